/* A plant FMU's model functions for the FMI glue (see armcosim_model.h): the paper's TwoLinkArm and
 * every robot's arm, over the FMU's plant model (plant_model.h). */
#include <math.h>
#include <string.h>

#include "armcosim_model.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

#define N N_PLANT
/* |q| or |dq| beyond this is taken as divergence, not motion (rad, rad/s). */
#define DIVERGENCE_LIMIT 1e6

int model_reset(struct ModelData *m, const ModelHost *host) {
    (void)host;
    memset(m, 0, sizeof *m);
    plant_reset(&m->parameters);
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
    return 0;
}

void model_release(struct ModelData *m, const ModelHost *host) {
    (void)host;
    plant_release(&m->model);         /* zeroed by model_reset: nothing to free before initialisation */
    m->has_model = 0;
}

void model_setup(struct ModelData *m, double start_time) {
    m->start_time = start_time;
}

int model_initialize(struct ModelData *m, const ModelHost *host, char *problems, size_t size) {
    (void)host;
    m->model = m->parameters;
    plant_prepare(&m->model);
    m->has_model = 1;
    memcpy(m->state, m->q0, sizeof m->q0);
    memcpy(m->state + N, m->dq0, sizeof m->dq0);
    m->time = m->start_time;
    m->held_valid = m->feedthrough_valid = 0;
    return plant_problems(&m->model, problems, size);
}

void model_inputs_changed(struct ModelData *m) {
    m->held_valid = m->feedthrough_valid = 0;
}

/* The plant's products for the torque now held, formed once per torque. */
static const PlantHeld *torque_held(struct ModelData *m) {
    if (!m->held_valid) {
        plant_hold(&m->model, m->tau, &m->held);
        m->held_valid = 1;
    }
    return &m->held;
}

void model_prepare_outputs(struct ModelData *m, int initialized, int failed) {
    double *q = m->out, *dq = m->out + N, *ddq = m->out + 2 * N, *d = m->out + 3 * N;
    (void)initialized;
    if (!m->has_model) {            /* before initialisation: the initial state from the parameters */
        memcpy(q, m->q0, sizeof m->q0);
        memcpy(dq, m->dq0, sizeof m->dq0);
    } else {
        memcpy(m->out, m->state, sizeof m->state);
    }
    if (!m->has_model || failed) {
        memset(ddq, 0, 2 * N * sizeof(double));
        m->feedthrough_valid = 0;
        return;
    }
    if (!m->feedthrough_valid) {
        plant_feedthrough(&m->model, torque_held(m), m->time, q, dq, m->tau, ddq, d);
        m->feedthrough_valid = 1;
    }
}

int model_step(struct ModelData *m, const ModelHost *host, double t, double h, char *problem, size_t size) {
    double state[2 * N], largest = 0.0;
    const double *first;
    char text[40 * 2 * N + 40];
    int i, finite = 1;
    (void)host;                       /* t is where the last step ended: the glue checks it */
    for (i = 0; i < N; i++) {
        if (!isfinite(m->tau[i])) {
            py_repr_sequence(m->tau, N, 0, text, sizeof text);
            text_append(problem, size, "torque input tau = %s is not finite", text);
            return -1;
        }
    }
    memcpy(state, m->state, sizeof state);
    /* the feedthrough read at this t is RK4's first stage (the same numbers) */
    first = m->feedthrough_valid && t == m->time ? m->out + 2 * N : NULL;
    if (plant_integrate(&m->model, torque_held(m), t, state, h, m->substeps, first) != 0) finite = 0;
    for (i = 0; i < 2 * N; i++) {
        if (!isfinite(state[i])) finite = 0;
        else if (fabs(state[i]) > largest) largest = fabs(state[i]);
    }
    if (!finite || largest > DIVERGENCE_LIMIT) {
        py_repr_sequence(state, 2 * N, 1, text, sizeof text);
        text_append(problem, size, "the state diverged to (q, dq) = %s", text);
        plant_divergence_cause(&m->model, torque_held(m), m->state, h, m->substeps, problem, size);
        return -1;
    }
    memcpy(m->state, state, sizeof state);
    m->time = t + h;
    m->feedthrough_valid = 0;
    return 0;
}

size_t model_state_size(const struct ModelData *m) {
    (void)m;
    return sizeof(struct ModelData);
}

void model_state_write(const struct ModelData *m, unsigned char *bytes) {
    memcpy(bytes, m, sizeof *m);
}

int model_state_read(struct ModelData *m, const ModelHost *host, const unsigned char *bytes, size_t size,
                     char *problem, size_t problem_size) {
    struct ModelData read;
    (void)host;
    if (size != sizeof read) {
        text_append(problem, problem_size, "the model part has %lu bytes, not %lu", (unsigned long)size,
                    (unsigned long)sizeof read);
        return -1;
    }
    memcpy(&read, bytes, sizeof read);
    if (read.has_model != 0 && read.has_model != 1) {
        text_append(problem, problem_size, "the model part is corrupt");
        return -1;
    }
    if (plant_adopt(&read.model, &m->model, problem, problem_size) != 0) return -1;
    read.held_valid = read.feedthrough_valid = 0;
    *m = read;
    return 0;
}
