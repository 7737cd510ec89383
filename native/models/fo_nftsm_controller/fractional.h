/* D^a of the tracking error for two channels, fed one sample per controller step: the interface the
 * control law uses, so that the algorithm behind it can follow the Python reference.  Today it is
 * the full-history Grunwald-Letnikov derivative of gl_fractional.c (the C twin of the Python
 * fractional module), created at the first sample with that sample's step.  No pointers: the
 * whole state is a flat struct. */
#ifndef ARMCOSIM_FRACTIONAL_H
#define ARMCOSIM_FRACTIONAL_H

#include <stddef.h>

#include "gl_fractional.h"

typedef struct {
    int started;             /* gl holds a derivative made at the first sample */
    GLDerivative gl;
} FractionalDerivative;

void fractional_reset(FractionalDerivative *f);
/* Append the sample at t_k and write D^order at t_k of each channel; the first call fixes the step.
 * 0, or -1 with the reason in problem. */
int fractional_update(FractionalDerivative *f, double order, const double sample[2], double step, double out[2],
                      char *problem, size_t problem_size);
/* The state as bytes (order, step and the derivative's own flat state), and back: read re-creates
 * the derivative from order and step and lets it check the rest; 0 or -1 (corrupt). */
size_t fractional_state_size(const FractionalDerivative *f);
void fractional_state_write(const FractionalDerivative *f, unsigned char *bytes);
int fractional_state_read(FractionalDerivative *f, const unsigned char *bytes, size_t size);

#endif
