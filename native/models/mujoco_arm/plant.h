/* The MuJoCo plant's types (the C twin of plant_fmu/mujoco_plant.py): the robot's compiled MJCF
 * stepped by MuJoCo, as the plant model that two_link_arm/model.c steps (plant_model.h). */
#ifndef ARMCOSIM_PLANT_H
#define ARMCOSIM_PLANT_H

#include "robot_description.h"
#include "robot_dynamics.h"

typedef struct {
    double offset[ROBOT_JOINTS], amplitude[ROBOT_JOINTS], frequency[ROBOT_JOINTS];
} RobotDisturbance;

/* MuJoCo's model and data of one instance (allocated by MuJoCo in plant_prepare, freed in plant_release). */
typedef struct MujocoEngine MujocoEngine;

typedef struct {
    RobotDynamics nominal;                 /* M0, C0, G0 of the description: the lumped disturbance d */
    double model_error;                    /* the true arm's masses and inertias are the MJCF's over 1 - model_error */
    RobotDisturbance disturbance;
    double damping[ROBOT_JOINTS], friction[ROBOT_JOINTS], effort[ROBOT_JOINTS];
    int limit_torque;
    int integrator;                        /* 0 RK4, 1 Euler, 2 implicitfast */
    double armature[ROBOT_JOINTS], frictionloss[ROBOT_JOINTS];
    int joint_limits;
    double payload_mass, payload_com[3], payload_inertia[3], payload_time;
    MujocoEngine *engine;                  /* NULL before plant_prepare or when MuJoCo refused the model */
    char load_error[512];                  /* MuJoCo's reason when it refused the model */
} MujocoPlant;

/* The torque held: the motors' controls (MuJoCo clamps them by their forcerange), 2 pi f. */
typedef struct {
    double torque[ROBOT_JOINTS], omega[ROBOT_JOINTS];
} HeldControl;

#define PLANT_JOINTS ROBOT_JOINTS

typedef MujocoPlant PlantModel;
typedef HeldControl PlantHeld;

#endif
