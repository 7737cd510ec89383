#include "control_law.h"

#include <math.h>
#include <string.h>

#define N LAW_JOINTS

void initial_output(const JointGains *joints, ControlOutput *out) {
    int i;
    memset(out, 0, sizeof *out);
    for (i = 0; i < N; i++) {
        out->disturbance_estimate[i] = joints[i].d_hat0;
        out->k1_hat[i] = joints[i].k1_hat0;
        out->k3_hat[i] = joints[i].k3_hat0;
        out->b3_hat[i] = joints[i].b3_hat0;
    }
}

void law_init(FoNftsmLaw *law, const LawSettings *settings, const JointGains *joints, const NominalModel *nominal) {
    int i;
    memset(law, 0, sizeof *law);
    law->settings = *settings;
    memcpy(law->joint_gains, joints, sizeof law->joint_gains);
    law->nominal = *nominal;
    observer_init(&law->observer, joints);
    for (i = 0; i < N; i++) {
        const JointGains *g = joints + i;
        law->k1_hat[i] = g->k1_hat0;
        law->k3_hat[i] = g->k3_hat0;
        law->m1_l1[i] = g->m1 * g->l1;
        law->m2_l2[i] = g->m2 * g->l2;
        law->equivalent_scale[i] = 1.0 / (g->l2 * g->m2);
    }
}

void law_limit_torque(FoNftsmLaw *law, int clip, const double *limit) {
    law->clip_torque = clip != 0;
    memcpy(law->torque_limit, limit, sizeof law->torque_limit);
}

/* Equivalent term of eq. 29 (form 1) or its derivation from eq. 11 (form 2). */
static double fo_equivalent(const FoNftsmLaw *law, double e, double de, double fractional, double step, int joint) {
    const JointGains *g = law->joint_gains + joint;
    double scale = law->equivalent_scale[joint], m1_l1 = law->m1_l1[joint], fractional_rate, floored, magnitude;
    if (law->settings.equivalent_form == 1)
        return scale * sig(de, 2.0 - g->l2) * (fractional + m1_l1 * pow(fabs(e), g->l1 - 1.0));
    fractional_rate = law->samples == 0 ? 0.0 : (fractional - law->previous_fractional[joint]) / step;
    magnitude = fabs(de);
    floored = law->settings.de_floor > magnitude ? law->settings.de_floor : magnitude;  /* Python max(|de|, de_floor) */
    return scale * pow(floored, 1.0 - g->l2) * (fractional_rate + m1_l1 * pow(fabs(e), g->l1 - 1.0) * de);
}

/* Explicit Euler for the integral term of eq. 12 and the adaptive laws eq. 13-14. */
static void advance(FoNftsmLaw *law, double step, const double *surface, const double *error_rate) {
    int i;
    for (i = 0; i < N; i++) {
        const JointGains *g = law->joint_gains + i;
        double step_k2 = step * g->k2, step_eta1 = step * g->eta1, step_eta2 = step * g->eta2;
        double exponent = g->l2 - 1.0;
        double s = surface[i];
        if (law->clipped[i]) continue;             /* anti-windup: no integration while the joint is clipped */
        law->switching_integral[i] += step_k2 * sign(s);
        if (LAW_ADAPTIVE(&law->settings)) {
            double common = law->m2_l2[i] * pow(fabs(error_rate[i]), exponent);
            law->k1_hat[i] += step_eta1 * common * pow(fabs(s), 1.5);                       /* eq. 13 */
            law->k3_hat[i] += step_eta2 * common * s * s;                                   /* eq. 14 */
        }
    }
}

int law_step(FoNftsmLaw *law, double step, const double *q, const double *dq, const double *q_ref,
             const double *dq_ref, const double *ddq_ref, const double *fractional, ControlOutput *out) {
    const LawSettings *settings = &law->settings;
    double error[N], error_rate[N], d_hat[N], surface[N], commanded[N];
    double bias[N], m0_commanded[N], torque[N], demand[N], held[N], nominal[N];
    NominalInertia m0;
    int i;
    for (i = 0; i < N; i++) error[i] = q_ref[i] - q[i];                                      /* eq. 8 */
    for (i = 0; i < N; i++) error_rate[i] = dq_ref[i] - dq[i];
    observer_update(&law->observer, law->joint_gains, dq, step, law->clip_torque ? law->clipped : NULL,
                    d_hat);                                                                   /* eq. 16-19 */
    for (i = 0; i < N; i++) {
        const JointGains *g = law->joint_gains + i;
        double m1 = g->m1, m2 = g->m2, l1 = g->l1, l2 = g->l2, k4 = g->k4;
        double e = error[i], de = error_rate[i], s, equivalent, reaching, compensation;
        if (LAW_FRACTIONAL_SURFACE(settings)) {
            s = fractional[i] + m1 * sig(e, l1) + m2 * sig(de, l2);                         /* eq. 10 */
            equivalent = fo_equivalent(law, e, de, fractional[i], step, i);
        } else {
            s = de + m1 * sig(e, l1);                                                       /* NTSM */
            equivalent = law->m1_l1[i] * de * pow(fabs(e), l1 - 1.0);                       /* eq. 37 */
        }
        reaching = law->k1_hat[i] * sig(s, 0.5) + law->switching_integral[i]                /* eq. 12 */
                   + law->k3_hat[i] * s + k4 * sign(s);
        compensation = LAW_COMPENSATES(settings) ? d_hat[i] : 0.0;
        commanded[i] = ddq_ref[i] + reaching + equivalent - compensation;
        surface[i] = s;
    }
    nominal_inertia_and_bias(&law->nominal, q, dq, dq_ref, step, &m0, bias);
    nominal_multiply(&m0, commanded, m0_commanded);
    for (i = 0; i < N; i++) torque[i] = demand[i] = m0_commanded[i] + bias[i];              /* eq. 29 */
    if (law->clip_torque) {
        for (i = 0; i < N; i++) {                  /* Python's min(max(tau, -limit), limit) */
            double limit = law->torque_limit[i];
            law->clipped[i] = fabs(demand[i]) > limit;
            if (-limit > torque[i]) torque[i] = -limit;
            if (limit < torque[i]) torque[i] = limit;
        }
    }
    /* The observer's model of the coming interval: M0^-1 (tau - C0 dq - G0) (eq. 17). */
    for (i = 0; i < N; i++) held[i] = torque[i] - bias[i];
    if (nominal_solve(&m0, held, nominal) != 0) return -1;
    memcpy(out->torque, torque, sizeof torque);
    memcpy(out->tracking_error, error, sizeof error);
    memcpy(out->sliding_variable, surface, sizeof surface);
    memcpy(out->disturbance_estimate, d_hat, sizeof d_hat);
    memcpy(out->k1_hat, law->k1_hat, sizeof law->k1_hat);
    memcpy(out->k3_hat, law->k3_hat, sizeof law->k3_hat);
    memcpy(out->b3_hat, law->observer.switching_gain, sizeof out->b3_hat);
    memcpy(out->observer_sliding_variable, law->observer.sliding_variable, sizeof out->observer_sliding_variable);
    advance(law, step, surface, error_rate);
    memcpy(law->previous_fractional, fractional, sizeof law->previous_fractional);
    memcpy(law->observer.nominal_acceleration, nominal, sizeof nominal);
    law->samples += 1;
    return 0;
}
