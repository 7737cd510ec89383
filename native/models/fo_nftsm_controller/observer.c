#include "observer.h"

#include <math.h>
#include <string.h>

void observer_init(ObserverState *st, const JointGains *joints) {
    int i;
    memset(st, 0, sizeof *st);
    for (i = 0; i < OBSERVER_JOINTS; i++) {
        st->switching_gain[i] = joints[i].b3_hat0;
        st->disturbance_estimate[i] = joints[i].d_hat0;
    }
}

double stable_error_bound(const JointGains *g, double step) {
    return pow(2.0 / (step * g->b1 * g->h1), 1.0 / (g->h1 - 1.0));
}

void observer_update(ObserverState *st, const JointGains *joints, const double *dq, double step,
                     const int *frozen, double *out) {
    int i;
    if (!st->started) {
        /* First sample: start the velocity estimate on the measurement (z = 0, s_a = 0). */
        memcpy(st->velocity_estimate, dq, sizeof st->velocity_estimate);
        st->started = 1;
        memcpy(out, st->disturbance_estimate, sizeof st->disturbance_estimate);
        return;
    }
    for (i = 0; i < OBSERVER_JOINTS; i++) {
        const JointGains *g = joints + i;
        double b1 = g->b1, b2 = g->b2, h1 = g->h1, h2 = g->h2, step_v = step * g->v;
        double auxiliary, s_a;
        st->velocity_estimate[i] += step * (st->disturbance_estimate[i] + st->nominal_acceleration[i]); /* eq. 17 */
        auxiliary = dq[i] - st->velocity_estimate[i];
        s_a = (auxiliary - st->auxiliary[i]) / step;                                               /* eq. 16 */
        st->auxiliary[i] = auxiliary;
        st->sliding_variable[i] = s_a;
        if (frozen && frozen[i]) continue;
        st->disturbance_estimate[i] += step * (b1 * sig(s_a, h1) + b2 * sig(s_a, h2)
                                               + st->switching_gain[i] * sign(s_a));               /* eq. 18 */
        st->switching_gain[i] += step_v * fabs(s_a);                                               /* eq. 19 */
    }
    memcpy(out, st->disturbance_estimate, sizeof st->disturbance_estimate);
}
