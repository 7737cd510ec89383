#include "manipulator.h"

#include <math.h>

/* math.pi */
#define PY_PI 3.141592653589793

void disturbance_torque(const ExternalDisturbance *d, double t, double out[2]) {
    out[0] = d->offset[0] + d->amplitude[0] * sin(2.0 * PY_PI * d->frequency[0] * t);
    out[1] = d->offset[1] + d->amplitude[1] * sin(2.0 * PY_PI * d->frequency[1] * t);
}

void held_torque(const Manipulator *model, const double tau[2], HeldTorque *held) {
    const ArmParameters *arm = &model->arm;
    held->keep = 1.0 - model->model_error;
    held->tau1 = tau[0];
    held->tau2 = tau[1];
    held->p2 = arm->p2;
    held->p3 = arm->p3;
    held->p1_p2 = arm->p1 + arm->p2;
    held->twice_p3 = 2.0 * arm->p3;
    held->p4_g = arm->p4 * arm->g;
    held->p5_g = arm->p5 * arm->g;
    held->offset1 = model->disturbance.offset[0];
    held->offset2 = model->disturbance.offset[1];
    held->amplitude1 = model->disturbance.amplitude[0];
    held->amplitude2 = model->disturbance.amplitude[1];
    held->omega1 = 2.0 * PY_PI * model->disturbance.frequency[0];
    held->omega2 = 2.0 * PY_PI * model->disturbance.frequency[1];
}

void held_acceleration(const HeldTorque *k, double t, double q1, double q2, double dq1, double dq2, double out[2]) {
    double rhs1 = k->keep * (k->tau1 + (k->offset1 + k->amplitude1 * sin(k->omega1 * t)));
    double rhs2 = k->keep * (k->tau2 + (k->offset2 + k->amplitude2 * sin(k->omega2 * t)));
    double c2 = cos(q2), h = k->p3 * sin(q2);
    double gravity2 = k->p5_g * cos(q1 + q2);
    double m11, m12, det;
    rhs1 -= -h * dq2 * dq1 + -h * (dq1 + dq2) * dq2 + (k->p4_g * cos(q1) + gravity2);
    rhs2 -= h * dq1 * dq1 + gravity2;
    m11 = k->p1_p2 + k->twice_p3 * c2;
    m12 = k->p2 + k->p3 * c2;
    det = m11 * k->p2 - m12 * m12;
    out[0] = (k->p2 * rhs1 - m12 * rhs2) / det;
    out[1] = (m11 * rhs2 - m12 * rhs1) / det;
}

void lumped_disturbance(const Manipulator *model, double t, const double q[2], const double dq[2],
                        const double ddq[2], double out[2]) {
    double uncertain_share = model->model_error / (1.0 - model->model_error);
    double m0[3], m0_ddq[2], bias[2], tau_d[2], lumped[2];
    inertia_matrix(&model->arm, q[1], m0);
    multiply_symmetric(m0, ddq, m0_ddq);
    bias_torque(&model->arm, q, dq, bias);
    disturbance_torque(&model->disturbance, t, tau_d);
    lumped[0] = tau_d[0] - uncertain_share * (m0_ddq[0] + bias[0]);
    lumped[1] = tau_d[1] - uncertain_share * (m0_ddq[1] + bias[1]);
    solve_symmetric(m0, lumped, out);
}

void integrate_two_joints(const HeldTorque *held, double t, double x[4], double duration, int substeps) {
    double h = duration / substeps;
    double half = 0.5 * h, sixth = h / 6.0;
    double q1 = x[0], q2 = x[1], v1 = x[2], v2 = x[3];
    double k[2], a1, b1, a2, b2, a3, b3, a4, b4;
    double q1_2, q2_2, v1_2, v2_2, q1_3, q2_3, v1_3, v2_3, q1_4, q2_4, v1_4, v2_4;
    double start, middle, n1, n2, n3, n4;
    int i;
    for (i = 0; i < substeps; i++) {
        start = t + (double)i * h;
        middle = start + 0.5 * h;
        held_acceleration(held, start, q1, q2, v1, v2, k);                          /* k1 */
        a1 = k[0]; b1 = k[1];
        q1_2 = q1 + half * v1; q2_2 = q2 + half * v2; v1_2 = v1 + half * a1; v2_2 = v2 + half * b1;
        held_acceleration(held, middle, q1_2, q2_2, v1_2, v2_2, k);                 /* k2 */
        a2 = k[0]; b2 = k[1];
        q1_3 = q1 + half * v1_2; q2_3 = q2 + half * v2_2; v1_3 = v1 + half * a2; v2_3 = v2 + half * b2;
        held_acceleration(held, middle, q1_3, q2_3, v1_3, v2_3, k);                 /* k3 */
        a3 = k[0]; b3 = k[1];
        q1_4 = q1 + h * v1_3; q2_4 = q2 + h * v2_3; v1_4 = v1 + h * a3; v2_4 = v2 + h * b3;
        held_acceleration(held, start + h, q1_4, q2_4, v1_4, v2_4, k);              /* k4 */
        a4 = k[0]; b4 = k[1];
        n1 = q1 + sixth * (v1 + 2.0 * v1_2 + 2.0 * v1_3 + v1_4);
        n2 = q2 + sixth * (v2 + 2.0 * v2_2 + 2.0 * v2_3 + v2_4);
        n3 = v1 + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        n4 = v2 + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        q1 = n1; q2 = n2; v1 = n3; v2 = n4;
    }
    x[0] = q1; x[1] = q2; x[2] = v1; x[3] = v2;
}
