/* What the FMI 2.0 and FMI 3.0 glues share (glue_common.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "glue_common.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

/* One declared parameter as check_parameters reads it (its value beside it, in the same order): a
 * constant table walked by one loop compiles in a fraction of the time of one inlined check per
 * parameter (a robot's controller has hundreds). */
typedef struct {
    const char *name;
    double lo, hi;
    const char *range;
    int integer;
} ParameterCheck;

#define CHECKED_REAL 0
#define CHECKED_INTEGER 1
#define X(vr, type, cname, name, start, lo, hi, range) {name, lo, hi, range, CHECKED_##type},
static const ParameterCheck PARAMETER_CHECKS[] = {ARMCOSIM_PARAMETERS(X) {NULL, 0.0, 0.0, NULL, 0}};
#undef X
#undef CHECKED_REAL
#undef CHECKED_INTEGER

/* The Python FMUs' parameter checks (ParameterSpec.problem in parameter_table/parameter_spec.py), in
 * declaration order, with the same texts, appended to `problems`.  min and max are the declared
 * ones: an open bound is declared as the nearest allowed double, so this refuses exactly what the
 * Python check refuses. */
static void check_parameters(const struct ModelData *m, char *problems, size_t size) {
    char number[40];
    size_t i;
#define X(vr, type, cname, name, start, lo, hi, range) (double)(M_##cname),
    const double values[] = {ARMCOSIM_PARAMETERS(X) 0.0};
#undef X
    (void)m;
    for (i = 0; PARAMETER_CHECKS[i].name; i++) {
        const ParameterCheck *c = &PARAMETER_CHECKS[i];
        double value = values[i];
        if (c->integer) {
            if (value < c->lo || value > c->hi)
                text_append(problems, size, "%s%s = %d is outside the allowed range %s", problems[0] ? "; " : "",
                            c->name, (int)value, c->range);
        } else if (!isfinite(value)) {
            py_repr(value, number, sizeof number);
            text_append(problems, size, "%s%s = %s is not finite; allowed range %s", problems[0] ? "; " : "",
                        c->name, number, c->range);
        } else if (value < c->lo || value > c->hi) {
            py_repr(value, number, sizeof number);
            text_append(problems, size, "%s%s = %s is outside the allowed range %s", problems[0] ? "; " : "",
                        c->name, number, c->range);
        }
    }
}

int glue_initialize(struct ModelData *m, const ModelHost *host, char *message, size_t size) {
    char problems[ARMCOSIM_MESSAGE_SIZE] = "";
    check_parameters(m, problems, sizeof problems);
    if (!problems[0]) model_initialize(m, host, problems, sizeof problems);
    if (!problems[0]) return 0;
    snprintf(message, size, "refusing to run: %s", problems);
    return -1;
}

int glue_time_jump(double t, double h, double expected, char *message, size_t size) {
    char t_text[40], h_text[40], expected_text[40];
    if (fabs(t - expected) <= armcosim_time_tolerance(expected, h)) return 0;
    py_repr(t, t_text, sizeof t_text);
    py_repr(h, h_text, sizeof h_text);
    py_repr(expected, expected_text, sizeof expected_text);
    snprintf(message, size, "step at t = %s, h = %s refused: the communication point must be t = %s, where the last "
             "step ended (no time jumps)", t_text, h_text, expected_text);
    return -1;
}

int glue_real_value(const struct ModelData *m, unsigned vr, double *value) {
    switch (vr) {
#define CASE_REAL(vr_, cname) case vr_: *value = M_##cname; return 0;
#define CASE_INTEGER(vr_, cname)
#define X(vr_, type, cname, name, start, lo, hi, range) CASE_##type(vr_, cname)
        ARMCOSIM_PARAMETERS(X)
#undef X
#define X(vr_, cname, name, start) case vr_: *value = M_##cname; return 0;
        ARMCOSIM_REAL_INPUTS(X)
#undef X
#define X(vr_, cname, name) case vr_: *value = M_##cname; return 0;
        ARMCOSIM_REAL_OUTPUTS(X)
#undef X
#undef CASE_REAL
#undef CASE_INTEGER
    default: return -1;
    }
}

int glue_integer_value(const struct ModelData *m, unsigned vr, int *value) {
    (void)m;
    (void)value;
    switch (vr) {
#define CASE_REAL(vr_, cname)
#define CASE_INTEGER(vr_, cname) case vr_: *value = (int)M_##cname; return 0;
#define X(vr_, type, cname, name, start, lo, hi, range) CASE_##type(vr_, cname)
        ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_REAL
#undef CASE_INTEGER
    default: return -1;
    }
}

/* A fixed parameter set after initialisation keeps its value, with the Python FMUs' warning. */
static void ignored_parameter(const ModelHost *host, const char *name, const char *new_text, const char *old_text) {
    char message[ARMCOSIM_MESSAGE_SIZE];
    snprintf(message, sizeof message, "parameter %s is fixed after initialisation; the new value %s is ignored "
             "(it keeps %s)", name, new_text, old_text);
    host->warn(host->instance, message);
}

