/* A joint reference from a table of quintic segments (the Python reference trajectory_fmu/table.py:
 * the same operations in the same order).  The table is compiled in: table_joints.h (its size) and
 * reference_table.h (its numbers) are written by the build from the motion. */
#ifndef ARMCOSIM_TABLE_H
#define ARMCOSIM_TABLE_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define table_evaluate ARMCOSIM_SYMBOL(table_evaluate)

#include "table_joints.h"

/* out = (q_d, dq_d, ddq_d) at time t, TABLE_JOINTS values each. */
void table_evaluate(double t, double *out);

#endif
