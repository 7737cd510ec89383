#include "arm_dynamics.h"

#include <math.h>

#include "pyformat.h"

void inertia_matrix(const ArmParameters *arm, double q2, double m[3]) {
    double c2 = cos(q2);
    double m12 = arm->p2 + arm->p3 * c2;
    m[0] = arm->p1 + arm->p2 + 2.0 * arm->p3 * c2;
    m[1] = m12;
    m[2] = arm->p2;
}

void coriolis_matrix(const ArmParameters *arm, double q2, double dq1, double dq2, double c[4]) {
    double h = arm->p3 * sin(q2);
    c[0] = -h * dq2;
    c[1] = -h * (dq1 + dq2);
    c[2] = h * dq1;
    c[3] = 0.0;
}

void gravity_vector(const ArmParameters *arm, double q1, double q2, double g[2]) {
    double c12 = cos(q1 + q2);
    g[0] = arm->p4 * arm->g * cos(q1) + arm->p5 * arm->g * c12;
    g[1] = arm->p5 * arm->g * c12;
}

void bias_torque(const ArmParameters *arm, const double q[2], const double dq[2], double out[2]) {
    double c[4], g[2];
    coriolis_matrix(arm, q[1], dq[0], dq[1], c);
    gravity_vector(arm, q[0], q[1], g);
    out[0] = c[0] * dq[0] + c[1] * dq[1] + g[0];
    out[1] = c[2] * dq[0] + c[3] * dq[1] + g[1];
}

void multiply_symmetric(const double m[3], const double x[2], double out[2]) {
    double a = m[0] * x[0] + m[1] * x[1];
    double b = m[1] * x[0] + m[2] * x[1];
    out[0] = a;
    out[1] = b;
}

void solve_symmetric(const double m[3], const double b[2], double out[2]) {
    double det = m[0] * m[2] - m[1] * m[1];
    double x0 = (m[2] * b[0] - m[1] * b[1]) / det;
    double x1 = (m[0] * b[1] - m[1] * b[0]) / det;
    out[0] = x0;
    out[1] = x1;
}

int arm_problems(const ArmParameters *arm, char *problems, unsigned long size) {
    /* Non-finite values and p1, p2 <= 0 are refused by the parameter ranges before this runs. */
    if (arm->p1 > 0 && arm->p2 > 0 && arm->p1 * arm->p2 <= pow(arm->p3, 2.0)) {
        char product[40], square[40];
        py_repr(arm->p1 * arm->p2, product, sizeof product);
        py_repr(pow(arm->p3, 2.0), square, sizeof square);
        text_append(problems, size, "%sp1 p2 = %s must exceed p3^2 = %s for a positive definite inertia matrix",
                    problems[0] ? "; " : "", product, square);
        return 1;
    }
    return 0;
}
