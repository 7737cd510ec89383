#include "robot_bodies.h"

#include "armcosim_model.h"
#include "pyformat.h"

/* is_positive_definite of robot_model/rotations.py: Sylvester's criterion. */
static int positive_definite(const double *in) {
    double ixx = in[0], ixy = in[1], ixz = in[2], iyy = in[3], iyz = in[4], izz = in[5];
    double minor2 = ixx * iyy - ixy * ixy;
    double det = ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz) + ixz * (ixy * iyz - iyy * ixz);
    return ixx > 0.0 && minor2 > 0.0 && det > 0.0;
}

int robot_body_problems(const RobotDynamics *robot, char *problems, unsigned long size) {
    static const char *const names[ROBOT_JOINTS] = ROBOT_JOINT_NAMES;
    char found[ARMCOSIM_MESSAGE_SIZE] = "", inertia[240];
    int i, k, any;
    for (i = 0; i < robot->n; i++) {
        const double *in = robot->inertia[i];
        const char *problem = NULL;
        for (k = 0, any = 0; k < 6; k++) any |= in[k] != 0.0;
        if (robot->mass[i] > 0.0 && any && !positive_definite(in))
            problem = "is not positive definite (nor zero: a point mass)";
        else if (robot->mass[i] == 0.0 && any) problem = "of a body without mass must be zero";
        if (problem) {
            py_repr_sequence(in, 6, 1, inertia, sizeof inertia);
            text_append(found, sizeof found, "%sjoint %s: inertia %s %s", found[0] ? "; " : "", names[i], inertia,
                        problem);
        }
    }
    if (!found[0]) return 0;
    text_append(problems, size, "%sthe nominal robot is not physical: %s", problems[0] ? "; " : "", found);
    return 1;
}
