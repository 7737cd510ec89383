/* Rigid-body dynamics of a serial manipulator of n revolute or prismatic joints,
 * M(q) ddq + C(q, dq) dq + G(q) = tau, in joint frames (recursive Newton-Euler for C dq + G and G,
 * composite rigid bodies for M, a Cholesky solve for the forward dynamics).
 *
 * The C twin of robot_model/dynamics.py (the Python reference): one function per Python function,
 * the same floating-point operations in the same order, so every result is bit-identical when
 * compiled with -ffp-contract=off (no fused multiply-add) and linked with the libm CPython uses.
 * No global state, no allocation: the description is one flat struct with an array per joint
 * quantity, and every work buffer lives on the caller's stack.
 */
#ifndef ARMCOSIM_ROBOT_DYNAMICS_H
#define ARMCOSIM_ROBOT_DYNAMICS_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define robot_prepare ARMCOSIM_SYMBOL(robot_prepare)
#define robot_inverse_dynamics ARMCOSIM_SYMBOL(robot_inverse_dynamics)
#define robot_bias_forces ARMCOSIM_SYMBOL(robot_bias_forces)
#define robot_gravity_forces ARMCOSIM_SYMBOL(robot_gravity_forces)
#define robot_inertia_matrix ARMCOSIM_SYMBOL(robot_inertia_matrix)
#define robot_inertia_and_bias ARMCOSIM_SYMBOL(robot_inertia_and_bias)
#define robot_cholesky_solve ARMCOSIM_SYMBOL(robot_cholesky_solve)
#define robot_forward_dynamics ARMCOSIM_SYMBOL(robot_forward_dynamics)
#define robot_kinetic_energy ARMCOSIM_SYMBOL(robot_kinetic_energy)
#define robot_potential_energy ARMCOSIM_SYMBOL(robot_potential_energy)
#define robot_dynamics_struct_size ARMCOSIM_SYMBOL(robot_dynamics_struct_size)
#define robot_damping_stiffness ARMCOSIM_SYMBOL(robot_damping_stiffness)
#define robot_stiff_substeps ARMCOSIM_SYMBOL(robot_stiff_substeps)

/* The most joints a native robot FMU has (the native build refuses a longer chain by name). */
#define ROBOT_MAX_JOINTS 16

enum { ROBOT_REVOLUTE = 0, ROBOT_PRISMATIC = 1 };

/* robot_model.description.RobotDescription: per actuated joint i (0-based), the fixed transform
 * from joint i-1's frame (the root link for i = 0) to joint i's frame (rotation row-major, so a
 * vector x of joint i's frame is rotation x + translation in the parent's), the joint axis in
 * joint i's frame, and the body joint i moves, in joint i's frame: mass, centre of mass, and the
 * inertia about the centre of mass (ixx, ixy, ixz, iyy, iyz, izz). Gravity acts along -z of the
 * root link. Below them, what robot_prepare derives (joint_constants_of): E(q) = U + cos q V +
 * sin q W, u = R0 a, the first moment h = m c and the inertia Io about the joint's origin. */
typedef struct {
    int n;
    int joint_type[ROBOT_MAX_JOINTS];               /* ROBOT_REVOLUTE or ROBOT_PRISMATIC */
    double origin_rotation[ROBOT_MAX_JOINTS][9];
    double origin_translation[ROBOT_MAX_JOINTS][3];
    double axis[ROBOT_MAX_JOINTS][3];
    double mass[ROBOT_MAX_JOINTS];
    double com[ROBOT_MAX_JOINTS][3];
    double inertia[ROBOT_MAX_JOINTS][6];
    double gravity;
    double armature[ROBOT_MAX_JOINTS];              /* rotor inertia on M's diagonal (0: none) */
    /* derived by robot_prepare */
    double big_u[ROBOT_MAX_JOINTS][9], big_v[ROBOT_MAX_JOINTS][9], big_w[ROBOT_MAX_JOINTS][9];
    double u[ROBOT_MAX_JOINTS][3];
    double first_moment[ROBOT_MAX_JOINTS][3];
    double origin_inertia[ROBOT_MAX_JOINTS][6];
} RobotDynamics;

/* Derive the per-joint constants from the description (after any change of it, before the rest). */
void robot_prepare(RobotDynamics *robot);
/* tau = M(q) ddq + C(q, dq) dq + G(q) (RNEA, gravity included; with the armature's armature ddq). */
void robot_inverse_dynamics(const RobotDynamics *robot, const double *q, const double *dq, const double *ddq,
                            double *tau);
/* C(q, dq) dq + G(q): the RNEA with ddq = 0. */
void robot_bias_forces(const RobotDynamics *robot, const double *q, const double *dq, double *out);
/* G(q). */
void robot_gravity_forces(const RobotDynamics *robot, const double *q, double *out);
/* M(q), n x n row-major (CRBA; symmetric). */
void robot_inertia_matrix(const RobotDynamics *robot, const double *q, double *matrix);
/* M(q) and C(q, dq) dq + G(q) at once (the joint transforms computed once; the same values). */
void robot_inertia_and_bias(const RobotDynamics *robot, const double *q, const double *dq, double *matrix,
                            double *bias);
/* x with matrix x = rhs, matrix n x n row-major symmetric positive definite (Cholesky, its lower
 * triangle read); 0, or -1 when a pivot is not positive (x is then left unchanged). */
int robot_cholesky_solve(int n, const double *matrix, const double *rhs, double *x);
/* ddq with M(q) ddq = tau - (C(q, dq) dq + G(q)); 0, or -1 when M is not positive definite. */
int robot_forward_dynamics(const RobotDynamics *robot, const double *q, const double *dq, const double *tau,
                           double *ddq);
/* The kinetic energy from the body velocities, and the potential energy of gravity (zero at the
 * root's origin). */
double robot_kinetic_energy(const RobotDynamics *robot, const double *q, const double *dq);
double robot_potential_energy(const RobotDynamics *robot, const double *q);
/* sizeof(RobotDynamics), for foreign-function callers (ctypes checks its own layout against it). */
int robot_dynamics_struct_size(void);

/* A plant's joint damping and its RK4 step (plant_fmu/robot_plant.py: DAMPING_STEP_LIMIT,
 * MAX_STIFF_SUBSTEPS, STICKING_TIME; the Newton-Euler and the MuJoCo plant subdivide a step alike). */
#define ROBOT_DAMPING_STEP_LIMIT 1.0
#define ROBOT_MAX_STIFF_SUBSTEPS 10000
#define ROBOT_STICKING_TIME 1e-3
/* robot_plant.py damping_stiffness: keep sum_i D_i (M(q)^-1)_ii, 0.0 without damping; -1.0 when M
 * is not positive definite. */
double robot_damping_stiffness(const RobotDynamics *robot, const double *q, double keep, const double *damping);
/* robot_plant.py stiff_substeps: at least substeps, and enough that (step / sub-steps) stiffness <=
 * ROBOT_DAMPING_STEP_LIMIT (at most ROBOT_MAX_STIFF_SUBSTEPS). */
int robot_stiff_substeps(double stiffness, double step, int substeps);

#endif
