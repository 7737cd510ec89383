/* AFSMDO, the adaptive fixed-time sliding-mode disturbance observer of eq. 16-19, sampled, for the
 * controller's joints, each with its own gains (the Python reference controller_fmu/observer.py:
 * the same operations in the same order). */
#ifndef ARMCOSIM_OBSERVER_H
#define ARMCOSIM_OBSERVER_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define observer_init ARMCOSIM_SYMBOL(observer_init)
#define observer_update ARMCOSIM_SYMBOL(observer_update)
#define stable_error_bound ARMCOSIM_SYMBOL(stable_error_bound)

#include "controller_joints.h"
#include "gains.h"

#define OBSERVER_JOINTS CONTROLLER_JOINTS

typedef struct {
    double velocity_estimate[OBSERVER_JOINTS];      /* m_hat */
    double auxiliary[OBSERVER_JOINTS];              /* z = dq - m_hat */
    double sliding_variable[OBSERVER_JOINTS];       /* s_a */
    double disturbance_estimate[OBSERVER_JOINTS];   /* d_hat */
    double switching_gain[OBSERVER_JOINTS];         /* b3_hat */
    double nominal_acceleration[OBSERVER_JOINTS];   /* M0^-1 (tau - C0 dq - G0) of the last sample */
    int started;
} ObserverState;

/* joints: each joint's gains. */
void observer_init(ObserverState *st, const JointGains *joints);
/* Take the velocity measured at t_k; d_hat at t_k into out. */
/* frozen: NULL, or per joint nonzero when its torque was clipped over the last interval (its d_hat
 * and b3_hat stay: anti-windup). */
void observer_update(ObserverState *st, const JointGains *joints, const double *dq, double step,
                     const int *frozen, double *out);
/* Largest |d - d_hat| for which the sampled eq. 18 still contracts at this step. */
double stable_error_bound(const JointGains *g, double step);

#endif
