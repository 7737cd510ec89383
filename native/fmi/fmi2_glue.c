/* Generic FMI 2.0 co-simulation glue for one armcosim model.
 *
 * Implements every fmi2 function: the call sequence of the FMI 2.0 state machine, null-pointer
 * checks, messages through the importer's logger, value references from the generated tables,
 * parameter range checks with the same messages as the Python FMUs, and get/set/serialize of the
 * whole FMU state.  No global state: everything is in the instance; several instances may live in
 * one process.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "fmi2Functions.h"
#include "armcosim_model.h"
#include "glue_common.h"
#include "fmu_variables.h"
#include "model.h"
#include "pyformat.h"

/* States of the FMI 2.0 co-simulation state machine (a bit each, so calls list where they are allowed). */
enum {
    PHASE_INSTANTIATED = 1, PHASE_INITIALIZATION = 2, PHASE_STEP_COMPLETE = 4,
    PHASE_STEP_FAILED = 8, PHASE_TERMINATED = 16, PHASE_ERROR = 32
};
#define PHASE_ANY (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED \
                   | PHASE_TERMINATED | PHASE_ERROR)

/* The magic number of a serialized FMU state (its header: glue_common.h). */
#define STATE_MAGIC 0x41524D43u                 /* "ARMC" */

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    fmi2Boolean logging_on;
    GlueRun run;                      /* run.last_successful_time: fmi2LastSuccessfulTime */
    ModelHost host;
    struct ModelData model;
} Instance;

/* A saved FMU state: the header and the bytes after it in one allocation. */
typedef struct {
    StateHeader header;
} SavedState;

/* ----- messages --------------------------------------------------------------------------------- */
static const char *category_for(fmi2Status status) {
    switch (status) {
    case fmi2OK: return ARMCOSIM_CATEGORY_OK;
    case fmi2Warning: return ARMCOSIM_CATEGORY_WARNING;
    case fmi2Discard: return ARMCOSIM_CATEGORY_DISCARD;
    case fmi2Error: return ARMCOSIM_CATEGORY_ERROR;
    case fmi2Fatal: return ARMCOSIM_CATEGORY_FATAL;
    default: return "logAll";
    }
}

/* The logger takes the message as a printf format: a '%' in it is doubled, as the Python FMUs do. */
static void log_in(const Instance *inst, fmi2Status status, const char *category, const char *text) {
    char escaped[2 * ARMCOSIM_MESSAGE_SIZE];
    size_t i, j = 0;
    if (!inst || !inst->callbacks.logger) return;
    if (status == fmi2OK && !inst->logging_on) return;
    for (i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status, category, escaped);
}

/* Every error reported stops the instance: later steps are refused (the FMI standard lets an
 * instance that returned fmi2Error go no further; the Python FMUs, whose wrapper returns fmi2OK
 * from a failed get or set, stop the same way). */
static void log_text(Instance *inst, fmi2Status status, const char *text) {
    if (inst && status >= fmi2Error) inst->run.failed = 1;
    log_in(inst, status, category_for(status), text);
}

