/* The MuJoCo plant (plant_model.h), the C twin of plant_fmu/mujoco_plant.py: the robot's MJCF
 * (robot_mjcf.h, compiled in) loaded by MuJoCo's C API and stepped by mj_step with the chosen
 * integrator; every operation in the order of the Python plant, so both give the same numbers. */
#include "plant_model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "pyformat.h"
#include "robot_mjcf.h"

/* math.pi */
#define PY_PI 3.141592653589793
#define N ROBOT_JOINTS

/* The tool body as numbers: mass, centre (3), inertial frame (quaternion, 4), principal inertia (3). */
#define TOOL_BODY 11
#define TOOL_CENTRE 1
#define TOOL_FRAME 4
#define TOOL_INERTIA 8

struct MujocoEngine {
    mjModel *model;
    mjData *data;
    int qpos[N], dof[N], motor[N];
    int tool;                               /* the last joint's body, which carries the payload */
    double unloaded[TOOL_BODY], loaded[TOOL_BODY];
    int has_payload;
    int carrying;                           /* -1 before the first step, else whether the tool carries the payload */
};

static double sign(double x) {
    return (double)((x > 0.0) - (x < 0.0));
}

void plant_reset(PlantModel *plant) {
    const RobotDynamics description = ROBOT_DESCRIPTION;     /* the controller's nominal model, compiled in */
    plant->nominal = description;
}

static void tool_body(const mjModel *model, int tool, double *body) {
    body[0] = model->body_mass[tool];
    memcpy(body + TOOL_CENTRE, model->body_ipos + 3 * tool, 3 * sizeof(double));
    memcpy(body + TOOL_FRAME, model->body_iquat + 4 * tool, 4 * sizeof(double));
    memcpy(body + TOOL_INERTIA, model->body_inertia + 3 * tool, 3 * sizeof(double));
}

/* The tool body with the payload on it (mujoco_plant.MujocoPlant._loaded_tool: the payload as given,
 * model_error scales the arm, not what it picks up). */
static void loaded_tool(const PlantModel *plant, const double *centre_of_payload, const double *unloaded,
                        double *loaded) {
    double rotation[9], body[9], inertia[9], joined[3], eigenvalues[3], axes[9], quaternion[4];
    double mass = unloaded[0], payload = plant->payload_mass, total = mass + payload;
    const double *centre = unloaded + TOOL_CENTRE;
    int i, j, k;
    mju_quat2Mat(rotation, unloaded + TOOL_FRAME);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double sum = 0.0;
            for (k = 0; k < 3; k++) sum += rotation[3 * i + k] * unloaded[TOOL_INERTIA + k] * rotation[3 * j + k];
            body[3 * i + j] = sum;
        }
    for (i = 0; i < 3; i++) joined[i] = (mass * centre[i] + payload * centre_of_payload[i]) / total;
    memset(inertia, 0, sizeof inertia);
    for (k = 0; k < 2; k++) {
        double m = k ? payload : mass, r[3], rr;
        const double *c = k ? centre_of_payload : centre;
        for (i = 0; i < 3; i++) r[i] = c[i] - joined[i];
        rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
                inertia[3 * i + j] += (k ? (i == j ? plant->payload_inertia[i] : 0.0) : body[3 * i + j])
                                      + m * ((i == j ? rr : 0.0) - r[i] * r[j]);
    }
    mju_eig3(eigenvalues, axes, quaternion, inertia);
    loaded[0] = total;
    memcpy(loaded + TOOL_CENTRE, joined, sizeof joined);
    memcpy(loaded + TOOL_FRAME, quaternion, sizeof quaternion);
    memcpy(loaded + TOOL_INERTIA, eigenvalues, sizeof eigenvalues);
}

static void set_tool(mjModel *model, int tool, const double *body) {
    model->body_mass[tool] = body[0];
    memcpy(model->body_ipos + 3 * tool, body + TOOL_CENTRE, 3 * sizeof(double));
    memcpy(model->body_iquat + 4 * tool, body + TOOL_FRAME, 4 * sizeof(double));
    memcpy(model->body_inertia + 3 * tool, body + TOOL_INERTIA, 3 * sizeof(double));
}