int glue_set_real(struct ModelData *m, const ModelHost *host, int initialized, unsigned vr, double value) {
    char new_text[40], old_text[40];
    double *parameter = NULL;
    const char *name_of = NULL;
    switch (vr) {         /* each case names its variable only: the one tail below compiles once */
#define CASE_REAL(vr_, cname, name) case vr_: parameter = &(M_##cname); name_of = name; break;
#define CASE_INTEGER(vr_, cname, name)
#define X(vr_, type, cname, name, start, lo, hi, range) CASE_##type(vr_, cname, name)
        ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_REAL
#undef CASE_INTEGER
#define X(vr_, cname, name, start) case vr_: M_##cname = value; return 1;
        ARMCOSIM_REAL_INPUTS(X)
#undef X
    default: return -1;
    }
    if (initialized) {
        py_repr(value, new_text, sizeof new_text);
        py_repr(*parameter, old_text, sizeof old_text);
        ignored_parameter(host, name_of, new_text, old_text);
        return 2;
    }
    *parameter = value;
    return 0;
}

int glue_set_integer(struct ModelData *m, const ModelHost *host, int initialized, unsigned vr, int value) {
    char new_text[24], old_text[24];
    (void)m; (void)host; (void)initialized; (void)new_text; (void)old_text; (void)value;  /* no Integer parameters */
    switch (vr) {
#define CASE_INTEGER(vr_, cname, name)                                           \
    case vr_:                                                                    \
        if (initialized) {                                                       \
            snprintf(new_text, sizeof new_text, "%d", value);                    \
            snprintf(old_text, sizeof old_text, "%d", (int)M_##cname);           \
            ignored_parameter(host, name, new_text, old_text);                   \
            return 2;                                                            \
        }                                                                        \
        M_##cname = value;                                                       \
        return 0;
#define CASE_REAL(vr_, cname, name)
#define X(vr_, type, cname, name, start, lo, hi, range) CASE_##type(vr_, cname, name)
        ARMCOSIM_PARAMETERS(X)
#undef X
#undef CASE_REAL
#undef CASE_INTEGER
    default: return -1;
    }
}

int glue_reset(struct ModelData *m, const ModelHost *host, GlueRun *run, int instantiated) {
    model_release(m, host);
    run->phase = instantiated;
    run->failed = run->initialized = 0;
    run->start_time = run->last_successful_time = 0.0;
    return model_reset(m, host);
}

StateHeader *glue_save_state(const struct ModelData *m, const ModelHost *host, uint32_t magic, const GlueRun *run) {
    uint64_t size = (uint64_t)sizeof(StateHeader) + (uint64_t)model_state_size(m);
    StateHeader *header = (StateHeader *)host->allocate(host->instance, (size_t)size, 1);
    if (!header) return NULL;
    memset(header, 0, sizeof *header);
    header->magic = magic;
    header->format = STATE_FORMAT;
    header->checksum = ARMCOSIM_CHECKSUM;
    header->model_data_size = (uint32_t)sizeof(struct ModelData);
    header->size = size;
    header->phase = run->phase;
    header->failed = run->failed;
    header->initialized = run->initialized;
    header->start_time = run->start_time;
    header->last_successful_time = run->last_successful_time;
    model_state_write(m, (unsigned char *)header + sizeof(StateHeader));
    return header;
}

int glue_restore_state(struct ModelData *m, const ModelHost *host, GlueRun *run, const unsigned char *bytes,
                       size_t size, char *problem, size_t problem_size) {
    StateHeader header;
    memcpy(&header, bytes, sizeof header);
    if (model_state_read(m, host, bytes + sizeof header, size - sizeof header, problem, problem_size) != 0)
        return -1;
    run->phase = header.phase;
    run->failed = header.failed;
    run->initialized = header.initialized;
    run->start_time = header.start_time;
    run->last_successful_time = header.last_successful_time;
    return 0;
}

int glue_state_problem(const unsigned char *bytes, size_t size, uint32_t magic, int phases, const char *what,
                       char *problem, size_t problem_size) {
    StateHeader header;
    if (size < sizeof header) {
        snprintf(problem, problem_size, "%lu bytes are too few for a " ARMCOSIM_MODEL_IDENTIFIER " state",
                 (unsigned long)size);
        return -1;
    }
    memcpy(&header, bytes, sizeof header);
    if (header.magic != magic || header.format != STATE_FORMAT) {
        snprintf(problem, problem_size, "not an %s (wrong magic number or format)", what);
        return -1;
    }
    if (header.checksum != ARMCOSIM_CHECKSUM || header.model_data_size != sizeof(struct ModelData)) {
        snprintf(problem, problem_size, "the state belongs to another model or build, not to "
                 ARMCOSIM_MODEL_IDENTIFIER " " ARMCOSIM_GUID);
        return -1;
    }
    if (header.size != (uint64_t)size) {
        snprintf(problem, problem_size, "the state says it has %lu bytes, not %lu", (unsigned long)header.size,
                 (unsigned long)size);
        return -1;
    }
    /* one phase, a single bit of `phases` */
    if (!(header.phase > 0 && (header.phase & (header.phase - 1)) == 0 && (header.phase & phases) != 0)
        || (header.failed != 0 && header.failed != 1) || (header.initialized != 0 && header.initialized != 1)
        || !isfinite(header.start_time) || !isfinite(header.last_successful_time)) {
        snprintf(problem, problem_size, "the state's header is corrupt");
        return -1;
    }
    return 0;
}
