/* Grunwald-Letnikov D^a with the last memory_length samples (samples before the first one count as
 * zero), summed oldest first in a plain loop.  Stand-in until the full-history algorithm shared
 * with the Python reference replaces it. */
#include "fractional.h"

#include <math.h>
#include <string.h>

static int grow(FractionalDerivative *f, const ModelHost *host, long needed) {
    long capacity = f->capacity ? f->capacity : 64, j, c;
    double *history, *weights;
    if (needed <= f->capacity) return 0;
    while (capacity < needed) capacity *= 2;
    history = (double *)host->allocate(host->instance, (size_t)(2 * capacity), sizeof(double));
    weights = (double *)host->allocate(host->instance, (size_t)capacity, sizeof(double));
    if (!history || !weights) {
        host->release(host->instance, history);
        host->release(host->instance, weights);
        return -1;
    }
    for (c = 0; c < 2; c++)
        if (f->count) memcpy(history + c * capacity, f->history + c * f->capacity, (size_t)f->count * sizeof(double));
    if (f->capacity) memcpy(weights, f->weights, (size_t)f->capacity * sizeof(double));
    for (j = f->capacity; j < capacity; j++)
        weights[j] = j == 0 ? 1.0 : weights[j - 1] * (1.0 - (f->order + 1.0) / (double)j);
    host->release(host->instance, f->history);
    host->release(host->instance, f->weights);
    f->history = history;
    f->weights = weights;
    f->capacity = capacity;
    return 0;
}

int fractional_init(FractionalDerivative *f, const ModelHost *host, double order, long memory_length) {
    fractional_release(f, host);
    f->order = order;
    f->memory_length = memory_length;
    f->count = 0;
    return grow(f, host, 1);
}

void fractional_release(FractionalDerivative *f, const ModelHost *host) {
    host->release(host->instance, f->history);
    host->release(host->instance, f->weights);
    memset(f, 0, sizeof *f);
}

int fractional_update(FractionalDerivative *f, const ModelHost *host, const double sample[2], double step,
                      double out[2]) {
    long k, j, n;
    int c;
    double scale;
    if (grow(f, host, f->count + 1) != 0) return -1;
    k = f->count;
    f->history[k] = sample[0];
    f->history[f->capacity + k] = sample[1];
    f->count = k + 1;
    n = f->memory_length < f->count ? f->memory_length : f->count;
    scale = pow(step, -f->order);
    for (c = 0; c < 2; c++) {
        const double *x = f->history + c * f->capacity;
        double sum = 0.0;
        for (j = n - 1; j >= 0; j--) sum += f->weights[j] * x[k - j];
        out[c] = sum * scale;
    }
    return 0;
}

typedef struct {
    double order;
    long memory_length, count;
} FractionalHeader;

size_t fractional_state_size(const FractionalDerivative *f) {
    return sizeof(FractionalHeader) + 2 * (size_t)f->count * sizeof(double);
}

void fractional_state_write(const FractionalDerivative *f, unsigned char *bytes) {
    FractionalHeader header;
    size_t n = (size_t)f->count * sizeof(double);
    memset(&header, 0, sizeof header);
    header.order = f->order;
    header.memory_length = f->memory_length;
    header.count = f->count;
    memcpy(bytes, &header, sizeof header);
    if (n) {
        memcpy(bytes + sizeof header, f->history, n);
        memcpy(bytes + sizeof header + n, f->history + f->capacity, n);
    }
}

int fractional_state_read(FractionalDerivative *f, const ModelHost *host, const unsigned char *bytes, size_t size) {
    FractionalHeader header;
    size_t n;
    if (size < sizeof header) return -1;
    memcpy(&header, bytes, sizeof header);
    if (header.count < 0 || header.memory_length < 0 || !isfinite(header.order)
        || (size - sizeof header) / (2 * sizeof(double)) != (size_t)header.count
        || (size - sizeof header) % (2 * sizeof(double)) != 0)
        return -1;
    n = (size_t)header.count * sizeof(double);
    fractional_release(f, host);
    f->order = header.order;
    f->memory_length = header.memory_length;
    if (grow(f, host, header.count + 1) != 0) return -1;
    if (n) {
        memcpy(f->history, bytes + sizeof header, n);
        memcpy(f->history + f->capacity, bytes + sizeof header + n, n);
    }
    f->count = header.count;
    return 0;
}
