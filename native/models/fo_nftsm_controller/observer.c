#include "observer.h"

#include <math.h>
#include <string.h>

void observer_init(ObserverState *st, const ControllerGains *g) {
    memset(st, 0, sizeof *st);
    st->switching_gain[0] = st->switching_gain[1] = g->b3_hat0;
    st->disturbance_estimate[0] = st->disturbance_estimate[1] = g->d_hat0;
}

double stable_error_bound(const ControllerGains *g, double step) {
    return pow(2.0 / (step * g->b1 * g->h1), 1.0 / (g->h1 - 1.0));
}

void observer_update(ObserverState *st, const ControllerGains *g, const double dq[2], double step, double out[2]) {
    double b1 = g->b1, b2 = g->b2, h1 = g->h1, h2 = g->h2, step_v = step * g->v;
    int i;
    if (!st->started) {
        /* First sample: start the velocity estimate on the measurement (z = 0, s_a = 0). */
        st->velocity_estimate[0] = dq[0];
        st->velocity_estimate[1] = dq[1];
        st->started = 1;
        out[0] = st->disturbance_estimate[0];
        out[1] = st->disturbance_estimate[1];
        return;
    }
    for (i = 0; i < 2; i++) {
        double auxiliary, s_a;
        st->velocity_estimate[i] += step * (st->disturbance_estimate[i] + st->nominal_acceleration[i]); /* eq. 17 */
        auxiliary = dq[i] - st->velocity_estimate[i];
        s_a = (auxiliary - st->auxiliary[i]) / step;                                               /* eq. 16 */
        st->auxiliary[i] = auxiliary;
        st->sliding_variable[i] = s_a;
        st->disturbance_estimate[i] += step * (b1 * sig(s_a, h1) + b2 * sig(s_a, h2)
                                               + st->switching_gain[i] * sign(s_a));               /* eq. 18 */
        st->switching_gain[i] += step_v * fabs(s_a);                                               /* eq. 19 */
    }
    out[0] = st->disturbance_estimate[0];
    out[1] = st->disturbance_estimate[1];
}