static void log_format(Instance *inst, fmi2Status status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void log_format(Instance *inst, fmi2Status status, const char *format, ...) {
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
    log_text(inst, fmi2Error, message);
}

/* ----- the model's host: memory through the importer's callbacks ---------------------------------- */
static void *host_allocate(void *instance, size_t count, size_t size) {
    Instance *inst = (Instance *)instance;
    return inst->callbacks.allocateMemory(count, size);
}

static void host_release(void *instance, void *memory) {
    Instance *inst = (Instance *)instance;
    if (memory) inst->callbacks.freeMemory(memory);
}

static void host_warn(void *instance, const char *message) {
    log_text((Instance *)instance, fmi2Warning, message);
}

/* ----- call checks --------------------------------------------------------------------------------- */
static const char *phase_name(int phase) {
    switch (phase) {
    case PHASE_INSTANTIATED: return "instantiated";
    case PHASE_INITIALIZATION: return "initialization mode";
    case PHASE_STEP_COMPLETE: return "step complete";
    case PHASE_STEP_FAILED: return "step failed";
    case PHASE_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* fmi2OK when `c` is an instance in one of `allowed`; else logs why and returns fmi2Error. */
static fmi2Status check_call(Instance *inst, const char *function, int allowed) {
    if (!inst) return fmi2Error;
    if (!(inst->run.phase & allowed)) {
        log_format(inst, fmi2Error, "%s must not be called in state %s", function, phase_name(inst->run.phase));
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status check_arrays(Instance *inst, const char *function, size_t nvr, const void *vr,
                               const void *values) {
    if (nvr > 0 && (!vr || !values)) {
        log_format(inst, fmi2Error, "%s: vr or value is NULL for nvr = %lu", function, (unsigned long)nvr);
        return fmi2Error;
    }
    return fmi2OK;
}

/* ----- the standard's inquiry functions --------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2SetDebugLogging", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (nCategories > 0 && !categories) {
        log_text(inst, fmi2Error, "fmi2SetDebugLogging: categories is NULL");
        return fmi2Error;
    }
    inst->logging_on = loggingOn;
    return fmi2OK;
}

/* ----- creation and destruction ------------------------------------------------------------------------ */
fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    size_t length;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    if (!instanceName || !instanceName[0]) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, "?", fmi2Error, "logStatusError",
                              "fmi2Instantiate: instanceName is NULL or empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              ARMCOSIM_MODEL_IDENTIFIER " is a co-simulation FMU only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, ARMCOSIM_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the GUID does not match " ARMCOSIM_MODEL_IDENTIFIER
                              "'s modelDescription.xml (" ARMCOSIM_GUID ")");
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) return NULL;
    memset(inst, 0, sizeof *inst);
    inst->callbacks = *functions;
    length = strlen(instanceName);
    inst->name = (char *)functions->allocateMemory(length + 1, 1);
    if (!inst->name) {
        functions->freeMemory(inst);
        return NULL;
    }
    memcpy(inst->name, instanceName, length + 1);
    inst->logging_on = loggingOn;
    inst->run.phase = PHASE_INSTANTIATED;
    inst->host.instance = inst;
    inst->host.allocate = host_allocate;
    inst->host.release = host_release;
    inst->host.warn = host_warn;
    if (model_reset(&inst->model, &inst->host) != 0) {
        log_text(inst, fmi2Error, "fmi2Instantiate: out of memory");
        model_release(&inst->model, &inst->host);
        functions->freeMemory(inst->name);
        functions->freeMemory(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    fmi2CallbackFreeMemory release;
    if (!inst) return;
    release = inst->callbacks.freeMemory;
    model_release(&inst->model, &inst->host);
    release(inst->name);
    release(inst);
}

/* ----- initialisation, termination, reset ---------------------------------------------------------------- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    char problem[ARMCOSIM_MESSAGE_SIZE];
    (void)toleranceDefined;
    (void)tolerance;
    if (check_call(inst, "fmi2SetupExperiment", PHASE_INSTANTIATED) != fmi2OK) return fmi2Error;
    if (glue_experiment_problem(startTime, stopTimeDefined, stopTime, problem, sizeof problem) != 0) {
        log_format(inst, fmi2Error, "fmi2SetupExperiment: %s", problem);
        return fmi2Error;
    }
    inst->run.start_time = inst->run.last_successful_time = startTime;
    model_setup(&inst->model, startTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2EnterInitializationMode", PHASE_INSTANTIATED) != fmi2OK) return fmi2Error;
    inst->run.phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    char message[ARMCOSIM_MESSAGE_SIZE];
    int refused;
    if (check_call(inst, "fmi2ExitInitializationMode", PHASE_INITIALIZATION) != fmi2OK) return fmi2Error;
    refused = glue_initialize(&inst->model, &inst->host, message, sizeof message) != 0;
    inst->run.initialized = 1;
    inst->run.phase = PHASE_STEP_COMPLETE;
    if (refused) {
        fail(inst, message);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2Terminate", PHASE_STEP_COMPLETE | PHASE_STEP_FAILED) != fmi2OK) return fmi2Error;
    inst->run.phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2Reset", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (glue_reset(&inst->model, &inst->host, &inst->run, PHASE_INSTANTIATED) != 0) {
        log_text(inst, fmi2Error, "fmi2Reset: out of memory");
        inst->run.phase = PHASE_ERROR;
        return fmi2Error;
    }
    return fmi2OK;
}

/* ----- values -------------------------------------------------------------------------------------------- */
#define GETTABLE (PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | PHASE_TERMINATED | PHASE_ERROR)
#define SETTABLE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    struct ModelData *m;
    size_t i;
    if (check_call(inst, "fmi2GetReal", GETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2GetReal", nvr, vr, value) != fmi2OK) return fmi2Error;
    m = &inst->model;
    if (nvr) model_prepare_outputs(m, inst->run.initialized, inst->run.failed);
    for (i = 0; i < nvr; i++) {
        if (glue_real_value(m, vr[i], &value[i]) != 0) {
            log_format(inst, fmi2Error, "fmi2GetReal: %u is not the value reference of a Real variable",
                       (unsigned)vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    struct ModelData *m;
    size_t i;
    if (check_call(inst, "fmi2GetInteger", GETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2GetInteger", nvr, vr, value) != fmi2OK) return fmi2Error;
    m = &inst->model;
    for (i = 0; i < nvr; i++) {
        if (glue_integer_value(m, vr[i], &value[i]) != 0) {
            log_format(inst, fmi2Error, "fmi2GetInteger: %u is not the value reference of an Integer variable",
                       (unsigned)vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2GetBoolean", GETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2GetBoolean", nvr, vr, value) != fmi2OK) return fmi2Error;
    if (nvr) {
        log_format(inst, fmi2Error, "fmi2GetBoolean: %u is not the value reference of a Boolean variable "
                   "(this FMU has none)", (unsigned)vr[0]);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2GetString", GETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2GetString", nvr, vr, value) != fmi2OK) return fmi2Error;
    if (nvr) {
        log_format(inst, fmi2Error, "fmi2GetString: %u is not the value reference of a String variable "
                   "(this FMU has none)", (unsigned)vr[0]);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    struct ModelData *m;
    fmi2Status status = fmi2OK;
    size_t i;
    int inputs = 0;
    if (check_call(inst, "fmi2SetReal", SETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2SetReal", nvr, vr, value) != fmi2OK) return fmi2Error;
    m = &inst->model;
    for (i = 0; i < nvr; i++) {
        int done = glue_set_real(m, &inst->host, inst->run.initialized, vr[i], value[i]);
        if (done < 0) {
            if (inputs) model_inputs_changed(m);
            log_format(inst, fmi2Error, "fmi2SetReal: %u is not the value reference of a Real parameter or "
                       "input", (unsigned)vr[i]);
            return fmi2Error;
        }
        inputs |= done == 1;
        if (done == 2) status = fmi2Warning;
    }
    if (inputs) model_inputs_changed(m);
    return status;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    fmi2Status status = fmi2OK;
    size_t i;
    if (check_call(inst, "fmi2SetInteger", SETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2SetInteger", nvr, vr, value) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        int done = glue_set_integer(&inst->model, &inst->host, inst->run.initialized, vr[i], value[i]);
        if (done < 0) {
            log_format(inst, fmi2Error, "fmi2SetInteger: %u is not the value reference of an Integer parameter",
                       (unsigned)vr[i]);
            return fmi2Error;
        }
        if (done == 2) status = fmi2Warning;
    }
    return status;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2SetBoolean", SETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2SetBoolean", nvr, vr, value) != fmi2OK) return fmi2Error;
    if (nvr) {
        log_format(inst, fmi2Error, "fmi2SetBoolean: %u is not the value reference of a Boolean variable "
                   "(this FMU has none)", (unsigned)vr[0]);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2SetString", SETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, "fmi2SetString", nvr, vr, value) != fmi2OK) return fmi2Error;
    if (nvr) {
        log_format(inst, fmi2Error, "fmi2SetString: %u is not the value reference of a String variable "
                   "(this FMU has none)", (unsigned)vr[0]);
        return fmi2Error;
    }
    return fmi2OK;
}

/* ----- FMU state ------------------------------------------------------------------------------------------ */
/* Check a state's bytes before anything is changed; 0 or -1 with the reason logged. */
static int check_state_bytes(Instance *inst, const char *function, const unsigned char *bytes, size_t size) {
    char problem[ARMCOSIM_MESSAGE_SIZE];
    if (glue_state_problem(bytes, size, STATE_MAGIC, PHASE_ANY & ~PHASE_ERROR, "armcosim FMU state", problem,
                           sizeof problem) != 0) {
        log_format(inst, fmi2Error, "%s: %s", function, problem);
        return -1;
    }
    return 0;
}

static fmi2Status restore_state(Instance *inst, const char *function, const unsigned char *bytes, size_t size) {
    char problem[ARMCOSIM_MESSAGE_SIZE] = "";
    if (check_state_bytes(inst, function, bytes, size) != 0) return fmi2Error;
    if (glue_restore_state(&inst->model, &inst->host, &inst->run, bytes, size, problem, sizeof problem) != 0) {
        log_format(inst, fmi2Error, "%s: %s", function, problem);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    SavedState *saved;
    if (check_call(inst, "fmi2GetFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!FMUstate) {
        log_text(inst, fmi2Error, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    saved = (SavedState *)glue_save_state(&inst->model, &inst->host, STATE_MAGIC, &inst->run);
    if (!saved) {
        log_text(inst, fmi2Error, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    if (*FMUstate) inst->callbacks.freeMemory(*FMUstate);      /* a state of ours being overwritten */
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = (Instance *)c;
    const SavedState *saved = (const SavedState *)FMUstate;
    if (check_call(inst, "fmi2SetFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!saved) {
        log_text(inst, fmi2Error, "fmi2SetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (saved->header.magic != STATE_MAGIC) {
        log_text(inst, fmi2Error, "fmi2SetFMUstate: not an FMU state of " ARMCOSIM_MODEL_IDENTIFIER);
        return fmi2Error;
    }
    return restore_state(inst, "fmi2SetFMUstate", (const unsigned char *)saved, (size_t)saved->header.size);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2FreeFMUstate", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!FMUstate) {
        log_text(inst, fmi2Error, "fmi2FreeFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (*FMUstate) inst->callbacks.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *inst = (Instance *)c;
    const SavedState *saved = (const SavedState *)FMUstate;
    if (check_call(inst, "fmi2SerializedFMUstateSize", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!saved || !size) {
        log_text(inst, fmi2Error, "fmi2SerializedFMUstateSize: FMUstate or size is NULL");
        return fmi2Error;
    }
    *size = (size_t)saved->header.size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *inst = (Instance *)c;
    const SavedState *saved = (const SavedState *)FMUstate;
    if (check_call(inst, "fmi2SerializeFMUstate", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!saved || !serializedState) {
        log_text(inst, fmi2Error, "fmi2SerializeFMUstate: FMUstate or serializedState is NULL");
        return fmi2Error;
    }
    if (size < saved->header.size) {
        log_format(inst, fmi2Error, "fmi2SerializeFMUstate: the buffer has %lu bytes, the state needs %lu",
                   (unsigned long)size, (unsigned long)saved->header.size);
        return fmi2Error;
    }
    memcpy(serializedState, saved, (size_t)saved->header.size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    SavedState *saved;
    if (check_call(inst, "fmi2DeSerializeFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!serializedState || !FMUstate) {
        log_text(inst, fmi2Error, "fmi2DeSerializeFMUstate: serializedState or FMUstate is NULL");
        return fmi2Error;
    }
    if (check_state_bytes(inst, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size) != 0)
        return fmi2Error;
    saved = (SavedState *)inst->callbacks.allocateMemory(size, 1);
    if (!saved) {
        log_text(inst, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    memcpy(saved, serializedState, size);
    if (*FMUstate) inst->callbacks.freeMemory(*FMUstate);
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    log_text((Instance *)c, fmi2Error, "fmi2GetDirectionalDerivative: not provided "
             "(providesDirectionalDerivative is false)");
    return fmi2Error;
}

/* ----- co-simulation ------------------------------------------------------------------------------------------ */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_text((Instance *)c, fmi2Error, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_text((Instance *)c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided "
             "(maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

/* Every refused step returns fmi2Discard with fmi2Terminated true (fmi2GetBooleanStatus), which
 * tells any FMI 2.0 host to end the simulation rather than retry, and logs its reason with status
 * fmi2Discard in the category logStepRefused, as the pythonfmu FMUs do; a refusal leaves the
 * instance where the last step ended. */
static fmi2Status refuse_step(Instance *inst, const char *message) {
    inst->run.failed = 1;
    log_in(inst, fmi2Discard, ARMCOSIM_CATEGORY_STEP_REFUSED, message);
    inst->run.phase = PHASE_STEP_FAILED;
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    char problem[ARMCOSIM_MESSAGE_SIZE];
    char message[ARMCOSIM_MESSAGE_SIZE];
    char t_text[40], h_text[40];
    const double expected = inst ? inst->run.last_successful_time : 0.0;
    (void)noSetFMUStatePriorToCurrentPoint;
    problem[0] = '\0';
    if (check_call(inst, "fmi2DoStep", PHASE_STEP_COMPLETE | PHASE_STEP_FAILED) != fmi2OK) return fmi2Error;
    /* Only messages need t and h as text (formatting them costs more than the step of some models). */
#define FORMAT_TIMES() (py_repr(currentCommunicationPoint, t_text, sizeof t_text), \
                        py_repr(communicationStepSize, h_text, sizeof h_text))
    if (glue_step_problem(currentCommunicationPoint, communicationStepSize, problem, sizeof problem) != 0) {
        log_format(inst, fmi2Error, "fmi2DoStep: %s", problem);
        return fmi2Error;
    }
    if (inst->run.failed) {
        FORMAT_TIMES();
        snprintf(message, sizeof message, "step at t = %s refused: an earlier error stopped this instance", t_text);
        return refuse_step(inst, message);
    }
    if (glue_time_jump(currentCommunicationPoint, communicationStepSize, expected, message, sizeof message) != 0)
        return refuse_step(inst, message);
    if (model_step(&inst->model, &inst->host, currentCommunicationPoint, communicationStepSize, problem,
                   sizeof problem) != 0) {
        FORMAT_TIMES();
        snprintf(message, sizeof message, "step at t = %s, h = %s refused: %s", t_text, h_text, problem);
        return refuse_step(inst, message);
    }
    inst->run.phase = PHASE_STEP_COMPLETE;
    inst->run.last_successful_time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
#undef FORMAT_TIMES
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2CancelStep", PHASE_STEP_COMPLETE) != fmi2OK) return fmi2Error;
    log_text(inst, fmi2Error, "fmi2CancelStep: doStep always completes synchronously");
    return fmi2Error;
}

/* The status getters' checks: called after a step or terminate, with somewhere to write the value. */
static fmi2Status check_status_call(Instance *inst, const char *function, const void *value) {
    if (check_call(inst, function, PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | PHASE_TERMINATED) != fmi2OK)
        return fmi2Error;
    if (!value) {
        log_format(inst, fmi2Error, "%s: value is NULL", function);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetStatus", value) != fmi2OK) return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = inst->run.phase == PHASE_STEP_FAILED ? fmi2Discard : fmi2OK;
        return fmi2OK;
    }
    log_text(inst, fmi2Discard, "fmi2GetStatus: only fmi2DoStepStatus is provided");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetRealStatus", value) != fmi2OK) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->run.last_successful_time;
        return fmi2OK;
    }
    log_text(inst, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided");
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetIntegerStatus", value) != fmi2OK) return fmi2Error;
    (void)s;
    log_text(inst, fmi2Discard, "fmi2GetIntegerStatus: not provided (doStep is synchronous)");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetBooleanStatus", value) != fmi2OK) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = inst->run.failed ? fmi2True : fmi2False;   /* after a refusal: end the simulation, do not retry */
        return fmi2OK;
    }
    log_text(inst, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated is provided");
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetStringStatus", value) != fmi2OK) return fmi2Error;
    (void)s;
    log_text(inst, fmi2Discard, "fmi2GetStringStatus: not provided (doStep is synchronous)");
    return fmi2Discard;
}
