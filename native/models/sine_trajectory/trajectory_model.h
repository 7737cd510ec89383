/* The state of a trajectory FMU, whatever its joints (model.c serves the paper's SineTrajectory and
 * every robot trajectory; each FMU's model.h adds its variables' M_ macros). */
#ifndef ARMCOSIM_TRAJECTORY_MODEL_H
#define ARMCOSIM_TRAJECTORY_MODEL_H

#include "sine.h"

struct ModelData {
    SineReference parameters;         /* as set */
    SineReference reference;          /* in use: the start values until initialisation */
    double time, start_time;
    int evaluated;                    /* out[] holds the reference at evaluated_time */
    double evaluated_time;
    double out[3 * SINE_JOINTS];      /* q_ref, dq_ref, ddq_ref */
};

/* What model.c does with the reference: the parameters become the reference in use (at reset and
 * initialisation), and the reference at the model's time is written to out. */
#define TRAJECTORY_ADOPT_PARAMETERS(m) ((m)->reference = (m)->parameters)
#define TRAJECTORY_EVALUATE(m, out) sine_evaluate(&(m)->reference, (m)->time, (out))

#endif
