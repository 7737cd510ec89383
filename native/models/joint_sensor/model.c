/* Joint-sensor model functions for the FMI glue (see armcosim_model.h). */
#include <string.h>

#include "armcosim_model.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

int model_reset(struct ModelData *m, const ModelHost *host) {
    (void)host;
    memset(m, 0, sizeof *m);
#define CASE_REAL(cname, start) M_##cname = start;
#define CASE_INTEGER(cname, start) M_##cname = start;
#define X(vr, type, cname, name, start, lo, hi, range) CASE_##type(cname, start)
    ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_INTEGER
#undef CASE_REAL
    sensor_start(&m->bank, &m->parameters);
    return 0;
}

void model_release(struct ModelData *m, const ModelHost *host) {
    (void)m;
    (void)host;
}

void model_setup(struct ModelData *m, double start_time) {
    (void)m;
    (void)start_time;
}

int model_initialize(struct ModelData *m, const ModelHost *host, char *problems, size_t size) {
    (void)host;
    (void)problems;
    (void)size;
    sensor_start(&m->bank, &m->parameters);
    return 0;
}

void model_inputs_changed(struct ModelData *m) {
    (void)m;
}

void model_prepare_outputs(struct ModelData *m, int initialized, int failed) {
    (void)initialized;
    (void)failed;
    sensor_outputs(&m->bank, m->out);
}

int model_step(struct ModelData *m, const ModelHost *host, double t, double h, char *problem, size_t size) {
    (void)host;
    (void)t;
    (void)problem;
    (void)size;
    sensor_sample(&m->bank, m->angle, h);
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
    return 0;
}
