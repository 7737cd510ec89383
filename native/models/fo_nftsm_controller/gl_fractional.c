/* Full-history Grunwald-Letnikov fractional derivative: C99 twin of fractional.py
 * (FullHistoryGrunwaldLetnikov). Same IEEE double operations in the same order as the Python code,
 * so results are bit-identical; compile with -ffp-contract=off so no multiply-add is fused.
 *
 *   D^a x_k = h^-a * sum_{j=0}^{k} w_j x_{k-j},  w_0 = 1,  w_j = w_{j-1} (1 - (a + 1) / j)
 */
#include "gl_fractional.h"

#include <math.h>

#define GL_PI 3.141592653589793   /* == Python math.pi */

/* (-1)^n / n!, as fractional.TAYLOR */
static const double taylor[GL_MOMENTS] = {1.0, -1.0, 0.5, -1.0 / 6.0, 1.0 / 24.0};

/* e^x - 1 for x > 0 without cancellation (as fractional._expm1). */
static double gl_expm1(double x)
{
    if (x < 0.5) {
        double s = 1.0;
        int n;
        for (n = 18; n > 1; n--)
            s = 1.0 + x / (double)n * s;
        return x * s;
    }
    return exp(x) - 1.0;
}

static int not_finite(double v) { return !(v == v) || v - v != 0.0; }   /* NaN or inf */

int gl_init(GLDerivative *d, double order, int channels, double step)
{
    return gl_init_params(d, order, channels, step, GL_DEFAULT_DIRECT_LAGS, GL_DEFAULT_SPACING,
                          GL_DEFAULT_MAX_LAG, GL_DEFAULT_TOLERANCE, GL_DEFAULT_LUMP);
}

/* SOE nodes/weights (as fractional.soe_modes) and lumped tables (as fractional.lumped_tables). */
static int gl_modes(GLDerivative *d, double spacing, double max_lag, double tolerance, double lump,
                    double w_n0)
{
    const double a = d->order;
    const double prefactor = -(sin(GL_PI * a) / GL_PI) * spacing;
    const double x_min = pow(tolerance * 0.88 * (1.0 + a), 1.0 / (1.0 + a)) / max_lag;
    double sums[GL_MOMENTS] = {0.0, 0.0, 0.0, 0.0, 0.0};
    int i = (int)floor(log(x_min) / spacing), m = 0, n;

    for (n = 0; n < GL_MOMENTS; n++) d->tables[0][n] = 0.0;
    for (;;) {
        const double x = exp((double)i * spacing);
        const double c = prefactor * x * pow(gl_expm1(x), a) * exp(-x * (double)d->direct_lags);
        double t;
        if (x > 1.0 && fabs(c) < 1e-3 * tolerance * fabs(w_n0)) break;
        if (m >= GL_MAX_MODES) return GL_ERR_MODES;
        d->nodes[m] = x;
        d->decays[m] = exp(-x);
        d->mode_weights[m] = c;
        d->thresholds[m] = lump / x;
        t = c;
        for (n = 0; n < GL_MOMENTS; n++) {
            sums[n] = sums[n] + t;
            t = t * x;
        }
        for (n = 0; n < GL_MOMENTS; n++) d->tables[m + 1][n] = sums[n] * taylor[n];
        m++;
        i++;
    }
    d->modes = m;
    return GL_OK;
}

int gl_init_params(GLDerivative *d, double order, int channels, double step, int direct_lags,
                   double spacing, double max_lag, double tolerance, double lump)
{
    double w;
    int j, c, rc;

    if (!(order > 0.0 && order < 1.0)) return GL_ERR_ORDER;
    if (channels < 1 || channels > GL_MAX_CHANNELS) return GL_ERR_CHANNELS;
    if (!(step > 0.0) || not_finite(step)) return GL_ERR_STEP;
    if (direct_lags < 1 || direct_lags > GL_MAX_DIRECT) return GL_ERR_DIRECT;
    if (!(spacing > 0.0) || !(max_lag >= 1.0) || !(tolerance > 0.0) || !(lump > 0.0))
        return GL_ERR_MODES;
    d->order = order;
    d->step = step;
    d->channels = channels;
    d->direct_lags = direct_lags;

    /* w_j = w_{j-1} (1 - (a + 1) / j) */
    w = 1.0;
    d->direct_weights[0] = 1.0;
    for (j = 1; j <= direct_lags; j++) {
        w = w * (1.0 - (order + 1.0) / (double)j);
        if (j < direct_lags) d->direct_weights[j] = w;
    }
    rc = gl_modes(d, spacing, max_lag, tolerance, lump, w);
    if (rc != GL_OK) return rc;
    d->scale = pow(step, -order);

    d->count = 0.0;
    d->lumped = d->modes;
    for (c = 0; c < GL_MAX_CHANNELS; c++) {
        for (j = 0; j < GL_MAX_DIRECT; j++) d->history[c][j] = 0.0;
        for (j = 0; j < GL_MAX_MODES; j++) d->z[c][j] = 0.0;
        for (j = 0; j < GL_MOMENTS; j++) d->moments[c][j] = 0.0;
    }
    return GL_OK;
}

