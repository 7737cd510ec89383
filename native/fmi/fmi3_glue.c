/* Generic FMI 3.0 co-simulation glue for one armcosim model, beside the FMI 2.0 one (fmi2_glue.c).
 *
 * The same model interface (armcosim_model.h) and the same generated tables of scalar variables
 * (fmu_variables.h, value references of the FMI 2.0 description) as the FMI 2.0 glue; fmu_arrays.h,
 * generated with it, says which scalars make up each FMI 3.0 variable: the joint signals q[1], q[2]
 * become the Float64 array q, sized by the structural parameter n_joints. Implements the FMI 3.0
 * co-simulation functions without event mode (hasEventMode is false), with the same parameter
 * checks and messages as the FMI 2.0 FMUs, and get/set/serialize of the whole FMU state; the rest
 * refuses (fmi3_unsupported.c). No global state: everything is in the instance.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "armcosim_model.h"
#include "glue_common.h"
#include "fmu_variables.h"
#include "fmu_arrays.h"
#include "model.h"
#include "pyformat.h"

/* States of the FMI 3.0 co-simulation state machine without event mode (a bit each). */
enum { PHASE_INSTANTIATED = 1, PHASE_INITIALIZATION = 2, PHASE_STEP = 4, PHASE_TERMINATED = 8, PHASE_ERROR = 16 };
#define PHASE_ANY (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP | PHASE_TERMINATED | PHASE_ERROR)
#define GETTABLE (PHASE_INITIALIZATION | PHASE_STEP | PHASE_TERMINATED | PHASE_ERROR)
#define SETTABLE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP)

/* The magic number of a serialized FMU state (its header: glue_common.h); "AR3C": not an FMI 2.0
 * state of the same model. */
#define STATE_MAGIC 0x41523343u

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    char *name;
    fmi3Boolean logging_on;
    GlueRun run;
    ModelHost host;
    struct ModelData model;
} Instance;

/* One FMI 3.0 variable: its value reference and the FMI 2.0 scalars ELEMENTS[first .. first + count - 1]. */
typedef struct { fmi3ValueReference vr; unsigned first, count; } Variable3;
static const unsigned ELEMENTS[] = ARMCOSIM_ELEMENTS;
#define ROW(vr, first, count) {vr, first, count},
static const Variable3 FLOAT64[] = {ARMCOSIM_FLOAT64(ROW) {0, 0, 0}};
static const Variable3 INT32[] = {ARMCOSIM_INT32(ROW) {0, 0, 0}};
#undef ROW
/* value reference -> its row in FLOAT64 / INT32 plus one, 0 for none (generated with the tables) */
static const unsigned FLOAT64_INDEX[] = ARMCOSIM_FLOAT64_INDEX;
static const unsigned INT32_INDEX[] = ARMCOSIM_INT32_INDEX;

/* ----- messages --------------------------------------------------------------------------------- */
static const char *category_for(fmi3Status status) {
    switch (status) {
    case fmi3OK: return ARMCOSIM_CATEGORY_OK;
    case fmi3Warning: return ARMCOSIM_CATEGORY_WARNING;
    case fmi3Discard: return ARMCOSIM_CATEGORY_DISCARD;
    case fmi3Error: return ARMCOSIM_CATEGORY_ERROR;
    default: return ARMCOSIM_CATEGORY_FATAL;
    }
}

/* Every error reported stops the instance: later steps are refused (the FMI standard lets an
 * instance that returned fmi3Error go no further; the Python FMUs, whose wrapper returns fmi3OK
 * from a failed get or set, stop the same way). */
static void log_text(Instance *inst, fmi3Status status, const char *text) {
    if (inst && status >= fmi3Error) inst->run.failed = 1;
    if (!inst || !inst->logger) return;
    if (status == fmi3OK && !inst->logging_on) return;
    inst->logger(inst->environment, status, category_for(status), text);       /* no printf format in FMI 3.0 */
}

