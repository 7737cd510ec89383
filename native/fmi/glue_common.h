/* What the FMI 2.0 glue (fmi2_glue.c) and the FMI 3.0 glue (fmi3_glue.c) share: the scalars by
 * their FMI 2.0 value reference (the tables of fmu_variables.h), the Python FMUs' parameter checks,
 * and the header of a saved FMU state.  Compiled into each FMU with its model (the M_ macros of
 * model.h); no global state.  The functions are prefixed like the model's (armcosim_symbols.h). */
#ifndef ARMCOSIM_GLUE_COMMON_H
#define ARMCOSIM_GLUE_COMMON_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define glue_time_jump ARMCOSIM_SYMBOL(glue_time_jump)
#define glue_initialize ARMCOSIM_SYMBOL(glue_initialize)
#define glue_real_value ARMCOSIM_SYMBOL(glue_real_value)
#define glue_integer_value ARMCOSIM_SYMBOL(glue_integer_value)
#define glue_set_real ARMCOSIM_SYMBOL(glue_set_real)
#define glue_set_integer ARMCOSIM_SYMBOL(glue_set_integer)
#define glue_reset ARMCOSIM_SYMBOL(glue_reset)
#define glue_save_state ARMCOSIM_SYMBOL(glue_save_state)
#define glue_restore_state ARMCOSIM_SYMBOL(glue_restore_state)
#define glue_state_problem ARMCOSIM_SYMBOL(glue_state_problem)

#include <stddef.h>
#include <stdint.h>

#include "armcosim_model.h"
#include "call_arguments.h"

/* The serialized FMU state starts with this header (magic: the glue's own, so states of the two
 * FMI versions of one model are told apart). */
#define STATE_FORMAT 1u
typedef struct {
    uint32_t magic, format, checksum, model_data_size;
    uint64_t size;                              /* of the whole blob, header included */
    int32_t phase, failed, initialized, reserved;
    double start_time, last_successful_time;
} StateHeader;

/* A doStep at t (step h) when the last step ended at `expected`: 0 when t is within
 * armcosim_time_tolerance of it, else -1 with the refusal ("step at t = .., h = .. refused: the
 * communication point must be t = .., where the last step ended (no time jumps)") in `message`:
 * the Python FMUs' rule and text (slave_base.py), for both FMI versions. */
int glue_time_jump(double t, double h, double expected, char *message, size_t size);
/* Leaving initialisation: the Python FMUs' parameter checks, then the model built from the
 * parameters; 0, or -1 with "refusing to run: <problems>" in `message`. */
int glue_initialize(struct ModelData *m, const ModelHost *host, char *message, size_t size);

/* A Real (parameter, input or output) or Integer (parameter) scalar: 0, or -1 when vr is none. */
int glue_real_value(const struct ModelData *m, unsigned vr, double *value);
int glue_integer_value(const struct ModelData *m, unsigned vr, int *value);

/* Set one scalar: 0 (a parameter), 1 (an input: the model must hear of it), 2 (a parameter after
 * initialisation: kept, with the Python FMUs' warning through host->warn), -1 (no such variable). */
int glue_set_real(struct ModelData *m, const ModelHost *host, int initialized, unsigned vr, double value);
int glue_set_integer(struct ModelData *m, const ModelHost *host, int initialized, unsigned vr, int value);

/* Where an instance's run is: what a saved FMU state keeps beside the model's bytes. */
typedef struct {
    int phase;                        /* the glue's state-machine phase (a bit each) */
    int failed, initialized;
    double start_time;
    double last_successful_time;      /* where the last doStep got to */
} GlueRun;

/* reset: the model released and made anew from its start values, the run back at its start in
 * phase `instantiated`; 0, or -1 when out of memory. */
int glue_reset(struct ModelData *m, const ModelHost *host, GlueRun *run, int instantiated);

/* A new saved state (the header, then the model's bytes, in one allocation through host->allocate;
 * header.size bytes in all), or NULL when out of memory. */
StateHeader *glue_save_state(const struct ModelData *m, const ModelHost *host, uint32_t magic, const GlueRun *run);
/* Restore a state that glue_state_problem accepted: 0, or -1 with the model's reason in `problem`
 * (then the run is unchanged). */
int glue_restore_state(struct ModelData *m, const ModelHost *host, GlueRun *run, const unsigned char *bytes,
                       size_t size, char *problem, size_t problem_size);

/* Check a state's bytes before anything is changed: 0, or -1 with the reason in `problem`.  `phases`
 * has a bit for each state-machine phase a state may hold; `what` names the kind of state, as in
 * "not an <what> (wrong magic number or format)". */
int glue_state_problem(const unsigned char *bytes, size_t size, uint32_t magic, int phases, const char *what,
                       char *problem, size_t problem_size);

#endif
