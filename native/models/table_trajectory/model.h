/* A table trajectory FMU (mirrors trajectory_fmu/table_trajectory_slave.py): the motion's table
 * compiled in; the reference at t is the table's at t - delay.  After doStep(t, h) the outputs are
 * the reference at t + h.  Its model functions are the sine trajectory's (sine_trajectory/model.c). */
#ifndef ARMCOSIM_TABLE_TRAJECTORY_MODEL_H
#define ARMCOSIM_TABLE_TRAJECTORY_MODEL_H

#include "table.h"

struct ModelData {
    double delay;                     /* as set (s) */
    double time, start_time;
    int evaluated;                    /* out[] holds the reference at evaluated_time */
    double evaluated_time;
    double out[3 * TABLE_JOINTS];     /* q_ref, dq_ref, ddq_ref */
};

/* model.c's reference: the table, shifted by delay (nothing to adopt: the parameter is read as it is). */
#define TRAJECTORY_ADOPT_PARAMETERS(m) ((void)(m))
#define TRAJECTORY_EVALUATE(m, out) table_evaluate((m)->time - (m)->delay, (out))

#define M_delay (m->delay)
#define M_q_ref_(i) (m->out[(i) - 1])
#define M_dq_ref_(i) (m->out[TABLE_JOINTS + (i) - 1])
#define M_ddq_ref_(i) (m->out[2 * TABLE_JOINTS + (i) - 1])

#endif
