/* A robot's controller FMU (mirrors controller_fmu/robot_controller_slave.py): the paper
 * controller's model (fo_nftsm_controller/model.c) for the robot's joints, every gain per joint, the
 * robot's dynamics as nominal model with its bodies and gravity as parameters. */
#ifndef ARMCOSIM_ROBOT_CONTROLLER_MODEL_H
#define ARMCOSIM_ROBOT_CONTROLLER_MODEL_H

#include "controller_model.h"

/* Gains per joint, in joint_gains; settings holds the law's settings. */
#define MODEL_GAINS_PER_JOINT 1

#define M_variant (m->settings.variant)
#define M_a (m->settings.a)
#define M_equivalent_form (m->settings.equivalent_form)
#define M_de_floor (m->settings.de_floor)
#define M_fo_memory_length (m->settings.fo_memory_length)
#define M_m1_(i) (m->joint_gains[(i) - 1].m1)
#define M_m2_(i) (m->joint_gains[(i) - 1].m2)
#define M_l1_(i) (m->joint_gains[(i) - 1].l1)
#define M_l2_(i) (m->joint_gains[(i) - 1].l2)
#define M_k1_hat0_(i) (m->joint_gains[(i) - 1].k1_hat0)
#define M_k2_(i) (m->joint_gains[(i) - 1].k2)
#define M_k3_hat0_(i) (m->joint_gains[(i) - 1].k3_hat0)
#define M_k4_(i) (m->joint_gains[(i) - 1].k4)
#define M_eta1_(i) (m->joint_gains[(i) - 1].eta1)
#define M_eta2_(i) (m->joint_gains[(i) - 1].eta2)
#define M_b1_(i) (m->joint_gains[(i) - 1].b1)
#define M_b2_(i) (m->joint_gains[(i) - 1].b2)
#define M_v_(i) (m->joint_gains[(i) - 1].v)
#define M_h1_(i) (m->joint_gains[(i) - 1].h1)
#define M_h2_(i) (m->joint_gains[(i) - 1].h2)
#define M_b3_hat0_(i) (m->joint_gains[(i) - 1].b3_hat0)
#define M_d_hat0_(i) (m->joint_gains[(i) - 1].d_hat0)
#define M_g (m->nominal.dynamics.gravity)
#define M_mass_(i) (m->nominal.dynamics.mass[(i) - 1])
#define M_com_x_(i) (m->nominal.dynamics.com[(i) - 1][0])
#define M_com_y_(i) (m->nominal.dynamics.com[(i) - 1][1])
#define M_com_z_(i) (m->nominal.dynamics.com[(i) - 1][2])
#define M_ixx_(i) (m->nominal.dynamics.inertia[(i) - 1][0])
#define M_ixy_(i) (m->nominal.dynamics.inertia[(i) - 1][1])
#define M_ixz_(i) (m->nominal.dynamics.inertia[(i) - 1][2])
#define M_iyy_(i) (m->nominal.dynamics.inertia[(i) - 1][3])
#define M_iyz_(i) (m->nominal.dynamics.inertia[(i) - 1][4])
#define M_izz_(i) (m->nominal.dynamics.inertia[(i) - 1][5])
#define M_nominal_damping_(i) (m->nominal.damping[(i) - 1])
#define M_nominal_friction_(i) (m->nominal.friction[(i) - 1])
#define M_friction_smoothing (m->nominal.friction_smoothing)
#define M_feedforward_velocity (m->nominal.feedforward_velocity)
#define M_held_torque_gain (m->nominal.held_torque_gain)
#define M_clip_torque (m->clip_torque)
#define M_tau_max_(i) (m->tau_max[(i) - 1])
#define M_q_(i) (m->q[(i) - 1])
#define M_dq_(i) (m->dq[(i) - 1])
#define M_q_ref_(i) (m->q_ref[(i) - 1])
#define M_dq_ref_(i) (m->dq_ref[(i) - 1])
#define M_ddq_ref_(i) (m->ddq_ref[(i) - 1])
#define M_tau_(i) (m->output.torque[(i) - 1])
#define M_e_(i) (m->output.tracking_error[(i) - 1])
#define M_s_(i) (m->output.sliding_variable[(i) - 1])
#define M_d_hat_(i) (m->output.disturbance_estimate[(i) - 1])
#define M_k1_hat_(i) (m->output.k1_hat[(i) - 1])
#define M_k3_hat_(i) (m->output.k3_hat[(i) - 1])
#define M_b3_hat_(i) (m->output.b3_hat[(i) - 1])
#define M_s_a_(i) (m->output.observer_sliding_variable[(i) - 1])

#endif
