/* A robot controller's nominal model M0, C0, G0: the robot's rigid-body dynamics (RobotNominal of
 * controller_fmu/nominal_robot.py), its bodies and gravity the FMU's parameters, with the joints'
 * nominal damping D0 and Coulomb friction F0 (h0 = C0 dq + G0 + D0 dq + F0 tanh(dq / eps)). */
#ifndef ARMCOSIM_NOMINAL_H
#define ARMCOSIM_NOMINAL_H

#include "robot_description.h"
#include "robot_dynamics.h"

typedef struct {
    RobotDynamics dynamics;
    double damping[ROBOT_JOINTS], friction[ROBOT_JOINTS];
    double friction_smoothing;              /* eps of tanh(dq / eps) */
    int feedforward_velocity;               /* 1: D0 and F0 compensated at dq_ref, 0: at dq */
    int held_torque_gain;                   /* 1: phi scales a damped joint's acceleration (HeldInertia) */
} NominalModel;
typedef struct {
    double m[ROBOT_JOINTS * ROBOT_JOINTS];   /* row-major */
    int held;                                /* a nominal damping: hold holds phi (HeldInertia) */
    double hold[ROBOT_JOINTS];
} NominalInertia;

#endif