static void log_format(Instance *inst, fmi3Status status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void log_format(Instance *inst, fmi3Status status, const char *format, ...) {
    char text[ARMCOSIM_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    log_text(inst, status, text);
}

/* The Python FMUs' fail(): log with status error; every later step is refused. */
static void fail(Instance *inst, const char *message) {
    inst->run.failed = 1;
    log_text(inst, fmi3Error, message);
}

/* ----- the model's host: FMI 3.0 has no memory callbacks, so the C library's ---------------------- */
static void *host_allocate(void *instance, size_t count, size_t size) {
    (void)instance;
    return calloc(count, size);
}

static void host_release(void *instance, void *memory) {
    (void)instance;
    free(memory);
}

static void host_warn(void *instance, const char *message) {
    log_text((Instance *)instance, fmi3Warning, message);
}

/* ----- call checks --------------------------------------------------------------------------------- */
static const char *phase_name(int phase) {
    switch (phase) {
    case PHASE_INSTANTIATED: return "Instantiated";
    case PHASE_INITIALIZATION: return "Initialization Mode";
    case PHASE_STEP: return "Step Mode";
    case PHASE_TERMINATED: return "Terminated";
    default: return "an error";
    }
}

static fmi3Status check_call(Instance *inst, const char *function, int allowed) {
    if (!inst) return fmi3Error;
    if (!(inst->run.phase & allowed)) {
        log_format(inst, fmi3Error, "%s must not be called in state %s", function, phase_name(inst->run.phase));
        return fmi3Error;
    }
    return fmi3OK;
}

static fmi3Status check_arrays(Instance *inst, const char *function, size_t nvr, const void *vr, size_t n,
                               const void *values) {
    if ((nvr > 0 && !vr) || (n > 0 && !values)) {
        log_format(inst, fmi3Error, "%s: valueReferences or values is NULL", function);
        return fmi3Error;
    }
    return fmi3OK;
}

/* The row of vr in `table` through its index (a scan of the table from its start cost more than
 * the values' copies: paper-fmi3-native stepped 1.3 times slower than paper-native). */
static const Variable3 *find(const Variable3 *table, const unsigned *index, size_t index_count,
                             fmi3ValueReference vr) {
    return vr < index_count && index[vr] ? &table[index[vr] - 1] : NULL;
}
#define FIND(TABLE, vr) find(TABLE, TABLE##_INDEX, sizeof TABLE##_INDEX / sizeof TABLE##_INDEX[0], vr)

/* ----- the standard's inquiry functions --------------------------------------------------------------- */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3SetDebugLogging", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (nCategories > 0 && !categories) {
        log_text(inst, fmi3Error, "fmi3SetDebugLogging: categories is NULL");
        return fmi3Error;
    }
    inst->logging_on = loggingOn;
    return fmi3OK;
}

/* ----- creation and destruction ------------------------------------------------------------------------ */
fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    size_t length;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instanceName || !instanceName[0]) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "fmi3InstantiateCoSimulation: instanceName is NULL or empty");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, ARMCOSIM_GUID) != 0) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "fmi3InstantiateCoSimulation: the instantiationToken does not match "
                                   ARMCOSIM_MODEL_IDENTIFIER "'s modelDescription.xml (" ARMCOSIM_GUID ")");
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   ARMCOSIM_MODEL_IDENTIFIER " has no event mode (hasEventMode is false)");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    length = strlen(instanceName);
    inst->name = (char *)malloc(length + 1);
    if (!inst->name) {
        free(inst);
        return NULL;
    }
    memcpy(inst->name, instanceName, length + 1);
    inst->environment = instanceEnvironment;
    inst->logger = logMessage;
    inst->logging_on = loggingOn;
    inst->run.phase = PHASE_INSTANTIATED;
    inst->host.instance = inst;
    inst->host.allocate = host_allocate;
    inst->host.release = host_release;
    inst->host.warn = host_warn;
    if (model_reset(&inst->model, &inst->host) != 0) {
        log_text(inst, fmi3Error, "fmi3InstantiateCoSimulation: out of memory");
        model_release(&inst->model, &inst->host);
        free(inst->name);
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return;
    model_release(&inst->model, &inst->host);
    free(inst->name);
    free(inst);
}

