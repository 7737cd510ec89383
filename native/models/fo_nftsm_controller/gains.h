/* Controller settings (the Python reference controller_fmu/gains.py): the law's settings and one
 * joint's gains, the values of the FMU parameters; the variant flags, and sig / sign. */
#ifndef ARMCOSIM_GAINS_H
#define ARMCOSIM_GAINS_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define sig ARMCOSIM_SYMBOL(sig)
#define sign ARMCOSIM_SYMBOL(sign)
#define gains_problems ARMCOSIM_SYMBOL(gains_problems)

/* LawSettings: the whole law's (one value for every joint). */
typedef struct {
    int variant;
    double a;
    int equivalent_form;
    double de_floor;
    int fo_memory_length;
} LawSettings;

/* JointGains: one joint's gains. */
typedef struct {
    double m1, m2, l1, l2, k1_hat0, k2, k3_hat0, k4, eta1, eta2, b1, b2, v, h1, h2, b3_hat0, d_hat0;
} JointGains;

/* Controllers 1, 3 and 4 adapt k1 and k3; 1, 2 and 4 use the FO-NFTSM surface; 4 does not compensate
 * (LawSettings.adaptive, .fractional_surface, .compensates_disturbance). */
#define LAW_ADAPTIVE(s) ((s)->variant != 2)
#define LAW_FRACTIONAL_SURFACE(s) ((s)->variant != 3)
#define LAW_COMPENSATES(s) ((s)->variant != 4)

/* sig^p(x) = |x|^p sign(x) with sign(0) = 0; sign(x) with sign(0) = 0. */
double sig(double x, double power);
double sign(double x);
/* The cross-condition of JointGains.problems(), l1 > l2: of the one set of gains joints[0] (the paper
 * FMU's, for every joint), or when per_joint of each of the n joints' gains ("joint i: ...",
 * joint_gain_problems); appends to problems, returns the count. */
int gains_problems(const JointGains *joints, int n, int per_joint, char *problems, unsigned long size);

#endif
