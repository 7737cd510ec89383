#include "fractional.h"

#include <math.h>
#include <string.h>

#include "pyformat.h"

void fractional_reset(FractionalDerivative *f) {
    memset(f, 0, sizeof *f);
}

int fractional_update(FractionalDerivative *f, double order, const double sample[2], double step, double out[2],
                      char *problem, size_t problem_size) {
    if (!f->started) {
        int code = gl_init(&f->gl, order, 2, step);
        if (code != GL_OK) {
            char a[40], h[40];
            py_repr(order, a, sizeof a);
            py_repr(step, h, sizeof h);
            text_append(problem, problem_size, "the fractional derivative cannot be set up for a = %s, h = %s "
                        "(gl_init error %d)", a, h, code);
            return -1;
        }
        f->started = 1;
    }
    gl_update(&f->gl, sample, out);
    return 0;
}

/* Largest flat state of gl_get_state: count, lumped, then per channel history, modes, moments. */
#define FLAT_MAX (2 + GL_MAX_CHANNELS * (GL_MAX_DIRECT + GL_MAX_MODES + GL_MOMENTS))

/* Layout: int started, then (when started) double order, double step, int n, and the n doubles of
 * gl_get_state (copied through an aligned buffer, since the bytes need not be aligned). */
size_t fractional_state_size(const FractionalDerivative *f) {
    size_t size = sizeof(int);
    if (f->started) size += 2 * sizeof(double) + sizeof(int) + (size_t)gl_state_size(&f->gl) * sizeof(double);
    return size;
}

void fractional_state_write(const FractionalDerivative *f, unsigned char *bytes) {
    double flat[FLAT_MAX];
    int started = f->started, n;
    memcpy(bytes, &started, sizeof started);
    if (!started) return;
    bytes += sizeof started;
    memcpy(bytes, &f->gl.order, sizeof(double));
    memcpy(bytes + sizeof(double), &f->gl.step, sizeof(double));
    bytes += 2 * sizeof(double);
    n = gl_state_size(&f->gl);
    memcpy(bytes, &n, sizeof n);
    bytes += sizeof n;
    gl_get_state(&f->gl, flat);
    memcpy(bytes, flat, (size_t)n * sizeof(double));
}

int fractional_state_read(FractionalDerivative *f, const unsigned char *bytes, size_t size) {
    double flat[FLAT_MAX], order, step;
    int started, n;
    FractionalDerivative read;
    if (size < sizeof started) return -1;
    memcpy(&started, bytes, sizeof started);
    if (started == 0) {
        if (size != sizeof started) return -1;
        fractional_reset(f);
        return 0;
    }
    if (started != 1 || size < sizeof started + 2 * sizeof(double) + sizeof n) return -1;
    bytes += sizeof started;
    memcpy(&order, bytes, sizeof order);
    memcpy(&step, bytes + sizeof(double), sizeof step);
    bytes += 2 * sizeof(double);
    memcpy(&n, bytes, sizeof n);
    bytes += sizeof n;
    if (n < 0 || n > FLAT_MAX || size != sizeof started + 2 * sizeof(double) + sizeof n + (size_t)n * sizeof(double))
        return -1;
    memcpy(flat, bytes, (size_t)n * sizeof(double));
    fractional_reset(&read);
    if (gl_init(&read.gl, order, 2, step) != GL_OK || gl_set_state(&read.gl, flat, n) != GL_OK) return -1;
    read.started = 1;
    *f = read;
    return 0;
}
