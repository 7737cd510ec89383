#include "control_law.h"

#include <math.h>
#include <string.h>

void initial_output(const ControllerGains *g, ControlOutput *out) {
    memset(out, 0, sizeof *out);
    out->k1_hat[0] = out->k1_hat[1] = g->k1_hat0;
    out->k3_hat[0] = out->k3_hat[1] = g->k3_hat0;
    out->disturbance_estimate[0] = out->disturbance_estimate[1] = g->d_hat0;
    out->b3_hat[0] = out->b3_hat[1] = g->b3_hat0;
}

void law_init(FoNftsmLaw *law, const ControllerGains *g, const ArmParameters *arm) {
    memset(law, 0, sizeof *law);
    law->gains = *g;
    law->nominal_arm = *arm;
    observer_init(&law->observer, g);
    law->k1_hat[0] = law->k1_hat[1] = g->k1_hat0;
    law->k3_hat[0] = law->k3_hat[1] = g->k3_hat0;
    law->m1_l1 = g->m1 * g->l1;
    law->m2_l2 = g->m2 * g->l2;
    law->equivalent_scale = 1.0 / (g->l2 * g->m2);
}

/* Equivalent term of eq. 29 (form 1) or its derivation from eq. 11 (form 2). */
static double fo_equivalent(const FoNftsmLaw *law, double e, double de, double fractional, double step, int joint) {
    const ControllerGains *g = &law->gains;
    double scale = law->equivalent_scale, fractional_rate, floored, magnitude;
    if (g->equivalent_form == 1)
        return scale * sig(de, 2.0 - g->l2) * (fractional + law->m1_l1 * pow(fabs(e), g->l1 - 1.0));
    fractional_rate = law->samples == 0 ? 0.0 : (fractional - law->previous_fractional[joint]) / step;
    magnitude = fabs(de);
    floored = g->de_floor > magnitude ? g->de_floor : magnitude;      /* Python max(|de|, de_floor) */
    return scale * pow(floored, 1.0 - g->l2) * (fractional_rate + law->m1_l1 * pow(fabs(e), g->l1 - 1.0) * de);
}

/* Explicit Euler for the integral term of eq. 12 and the adaptive laws eq. 13-14. */
static void advance(FoNftsmLaw *law, double step, const double surface[2], const double error_rate[2]) {
    const ControllerGains *g = &law->gains;
    double step_k2 = step * g->k2, step_eta1 = step * g->eta1, step_eta2 = step * g->eta2;
    double exponent = g->l2 - 1.0;
    int i;
    for (i = 0; i < 2; i++) {
        double s = surface[i];
        law->switching_integral[i] += step_k2 * sign(s);
        if (GAINS_ADAPTIVE(g)) {
            double common = law->m2_l2 * pow(fabs(error_rate[i]), exponent);
            law->k1_hat[i] += step_eta1 * common * pow(fabs(s), 1.5);                       /* eq. 13 */
            law->k3_hat[i] += step_eta2 * common * s * s;                                   /* eq. 14 */
        }
    }
}

void law_step(FoNftsmLaw *law, double step, const double q[2], const double dq[2], const double q_ref[2],
              const double dq_ref[2], const double ddq_ref[2], const double fractional[2], ControlOutput *out) {
    const ControllerGains *g = &law->gains;
    double m1 = g->m1, m2 = g->m2, l1 = g->l1, l2 = g->l2, k4 = g->k4;
    double error[2], error_rate[2], d_hat[2], surface[2], commanded[2];
    double m0[3], bias[3], m0_commanded[2], torque[2], held[2], nominal[2];
    int i;
    error[0] = q_ref[0] - q[0];                                                             /* eq. 8 */
    error[1] = q_ref[1] - q[1];
    error_rate[0] = dq_ref[0] - dq[0];
    error_rate[1] = dq_ref[1] - dq[1];
    observer_update(&law->observer, g, dq, step, d_hat);                                    /* eq. 16-19 */
    for (i = 0; i < 2; i++) {
        double e = error[i], de = error_rate[i], s, equivalent, reaching, compensation;
        if (GAINS_FRACTIONAL_SURFACE(g)) {
            s = fractional[i] + m1 * sig(e, l1) + m2 * sig(de, l2);                         /* eq. 10 */
            equivalent = fo_equivalent(law, e, de, fractional[i], step, i);
        } else {
            s = de + m1 * sig(e, l1);                                                       /* NTSM */
            equivalent = law->m1_l1 * de * pow(fabs(e), l1 - 1.0);                          /* eq. 37 */
        }
        reaching = law->k1_hat[i] * sig(s, 0.5) + law->switching_integral[i]                /* eq. 12 */
                   + law->k3_hat[i] * s + k4 * sign(s);
        compensation = GAINS_COMPENSATES(g) ? d_hat[i] : 0.0;
        commanded[i] = ddq_ref[i] + reaching + equivalent - compensation;
        surface[i] = s;
    }
    inertia_matrix(&law->nominal_arm, q[1], m0);
    bias_torque(&law->nominal_arm, q, dq, bias);
    multiply_symmetric(m0, commanded, m0_commanded);
    torque[0] = m0_commanded[0] + bias[0];                                                   /* eq. 29 */
    torque[1] = m0_commanded[1] + bias[1];
    memcpy(out->torque, torque, sizeof torque);
    memcpy(out->tracking_error, error, sizeof error);
    memcpy(out->sliding_variable, surface, sizeof surface);
    memcpy(out->disturbance_estimate, d_hat, sizeof d_hat);
    memcpy(out->k1_hat, law->k1_hat, sizeof law->k1_hat);
    memcpy(out->k3_hat, law->k3_hat, sizeof law->k3_hat);
    memcpy(out->b3_hat, law->observer.switching_gain, sizeof out->b3_hat);
    memcpy(out->observer_sliding_variable, law->observer.sliding_variable, sizeof out->observer_sliding_variable);
    advance(law, step, surface, error_rate);
    law->previous_fractional[0] = fractional[0];
    law->previous_fractional[1] = fractional[1];
    /* The observer's model of the coming interval: M0^-1 (tau - C0 dq - G0) (eq. 17). */
    held[0] = torque[0] - bias[0];
    held[1] = torque[1] - bias[1];
    solve_symmetric(m0, held, nominal);
    law->observer.nominal_acceleration[0] = nominal[0];
    law->observer.nominal_acceleration[1] = nominal[1];
    law->samples += 1;
}
