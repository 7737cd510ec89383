/* The state of a controller FMU, whatever its joints and nominal model (model.c serves the paper's
 * FoNftsmController and every robot controller; each FMU's model.h adds its variables' M_ macros). */
#ifndef ARMCOSIM_CONTROLLER_MODEL_H
#define ARMCOSIM_CONTROLLER_MODEL_H

#include "control_law.h"

struct ModelData {
    LawSettings settings;             /* as set: the law's settings */
    JointGains joint_gains[CONTROLLER_JOINTS];   /* each joint's gains (the paper FMU: joint_gains[0] as set, copied) */
    NominalModel nominal;
    double q[CONTROLLER_JOINTS], dq[CONTROLLER_JOINTS], q_ref[CONTROLLER_JOINTS], dq_ref[CONTROLLER_JOINTS];
    double ddq_ref[CONTROLLER_JOINTS];
    int has_law;
    FoNftsmLaw law;
    int has_sample_period;
    double sample_period;
    ControlOutput output;
    int clip_torque;                  /* a robot controller's actuator limits (the paper FMU: 0, none) */
    double tau_max[CONTROLLER_JOINTS];
    FractionalDerivative fractional;  /* D^a and its history (the FMU state carries it) */
};

#endif