/* Activate lumped modes whose Taylor regime ends now: z = C_i sum_n (-x_i)^n/n! T_n (Horner). */
static void gl_activate(GLDerivative *d)
{
    int s = d->lumped, c;
    while (s > 0 && d->count > d->thresholds[s - 1]) {
        const double x = d->nodes[s - 1], cw = d->mode_weights[s - 1];
        s--;
        for (c = 0; c < d->channels; c++) {
            const double *t = d->moments[c];
            double y = t[4] * taylor[4];
            y = y * x + t[3] * taylor[3];
            y = y * x + t[2] * taylor[2];
            y = y * x + t[1] * taylor[1];
            y = y * x + t[0];
            d->z[c][s] = cw * y;
        }
    }
    d->lumped = s;
}

void gl_update(GLDerivative *d, const double *sample, double *out)
{
    const int n0 = d->direct_lags, m = d->modes;
    const double *l;
    int c, i;

    if (d->lumped > 0 && d->count > d->thresholds[d->lumped - 1]) gl_activate(d);
    l = d->tables[d->lumped];
    for (c = 0; c < d->channels; c++) {
        double *history = d->history[c], *z = d->z[c], *t = d->moments[c];
        const double v = history[n0 - 1];                 /* v = x_{k-N0} */
        double t0, t1, t2, t3, t4, acc;
        for (i = n0 - 1; i > 0; i--) history[i] = history[i - 1];
        history[0] = sample[c];
        /* T_n <- sum_p binom(n, p) T_p (+ v for n = 0) */
        t0 = t[0] + v;
        t1 = t[1] + t[0];
        t2 = t[2] + 2.0 * t[1] + t[0];
        t3 = t[3] + 3.0 * t[2] + 3.0 * t[1] + t[0];
        t4 = t[4] + 4.0 * t[3] + 6.0 * t[2] + 4.0 * t[1] + t[0];
        t[0] = t0;
        t[1] = t1;
        t[2] = t2;
        t[3] = t3;
        t[4] = t4;
        /* z_i <- r_i z_i + C_i v */
        for (i = d->lumped; i < m; i++) z[i] = d->decays[i] * z[i] + d->mode_weights[i] * v;
        /* left to right: lumped, explicit modes (slow to fast), then w_j x_{k-j} for j < N0 */
        acc = l[0] * t0 + l[1] * t1 + l[2] * t2 + l[3] * t3 + l[4] * t4;
        for (i = d->lumped; i < m; i++) acc += z[i];
        for (i = 0; i < n0; i++) acc += d->direct_weights[i] * history[i];
        out[c] = d->scale * acc;
    }
    d->count += 1.0;
}

int gl_mode_count(const GLDerivative *d) { return d->modes; }

int gl_active_mode_count(const GLDerivative *d) { return d->modes - d->lumped; }

int gl_state_size(const GLDerivative *d)
{
    return 2 + d->channels * (d->direct_lags + d->modes + GL_MOMENTS);
}

void gl_get_state(const GLDerivative *d, double *state)
{
    int c, i, k = 2;
    state[0] = d->count;
    state[1] = (double)d->lumped;
    for (c = 0; c < d->channels; c++) {
        for (i = 0; i < d->direct_lags; i++) state[k++] = d->history[c][i];
        for (i = 0; i < d->modes; i++) state[k++] = i < d->lumped ? 0.0 : d->z[c][i];
        for (i = 0; i < GL_MOMENTS; i++) state[k++] = d->moments[c][i];
    }
}

int gl_set_state(GLDerivative *d, const double *state, int size)
{
    int c, i, k, s;
    if (size != gl_state_size(d)) return GL_ERR_STATE_SIZE;
    for (k = 0; k < size; k++)
        if (not_finite(state[k])) return GL_ERR_STATE;
    if (!(state[0] >= 0.0 && state[0] < 9007199254740992.0) || state[0] != floor(state[0]))
        return GL_ERR_STATE;
    /* the lumped count implied by count (as fractional._lumped_for) */
    s = d->modes;
    while (s > 0 && state[0] - 1.0 > d->thresholds[s - 1]) s--;
    if (state[1] != (double)s) return GL_ERR_STATE;
    d->count = state[0];
    d->lumped = s;
    k = 2;
    for (c = 0; c < d->channels; c++) {
        for (i = 0; i < d->direct_lags; i++) d->history[c][i] = state[k++];
        for (i = 0; i < d->modes; i++, k++) d->z[c][i] = i < s ? 0.0 : state[k];
        for (i = 0; i < GL_MOMENTS; i++) d->moments[c][i] = state[k++];
    }
    return GL_OK;
}

int gl_struct_size(void) { return (int)sizeof(GLDerivative); }

void gl_run(GLDerivative *d, const double *samples, int n, double *out)
{
    int k;
    for (k = 0; k < n; k++) gl_update(d, samples + (long)k * d->channels, out + (long)k * d->channels);
}
