/* D^a of the tracking error, one channel per joint, fed one sample per controller step: the interface the
 * control law uses, following controller_fmu/fractional.py.  fo_memory_length = 0: the full-history
 * Grunwald-Letnikov derivative of gl_fractional.c (the C twin of FullHistoryGrunwaldLetnikov, a flat
 * struct); N > 0: the last N samples only (TruncatedGrunwaldLetnikov), summed exactly rounded as
 * Python's math.fsum, with its window in memory from the importer's callbacks.  Made at the first
 * sample, with that sample's step.  The whole state is part of the FMU state. */
#ifndef ARMCOSIM_FRACTIONAL_H
#define ARMCOSIM_FRACTIONAL_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define fractional_reset ARMCOSIM_SYMBOL(fractional_reset)
#define fractional_release ARMCOSIM_SYMBOL(fractional_release)
#define fractional_update ARMCOSIM_SYMBOL(fractional_update)
#define fractional_state_size ARMCOSIM_SYMBOL(fractional_state_size)
#define fractional_state_write ARMCOSIM_SYMBOL(fractional_state_write)
#define fractional_state_read ARMCOSIM_SYMBOL(fractional_state_read)

#include <stddef.h>

#include "armcosim_model.h"
#include "gl_fractional.h"

typedef struct {
    int started;
    int channels;                /* joints, at most GL_MAX_CHANNELS */
    long memory_length;          /* 0: full history (gl); N > 0: the window below */
    GLDerivative gl;
    double order, step, scale;   /* window: a, h, h^-a */
    long head;                   /* window: position of the newest sample */
    double *weights;             /* window: w_0 .. w_(N-1) */
    double *history;             /* window: history[c * N + (head + j) % N] = x_(k-j), channels x N */
    double *products;            /* window: w_j x_(k-j) of one channel, summed by fsum */
} FractionalDerivative;

void fractional_reset(FractionalDerivative *f);
void fractional_release(FractionalDerivative *f, const ModelHost *host);
/* Append the sample at t_k (`channels` values) and write D^order at t_k of each channel; the first
 * call fixes the step, the kind and the channels.  0, or -1 with the reason in problem. */
int fractional_update(FractionalDerivative *f, const ModelHost *host, double order, long memory_length,
                      int channels, const double *sample, double step, double *out, char *problem,
                      size_t problem_size);
/* The state as bytes, and back (read checks everything before it replaces f, the state of a
 * derivative of `channels` channels; 0 or -1). */
size_t fractional_state_size(const FractionalDerivative *f);
void fractional_state_write(const FractionalDerivative *f, unsigned char *bytes);
int fractional_state_read(FractionalDerivative *f, const ModelHost *host, int channels, const unsigned char *bytes,
                          size_t size);

#endif
