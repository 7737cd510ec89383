/* FoNftsmController: the paper's controllers 1 to 4 as a sampled-data co-simulation model (mirrors
 * controller_fmu/fo_nftsm_controller_slave.py).  Each doStep(t, h) samples the inputs at t, runs one sample
 * of the law and holds the outputs until the next step.  model.c serves robot controllers too, with
 * their own model.h (per-joint gains, the robot as nominal model). */
#ifndef ARMCOSIM_FO_NFTSM_CONTROLLER_MODEL_H
#define ARMCOSIM_FO_NFTSM_CONTROLLER_MODEL_H

#include "controller_model.h"

/* The paper FMU has one value of each gain for both joints, set into joint_gains[0] and copied to
 * the other joint (a robot controller's model.h sets this to 1: gains per joint, in joint_gains). */
#define MODEL_GAINS_PER_JOINT 0

#define M_variant (m->settings.variant)
#define M_m1 (m->joint_gains[0].m1)
#define M_m2 (m->joint_gains[0].m2)
#define M_a (m->settings.a)
#define M_l1 (m->joint_gains[0].l1)
#define M_l2 (m->joint_gains[0].l2)
#define M_k1_hat0 (m->joint_gains[0].k1_hat0)
#define M_k2 (m->joint_gains[0].k2)
#define M_k3_hat0 (m->joint_gains[0].k3_hat0)
#define M_k4 (m->joint_gains[0].k4)
#define M_eta1 (m->joint_gains[0].eta1)
#define M_eta2 (m->joint_gains[0].eta2)
#define M_b1 (m->joint_gains[0].b1)
#define M_b2 (m->joint_gains[0].b2)
#define M_v (m->joint_gains[0].v)
#define M_h1 (m->joint_gains[0].h1)
#define M_h2 (m->joint_gains[0].h2)
#define M_b3_hat0 (m->joint_gains[0].b3_hat0)
#define M_equivalent_form (m->settings.equivalent_form)
#define M_de_floor (m->settings.de_floor)
#define M_fo_memory_length (m->settings.fo_memory_length)
#define M_d_hat0 (m->joint_gains[0].d_hat0)
#define M_p1 (m->nominal.p1)
#define M_p2 (m->nominal.p2)
#define M_p3 (m->nominal.p3)
#define M_p4 (m->nominal.p4)
#define M_p5 (m->nominal.p5)
#define M_g (m->nominal.g)
#define M_q_1 (m->q[0])
#define M_q_2 (m->q[1])
#define M_dq_1 (m->dq[0])
#define M_dq_2 (m->dq[1])
#define M_q_ref_1 (m->q_ref[0])
#define M_q_ref_2 (m->q_ref[1])
#define M_dq_ref_1 (m->dq_ref[0])
#define M_dq_ref_2 (m->dq_ref[1])
#define M_ddq_ref_1 (m->ddq_ref[0])
#define M_ddq_ref_2 (m->ddq_ref[1])
#define M_tau_1 (m->output.torque[0])
#define M_tau_2 (m->output.torque[1])
#define M_e_1 (m->output.tracking_error[0])
#define M_e_2 (m->output.tracking_error[1])
#define M_s_1 (m->output.sliding_variable[0])
#define M_s_2 (m->output.sliding_variable[1])
#define M_d_hat_1 (m->output.disturbance_estimate[0])
#define M_d_hat_2 (m->output.disturbance_estimate[1])
#define M_k1_hat_1 (m->output.k1_hat[0])
#define M_k1_hat_2 (m->output.k1_hat[1])
#define M_k3_hat_1 (m->output.k3_hat[0])
#define M_k3_hat_2 (m->output.k3_hat[1])
#define M_b3_hat_1 (m->output.b3_hat[0])
#define M_b3_hat_2 (m->output.b3_hat[1])
#define M_s_a_1 (m->output.observer_sliding_variable[0])
#define M_s_a_2 (m->output.observer_sliding_variable[1])

#endif
