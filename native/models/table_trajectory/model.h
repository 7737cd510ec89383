/* A table trajectory FMU (mirrors trajectory_fmu/table_trajectory_slave.py): the motion's table
 * compiled in; the reference at t is the table's at t - delay.  After doStep(t, h) the outputs are the reference at t + h. */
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

#define M_delay (m->delay)
#define M_q_ref_(i) (m->out[(i) - 1])
#define M_dq_ref_(i) (m->out[TABLE_JOINTS + (i) - 1])
#define M_ddq_ref_(i) (m->out[2 * TABLE_JOINTS + (i) - 1])

#endif