/* ----- initialisation, termination, reset ---------------------------------------------------------------- */
fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *inst = (Instance *)instance;
    char problem[ARMCOSIM_MESSAGE_SIZE];
    (void)toleranceDefined;
    (void)tolerance;
    if (check_call(inst, "fmi3EnterInitializationMode", PHASE_INSTANTIATED) != fmi3OK) return fmi3Error;
    if (glue_experiment_problem(startTime, stopTimeDefined, stopTime, problem, sizeof problem) != 0) {
        log_format(inst, fmi3Error, "fmi3EnterInitializationMode: %s", problem);
        return fmi3Error;
    }
    inst->run.start_time = inst->run.last_successful_time = startTime;
    model_setup(&inst->model, startTime);
    inst->run.phase = PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    char message[ARMCOSIM_MESSAGE_SIZE];
    int refused;
    if (check_call(inst, "fmi3ExitInitializationMode", PHASE_INITIALIZATION) != fmi3OK) return fmi3Error;
    refused = glue_initialize(&inst->model, &inst->host, message, sizeof message) != 0;
    inst->run.initialized = 1;
    inst->run.phase = PHASE_STEP;
    if (refused) {
        fail(inst, message);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3EnterEventMode", PHASE_ANY) != fmi3OK) return fmi3Error;
    log_text(inst, fmi3Error, "fmi3EnterEventMode: " ARMCOSIM_MODEL_IDENTIFIER " has no event mode");
    return fmi3Error;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3EnterStepMode", PHASE_ANY) != fmi3OK) return fmi3Error;
    log_text(inst, fmi3Error, "fmi3EnterStepMode: " ARMCOSIM_MODEL_IDENTIFIER " has no event mode "
             "(it is in Step Mode after fmi3ExitInitializationMode)");
    return fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Instance *inst = (Instance *)instance;
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    if (check_call(inst, "fmi3UpdateDiscreteStates", PHASE_ANY) != fmi3OK) return fmi3Error;
    log_text(inst, fmi3Error, "fmi3UpdateDiscreteStates: " ARMCOSIM_MODEL_IDENTIFIER " has no event mode");
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3Terminate", PHASE_STEP) != fmi3OK) return fmi3Error;
    inst->run.phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3Reset", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (glue_reset(&inst->model, &inst->host, &inst->run, PHASE_INSTANTIATED) != 0) {
        log_text(inst, fmi3Error, "fmi3Reset: out of memory");
        inst->run.phase = PHASE_ERROR;
        return fmi3Error;
    }
    return fmi3OK;
}

