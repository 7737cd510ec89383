/* Sinusoidal joint references q_d = offset + A sin(w t + phase) and two derivatives, per joint (the
 * Python reference trajectory_fmu/sine.py: the same operations in the same order). */
#ifndef ARMCOSIM_SINE_H
#define ARMCOSIM_SINE_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define sine_evaluate ARMCOSIM_SYMBOL(sine_evaluate)

#include "sine_joints.h"

typedef struct {
    double amplitude[SINE_JOINTS], angular_frequency[SINE_JOINTS], phase[SINE_JOINTS], offset[SINE_JOINTS];
} SineReference;

/* out = (q_d, dq_d, ddq_d) at time t, SINE_JOINTS values each. */
void sine_evaluate(const SineReference *r, double t, double *out);

#endif
