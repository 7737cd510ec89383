/* The contract between the generic FMI 2.0 co-simulation glue (fmi2_glue.c) and one model.
 *
 * Each FMU is the glue compiled with one model: the model directory supplies "model.h", which
 * defines ModelData (the whole model state, no pointers except memory the model allocates through
 * the importer's callbacks) and one macro M_<name> per FMI variable (the field behind it), and the
 * build generates "fmu_variables.h" from the pythonfmu FMU's modelDescription.xml.  A variable the
 * Python FMU declares but model.h does not know is a compile error naming M_<variable>.
 *
 * No global state: everything lives in the instance.
 */
#ifndef ARMCOSIM_MODEL_H
#define ARMCOSIM_MODEL_H

#include <stddef.h>

#include "fmi2Functions.h"

/* Longest message a model or the glue formats (longer ones are cut, never overflowed). */
#define ARMCOSIM_MESSAGE_SIZE 2048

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