void plant_prepare(PlantModel *plant) {
    static const char *const joints[N] = ROBOT_JOINT_NAMES;
    static const char *const motors[N] = ROBOT_MOTOR_NAMES;
    static const char mjcf[] = ROBOT_MJCF;
    static const double lower_limits[N] = ROBOT_LOWER_LIMITS, upper_limits[N] = ROBOT_UPPER_LIMITS;
    const int integrators[3] = {mjINT_RK4, mjINT_EULER, mjINT_IMPLICITFAST};
    MujocoEngine *engine;
    mjModel *model;
    mjData *scratch;
    mjSpec *spec;
    double keep = 1.0 - plant->model_error, anchor[3], payload_centre[3];
    int i, last;
    robot_prepare(&plant->nominal);
    plant->engine = NULL;
    plant->load_error[0] = '\0';
    engine = calloc(1, sizeof *engine);
    if (!engine) {
        text_append(plant->load_error, sizeof plant->load_error, "out of memory");
        return;
    }
    /* parsed and compiled here (mj_loadXML would keep a copy of the model in MuJoCo's global state) */
    spec = mj_parseXMLString(mjcf, NULL, plant->load_error, (int)sizeof plant->load_error);
    model = spec ? mj_compile(spec, NULL) : NULL;
    if (spec && !model) text_append(plant->load_error, sizeof plant->load_error, "%s", mjs_getError(spec));
    if (spec) mj_deleteSpec(spec);
    if (!model) {
        free(engine);
        return;
    }
    for (i = 0; i < N; i++) {
        int joint = mj_name2id(model, mjOBJ_JOINT, joints[i]), motor = mj_name2id(model, mjOBJ_ACTUATOR, motors[i]);
        if (joint < 0 || motor < 0) {
            text_append(plant->load_error, sizeof plant->load_error, "the model has no %s %s",
                        joint < 0 ? "joint" : "motor", joint < 0 ? joints[i] : motors[i]);
            mj_deleteModel(model);
            free(engine);
            return;
        }
        engine->qpos[i] = model->jnt_qposadr[joint];
        engine->dof[i] = model->jnt_dofadr[joint];
        engine->motor[i] = motor;
    }
    for (i = 0; i < model->nbody; i++) model->body_mass[i] = model->body_mass[i] / keep;
    for (i = 0; i < 3 * model->nbody; i++) model->body_inertia[i] = model->body_inertia[i] / keep;
    for (i = 0; i < N; i++) {
        int dof = engine->dof[i], motor = engine->motor[i], joint = mj_name2id(model, mjOBJ_JOINT, joints[i]);
        double lower = lower_limits[i], upper = upper_limits[i];
        model->dof_damping[dof] = plant->damping[i];
        model->dof_armature[dof] = plant->armature[i] / keep;
        model->dof_frictionloss[dof] = plant->frictionloss[i];
        model->actuator_forcelimited[motor] = (mjtBool)plant->limit_torque;
        model->actuator_forcerange[2 * motor] = -plant->effort[i];
        model->actuator_forcerange[2 * motor + 1] = plant->effort[i];
        model->jnt_range[2 * joint] = lower;
        model->jnt_range[2 * joint + 1] = upper;
        model->jnt_limited[joint] = (mjtBool)(isfinite(lower) || isfinite(upper));
        model->jnt_actfrclimited[joint] = 0;     /* the motor's forcerange is the limit (limit_torque) */
    }
    model->opt.disableflags |= mjDSBL_CONTACT;
    if (!plant->joint_limits) model->opt.disableflags |= mjDSBL_LIMIT;
    model->opt.gravity[0] = 0.0;
    model->opt.gravity[1] = 0.0;
    model->opt.gravity[2] = -plant->nominal.gravity;
    model->opt.integrator = integrators[plant->integrator];
    last = mj_name2id(model, mjOBJ_JOINT, joints[N - 1]);
    engine->tool = model->jnt_bodyid[last];
    tool_body(model, engine->tool, engine->unloaded);
    /* the payload's centre from the last joint's frame (at its anchor) into its body's frame */
    memcpy(anchor, model->jnt_pos + 3 * last, sizeof anchor);
    for (i = 0; i < 3; i++) payload_centre[i] = plant->payload_com[i] + anchor[i];
    engine->has_payload = plant->payload_mass != 0.0;
    if (engine->has_payload) loaded_tool(plant, payload_centre, engine->unloaded, engine->loaded);
    engine->carrying = -1;
    scratch = mj_makeData(model);
    engine->data = scratch ? mj_makeData(model) : NULL;
    if (!engine->data) {
        if (scratch) mj_deleteData(scratch);
        text_append(plant->load_error, sizeof plant->load_error, "MuJoCo is out of memory");
        mj_deleteModel(model);
        free(engine);
        return;
    }
    mj_setConst(model, scratch);
    mj_deleteData(scratch);
    mj_deleteData(engine->data);              /* MjData(model) after mj_setConst, as the Python plant makes it */
    engine->data = mj_makeData(model);
    if (!engine->data) {
        text_append(plant->load_error, sizeof plant->load_error, "MuJoCo is out of memory");
        mj_deleteModel(model);
        free(engine);
        return;
    }
    engine->model = model;
    plant->engine = engine;
}

