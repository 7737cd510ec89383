#include "sine.h"

#include <math.h>

void sine_evaluate(const SineReference *r, double t, double out[6]) {
    double a1 = r->amplitude[0], a2 = r->amplitude[1];
    double w1 = r->angular_frequency[0], w2 = r->angular_frequency[1];
    double angle1 = w1 * t + r->phase[0], angle2 = w2 * t + r->phase[1];
    double s1 = sin(angle1), c1 = cos(angle1), s2 = sin(angle2), c2 = cos(angle2);
    out[0] = r->offset[0] + a1 * s1;
    out[1] = r->offset[1] + a2 * s2;
    out[2] = a1 * w1 * c1;
    out[3] = a2 * w2 * c2;
    out[4] = -a1 * w1 * w1 * s1;
    out[5] = -a2 * w2 * w2 * s2;
}
