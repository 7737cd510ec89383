/* The check a robot FMU makes of its nominal bodies as set (RobotDescription.problems of
 * robot_model/description.py, for what the parameter ranges leave open): a body with mass needs a
 * positive definite inertia or none at all (a point mass), a body without mass none at all. */
#ifndef ARMCOSIM_ROBOT_BODIES_H
#define ARMCOSIM_ROBOT_BODIES_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define robot_body_problems ARMCOSIM_SYMBOL(robot_body_problems)

#include "robot_description.h"

/* Appends "the nominal robot is not physical: joint NAME: ...; joint ...: ..." to `problems`
 * ("; "-separated) when a body is not physical; returns 1 then, else 0. */
int robot_body_problems(const RobotDynamics *robot, char *problems, unsigned long size);

#endif
