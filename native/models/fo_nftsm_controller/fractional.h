/* D^a of the tracking error for two channels, fed one sample per controller step: the interface the
 * control law uses, so that the algorithm behind it can change with the Python reference.
 * Memory comes from the importer's callbacks (ModelHost); the whole history is part of the FMU state. */
#ifndef ARMCOSIM_FRACTIONAL_H
#define ARMCOSIM_FRACTIONAL_H

#include <stddef.h>

#include "armcosim_model.h"

typedef struct {
    double order;
    long memory_length;      /* fo_memory_length */
    long count;              /* samples taken */
    long capacity;           /* samples per channel that history and weights hold */
    double *history;         /* channel-major: history[c * capacity + k], k = 0 .. count-1 */
    double *weights;         /* w_0 .. w_(capacity-1) */
} FractionalDerivative;

int fractional_init(FractionalDerivative *f, const ModelHost *host, double order, long memory_length);
void fractional_release(FractionalDerivative *f, const ModelHost *host);
/* Append the sample at t_k and write D^a at t_k of each channel; 0, or -1 when out of memory. */
int fractional_update(FractionalDerivative *f, const ModelHost *host, const double sample[2], double step,
                      double out[2]);
/* The state as bytes: the fields and the samples taken. */
size_t fractional_state_size(const FractionalDerivative *f);
void fractional_state_write(const FractionalDerivative *f, unsigned char *bytes);
/* Read into f (whose memory is reallocated as needed); 0, or -1 (corrupt or out of memory). */
int fractional_state_read(FractionalDerivative *f, const ModelHost *host, const unsigned char *bytes, size_t size);

#endif
