/* Full-history Grunwald-Letnikov fractional derivative, bit-identical twin of fractional.py
 * (FullHistoryGrunwaldLetnikov). See fractional.py for the method and citations.
 *
 *   D^a x_k = h^-a * sum_{j=0}^{k} w_j x_{k-j},  w_0 = 1,  w_j = w_{j-1} (1 - (a + 1) / j)
 *
 * Exact for lags j < N0; for j >= N0 a sum of exponentials (trapezoidal rule in u = log x of
 * w_j = -(sin(pi a)/pi) int_0^inf e^{-x j} (e^x - 1)^a dx). Modes too slow to matter yet are
 * lumped into 5 moments (Taylor of e^{-x m}) and activated as the run grows: cost ~ log n.
 * Build with: gcc -std=c99 -O2 -Wall -Wextra -Werror -ffp-contract=off ... -lm
 * No globals, no malloc: everything lives in GLDerivative.
 */
#ifndef GL_FRACTIONAL_H
#define GL_FRACTIONAL_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define gl_init ARMCOSIM_SYMBOL(gl_init)
#define gl_init_params ARMCOSIM_SYMBOL(gl_init_params)
#define gl_update ARMCOSIM_SYMBOL(gl_update)
#define gl_state_size ARMCOSIM_SYMBOL(gl_state_size)
#define gl_get_state ARMCOSIM_SYMBOL(gl_get_state)
#define gl_set_state ARMCOSIM_SYMBOL(gl_set_state)
#define gl_mode_count ARMCOSIM_SYMBOL(gl_mode_count)
#define gl_active_mode_count ARMCOSIM_SYMBOL(gl_active_mode_count)
#define gl_struct_size ARMCOSIM_SYMBOL(gl_struct_size)
#define gl_run ARMCOSIM_SYMBOL(gl_run)

/* GL_MAX_CHANNELS: the most channels of one derivative, one per joint of the FMU's controller
 * (its own controller_joints.h: two for the paper's arm, a robot's joints for a robot controller). */
#include "controller_joints.h"
#define GL_MAX_CHANNELS CONTROLLER_JOINTS
#define GL_MAX_DIRECT 64
#define GL_MAX_MODES 256

#define GL_DEFAULT_DIRECT_LAGS 8
#define GL_DEFAULT_SPACING 0.3
#define GL_DEFAULT_MAX_LAG 1e9
#define GL_DEFAULT_TOLERANCE 1e-13
#define GL_DEFAULT_LUMP 0.01
#define GL_MOMENTS 5

enum {
    GL_OK = 0,
    GL_ERR_ORDER = 1,      /* order not in (0, 1) */
    GL_ERR_CHANNELS = 2,   /* channels not in 1..GL_MAX_CHANNELS */
    GL_ERR_STEP = 3,       /* step not positive finite */
    GL_ERR_DIRECT = 4,     /* direct_lags not in 1..GL_MAX_DIRECT */
    GL_ERR_MODES = 5,      /* more than GL_MAX_MODES modes needed, or bad spacing/max_lag/tolerance */
    GL_ERR_STATE_SIZE = 6, /* gl_set_state: wrong size */
    GL_ERR_STATE = 7       /* gl_set_state: count/lumped inconsistent or non-finite values */
};

typedef struct {
    double order, step, scale;              /* a, h, h^-a */
    int channels, direct_lags, modes;       /* C, N0, M */
    double direct_weights[GL_MAX_DIRECT];   /* w_0 .. w_{N0-1} */
    double nodes[GL_MAX_MODES];             /* x_i, ascending */
    double decays[GL_MAX_MODES];            /* r_i = exp(-x_i) */
    double mode_weights[GL_MAX_MODES];      /* C_i = c_i exp(-x_i N0) */
    double thresholds[GL_MAX_MODES];        /* lump / x_i: mode i lumped while count - 1 <= this */
    double tables[GL_MAX_MODES + 1][GL_MOMENTS];  /* (-1)^n/n! sum_{i<s} C_i x_i^n */
    /* state */
    double count;                           /* samples that left the direct window (exact integer) */
    int lumped;                             /* s: modes 0..s-1 are lumped */
    double history[GL_MAX_CHANNELS][GL_MAX_DIRECT];   /* newest first */
    double z[GL_MAX_CHANNELS][GL_MAX_MODES];          /* explicit modes: indices s..M-1 */
    double moments[GL_MAX_CHANNELS][GL_MOMENTS];
} GLDerivative;

/* Default parameters (N0 = 8, du = 0.3, max lag 1e9, tolerance 1e-13, lump 0.01). */
int gl_init(GLDerivative *d, double order, int channels, double step);
int gl_init_params(GLDerivative *d, double order, int channels, double step, int direct_lags,
                   double spacing, double max_lag, double tolerance, double lump);
/* Append sample[0..channels-1] (x_k), write D^a x_k to out[0..channels-1]. */
void gl_update(GLDerivative *d, const double *sample, double *out);
/* Whole state as a flat array: count, lumped, then per channel history[N0], z[M] (lumped slots 0),
 * moments[5] -- the same as Python's flat_state(). gl_set_state checks size and consistency. */
int gl_state_size(const GLDerivative *d);
void gl_get_state(const GLDerivative *d, double *state);
int gl_set_state(GLDerivative *d, const double *state, int size);
int gl_mode_count(const GLDerivative *d);
int gl_active_mode_count(const GLDerivative *d);
/* sizeof(GLDerivative), for foreign-function callers (ctypes). */
int gl_struct_size(void);
/* n consecutive gl_update calls: samples/out are n x channels, row-major (for benchmarks/tests). */
void gl_run(GLDerivative *d, const double *samples, int n, double *out);

#endif
