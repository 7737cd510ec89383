/* Trajectory model functions for the FMI glue (see armcosim_model.h): SineTrajectory's, a robot's
 * sine trajectory's and a motion's table trajectory's, each model.h naming its reference through
 * TRAJECTORY_ADOPT_PARAMETERS and TRAJECTORY_EVALUATE (trajectory_model.h, table_trajectory/model.h). */
#include <string.h>

#include "armcosim_model.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

int model_reset(struct ModelData *m, const ModelHost *host) {
    (void)host;
    memset(m, 0, sizeof *m);
#define CASE_REAL(cname, start) M_##cname = start;
#define X(vr, type, cname, name, start, lo, hi, range) CASE_##type(cname, start)
    ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_REAL
    TRAJECTORY_ADOPT_PARAMETERS(m);
    return 0;
}

void model_release(struct ModelData *m, const ModelHost *host) {
    (void)m;
    (void)host;
}

void model_setup(struct ModelData *m, double start_time) {
    m->start_time = start_time;
}

int model_initialize(struct ModelData *m, const ModelHost *host, char *problems, size_t size) {
    (void)host;
    (void)problems;
    (void)size;
    TRAJECTORY_ADOPT_PARAMETERS(m);
    m->time = m->start_time;
    m->evaluated = 0;
    return 0;
}

void model_inputs_changed(struct ModelData *m) {
    (void)m;
}

void model_prepare_outputs(struct ModelData *m, int initialized, int failed) {
    (void)initialized;
    (void)failed;
    if (!m->evaluated || m->evaluated_time != m->time) {
        TRAJECTORY_EVALUATE(m, m->out);
        m->evaluated = 1;
        m->evaluated_time = m->time;
    }
}

int model_step(struct ModelData *m, const ModelHost *host, double t, double h, char *problem, size_t size) {
    (void)host;
    (void)problem;
    (void)size;
    m->time = t + h;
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
    (void)host;
    if (size != sizeof *m) {
        text_append(problem, problem_size, "the model part has %lu bytes, not %lu", (unsigned long)size,
                    (unsigned long)sizeof *m);
        return -1;
    }
    memcpy(m, bytes, sizeof *m);
    m->evaluated = 0;
    return 0;
}
