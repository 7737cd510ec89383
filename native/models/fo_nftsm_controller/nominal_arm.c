/* The closed-form two-link arm as the control law's nominal model (ClosedFormArm). */
#include "nominal_model.h"

void nominal_inertia_and_bias(const NominalModel *model, const double *q, const double *dq, const double *dq_ref,
                              double step, NominalInertia *m0, double *bias) {
    (void)dq_ref;
    (void)step;
    inertia_matrix(model, q[1], m0->m);
    bias_torque(model, q, dq, bias);
}

void nominal_multiply(const NominalInertia *m0, const double *x, double *out) {
    multiply_symmetric(m0->m, x, out);
}

int nominal_solve(const NominalInertia *m0, const double *b, double *out) {
    solve_symmetric(m0->m, b, out);
    return 0;
}

int nominal_problems(const NominalModel *model, char *problems, unsigned long size) {
    return arm_problems(model, problems, size);
}

void nominal_reset(NominalModel *model) {
    (void)model;                               /* p1..p5 and g are all parameters */
}

void nominal_prepare(NominalModel *model) {
    (void)model;                               /* the closed form needs nothing derived */
}
