/* What the control law asks of its nominal model (controller_fmu/nominal.py NominalModel); the
 * types come from the FMU's own nominal.h, the functions from its nominal_*.c. */
#ifndef ARMCOSIM_NOMINAL_MODEL_H
#define ARMCOSIM_NOMINAL_MODEL_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define nominal_reset ARMCOSIM_SYMBOL(nominal_reset)
#define nominal_prepare ARMCOSIM_SYMBOL(nominal_prepare)
#define nominal_inertia_and_bias ARMCOSIM_SYMBOL(nominal_inertia_and_bias)
#define nominal_multiply ARMCOSIM_SYMBOL(nominal_multiply)
#define nominal_solve ARMCOSIM_SYMBOL(nominal_solve)
#define nominal_problems ARMCOSIM_SYMBOL(nominal_problems)

#include "controller_joints.h"
#include "nominal.h"

/* The model's constants that are no FMU parameters (before the parameters' start values are set). */
void nominal_reset(NominalModel *model);
/* Derive what the model needs from its parameters as set (before the rest). */
void nominal_prepare(NominalModel *model);
/* M0(q) and h0 = C0(q, dq) dq + G0(q) for a torque held over `step` (the sample period), dq_ref the
 * reference velocity (a friction model's direction of motion). */
void nominal_inertia_and_bias(const NominalModel *model, const double *q, const double *dq, const double *dq_ref,
                              double step, NominalInertia *m0, double *bias);
/* M0 x. */
void nominal_multiply(const NominalInertia *m0, const double *x, double *out);
/* M0^-1 b; 0, or -1 when M0 is not positive definite. */
int nominal_solve(const NominalInertia *m0, const double *b, double *out);
/* The nominal model's problems beyond the parameter ranges, appended to `problems` ("; "-separated);
 * returns how many. */
int nominal_problems(const NominalModel *model, char *problems, unsigned long size);

#endif
