/* The robot's dynamics as the control law's nominal model (RobotNominal): M0 by the CRBA, h0 by the
 * RNEA (plus the nominal damping and friction of the joints that have them), M0^-1 b by a Cholesky solve. */
#include "nominal_model.h"

#include <math.h>

#include "robot_bodies.h"

#define N ROBOT_JOINTS

void nominal_inertia_and_bias(const NominalModel *model, const double *q, const double *dq, NominalInertia *m0,
                              double *bias) {
    int i;
    robot_inertia_and_bias(&model->dynamics, q, dq, m0->m, bias);
    for (i = 0; i < N; i++)
        if (model->damping[i] != 0.0) bias[i] = bias[i] + model->damping[i] * dq[i];
    for (i = 0; i < N; i++)
        if (model->friction[i] != 0.0) bias[i] = bias[i] + model->friction[i] * tanh(dq[i] / model->friction_smoothing);
}

void nominal_multiply(const NominalInertia *m0, const double *x, double *out) {
    int i, j;
    for (i = 0; i < N; i++) {                /* each row summed left to right from its first product */
        const double *row = m0->m + i * N;
        double total = row[0] * x[0];
        for (j = 1; j < N; j++) total += row[j] * x[j];
        out[i] = total;
    }
}

int nominal_solve(const NominalInertia *m0, const double *b, double *out) {
    return robot_cholesky_solve(N, m0->m, b, out);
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
