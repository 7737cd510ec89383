/* FoNftsmController model functions for the FMI glue (see armcosim_model.h). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "armcosim_model.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

#define N CONTROLLER_JOINTS
/* A gain or state beyond this means the loop has blown up, not that it is working hard. */
#define DIVERGENCE_LIMIT 1e12
/* Warn when the sampled observer is safe only for disturbance errors below this (rad/s2). */
#define OBSERVER_WARNING_BOUND 100.0

/* Each joint's gains as set: the one set of the paper FMU (joint_gains[0]) for every joint, or the
 * per-joint ones. */
static void joint_gains_of(struct ModelData *m) {
#if !MODEL_GAINS_PER_JOINT
    int i;
    for (i = 1; i < N; i++) m->joint_gains[i] = m->joint_gains[0];
#else
    (void)m;
#endif
}

int model_reset(struct ModelData *m, const ModelHost *host) {
    (void)host;
    memset(m, 0, sizeof *m);
    nominal_reset(&m->nominal);
#define CASE_REAL(cname, start) M_##cname = start;
#define CASE_INTEGER(cname, start) M_##cname = start;
#define X(vr, type, cname, name, start, lo, hi, range) CASE_##type(cname, start)
    ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_REAL
#undef CASE_INTEGER
#define X(vr, cname, name, start) M_##cname = start;
    ARMCOSIM_REAL_INPUTS(X)
#undef X
    joint_gains_of(m);
    initial_output(m->joint_gains, &m->output);  /* the defaults' k_hat(0) until initialisation */
    return 0;
}

void model_release(struct ModelData *m, const ModelHost *host) {
    fractional_release(&m->fractional, host);
}

void model_setup(struct ModelData *m, double start_time) {
    (void)m;
    (void)start_time;
}

int model_initialize(struct ModelData *m, const ModelHost *host, char *problems, size_t size) {
    int found;
    joint_gains_of(m);
    found = gains_problems(m->joint_gains, N, MODEL_GAINS_PER_JOINT, problems, size);
#if MODEL_GAINS_PER_JOINT
    if (found) return -1;                     /* a robot controller looks at its nominal robot after the gains */
#endif
    found += nominal_problems(&m->nominal, problems, size);
    if (found) return -1;
    nominal_prepare(&m->nominal);
    law_init(&m->law, &m->settings, m->joint_gains, &m->nominal);
    law_limit_torque(&m->law, m->clip_torque, m->tau_max);
    fractional_release(&m->fractional, host);   /* made at the first sample, with its step */
    m->has_law = 1;
    initial_output(m->joint_gains, &m->output);
    return 0;
}

void model_inputs_changed(struct ModelData *m) {
    (void)m;
}

void model_prepare_outputs(struct ModelData *m, int initialized, int failed) {
    (void)m;
    (void)initialized;
    (void)failed;
}

static int all_finite(const double *values, int count) {
    int i;
    for (i = 0; i < count; i++)
        if (!isfinite(values[i])) return 0;
    return 1;
}

