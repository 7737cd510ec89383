/* The true manipulator (nominal arm / (1 - model_error)), its external disturbance, and the RK4
 * integration with the torque held: robot_model/closed_form_manipulator.py, disturbance.py and
 * plant_fmu/integrator.py (the Python reference), with the same floating-point operations in the same order. */
#ifndef ARMCOSIM_MANIPULATOR_H
#define ARMCOSIM_MANIPULATOR_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define disturbance_torque ARMCOSIM_SYMBOL(disturbance_torque)
#define held_torque ARMCOSIM_SYMBOL(held_torque)
#define held_acceleration ARMCOSIM_SYMBOL(held_acceleration)
#define lumped_disturbance ARMCOSIM_SYMBOL(lumped_disturbance)
#define integrate_two_joints ARMCOSIM_SYMBOL(integrate_two_joints)

#include "arm_dynamics.h"

typedef struct {
    double offset[2], amplitude[2], frequency[2];
} ExternalDisturbance;

typedef struct {
    ArmParameters arm;
    double model_error;
    ExternalDisturbance disturbance;
} Manipulator;

/* Manipulator.held_torque_acceleration(tau): the products formed once per held torque. */
typedef struct {
    double keep, tau1, tau2, p2, p3, p1_p2, twice_p3, p4_g, p5_g;
    double offset1, offset2, amplitude1, amplitude2, omega1, omega2;
} HeldTorque;

void disturbance_torque(const ExternalDisturbance *d, double t, double out[2]);
void held_torque(const Manipulator *model, const double tau[2], HeldTorque *held);
void held_acceleration(const HeldTorque *held, double t, double q1, double q2, double dq1, double dq2,
                       double out[2]);
void lumped_disturbance(const Manipulator *model, double t, const double q[2], const double dq[2],
                        const double ddq[2], double out[2]);
/* integrator.integrate_two_joints: x = (q1, q2, dq1, dq2) advanced over `duration` in `substeps` RK4 steps. */
void integrate_two_joints(const HeldTorque *held, double t, double x[4], double duration, int substeps);

#endif
