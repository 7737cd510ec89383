/* A robot's MuJoCo plant FMU (mirrors plant_fmu/mujoco_arm_slave.py): the paper plant's model
 * (two_link_arm/model.c) over the MuJoCo plant (plant.h, mujoco_plant.c). Inputs tau; outputs q, dq
 * (the state at the current communication point) and ddq, d (direct feedthrough of tau). */
#ifndef ARMCOSIM_MUJOCO_ARM_MODEL_H
#define ARMCOSIM_MUJOCO_ARM_MODEL_H

#include "plant_model.h"

/* The FMI variables: scalars by name, per-joint families x[i] as M_x_(i) (the build writes M_x_1 ..). */
#define M_model_error (m->parameters.model_error)
#define M_substeps (m->substeps)
#define M_limit_torque (m->parameters.limit_torque)
#define M_integrator (m->parameters.integrator)
#define M_joint_limits (m->parameters.joint_limits)
#define M_payload_mass (m->parameters.payload_mass)
#define M_payload_com_x (m->parameters.payload_com[0])
#define M_payload_com_y (m->parameters.payload_com[1])
#define M_payload_com_z (m->parameters.payload_com[2])
#define M_payload_ixx (m->parameters.payload_inertia[0])
#define M_payload_iyy (m->parameters.payload_inertia[1])
#define M_payload_izz (m->parameters.payload_inertia[2])
#define M_payload_time (m->parameters.payload_time)
#define M_armature_(i) (m->parameters.armature[(i) - 1])
#define M_frictionloss_(i) (m->parameters.frictionloss[(i) - 1])
#define M_disturbance_offset_(i) (m->parameters.disturbance.offset[(i) - 1])
#define M_disturbance_amplitude_(i) (m->parameters.disturbance.amplitude[(i) - 1])
#define M_disturbance_frequency_(i) (m->parameters.disturbance.frequency[(i) - 1])
#define M_damping_(i) (m->parameters.damping[(i) - 1])
#define M_friction_(i) (m->parameters.friction[(i) - 1])
#define M_effort_(i) (m->parameters.effort[(i) - 1])
#define M_q0_(i) (m->q0[(i) - 1])
#define M_dq0_(i) (m->dq0[(i) - 1])
#define M_tau_(i) (m->tau[(i) - 1])
#define M_q_(i) (m->out[(i) - 1])
#define M_dq_(i) (m->out[N_PLANT + (i) - 1])
#define M_ddq_(i) (m->out[2 * N_PLANT + (i) - 1])
#define M_d_(i) (m->out[3 * N_PLANT + (i) - 1])

#endif
