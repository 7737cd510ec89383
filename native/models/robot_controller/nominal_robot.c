/* The robot's dynamics as the control law's nominal model (RobotNominal): M0 by the CRBA, h0 by the
 * RNEA (plus the nominal damping and friction of the joints that have them), M0^-1 b by a Cholesky solve. */
#include "nominal_model.h"

#include <math.h>

#include "robot_bodies.h"

#define N ROBOT_JOINTS

/* nominal_robot.py held_torque_gains: phi_i = x / (1 - e^-x), x = D0_i (M0^-1)_ii h; 1.0 where D0_i = 0. */
static void held_torque_gains(const NominalModel *model, NominalInertia *m0, double step) {
    double unit[N], column[N];
    int i, j;
    for (i = 0; i < N; i++) {
        m0->hold[i] = 1.0;
        if (model->damping[i] == 0.0) continue;
        for (j = 0; j < N; j++) unit[j] = j == i ? 1.0 : 0.0;
        if (robot_cholesky_solve(N, m0->m, unit, column) != 0) continue;   /* nominal_solve reports it */
        {
            double x = model->damping[i] * column[i] * step;
            m0->hold[i] = x / -expm1(-x);
        }
    }
}

void nominal_inertia_and_bias(const NominalModel *model, const double *q, const double *dq, const double *dq_ref,
                              double step, NominalInertia *m0, double *bias) {
    const double *velocity = model->feedforward_velocity ? dq_ref : dq;
    int i;
    robot_inertia_and_bias(&model->dynamics, q, dq, m0->m, bias);
    for (i = 0; i < N; i++)
        if (model->damping[i] != 0.0) bias[i] = bias[i] + model->damping[i] * velocity[i];
    for (i = 0; i < N; i++)
        if (model->friction[i] != 0.0) bias[i] = bias[i] + model->friction[i] * tanh(velocity[i] / model->friction_smoothing);
    m0->held = 0;
    for (i = 0; i < N; i++) if (model->held_torque_gain && model->damping[i] != 0.0) m0->held = 1;
    if (m0->held) held_torque_gains(model, m0, step);
}

void nominal_multiply(const NominalInertia *m0, const double *x, double *out) {
    double scaled[N];
    const double *v = x;
    int i, j;
    if (m0->held) {                          /* M0 (phi x) */
        for (i = 0; i < N; i++) scaled[i] = m0->hold[i] * x[i];
        v = scaled;
    }
    for (i = 0; i < N; i++) {                /* each row summed left to right from its first product */
        const double *row = m0->m + i * N;
        double total = row[0] * v[0];
        for (j = 1; j < N; j++) total += row[j] * v[j];
        out[i] = total;
    }
}

int nominal_solve(const NominalInertia *m0, const double *b, double *out) {
    int i;
    if (robot_cholesky_solve(N, m0->m, b, out) != 0) return -1;
    if (m0->held)                            /* M0^-1 b / phi */
        for (i = 0; i < N; i++) out[i] = out[i] / m0->hold[i];
    return 0;
}

int nominal_problems(const NominalModel *model, char *problems, unsigned long size) {
    return robot_body_problems(&model->dynamics, problems, size);
}

void nominal_reset(NominalModel *model) {
    const RobotDynamics description = ROBOT_DESCRIPTION;     /* the kinematics, compiled in */
    model->dynamics = description;
}

void nominal_prepare(NominalModel *model) {
    robot_prepare(&model->dynamics);
}
