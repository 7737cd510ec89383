#include "plant_model.h"

#include <math.h>
#include <string.h>

#include "pyformat.h"
#include "robot_bodies.h"

/* math.pi */
#define PY_PI 3.141592653589793
#define N ROBOT_JOINTS
/* robot_plant.py STICKING_TIME (robot_dynamics.h) */
#define STICKING_TIME ROBOT_STICKING_TIME
/* robot_plant.py FRICTION_SWEEPS */
#define FRICTION_SWEEPS 20

void plant_reset(PlantModel *plant) {
    const RobotDynamics description = ROBOT_DESCRIPTION;     /* the kinematics, compiled in */
    plant->nominal = description;
}

void plant_prepare(PlantModel *plant) {
    robot_prepare(&plant->nominal);
}

void plant_release(PlantModel *plant) {
    (void)plant;                                  /* nothing allocated */
}

int plant_adopt(PlantModel *read, const PlantModel *current, char *problem, size_t size) {
    (void)read;
    (void)current;
    (void)problem;
    (void)size;
    return 0;
}

int plant_problems(const PlantModel *plant, char *problems, size_t size) {
    return robot_body_problems(&plant->nominal, problems, size) ? -1 : 0;
}

void plant_hold(const PlantModel *plant, const double *tau, PlantHeld *held) {
    int i;
    held->keep = 1.0 - plant->model_error;
    for (i = 0; i < N; i++) {
        double torque = tau[i], limit = plant->effort[i];
        if (plant->limit_torque) {              /* Python's min(max(tau, -e), e): the first of equals */
            if (-limit > torque) torque = -limit;
            if (limit < torque) torque = limit;
        }
        held->torque[i] = torque;
        held->omega[i] = 2.0 * PY_PI * plant->disturbance.frequency[i];
    }
}

/* held_torque_force: keep (tau_c + tau_d(t) - damping dq), the force without the friction. */
static void held_force(const PlantModel *plant, const PlantHeld *held, double t, const double *dq, double *f) {
    const RobotDisturbance *d = &plant->disturbance;
    int i;
    for (i = 0; i < N; i++)
        f[i] = held->keep * ((held->torque[i] + (d->offset[i] + d->amplitude[i] * sin(held->omega[i] * t)))
                             - plant->damping[i] * dq[i]);
}

static int has_friction(const PlantModel *plant) {
    int i;
    for (i = 0; i < N; i++) if (plant->friction[i] != 0.0) return 1;
    return 0;
}

/* robot_plant.py stick_slip_friction: projected Gauss-Seidel from zero, Python's
 * min(max(x, -limit), limit); response + j N is column j of M0^-1 (set where limits[j] != 0). */
static void stick_slip_friction(const double *limits, const double *velocity, const double *sliding,
                                const double *response, double *force) {
    int sweep, i, j;
    for (i = 0; i < N; i++) force[i] = 0.0;
    for (sweep = 0; sweep < FRICTION_SWEEPS; sweep++) {
        for (i = 0; i < N; i++) {
            double residual, value, limit = limits[i];
            if (limit == 0.0) continue;
            residual = velocity[i] / STICKING_TIME + sliding[i];
            for (j = 0; j < N; j++)
                if (limits[j] != 0.0) residual += response[j * N + i] * force[j];
            value = force[i] - residual / response[i * N + i];
            if (-limit > value) value = -limit;
            if (limit < value) value = limit;
            force[i] = value;
        }
    }
}

/* RobotPlant.applied_acceleration: ddq = M0^-1 (free + friction - bias) */
static int applied_acceleration(const PlantModel *plant, double keep, const double *inertia, const double *bias,
                                const double *free, const double *dq, double *ddq) {
    double rhs[N], sliding[N], unit[N], limits[N], response[N * N], force[N];
    int i, j;
    for (i = 0; i < N; i++) rhs[i] = free[i] - bias[i];
    if (!has_friction(plant)) return robot_cholesky_solve(N, inertia, rhs, ddq);
    if (robot_cholesky_solve(N, inertia, rhs, sliding) != 0) return -1;
    for (i = 0; i < N; i++) {
        limits[i] = keep * plant->friction[i];
        if (limits[i] == 0.0) continue;
        for (j = 0; j < N; j++) unit[j] = j == i ? 1.0 : 0.0;
        if (robot_cholesky_solve(N, inertia, unit, response + i * N) != 0) return -1;
    }
    stick_slip_friction(limits, dq, sliding, response, force);
    for (i = 0; i < N; i++) rhs[i] = (limits[i] != 0.0 ? free[i] + force[i] : free[i]) - bias[i];
    return robot_cholesky_solve(N, inertia, rhs, ddq);
}

