/* A robot's joint-sensor FMU (mirrors sensor_fmu/joint_sensor_slave.py): inputs angle[i], outputs
 * q[i] and dq[i], a sampled device measuring at doStep(t, h) the angles of t. */
#ifndef ARMCOSIM_JOINT_SENSOR_MODEL_H
#define ARMCOSIM_JOINT_SENSOR_MODEL_H

#include "sensor.h"

struct ModelData {
    SensorSettings parameters;             /* as set */
    EncoderBank bank;
    double angle[SENSOR_JOINTS];           /* inputs */
    double out[2 * SENSOR_JOINTS];         /* q_m, dq_m */
};

#define M_counts (m->parameters.counts)
#define M_noise (m->parameters.noise)
#define M_delay (m->parameters.delay)
#define M_seed (m->parameters.seed)
#define M_velocity_filter (m->parameters.velocity_filter)
#define M_angle_(i) (m->angle[(i) - 1])
#define M_q_(i) (m->out[(i) - 1])
#define M_dq_(i) (m->out[SENSOR_JOINTS + (i) - 1])

#endif
