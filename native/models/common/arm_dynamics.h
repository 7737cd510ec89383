/* Rigid-body dynamics of the planar two-link arm, M(q) ddq + C(q, dq) dq + G(q) = tau.
 * One function per function of robot_model/closed_form.py (the Python reference), the same
 * floating-point operations in the same order (see there for the model and its sources). */
#ifndef ARMCOSIM_ARM_DYNAMICS_H
#define ARMCOSIM_ARM_DYNAMICS_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define inertia_matrix ARMCOSIM_SYMBOL(inertia_matrix)
#define coriolis_matrix ARMCOSIM_SYMBOL(coriolis_matrix)
#define gravity_vector ARMCOSIM_SYMBOL(gravity_vector)
#define bias_torque ARMCOSIM_SYMBOL(bias_torque)
#define multiply_symmetric ARMCOSIM_SYMBOL(multiply_symmetric)
#define solve_symmetric ARMCOSIM_SYMBOL(solve_symmetric)
#define arm_problems ARMCOSIM_SYMBOL(arm_problems)

typedef struct {
    double p1, p2, p3, p4, p5, g;
} ArmParameters;

/* Symmetric 2x2 matrix stored as (m11, m12, m22); general 2x2 row-major (c11, c12, c21, c22). */
void inertia_matrix(const ArmParameters *arm, double q2, double m[3]);
void coriolis_matrix(const ArmParameters *arm, double q2, double dq1, double dq2, double c[4]);
void gravity_vector(const ArmParameters *arm, double q1, double q2, double g[2]);
void bias_torque(const ArmParameters *arm, const double q[2], const double dq[2], double out[2]);
void multiply_symmetric(const double m[3], const double x[2], double out[2]);
void solve_symmetric(const double m[3], const double b[2], double out[2]);
/* ArmParameters.problems() beyond the range checks: M positive definite (p1 p2 > p3^2); appends
 * to `problems` ("; "-separated) and returns the number of problems found. */
int arm_problems(const ArmParameters *arm, char *problems, unsigned long size);

#endif
