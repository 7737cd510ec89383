/* The arguments of an FMI call checked before any model or slave sees them, as every armcosim FMU
 * checks them: the native glue (fmi2_glue.c, fmi3_glue.c) and the Python FMUs' wrapper
 * (python_wrapper/).  Model-free; no global state; prefixed like the model's (armcosim_symbols.h). */
#ifndef ARMCOSIM_CALL_ARGUMENTS_H
#define ARMCOSIM_CALL_ARGUMENTS_H

#include "armcosim_symbols.h"
#define glue_experiment_problem ARMCOSIM_SYMBOL(glue_experiment_problem)
#define glue_step_problem ARMCOSIM_SYMBOL(glue_step_problem)

#include <stddef.h>

/* The experiment's times (setupExperiment, FMI 3.0's enterInitializationMode): 0, or -1 with the
 * reason in `problem`. */
int glue_experiment_problem(double start_time, int stop_time_defined, double stop_time, char *problem, size_t size);
/* A communication step's arguments (doStep): 0, or -1 with the reason in `problem`. */
int glue_step_problem(double t, double h, char *problem, size_t size);

#endif
