/* What a plant FMU's model.c asks of its plant (the two-link arm, or a robot's n joints), and the
 * FMU's state. The types come from the FMU's own plant.h, the functions from its plant C file; each
 * FMU's model.h adds its variables' M_ macros. */
#ifndef ARMCOSIM_PLANT_MODEL_H
#define ARMCOSIM_PLANT_MODEL_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define plant_reset ARMCOSIM_SYMBOL(plant_reset)
#define plant_prepare ARMCOSIM_SYMBOL(plant_prepare)
#define plant_problems ARMCOSIM_SYMBOL(plant_problems)
#define plant_hold ARMCOSIM_SYMBOL(plant_hold)
#define plant_feedthrough ARMCOSIM_SYMBOL(plant_feedthrough)
#define plant_integrate ARMCOSIM_SYMBOL(plant_integrate)
#define plant_divergence_cause ARMCOSIM_SYMBOL(plant_divergence_cause)
#define plant_release ARMCOSIM_SYMBOL(plant_release)
#define plant_adopt ARMCOSIM_SYMBOL(plant_adopt)

#include <stddef.h>

#include "plant.h"

#define N_PLANT PLANT_JOINTS

/* The plant's constants that are no FMU parameters (before the parameters' start values are set). */
void plant_reset(PlantModel *plant);
/* Derive what the plant needs from its parameters as set. */
void plant_prepare(PlantModel *plant);
/* Free what plant_prepare allocated (an engine's model); nothing for the plants of plain C. */
void plant_release(PlantModel *plant);
/* A state read back (fmi2SetFMUstate) keeps what this instance allocated: `read` takes `current`'s
 * allocations; 0, or -1 with the reason in `problem`. */
int plant_adopt(PlantModel *read, const PlantModel *current, char *problem, size_t size);
/* The prepared plant's problems beyond the parameter ranges, appended to `problems` ("; "-separated); 0 or -1. */
int plant_problems(const PlantModel *plant, char *problems, size_t size);
/* The products formed once per torque held. */
void plant_hold(const PlantModel *plant, const double *tau, PlantHeld *held);
/* The feedthrough at (t, q, dq): ddq for the torque held and the true lumped disturbance d for the
 * torque input tau; 0, or -1 when M is not positive definite. */
int plant_feedthrough(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                      const double *tau, double *ddq, double *d);
/* x = (q, dq) advanced over `duration` in `substeps` RK4 steps with the torque held; first: ddq at
 * (t, x) when known (the feedthrough read at t), which RK4's first stage then takes, else NULL; 0 or -1. */
int plant_integrate(const PlantModel *plant, const PlantHeld *held, double t, double *x, double duration, int substeps,
                    const double *first);
/* Append to `problem` what a step from x that diverged most likely means and the parameter to change
 * (a robot plant: robot_arm_slave.divergence_cause); the paper's arm appends nothing. */
void plant_divergence_cause(const PlantModel *plant, const PlantHeld *held, const double *x, double duration,
                            int substeps, char *problem, size_t size);

struct ModelData {
    PlantModel parameters;            /* as set */
    double q0[N_PLANT], dq0[N_PLANT];
    int substeps;
    double tau[N_PLANT];
    int has_model;                    /* initialize() built the model (Python: self.model is not None) */
    PlantModel model;
    double state[2 * N_PLANT];        /* q, dq */
    double time, start_time;
    int held_valid, feedthrough_valid;
    PlantHeld held;                   /* for the torque now held (step and feedthrough share it) */
    double out[4 * N_PLANT];          /* q, dq, ddq, d */
};

#endif