/* ddq of held_torque_derivative: forward dynamics of the nominal robot under the held force and friction. */
static int acceleration(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                        double *ddq) {
    double f[N], inertia[N * N], bias[N];
    held_force(plant, held, t, dq, f);
    if (!has_friction(plant)) return robot_forward_dynamics(&plant->nominal, q, dq, f, ddq);
    robot_inertia_and_bias(&plant->nominal, q, dq, inertia, bias);
    return applied_acceleration(plant, held->keep, inertia, bias, f, dq, ddq);
}

int plant_feedthrough(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                      const double *tau, double *ddq, double *d) {
    /* RobotPlant.feedthrough: M0 and C0 dq + G0 once, ddq for the held force, d = ddq - M0^-1 (tau - h0) */
    double inertia[N * N], bias[N], f[N], rhs[N], nominal[N];
    int i;
    robot_inertia_and_bias(&plant->nominal, q, dq, inertia, bias);
    held_force(plant, held, t, dq, f);
    if (applied_acceleration(plant, held->keep, inertia, bias, f, dq, ddq) != 0) return -1;
    for (i = 0; i < N; i++) rhs[i] = tau[i] - bias[i];
    if (robot_cholesky_solve(N, inertia, rhs, nominal) != 0) return -1;
    for (i = 0; i < N; i++) d[i] = ddq[i] - nominal[i];
    return 0;
}

/* RobotPlant.stiffness: the damping's (robot_damping_stiffness), plus 1 / STICKING_TIME with friction;
 * -1.0 when M0 is not positive definite. */
static double damping_stiffness(const PlantModel *plant, const double *q, double keep) {
    double stiffness = robot_damping_stiffness(&plant->nominal, q, keep, plant->damping);
    if (stiffness < 0.0 || !has_friction(plant)) return stiffness;
    return stiffness + 1.0 / STICKING_TIME;
}

void plant_divergence_cause(const PlantModel *plant, const PlantHeld *held, const double *x, double duration,
                            int substeps, char *problem, size_t size) {
    double stiffness = damping_stiffness(plant, x, held->keep);
    int taken = stiffness < 0.0 ? substeps : robot_stiff_substeps(stiffness, duration, substeps);
    double h = duration / taken;
    if (stiffness > 0.0 && h * stiffness > ROBOT_DAMPING_STEP_LIMIT)
        text_append(problem, size, "; the joint damping is too stiff for the step: its fastest mode decays at up to "
                    "%.3g 1/s, RK4 with %d sub-steps of %.3g s needs h lambda < 2.785: lower damping[i] on the light "
                    "links or the communication step", stiffness, taken, h);
    else
        text_append(problem, size, " after %d RK4 sub-step(s) of %.3g s; the likely cause is a torque input that "
                    "grows without bound (a controller that lost the arm): check the controller's gains and tau, or "
                    "raise substeps if the arm is stiff", taken, h);
}

int plant_integrate(const PlantModel *plant, const PlantHeld *held, double t, double *x, double duration, int substeps,
                    const double *first) {
    double stiffness = damping_stiffness(plant, x, held->keep), h, sixth;
    double k1[N], k2[N], k3[N], k4[N], q[N], v[N], v2[N], v3[N], v4[N], stage_q[N];
    int step, i;
    if (stiffness < 0.0) return -1;
    substeps = robot_stiff_substeps(stiffness, duration, substeps);
    h = duration / substeps;
    sixth = h / 6.0;
    memcpy(q, x, sizeof q);
    memcpy(v, x + N, sizeof v);
    for (step = 0; step < substeps; step++) {      /* plant_fmu/integrator.py rk4_step at t + i h */
        double start = t + (double)step * h;
        if (step == 0 && first) memcpy(k1, first, sizeof k1);
        else if (acceleration(plant, held, start, q, v, k1) != 0) return -1;
        for (i = 0; i < N; i++) {
            stage_q[i] = q[i] + 0.5 * h * v[i];
            v2[i] = v[i] + 0.5 * h * k1[i];
        }
        if (acceleration(plant, held, start + 0.5 * h, stage_q, v2, k2) != 0) return -1;
        for (i = 0; i < N; i++) {
            stage_q[i] = q[i] + 0.5 * h * v2[i];
            v3[i] = v[i] + 0.5 * h * k2[i];
        }
        if (acceleration(plant, held, start + 0.5 * h, stage_q, v3, k3) != 0) return -1;
        for (i = 0; i < N; i++) {
            stage_q[i] = q[i] + h * v3[i];
            v4[i] = v[i] + h * k3[i];
        }
        if (acceleration(plant, held, start + h, stage_q, v4, k4) != 0) return -1;
        for (i = 0; i < N; i++) {
            double next_q = q[i] + sixth * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            double next_v = v[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            q[i] = next_q;
            v[i] = next_v;
        }
    }
    memcpy(x, q, sizeof q);
    memcpy(x + N, v, sizeof v);
    return 0;
}
