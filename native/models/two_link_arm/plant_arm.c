/* The two-link arm (manipulator.c) as the plant model of model.c. */
#include "plant_model.h"

#include "pyformat.h"

void plant_reset(PlantModel *plant) {
    (void)plant;                                  /* every number of the arm is a parameter */
}

void plant_prepare(PlantModel *plant) {
    (void)plant;                                  /* the closed form needs nothing derived */
}

void plant_release(PlantModel *plant) {
    (void)plant;                                  /* nothing allocated */
}

int plant_adopt(PlantModel *read, const PlantModel *current, char *problem, size_t size) {
    (void)read;
    (void)current;
    (void)problem;
    (void)size;
    return 0;
}

int plant_problems(const PlantModel *plant, char *problems, size_t size) {
    return arm_problems(&plant->arm, problems, size) ? -1 : 0;
}

void plant_hold(const PlantModel *plant, const double *tau, PlantHeld *held) {
    held_torque(plant, tau, held);
}

int plant_feedthrough(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                      const double *tau, double *ddq, double *d) {
    (void)tau;                                    /* d of the paper's arm: from ddq, no clamp to see */
    held_acceleration(held, t, q[0], q[1], dq[0], dq[1], ddq);
    lumped_disturbance(plant, t, q, dq, ddq, d);
    return 0;
}

void plant_divergence_cause(const PlantModel *plant, const PlantHeld *held, const double *x, double duration,
                            int substeps, char *problem, size_t size) {
    (void)plant;
    (void)held;
    (void)x;
    (void)duration;
    (void)substeps;
    (void)problem;
    (void)size;
}

int plant_integrate(const PlantModel *plant, const PlantHeld *held, double t, double *x, double duration, int substeps,
                    const double *first) {
    (void)plant;
    (void)first;                                  /* the closed form's first stage costs less than a copy */
    integrate_two_joints(held, t, x, duration, substeps);
    return 0;
}
