/* The contract between the generic co-simulation glue and one model: the FMI 2.0 glue (fmi2_glue.c)
 * and the FMI 3.0 glue (fmi3_glue.c, with fmu_arrays.h for its array variables) call the same model
 * functions, what they share of their own lives in glue_common.c.
 *
 * Each FMU is a glue compiled with one model: the model directory supplies "model.h", which
 * defines ModelData (the whole model state, no pointers except memory the model allocates through
 * the importer's callbacks) and one macro M_<name> per FMI variable (the field behind it), and the
 * build generates "fmu_variables.h" from the pythonfmu FMU's modelDescription.xml.  A variable the
 * Python FMU declares but model.h does not know is a compile error naming M_<variable>.
 *
 * No global state: everything lives in the instance.
 */
#ifndef ARMCOSIM_MODEL_H
#define ARMCOSIM_MODEL_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define model_reset ARMCOSIM_SYMBOL(model_reset)
#define model_release ARMCOSIM_SYMBOL(model_release)
#define model_setup ARMCOSIM_SYMBOL(model_setup)
#define model_initialize ARMCOSIM_SYMBOL(model_initialize)
#define model_step ARMCOSIM_SYMBOL(model_step)
#define model_inputs_changed ARMCOSIM_SYMBOL(model_inputs_changed)
#define model_prepare_outputs ARMCOSIM_SYMBOL(model_prepare_outputs)
#define model_state_size ARMCOSIM_SYMBOL(model_state_size)
#define model_state_write ARMCOSIM_SYMBOL(model_state_write)
#define model_state_read ARMCOSIM_SYMBOL(model_state_read)

#include <float.h>
#include <math.h>
#include <stddef.h>

#include "fmi2Functions.h"

/* Longest message a model or the glue formats (longer ones are cut, never overflowed). */
#define ARMCOSIM_MESSAGE_SIZE 2048

/* How far a communication time may sit from the one expected (s), at time t with step h (s): the
 * rounding hosts put into their times, never a real change.  Hosts pass t_k = t_0 + k h (fmpy, the
 * Reference FMUs' fmusim), k nanoseconds (libcosim) or a running sum (Ecos), and h_k = t_(k+1) - t_k,
 * which differ from the exact values by an ulp of t or two: 1.5e-11 s at t = 86,400 s.  The
 * tolerance is 16 eps |t| (16 to 32 ulps of t) and 1e-9 of the step: it grows with t, so a run of
 * any length passes, while a step changed by 1e-6 or a time jump of 1 us is still refused at t = 1 day.
 * fmu_support/slave_base.py has the same formula (same operations, so the same decisions). */
static inline double armcosim_time_tolerance(double t, double h) {
    return 1e-9 * h + 16.0 * DBL_EPSILON * fabs(t);
}

/* Memory and messages, handed to the model by the glue. */
typedef struct {
    void *instance;                                              /* the glue's instance */
    void *(*allocate)(void *instance, size_t count, size_t size); /* zeroed, NULL on failure */
    void (*release)(void *instance, void *memory);
    void (*warn)(void *instance, const char *message);           /* a warning through the logger */
} ModelHost;

struct ModelData;

/* Start values (from fmu_variables.h) and the state before initialisation; returns 0 or -1 (memory). */
int model_reset(struct ModelData *m, const ModelHost *host);
/* Free what the model allocated. */
void model_release(struct ModelData *m, const ModelHost *host);
/* setupExperiment. */
void model_setup(struct ModelData *m, double start_time);
/* Build the model from the parameters (already range-checked by the glue); 0, or -1 with the
 * problems written to `problems`. */
int model_initialize(struct ModelData *m, const ModelHost *host, char *problems, size_t size);
/* One communication step; 0, or -1 with the reason in `problem`. */
int model_step(struct ModelData *m, const ModelHost *host, double t, double h, char *problem, size_t size);
/* An input was set. */
void model_inputs_changed(struct ModelData *m);
/* Make the M_ output fields current (called before outputs are read). */
void model_prepare_outputs(struct ModelData *m, int initialized, int failed);
/* FMU state: the model's part, as bytes (size, write, read back; read returns 0 or -1 with a reason). */
size_t model_state_size(const struct ModelData *m);
void model_state_write(const struct ModelData *m, unsigned char *bytes);
int model_state_read(struct ModelData *m, const ModelHost *host, const unsigned char *bytes, size_t size,
                     char *problem, size_t problem_size);

#endif