int model_step(struct ModelData *m, const ModelHost *host, double t, double h, char *problem, size_t size) {
    static const char *const names[5] = {"q", "dq", "q_ref", "dq_ref", "ddq_ref"};
    const double *inputs[5];
    double fractional[N], produced[5 * N], error[N], largest = 0.0;
    char text[40 * N + 40], other[40 * N + 40];
    ControlOutput output;
    int i;
    inputs[0] = m->q; inputs[1] = m->dq; inputs[2] = m->q_ref; inputs[3] = m->dq_ref; inputs[4] = m->ddq_ref;
    if (!m->has_sample_period) {
        double bound;
        m->has_sample_period = 1;
        m->sample_period = h;
        bound = stable_error_bound(&m->law.joint_gains[0], h);     /* the smallest of the joints' bounds */
        for (i = 1; i < N; i++) {
            double joint = stable_error_bound(&m->law.joint_gains[i], h);
            if (joint < bound) bound = joint;
        }
        if (bound < OBSERVER_WARNING_BOUND) {
            char message[ARMCOSIM_MESSAGE_SIZE];
            py_repr(h, text, sizeof text);
            snprintf(message, sizeof message, "communication step h = %s s is long for the sampled AFSMDO: eq. 18 "
                     "stays stable only while |d - d_hat| < %.3g rad/s2 (2 / (h b1 h1))^(1/(h1 - 1)); the paper "
                     "scenario diverges from h = 15 ms, use h <= 5 ms", text, bound);
            host->warn(host->instance, message);
        }
    } else if (!(fabs(h - m->sample_period) <= armcosim_time_tolerance(t, m->sample_period))) {
        /* Hosts pass h_k = t_(k+1) - t_k, which carries the rounding of t (armcosim_model.h). */
        py_repr(m->sample_period, text, sizeof text);
        py_repr(h, other, sizeof other);
        text_append(problem, size, "the communication step changed from %s to %s; the fractional derivative "
                    "and the observer need a fixed sample period", text, other);
        return -1;
    }
    for (i = 0; i < 5; i++) {
        if (!all_finite(inputs[i], N)) {
            py_repr_sequence(inputs[i], N, 0, text, sizeof text);
            text_append(problem, size, "input %s = %s is not finite", names[i], text);
            return -1;
        }
    }
    for (i = 0; i < N; i++) error[i] = m->q_ref[i] - m->q[i];
    if (fractional_update(&m->fractional, host, m->law.settings.a, m->law.settings.fo_memory_length, N, error, h,
                          fractional, problem, size) != 0)
        return -1;
    if (law_step(&m->law, h, m->q, m->dq, m->q_ref, m->dq_ref, m->ddq_ref, fractional, &output) != 0) {
        text_append(problem, size, "the nominal inertia matrix M0 is not positive definite");
        return -1;
    }
    memcpy(produced, output.torque, sizeof output.torque);
    memcpy(produced + N, output.disturbance_estimate, sizeof output.disturbance_estimate);
    memcpy(produced + 2 * N, output.k1_hat, sizeof output.k1_hat);
    memcpy(produced + 3 * N, output.k3_hat, sizeof output.k3_hat);
    memcpy(produced + 4 * N, output.b3_hat, sizeof output.b3_hat);
    for (i = 0; i < 5 * N; i++) {
        if (!isfinite(produced[i])) largest = INFINITY;
        else if (fabs(produced[i]) > largest) largest = fabs(produced[i]);
    }
    if (!all_finite(produced, 5 * N) || largest > DIVERGENCE_LIMIT) {
        py_repr_sequence(output.torque, N, 1, text, sizeof text);
        py_repr_sequence(output.disturbance_estimate, N, 1, other, sizeof other);
        text_append(problem, size, "the control law diverged: tau = %s, d_hat = %s", text, other);
        return -1;
    }
    m->output = output;
    return 0;
}

size_t model_state_size(const struct ModelData *m) {
    return sizeof(struct ModelData) + fractional_state_size(&m->fractional);
}

void model_state_write(const struct ModelData *m, unsigned char *bytes) {
    /* The struct's bytes with the derivative zeroed (it follows in its own checked layout). No
     * copy of the struct on the stack: it holds the derivative's tables (about 24 KB). */
    memcpy(bytes, m, sizeof *m);
    memset(bytes + offsetof(struct ModelData, fractional), 0, sizeof m->fractional);
    fractional_state_write(&m->fractional, bytes + sizeof *m);
}

int model_state_read(struct ModelData *m, const ModelHost *host, const unsigned char *bytes, size_t size,
                     char *problem, size_t problem_size) {
    /* Everything is checked in a copy from the importer's memory before the instance changes. */
    struct ModelData *read;
    int has_law, has_sample_period;
    if (size < sizeof *read) {
        text_append(problem, problem_size, "the model part has %lu bytes, fewer than %lu", (unsigned long)size,
                    (unsigned long)sizeof *read);
        return -1;
    }
    memcpy(&has_law, bytes + offsetof(struct ModelData, has_law), sizeof has_law);
    memcpy(&has_sample_period, bytes + offsetof(struct ModelData, has_sample_period), sizeof has_sample_period);
    if ((has_law != 0 && has_law != 1) || (has_sample_period != 0 && has_sample_period != 1)) {
        text_append(problem, problem_size, "the model part is corrupt");
        return -1;
    }
    read = (struct ModelData *)host->allocate(host->instance, 1, sizeof *read);
    if (!read) {
        text_append(problem, problem_size, "out of memory");
        return -1;
    }
    memcpy(read, bytes, sizeof *read);
    fractional_reset(&read->fractional);           /* the bytes hold no pointer */
    if (fractional_state_read(&read->fractional, host, N, bytes + sizeof *read, size - sizeof *read) != 0) {
        host->release(host->instance, read);
        text_append(problem, problem_size, "the fractional derivative's state is corrupt");
        return -1;
    }
    fractional_release(&m->fractional, host);
    *m = *read;
    host->release(host->instance, read);
    return 0;
}