/* ----- values -------------------------------------------------------------------------------------------- */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i, k = 0, total = 0;
    unsigned j;
    if (check_call(inst, "fmi3GetFloat64", GETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3GetFloat64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    for (i = 0; i < nvr; i++) {           /* every reference and the count checked before anything is written */
        const Variable3 *v = FIND(FLOAT64, vr[i]);
        if (!v) {
            log_format(inst, fmi3Error, "fmi3GetFloat64: %u is not the value reference of a Float64 variable",
                       (unsigned)vr[i]);
            return fmi3Error;
        }
        total += v->count;
    }
    if (total != nValues) {
        log_format(inst, fmi3Error, "fmi3GetFloat64: nValues = %lu does not match the variables' sizes (%lu values)",
                   (unsigned long)nValues, (unsigned long)total);
        return fmi3Error;
    }
    if (nvr) model_prepare_outputs(&inst->model, inst->run.initialized, inst->run.failed);
    for (i = 0; i < nvr; i++) {
        const Variable3 *v = FIND(FLOAT64, vr[i]);
        for (j = 0; j < v->count; j++) glue_real_value(&inst->model, ELEMENTS[v->first + j], &values[k++]);
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    Instance *inst = (Instance *)instance;
    fmi3Status status = fmi3OK;
    size_t i, k = 0, total = 0;
    unsigned j;
    int inputs = 0;
    if (check_call(inst, "fmi3SetFloat64", SETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3SetFloat64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    for (i = 0; i < nvr; i++) {           /* every reference and the count checked before anything is set */
        const Variable3 *v = FIND(FLOAT64, vr[i]);
        double probe;
        if (!v || glue_real_value(&inst->model, ELEMENTS[v->first], &probe) != 0) {
            log_format(inst, fmi3Error, "fmi3SetFloat64: %u is not the value reference of a Float64 parameter or "
                       "input", (unsigned)vr[i]);
            return fmi3Error;
        }
        total += v->count;
    }
    if (total != nValues) {
        log_format(inst, fmi3Error, "fmi3SetFloat64: nValues = %lu does not match the variables' sizes (%lu values)",
                   (unsigned long)nValues, (unsigned long)total);
        return fmi3Error;
    }
    for (i = 0; i < nvr; i++) {
        const Variable3 *v = FIND(FLOAT64, vr[i]);
        for (j = 0; j < v->count; j++) {
            int done = glue_set_real(&inst->model, &inst->host, inst->run.initialized, ELEMENTS[v->first + j],
                                     values[k++]);
            if (done < 0) {
                if (inputs) model_inputs_changed(&inst->model);
                log_format(inst, fmi3Error, "fmi3SetFloat64: %u is an output, which cannot be set", (unsigned)vr[i]);
                return fmi3Error;
            }
            inputs |= done == 1;
            if (done == 2) status = fmi3Warning;
        }
    }
    if (inputs) model_inputs_changed(&inst->model);
    return status;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    int value;
    if (check_call(inst, "fmi3GetInt32", GETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3GetInt32", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (nvr != nValues) {
        log_text(inst, fmi3Error, "fmi3GetInt32: nValues must equal nValueReferences (the Int32 variables are scalars)");
        return fmi3Error;
    }
    for (i = 0; i < nvr; i++) {
        const Variable3 *v = FIND(INT32, vr[i]);
        if (!v || glue_integer_value(&inst->model, ELEMENTS[v->first], &value) != 0) {
            log_format(inst, fmi3Error, "fmi3GetInt32: %u is not the value reference of an Int32 variable",
                       (unsigned)vr[i]);
            return fmi3Error;
        }
        values[i] = value;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    Instance *inst = (Instance *)instance;
    fmi3Status status = fmi3OK;
    size_t i;
    if (check_call(inst, "fmi3SetInt32", SETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3SetInt32", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (nvr != nValues) {
        log_text(inst, fmi3Error, "fmi3SetInt32: nValues must equal nValueReferences (the Int32 variables are scalars)");
        return fmi3Error;
    }
    for (i = 0; i < nvr; i++) {
        const Variable3 *v = FIND(INT32, vr[i]);
        int done = v ? glue_set_integer(&inst->model, &inst->host, inst->run.initialized, ELEMENTS[v->first], values[i])
                     : -1;
        if (done < 0) {
            log_format(inst, fmi3Error, "fmi3SetInt32: %u is not the value reference of an Int32 parameter",
                       (unsigned)vr[i]);
            return fmi3Error;
        }
        if (done == 2) status = fmi3Warning;
    }
    return status;
}

/* The structural parameter n_joints: the joint count, fixed (no configuration mode). */
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 values[],
                         size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    if (check_call(inst, "fmi3GetUInt64", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3GetUInt64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != ARMCOSIM_JOINTS_VR || nvr != nValues) {
            log_format(inst, fmi3Error, "fmi3GetUInt64: %u is not the value reference of a UInt64 variable",
                       (unsigned)vr[i]);
            return fmi3Error;
        }
        values[i] = ARMCOSIM_JOINTS;
    }
    return fmi3OK;
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 values[],
                         size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    if (check_call(inst, "fmi3SetUInt64", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3SetUInt64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    for (i = 0; i < nvr && i < nValues; i++) {
        if (vr[i] == ARMCOSIM_JOINTS_VR && values[i] == ARMCOSIM_JOINTS) continue;
        log_format(inst, fmi3Error, "fmi3SetUInt64: n_joints is %u in this build and cannot be changed",
                   (unsigned)ARMCOSIM_JOINTS);
        return fmi3Error;
    }
    return fmi3OK;
}

/* Every other type: this FMU has no such variable. */
#define NONE_OF(Type, CType, Const)                                                                             \
fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CType values[],    \
                         size_t nValues) {                                                                   \
    Instance *inst = (Instance *)instance;                                                                   \
    (void)values; (void)nValues;                                                                             \
    if (check_call(inst, "fmi3Get" #Type, GETTABLE) != fmi3OK) return fmi3Error;                              \
    if (!nvr) return fmi3OK;                                                                                 \
    log_format(inst, fmi3Error, "fmi3Get" #Type ": %u is not the value reference of a " #Type " variable "    \
               "(this FMU has none)", vr ? (unsigned)vr[0] : 0u);                                            \
    return fmi3Error;                                                                                        \
}                                                                                                            \
fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,                   \
                         Const CType values[], size_t nValues) {                                             \
    Instance *inst = (Instance *)instance;                                                                   \
    (void)values; (void)nValues;                                                                             \
    if (check_call(inst, "fmi3Set" #Type, SETTABLE) != fmi3OK) return fmi3Error;                              \
    if (!nvr) return fmi3OK;                                                                                 \
    log_format(inst, fmi3Error, "fmi3Set" #Type ": %u is not the value reference of a " #Type " variable "    \
               "(this FMU has none)", vr ? (unsigned)vr[0] : 0u);                                            \
    return fmi3Error;                                                                                        \
}
NONE_OF(Float32, fmi3Float32, const)
NONE_OF(Int8, fmi3Int8, const)
NONE_OF(UInt8, fmi3UInt8, const)
NONE_OF(Int16, fmi3Int16, const)
NONE_OF(UInt16, fmi3UInt16, const)
NONE_OF(UInt32, fmi3UInt32, const)
NONE_OF(Int64, fmi3Int64, const)
NONE_OF(Boolean, fmi3Boolean, const)
NONE_OF(String, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    Instance *inst = (Instance *)instance;
    (void)valueSizes; (void)values; (void)nValues;
    if (check_call(inst, "fmi3GetBinary", GETTABLE) != fmi3OK) return fmi3Error;
    if (!nvr) return fmi3OK;
    log_format(inst, fmi3Error, "fmi3GetBinary: %u is not the value reference of a Binary variable (this FMU has "
               "none)", vr ? (unsigned)vr[0] : 0u);
    return fmi3Error;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    Instance *inst = (Instance *)instance;
    (void)valueSizes; (void)values; (void)nValues;
    if (check_call(inst, "fmi3SetBinary", SETTABLE) != fmi3OK) return fmi3Error;
    if (!nvr) return fmi3OK;
    log_format(inst, fmi3Error, "fmi3SetBinary: %u is not the value reference of a Binary variable (this FMU has "
               "none)", vr ? (unsigned)vr[0] : 0u);
    return fmi3Error;
}

/* ----- FMU state: the header and the model's bytes in one allocation ---------------------------------------- */
/* Check a state's bytes before anything is changed; 0 or -1 with the reason logged. */
static int check_state_bytes(Instance *inst, const char *function, const unsigned char *bytes, size_t size) {
    char problem[ARMCOSIM_MESSAGE_SIZE];
    if (glue_state_problem(bytes, size, STATE_MAGIC, PHASE_ANY & ~PHASE_ERROR, "armcosim FMI 3.0 FMU state",
                           problem, sizeof problem) != 0) {
        log_format(inst, fmi3Error, "%s: %s", function, problem);
        return -1;
    }
    return 0;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    StateHeader *saved;
    if (check_call(inst, "fmi3GetFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!FMUState) {
        log_text(inst, fmi3Error, "fmi3GetFMUState: FMUState is NULL");
        return fmi3Error;
    }
    saved = glue_save_state(&inst->model, &inst->host, STATE_MAGIC, &inst->run);
    if (!saved) {
        log_text(inst, fmi3Error, "fmi3GetFMUState: out of memory");
        return fmi3Error;
    }
    free(*FMUState);                   /* a state of ours being overwritten, or NULL */
    *FMUState = saved;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    Instance *inst = (Instance *)instance;
    const StateHeader *saved = (const StateHeader *)FMUState;
    char problem[ARMCOSIM_MESSAGE_SIZE] = "";
    if (check_call(inst, "fmi3SetFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!saved || saved->magic != STATE_MAGIC) {
        log_text(inst, fmi3Error, "fmi3SetFMUState: not an FMU state of " ARMCOSIM_MODEL_IDENTIFIER);
        return fmi3Error;
    }
    if (check_state_bytes(inst, "fmi3SetFMUState", (const unsigned char *)saved, (size_t)saved->size) != 0)
        return fmi3Error;
    if (glue_restore_state(&inst->model, &inst->host, &inst->run, (const unsigned char *)saved, (size_t)saved->size,
                           problem, sizeof problem) != 0) {
        log_format(inst, fmi3Error, "fmi3SetFMUState: %s", problem);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3FreeFMUState", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!FMUState) {
        log_text(inst, fmi3Error, "fmi3FreeFMUState: FMUState is NULL");
        return fmi3Error;
    }
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    Instance *inst = (Instance *)instance;
    const StateHeader *saved = (const StateHeader *)FMUState;
    if (check_call(inst, "fmi3SerializedFMUStateSize", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!saved || !size) {
        log_text(inst, fmi3Error, "fmi3SerializedFMUStateSize: FMUState or size is NULL");
        return fmi3Error;
    }
    *size = (size_t)saved->size;
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    Instance *inst = (Instance *)instance;
    const StateHeader *saved = (const StateHeader *)FMUState;
    if (check_call(inst, "fmi3SerializeFMUState", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!saved || !serializedState) {
        log_text(inst, fmi3Error, "fmi3SerializeFMUState: FMUState or serializedState is NULL");
        return fmi3Error;
    }
    if (size < saved->size) {
        log_format(inst, fmi3Error, "fmi3SerializeFMUState: the buffer has %lu bytes, the state needs %lu",
                   (unsigned long)size, (unsigned long)saved->size);
        return fmi3Error;
    }
    memcpy(serializedState, saved, (size_t)saved->size);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    void *saved;
    if (check_call(inst, "fmi3DeserializeFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!serializedState || !FMUState) {
        log_text(inst, fmi3Error, "fmi3DeserializeFMUState: serializedState or FMUState is NULL");
        return fmi3Error;
    }
    if (check_state_bytes(inst, "fmi3DeserializeFMUState", serializedState, size) != 0) return fmi3Error;
    saved = malloc(size);
    if (!saved) {
        log_text(inst, fmi3Error, "fmi3DeserializeFMUState: out of memory");
        return fmi3Error;
    }
    memcpy(saved, serializedState, size);
    free(*FMUState);
    *FMUState = saved;
    return fmi3OK;
}

/* ----- co-simulation ------------------------------------------------------------------------------------------ */
static fmi3Status refuse_step(Instance *inst, const char *message, fmi3Boolean *terminateSimulation,
                              fmi3Float64 *lastSuccessfulTime) {
    inst->run.failed = 1;
    if (inst->logger) inst->logger(inst->environment, fmi3Discard, ARMCOSIM_CATEGORY_STEP_REFUSED, message);
    *terminateSimulation = fmi3True;
    *lastSuccessfulTime = inst->run.last_successful_time;
    return fmi3Discard;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    char problem[ARMCOSIM_MESSAGE_SIZE];
    char message[ARMCOSIM_MESSAGE_SIZE];
    char t_text[40], h_text[40];
    (void)noSetFMUStatePriorToCurrentPoint;
    problem[0] = '\0';
    if (check_call(inst, "fmi3DoStep", PHASE_STEP) != fmi3OK) return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime) {
        log_text(inst, fmi3Error, "fmi3DoStep: an output argument is NULL");
        return fmi3Error;
    }
    *eventHandlingNeeded = *earlyReturn = *terminateSimulation = fmi3False;
    *lastSuccessfulTime = inst->run.last_successful_time;
#define FORMAT_TIMES() (py_repr(currentCommunicationPoint, t_text, sizeof t_text), \
                        py_repr(communicationStepSize, h_text, sizeof h_text))
    if (glue_step_problem(currentCommunicationPoint, communicationStepSize, problem, sizeof problem) != 0) {
        log_format(inst, fmi3Error, "fmi3DoStep: %s", problem);
        return fmi3Error;
    }
    /* A refused step (an earlier error, a time jump, the model's refusal): logged with status
     * discard in the category logStepRefused, as the FMI 2.0 glue and the Python FMUs log it, and the
     * FMU asks to end the simulation (it cannot go on). lastSuccessfulTime stays where the last
     * step ended. */
    if (inst->run.failed) {
        FORMAT_TIMES();
        snprintf(message, sizeof message, "step at t = %s refused: an earlier error stopped this instance", t_text);
        return refuse_step(inst, message, terminateSimulation, lastSuccessfulTime);
    }
    if (glue_time_jump(currentCommunicationPoint, communicationStepSize, inst->run.last_successful_time, message,
                       sizeof message) != 0)
        return refuse_step(inst, message, terminateSimulation, lastSuccessfulTime);
    if (model_step(&inst->model, &inst->host, currentCommunicationPoint, communicationStepSize, problem,
                   sizeof problem) != 0) {
        FORMAT_TIMES();
        snprintf(message, sizeof message, "step at t = %s, h = %s refused: %s", t_text, h_text, problem);
        return refuse_step(inst, message, terminateSimulation, lastSuccessfulTime);
    }
    inst->run.last_successful_time = *lastSuccessfulTime = currentCommunicationPoint + communicationStepSize;
    return fmi3OK;
#undef FORMAT_TIMES
}
