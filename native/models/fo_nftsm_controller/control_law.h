/* The sampled control law of controllers 1 to 4 for the controller's joints, each with its own
 * gains (the Python reference controller_fmu/control_law.py: FoNftsmLaw.step with the same
 * operations in the same order), over the FMU's nominal model (nominal_model.h). */
#ifndef ARMCOSIM_CONTROL_LAW_H
#define ARMCOSIM_CONTROL_LAW_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define initial_output ARMCOSIM_SYMBOL(initial_output)
#define law_init ARMCOSIM_SYMBOL(law_init)
#define law_step ARMCOSIM_SYMBOL(law_step)
#define law_limit_torque ARMCOSIM_SYMBOL(law_limit_torque)

#include "controller_joints.h"
#include "fractional.h"
#include "gains.h"
#include "nominal_model.h"
#include "observer.h"

#define LAW_JOINTS CONTROLLER_JOINTS

/* What one sample produces, per joint. */
typedef struct {
    double torque[LAW_JOINTS], tracking_error[LAW_JOINTS], sliding_variable[LAW_JOINTS];
    double disturbance_estimate[LAW_JOINTS], k1_hat[LAW_JOINTS], k3_hat[LAW_JOINTS];
    double b3_hat[LAW_JOINTS], observer_sliding_variable[LAW_JOINTS];   /* the observer's after this sample */
} ControlOutput;

/* Everything a law carries between samples, except the fractional derivative's history. */
typedef struct {
    LawSettings settings;                   /* variant, a, equivalent_form, de_floor, fo_memory_length */
    JointGains joint_gains[LAW_JOINTS];
    NominalModel nominal;
    ObserverState observer;
    double k1_hat[LAW_JOINTS], k3_hat[LAW_JOINTS], switching_integral[LAW_JOINTS], previous_fractional[LAW_JOINTS];
    long samples;
    double m1_l1[LAW_JOINTS], m2_l2[LAW_JOINTS], equivalent_scale[LAW_JOINTS];
    int clip_torque;                        /* clip to torque_limit, with anti-windup (law_limit_torque) */
    double torque_limit[LAW_JOINTS];
    int clipped[LAW_JOINTS];                /* per joint: the torque held now is clipped */
} FoNftsmLaw;

void initial_output(const JointGains *joints, ControlOutput *out);
void law_init(FoNftsmLaw *law, const LawSettings *settings, const JointGains *joints, const NominalModel *nominal);
/* Clip the torque to +-limit per joint from now on (clip nonzero), stopping a clipped joint's
 * integrals (FoNftsmLaw's torque_limit); law_init leaves the torque unlimited. */
void law_limit_torque(FoNftsmLaw *law, int clip, const double *limit);
/* One sample with D^a e of this sample given (the fractional derivative is updated by the caller);
 * 0, or -1 when the nominal M0 is not positive definite. */
int law_step(FoNftsmLaw *law, double step, const double *q, const double *dq, const double *q_ref,
             const double *dq_ref, const double *ddq_ref, const double *fractional, ControlOutput *out);

#endif
