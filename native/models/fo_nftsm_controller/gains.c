#include "gains.h"

#include <math.h>
#include <stdio.h>

#include "pyformat.h"

double sig(double x, double power) {
    if (x == 0.0) return 0.0;
    return copysign(pow(fabs(x), power), x);
}

double sign(double x) {
    return (double)((x > 0.0) - (x < 0.0));
}

/* JointGains.problems() beyond the ranges: l1 > l2, with `joint` "joint i: " in front (or ""). */
static int order_problem(const JointGains *g, const char *joint, char *problems, unsigned long size) {
    if (!(g->l1 > g->l2)) {
        char l1[40], l2[40];
        py_repr(g->l1, l1, sizeof l1);
        py_repr(g->l2, l2, sizeof l2);
        text_append(problems, size, "%s%sl1 = %s must exceed l2 = %s (eq. 10: lambda1 > lambda2)",
                    problems[0] ? "; " : "", joint, l1, l2);
        return 1;
    }
    return 0;
}

int gains_problems(const JointGains *joints, int n, int per_joint, char *problems, unsigned long size) {
    int found = 0, i;
    char joint[32];
    if (!per_joint) return order_problem(joints, "", problems, size);
    for (i = 0; i < n; i++) {
        snprintf(joint, sizeof joint, "joint %d: ", i + 1);
        found += order_problem(joints + i, joint, problems, size);
    }
    return found;
}