void plant_release(PlantModel *plant) {
    if (!plant->engine) return;
    mj_deleteData(plant->engine->data);
    mj_deleteModel(plant->engine->model);
    free(plant->engine);
    plant->engine = NULL;
}

int plant_adopt(PlantModel *read, const PlantModel *current, char *problem, size_t size) {
    if (read->engine && !current->engine) {
        text_append(problem, size, "the state is of an initialized MuJoCo plant; this instance has no model");
        return -1;
    }
    read->engine = current->engine;      /* the engine stays this instance's; (q, dq, t) is the state */
    return 0;
}

int plant_problems(const PlantModel *plant, char *problems, size_t size) {
    if (plant->engine) return 0;
    text_append(problems, size, "%sMuJoCo cannot load the robot's model: %s", problems[0] ? "; " : "",
                plant->load_error);
    return -1;
}

void plant_hold(const PlantModel *plant, const double *tau, PlantHeld *held) {
    int i;
    for (i = 0; i < N; i++) {
        held->torque[i] = tau[i];             /* the motors clamp by their forcerange */
        held->omega[i] = 2.0 * PY_PI * plant->disturbance.frequency[i];
    }
}

/* The tool body with the payload from payload_time on (the model changes once, at the step there). */
static void carry(const PlantModel *plant, double t) {
    MujocoEngine *engine = plant->engine;
    int carrying = engine->has_payload && t >= plant->payload_time;
    if (carrying == engine->carrying) return;
    set_tool(engine->model, engine->tool, carrying ? engine->loaded : engine->unloaded);
    mj_setConst(engine->model, engine->data);
    engine->carrying = carrying;
}

/* MuJoCo's data at (t, q, dq) with the motors at the held torque and the applied joint forces: the
 * disturbance's mean over [t, t + h] by Simpson's rule (its value at t for h = 0) and -friction sign(dq). */
static void set_data(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                     double h) {
    const RobotDisturbance *d = &plant->disturbance;
    MujocoEngine *engine = plant->engine;
    mjData *data = engine->data;
    double middle = t + 0.5 * h, end = t + h;
    int i;
    carry(plant, t);
    data->time = t;
    for (i = 0; i < N; i++) {
        double omega = held->omega[i];
        double mean_sine = ((sin(omega * t) + 4.0 * sin(omega * middle)) + sin(omega * end)) / 6.0;
        data->qpos[engine->qpos[i]] = q[i];
        data->qvel[engine->dof[i]] = dq[i];
        data->ctrl[engine->motor[i]] = held->torque[i];
        data->qfrc_applied[engine->dof[i]] = (d->offset[i] + d->amplitude[i] * mean_sine)
                                             - plant->friction[i] * sign(dq[i]);
    }
    memset(data->qacc_warmstart, 0, (size_t)engine->model->nv * sizeof(mjtNum));   /* the state is (q, dq, t) */
}

/* MuJoCo's warnings counted so far (a warning means a state or torque MuJoCo refused: no number is true). */
static int warnings(const mjData *data) {
    int i, total = 0;
    for (i = 0; i < mjNWARNING; i++) total += data->warning[i].number;
    return total;
}

int plant_feedthrough(const PlantModel *plant, const PlantHeld *held, double t, const double *q, const double *dq,
                      const double *tau, double *ddq, double *d) {
    double inertia[N * N], bias[N], rhs[N], nominal[N];
    MujocoEngine *engine = plant->engine;
    int i, before;
    if (!engine) return -1;
    set_data(plant, held, t, q, dq, 0.0);
    before = warnings(engine->data);
    mj_forward(engine->model, engine->data);
    if (warnings(engine->data) != before) {
        for (i = 0; i < N; i++) ddq[i] = d[i] = NAN;
        return 0;
    }
    for (i = 0; i < N; i++) ddq[i] = engine->data->qacc[engine->dof[i]];
    robot_inertia_and_bias(&plant->nominal, q, dq, inertia, bias);      /* the controller's M0, C0 dq + G0 */
    for (i = 0; i < N; i++) rhs[i] = tau[i] - bias[i];
    if (robot_cholesky_solve(N, inertia, rhs, nominal) != 0) return -1;
    for (i = 0; i < N; i++) d[i] = ddq[i] - nominal[i];
    return 0;
}

/* mujoco_plant.py MujocoPlant.steps: the MuJoCo steps of a communication step, as many as the
 * Newton-Euler plant's RK4 sub-steps for the same damping and friction (RobotPlant.stiffness on the
 * description's M0 over 1 - model_error). */
static int mujoco_steps(const PlantModel *plant, const double *q, double duration, int substeps) {
    double stiffness = robot_damping_stiffness(&plant->nominal, q, 1.0 - plant->model_error, plant->damping);
    int i;
    if (stiffness < 0.0) return substeps;
    for (i = 0; i < N; i++) {
        if (plant->friction[i] != 0.0) {
            stiffness += 1.0 / ROBOT_STICKING_TIME;
            break;
        }
    }
    return robot_stiff_substeps(stiffness, duration, substeps);
}

void plant_divergence_cause(const PlantModel *plant, const PlantHeld *held, const double *x, double duration,
                            int substeps, char *problem, size_t size) {
    int steps = mujoco_steps(plant, x, duration, substeps);
    (void)held;
    text_append(problem, size, " after %d MuJoCo step(s) of %.3g s; stiff joint damping needs integrator = 2 "
                "(implicitfast, damping implicit) or more substeps, a torque that grows without bound a look at "
                "the controller's gains and tau", steps, duration / steps);
}

int plant_integrate(const PlantModel *plant, const PlantHeld *held, double t, double *x, double duration, int substeps,
                    const double *first) {
    MujocoEngine *engine = plant->engine;
    mjModel *model;
    mjData *data;
    double h, q[N], dq[N];
    int step, i;
    if (!engine) return -1;
    substeps = mujoco_steps(plant, x, duration, substeps);
    h = duration / substeps;
    model = engine->model;
    data = engine->data;
    (void)first;                              /* MuJoCo forms its own first stage */
    model->opt.timestep = h;
    memcpy(q, x, sizeof q);
    memcpy(dq, x + N, sizeof dq);
    for (i = 0; i < mjNWARNING; i++) data->warning[i].number = 0;
    for (step = 0; step < substeps; step++) {
        set_data(plant, held, t + (double)step * h, q, dq, h);
        mj_step(model, data);
        if (warnings(data)) {
            for (i = 0; i < 2 * N; i++) x[i] = NAN;
            return -1;
        }
        for (i = 0; i < N; i++) {
            q[i] = data->qpos[engine->qpos[i]];
            dq[i] = data->qvel[engine->dof[i]];
        }
    }
    memcpy(x, q, sizeof q);
    memcpy(x + N, dq, sizeof dq);
    return 0;
}
