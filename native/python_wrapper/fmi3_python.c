/* armcosim's FMI 3.0 co-simulation wrapper for a Python FMU: the fmi3 functions over the slave object
 * of the FMU's script (armcosim's FMI 3.0 slave, fmu_support/fmi3_slave.py, a pythonfmu3 Fmi3Slave),
 * in place of pythonfmu3's prebuilt binary.
 *
 * As the FMI 2.0 wrapper (fmi2_python.c) does, it calls the slave's methods as pythonfmu3's wrapper
 * does and answers as the native FMI 3.0 glue (native/fmi/fmi3_glue.c) does, with its states and
 * texts: the state machine without event mode, the instantiation token, every pointer the standard
 * lets an FMU check, value references and nValues checked against the slave's variables before
 * Python is called (an array of n elements takes n values), startTime passed to the slave at
 * fmi3EnterInitializationMode, a call's status the worse of what it returned and what the slave
 * logged, every Python exception a status and a message, every error stopping the instance (later
 * steps refused with terminateSimulation true).  The functions of the standard this FMU has no use
 * for are fmi3_unsupported.c's. */
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "call_arguments.h"
#include "pyformat.h"
#include "python_host.h"
#include "slave_calls.h"

#define MESSAGE_SIZE SLAVE_MESSAGE_SIZE

enum { PHASE_INSTANTIATED = 1, PHASE_INITIALIZATION = 2, PHASE_STEP = 4, PHASE_TERMINATED = 8, PHASE_ERROR = 16 };
#define PHASE_ANY (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP | PHASE_TERMINATED | PHASE_ERROR)
#define GETTABLE (PHASE_INITIALIZATION | PHASE_STEP | PHASE_TERMINATED | PHASE_ERROR)
#define SETTABLE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP)

/* A variable by its value reference: its type, its size (elements) and whether a master may set it. */
enum { TYPE_NONE = 0, TYPE_FLOAT64 = 1, TYPE_INT32 = 2, TYPE_UINT64 = 3 };
typedef struct {
    unsigned char type, settable;
    unsigned size;
} Variable;

#define STATE_MAGIC 0x50594D33u                 /* "3MYP": a saved state of this wrapper */

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    char *name;
    char *resources;
    fmi3Boolean logging_on, visible;
    int phase;
    double last_successful_time;
    SlaveLink link;                     /* link.failed: every later step is refused */
    Variable *variables;                /* by value reference */
    size_t variable_count;
    long joints;                        /* n_joints, the UInt64 structural parameter */
} Instance;

typedef struct {
    uint32_t magic;
    PyObject *state;
} SavedState;

/* ----- messages (FMI 3.0 messages are no printf formats) ------------------------------------------------ */
static void emit(void *owner, int status, const char *category, const char *text, int from_slave) {
    const Instance *inst = (const Instance *)owner;
    (void)from_slave;
    if (!inst->logger) return;
    if (status == SLAVE_OK && !inst->logging_on) return;
    inst->logger(inst->environment, (fmi3Status)status, category, text);
}

static void log_text(Instance *inst, fmi3Status status, const char *text) {
    if (inst) slave_log(&inst->link, status, text);
}

#define log_format(inst, status, ...) slave_logf(&(inst)->link, (status), __VA_ARGS__)

static void log_before_instance(fmi3LogMessageCallback logger, fmi3InstanceEnvironment environment, const char *text) {
    if (logger) logger(environment, fmi3Error, "logStatusError", text);
}

/* ----- the slave's variables ------------------------------------------------------------------------------ */
/* The slave's FMI 3.0 variables (its `variables`: type, FMI 2.0 element references, causality), its
 * time (a Float64 output) and n_joints; the GIL held. */
static int read_variables(Instance *inst) {
    const PythonApi *py = inst->link.py;
    PyObject *variables = py->PyObject_GetAttrString(inst->link.slave, "variables");
    PyObject *time_vr = py->PyObject_GetAttrString(inst->link.slave, "time_vr");
    PyObject *joints_vr = py->PyObject_GetAttrString(inst->link.slave, "joints_vr");
    PyObject *joints = py->PyObject_GetAttrString(inst->link.slave, "joints");
    ssize_t i, count = variables ? py->PySequence_Size(variables) : -1;
    long time_ref = time_vr ? py->PyLong_AsLong(time_vr) : -1, joints_ref = joints_vr ? py->PyLong_AsLong(joints_vr) : -1;
    int ok = count >= 0 && time_ref >= 0 && time_ref < 0xFFFFFF && joints_ref >= 0 && joints_ref < 0xFFFFFF && joints;
    size_t highest = 0;
    if (ok) {
        inst->joints = py->PyLong_AsLong(joints);
        highest = (size_t)(time_ref > joints_ref ? time_ref : joints_ref) + 1;
        inst->variables = (Variable *)calloc(highest, sizeof(Variable));
        inst->variable_count = highest;
        ok = inst->variables != NULL;
    }
    for (i = 0; ok && i < count; i++) {
        PyObject *variable = py->PySequence_GetItem(variables, i);
        PyObject *type = variable ? py->PyObject_GetAttrString(variable, "type") : NULL;
        PyObject *vr = variable ? py->PyObject_GetAttrString(variable, "vr") : NULL;
        PyObject *elements = variable ? py->PyObject_GetAttrString(variable, "vrs") : NULL;
        PyObject *attributes = variable ? py->PyObject_GetAttrString(variable, "attributes") : NULL;
        PyObject *causality = attributes ? wrapper_call_method(py, attributes, "get", slave_tuple(
                                  py, 1, py->PyUnicode_FromString("causality"))) : NULL;
        const char *type_text = type ? py->PyUnicode_AsUTF8AndSize(type, NULL) : NULL;
        const char *causality_text = causality && causality != py->none ? py->PyUnicode_AsUTF8AndSize(causality, NULL)
                                                                        : "";
        long reference = vr ? py->PyLong_AsLong(vr) : -1;
        ssize_t size = elements ? py->PySequence_Size(elements) : -1;
        ok = type_text && causality_text && reference >= 0 && (size_t)reference < highest && size > 0
             && (strcmp(type_text, "Float64") == 0 || strcmp(type_text, "Int32") == 0);
        if (ok) {
            Variable *v = &inst->variables[reference];
            v->type = strcmp(type_text, "Float64") == 0 ? TYPE_FLOAT64 : TYPE_INT32;
            v->size = (unsigned)size;
            v->settable = strcmp(causality_text, "parameter") == 0 || strcmp(causality_text, "input") == 0;
        }
        if (variable) py->Py_DecRef(variable);
        if (type) py->Py_DecRef(type);
        if (vr) py->Py_DecRef(vr);
        if (elements) py->Py_DecRef(elements);
        if (attributes) py->Py_DecRef(attributes);
        if (causality) py->Py_DecRef(causality);
    }
    if (ok) {
        inst->variables[time_ref].type = TYPE_FLOAT64;           /* time: an independent Float64 */
        inst->variables[time_ref].size = 1;
        inst->variables[joints_ref].type = TYPE_UINT64;          /* n_joints: structural, fixed in this build */
        inst->variables[joints_ref].size = 1;
    }
    if (variables) py->Py_DecRef(variables);
    if (time_vr) py->Py_DecRef(time_vr);
    if (joints_vr) py->Py_DecRef(joints_vr);
    if (joints) py->Py_DecRef(joints);
    if (py->PyErr_Occurred()) ok = 0;
    return ok ? 0 : -1;
}

static void drop_slave(Instance *inst) {
    slave_drop(&inst->link);
    free(inst->variables);
    inst->variables = NULL;
    inst->variable_count = 0;
}

static fmi3Status make_slave(Instance *inst, const char *function) {
    int status = slave_make(&inst->link, function, inst->name, inst->resources, inst->visible);
    if (status == SLAVE_OK && read_variables(inst) != 0) {
        status = slave_failure(&inst->link, function);
        drop_slave(inst);
    }
    return (fmi3Status)slave_settle(&inst->link, status);
}

/* ----- call checks ----------------------------------------------------------------------------------------- */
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
    if (!(inst->phase & allowed)) {
        log_format(inst, fmi3Error, "%s must not be called in state %s", function, phase_name(inst->phase));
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

/* Every reference a variable of `type` (a settable one for a set), and nValues the sum of their sizes:
 * fmi3OK, or the native glue's error. */
static fmi3Status check_references(Instance *inst, const char *function, const char *type_name, int type, int set,
                                   const fmi3ValueReference vr[], size_t nvr, size_t nValues) {
    size_t i, total = 0;
    for (i = 0; i < nvr; i++) {
        const Variable *v = vr[i] < inst->variable_count ? &inst->variables[vr[i]] : NULL;
        if (!v || v->type != type || (set && !v->settable)) {
            log_format(inst, fmi3Error, "%s: %u is not the value reference of a %s %s", function, (unsigned)vr[i],
                       type_name, set ? "parameter or input" : "variable");
            return fmi3Error;
        }
        total += v->size;
    }
    if (total != nValues) {
        log_format(inst, fmi3Error, "%s: nValues = %lu does not match the variables' sizes (%lu values)", function,
                   (unsigned long)nValues, (unsigned long)total);
        return fmi3Error;
    }
    return fmi3OK;
}

/* ----- inquiry, creation and destruction ---------------------------------------------------------------------- */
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

static char *copy_string(const char *text) {
    size_t length = strlen(text);
    char *copy = (char *)malloc(length + 1);
    if (copy) memcpy(copy, text, length + 1);
    return copy;
}

static void free_instance(Instance *inst) {
    if (inst->link.py) {
        int gil = inst->link.py->PyGILState_Ensure();
        drop_slave(inst);
        if (inst->link.slave_class) inst->link.py->Py_DecRef(inst->link.slave_class);
        inst->link.py->PyGILState_Release(gil);
    }
    free(inst->resources);
    free(inst->name);
    free(inst);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    WrapperSettings settings;
    char folder[WRAPPER_TEXT_SIZE], problem[MESSAGE_SIZE], text[MESSAGE_SIZE + 256];
    size_t length;
    int gil;
    fmi3Status status;
    (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (!instanceName || !instanceName[0]) {
        log_before_instance(logMessage, instanceEnvironment, "fmi3InstantiateCoSimulation: instanceName is NULL or empty");
        return NULL;
    }
    length = resourcePath ? strlen(resourcePath) : 0;
    if (!length || length >= sizeof folder) {
        log_before_instance(logMessage, instanceEnvironment,
                            "fmi3InstantiateCoSimulation: resourcePath is not the FMU's resources folder");
        return NULL;
    }
    memcpy(folder, resourcePath, length + 1);
    while (length > 1 && folder[length - 1] == '/') folder[--length] = '\0';      /* it ends with a '/' */
    if (wrapper_read_settings(folder, &settings, problem, sizeof problem) != 0) {
        snprintf(text, sizeof text, "fmi3InstantiateCoSimulation: %s", problem);
        log_before_instance(logMessage, instanceEnvironment, text);
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, settings.guid) != 0) {
        snprintf(text, sizeof text, "fmi3InstantiateCoSimulation: the instantiationToken %s does not match %s's "
                 "modelDescription.xml (%s)", instantiationToken ? instantiationToken : "(NULL)", settings.class_name,
                 settings.guid);
        log_before_instance(logMessage, instanceEnvironment, text);
        return NULL;
    }
    if (eventModeUsed) {
        log_before_instance(logMessage, instanceEnvironment,
                            "fmi3InstantiateCoSimulation: this FMU has no event mode (hasEventMode is false)");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->environment = instanceEnvironment;
    inst->logger = logMessage;
    inst->logging_on = loggingOn;
    inst->visible = visible;
    inst->phase = PHASE_INSTANTIATED;
    inst->link.emit = emit;
    inst->link.owner = inst;
    inst->name = copy_string(instanceName);
    inst->resources = copy_string(folder);
    if (!inst->name || !inst->resources) {
        log_before_instance(logMessage, instanceEnvironment, "fmi3InstantiateCoSimulation: out of memory");
        free_instance(inst);
        return NULL;
    }
    inst->link.py = wrapper_python(&settings, problem, sizeof problem);
    if (!inst->link.py) {
        snprintf(text, sizeof text, "fmi3InstantiateCoSimulation: no Python to run the slave: %s", problem);
        log_before_instance(logMessage, instanceEnvironment, text);
        free_instance(inst);
        return NULL;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if (slave_load_class(&inst->link, inst->resources, &settings) != 0)
        status = (fmi3Status)slave_failure(&inst->link, "fmi3InstantiateCoSimulation");
    else
        status = make_slave(inst, "fmi3InstantiateCoSimulation");
    inst->link.py->PyGILState_Release(gil);
    if (status >= fmi3Error) {
        free_instance(inst);
        return NULL;
    }
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (instance) free_instance((Instance *)instance);
}

static fmi3Status call_and_settle(Instance *inst, const char *function, const char *method, PyObject *arguments) {
    int gil = inst->link.py->PyGILState_Ensure();
    int status = slave_settle(&inst->link, slave_call(&inst->link, function, method, arguments, NULL));
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

/* ----- initialisation, termination, reset ----------------------------------------------------------------- */
fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *inst = (Instance *)instance;
    char problem[160];
    int gil, status;
    (void)toleranceDefined;
    (void)tolerance;
    if (check_call(inst, "fmi3EnterInitializationMode", PHASE_INSTANTIATED) != fmi3OK) return fmi3Error;
    if (glue_experiment_problem(startTime, stopTimeDefined, stopTime, problem, sizeof problem) != 0) {
        log_format(inst, fmi3Error, "fmi3EnterInitializationMode: %s", problem);
        return fmi3Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = slave_call(&inst->link, "fmi3EnterInitializationMode", "setup_experiment",
                        slave_tuple(inst->link.py, 1, inst->link.py->PyFloat_FromDouble(startTime)), NULL);
    if (status < SLAVE_ERROR)
        status = slave_call(&inst->link, "fmi3EnterInitializationMode", "enter_initialization_mode", NULL, NULL);
    status = slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    inst->phase = PHASE_INITIALIZATION;
    inst->last_successful_time = startTime;
    return (fmi3Status)status;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3ExitInitializationMode", PHASE_INITIALIZATION) != fmi3OK) return fmi3Error;
    inst->phase = PHASE_STEP;
    return call_and_settle(inst, "fmi3ExitInitializationMode", "exit_initialization_mode", NULL);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3EnterEventMode", PHASE_ANY) != fmi3OK) return fmi3Error;
    log_text(inst, fmi3Error, "fmi3EnterEventMode: this FMU has no event mode");
    return fmi3Error;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3EnterStepMode", PHASE_ANY) != fmi3OK) return fmi3Error;
    log_text(inst, fmi3Error, "fmi3EnterStepMode: this FMU has no event mode (it is in Step Mode after "
             "fmi3ExitInitializationMode)");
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
    log_text(inst, fmi3Error, "fmi3UpdateDiscreteStates: this FMU has no event mode");
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3Terminate", PHASE_STEP) != fmi3OK) return fmi3Error;
    inst->phase = PHASE_TERMINATED;
    return call_and_settle(inst, "fmi3Terminate", "terminate", NULL);
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    int gil;
    fmi3Status status;
    if (check_call(inst, "fmi3Reset", PHASE_ANY) != fmi3OK) return fmi3Error;
    gil = inst->link.py->PyGILState_Ensure();
    drop_slave(inst);
    inst->link.failed = 0;
    inst->last_successful_time = 0.0;
    status = make_slave(inst, "fmi3Reset");
    inst->link.py->PyGILState_Release(gil);
    inst->phase = inst->link.slave ? PHASE_INSTANTIATED : PHASE_ERROR;
    if (inst->link.slave) inst->link.failed = 0;
    return status;
}

/* ----- values ---------------------------------------------------------------------------------------------- */
typedef int (*StoreValue)(const PythonApi *py, PyObject *item, void *values, size_t index);

static int store_float64(const PythonApi *py, PyObject *item, void *values, size_t index) {
    double value = py->PyFloat_AsDouble(item);
    if (value == -1.0 && py->PyErr_Occurred()) return -1;
    ((fmi3Float64 *)values)[index] = value;
    return 0;
}

static int store_int32(const PythonApi *py, PyObject *item, void *values, size_t index) {
    long value = py->PyLong_AsLong(item);
    if (value == -1 && py->PyErr_Occurred()) return -1;
    ((fmi3Int32 *)values)[index] = (fmi3Int32)value;
    return 0;
}

static fmi3Status get_values(Instance *inst, const char *function, const char *type_name, const char *method, int type,
                             const fmi3ValueReference vr[], size_t nvr, void *values, size_t nValues, StoreValue store) {
    const PythonApi *py;
    PyObject *returned = NULL;
    int gil, status;
    size_t i;
    if (check_call(inst, function, GETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, function, nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (check_references(inst, function, type_name, type, 0, vr, nvr, nValues) != fmi3OK) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    py = inst->link.py;
    gil = py->PyGILState_Ensure();
    status = slave_call(&inst->link, function, method, slave_tuple(py, 1, slave_references(py, vr, nvr)), &returned);
    if (status == SLAVE_OK) {
        ssize_t count = py->PySequence_Size(returned);
        if (count != (ssize_t)nValues) {
            if (count < 0) py->PyErr_Clear();
            log_format(inst, fmi3Error, "%s: the slave gave %ld values for nValues = %lu", function, (long)count,
                       (unsigned long)nValues);
            status = SLAVE_ERROR;
        }
        for (i = 0; status == SLAVE_OK && i < nValues; i++) {
            PyObject *item = py->PySequence_GetItem(returned, (ssize_t)i);
            if (!item || store(py, item, values, i) != 0) status = slave_failure(&inst->link, function);
            if (item) py->Py_DecRef(item);
        }
        py->Py_DecRef(returned);
    }
    status = slave_settle(&inst->link, status);
    py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

typedef PyObject *(*MakeValue)(const PythonApi *py, const void *values, size_t index);

static PyObject *make_float64(const PythonApi *py, const void *values, size_t index) {
    return py->PyFloat_FromDouble(((const fmi3Float64 *)values)[index]);
}

static PyObject *make_int32(const PythonApi *py, const void *values, size_t index) {
    return py->PyLong_FromLong(((const fmi3Int32 *)values)[index]);
}

static fmi3Status set_values(Instance *inst, const char *function, const char *type_name, const char *method, int type,
                             const fmi3ValueReference vr[], size_t nvr, const void *values, size_t nValues,
                             MakeValue make) {
    const PythonApi *py;
    PyObject *list;
    int gil, status;
    size_t i;
    if (check_call(inst, function, SETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, function, nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (check_references(inst, function, type_name, type, 1, vr, nvr, nValues) != fmi3OK) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    py = inst->link.py;
    gil = py->PyGILState_Ensure();
    list = py->PyList_New((ssize_t)nValues);
    for (i = 0; list && i < nValues; i++) py->PyList_SetItem(list, (ssize_t)i, make(py, values, i));
    status = slave_call(&inst->link, function, method, slave_tuple(py, 2, slave_references(py, vr, nvr), list), NULL);
    status = slave_settle(&inst->link, status);
    py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    return get_values((Instance *)instance, "fmi3GetFloat64", "Float64", "get_float64", TYPE_FLOAT64, vr, nvr, values,
                      nValues, store_float64);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    return set_values((Instance *)instance, "fmi3SetFloat64", "Float64", "set_float64", TYPE_FLOAT64, vr, nvr, values,
                      nValues, make_float64);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    return get_values((Instance *)instance, "fmi3GetInt32", "Int32", "get_int32", TYPE_INT32, vr, nvr, values, nValues,
                      store_int32);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    return set_values((Instance *)instance, "fmi3SetInt32", "Int32", "set_int32", TYPE_INT32, vr, nvr, values, nValues,
                      make_int32);
}

/* n_joints: fixed in this build (the slave's `joints`), answered here. */
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 values[],
                         size_t nValues) {
    Instance *inst = (Instance *)instance;
    size_t i;
    if (check_call(inst, "fmi3GetUInt64", GETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3GetUInt64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (check_references(inst, "fmi3GetUInt64", "UInt64", TYPE_UINT64, 0, vr, nvr, nValues) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) values[i] = (fmi3UInt64)inst->joints;
    return fmi3OK;
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 values[],
                         size_t nValues) {
    Instance *inst = (Instance *)instance;
    (void)values;
    if (check_call(inst, "fmi3SetUInt64", SETTABLE) != fmi3OK) return fmi3Error;
    if (check_arrays(inst, "fmi3SetUInt64", nvr, vr, nValues, values) != fmi3OK) return fmi3Error;
    if (!nvr) return fmi3OK;
    log_format(inst, fmi3Error, "fmi3SetUInt64: %u is not the value reference of a UInt64 parameter or input "
               "(n_joints is %ld in this build and cannot be changed)", (unsigned)vr[0], inst->joints);
    return fmi3Error;
}

/* Every other type: this FMU has no such variable. */
#define NONE_OF(Type, CType)                                                                                  \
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
                         const CType values[], size_t nValues) {                                             \
    Instance *inst = (Instance *)instance;                                                                   \
    (void)values; (void)nValues;                                                                             \
    if (check_call(inst, "fmi3Set" #Type, SETTABLE) != fmi3OK) return fmi3Error;                              \
    if (!nvr) return fmi3OK;                                                                                 \
    log_format(inst, fmi3Error, "fmi3Set" #Type ": %u is not the value reference of a " #Type " variable "    \
               "(this FMU has none)", vr ? (unsigned)vr[0] : 0u);                                            \
    return fmi3Error;                                                                                        \
}
NONE_OF(Float32, fmi3Float32)
NONE_OF(Int8, fmi3Int8)
NONE_OF(UInt8, fmi3UInt8)
NONE_OF(Int16, fmi3Int16)
NONE_OF(UInt16, fmi3UInt16)
NONE_OF(UInt32, fmi3UInt32)
NONE_OF(Int64, fmi3Int64)
NONE_OF(Boolean, fmi3Boolean)
NONE_OF(String, fmi3String)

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

/* ----- FMU state: the slave's own state object ---------------------------------------------------------------- */
static void read_run(Instance *inst) {
    int initialized, failed;
    double next_time;
    if (slave_read_run(&inst->link, &initialized, &failed, &next_time) != 0) return;
    inst->link.failed = failed;
    inst->phase = initialized ? PHASE_STEP : PHASE_INSTANTIATED;
    inst->last_successful_time = next_time;
}

static const SavedState *our_state(Instance *inst, const char *function, fmi3FMUState FMUState) {
    const SavedState *saved = (const SavedState *)FMUState;
    if (!saved) {
        log_format(inst, fmi3Error, "%s: FMUState is NULL", function);
        return NULL;
    }
    if (saved->magic != STATE_MAGIC) {
        log_format(inst, fmi3Error, "%s: not an FMU state of this FMU", function);
        return NULL;
    }
    return saved;
}

static fmi3Status new_saved(Instance *inst, const char *function, PyObject *state, fmi3FMUState *FMUState) {
    SavedState *saved = (SavedState *)malloc(sizeof(SavedState));
    if (!saved) {
        inst->link.py->Py_DecRef(state);
        log_format(inst, fmi3Error, "%s: out of memory", function);
        return fmi3Error;
    }
    saved->magic = STATE_MAGIC;
    saved->state = state;
    if (*FMUState && ((SavedState *)*FMUState)->magic == STATE_MAGIC) {      /* a state of ours overwritten */
        SavedState *old = (SavedState *)*FMUState;
        if (old->state) inst->link.py->Py_DecRef(old->state);
        free(old);
    }
    *FMUState = saved;
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    PyObject *state = NULL;
    int gil, status;
    if (check_call(inst, "fmi3GetFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!FMUState) {
        log_text(inst, fmi3Error, "fmi3GetFMUState: FMUState is NULL");
        return fmi3Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = slave_settle(&inst->link, slave_call(&inst->link, "fmi3GetFMUState", "_get_fmu_state", NULL, &state));
    if (status < SLAVE_ERROR) status = new_saved(inst, "fmi3GetFMUState", state, FMUState);
    else if (state) inst->link.py->Py_DecRef(state);
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    Instance *inst = (Instance *)instance;
    const SavedState *saved;
    int gil, status;
    if (check_call(inst, "fmi3SetFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!(saved = our_state(inst, "fmi3SetFMUState", FMUState))) return fmi3Error;
    gil = inst->link.py->PyGILState_Ensure();
    inst->link.py->Py_IncRef(saved->state);
    status = slave_settle(&inst->link, slave_call(&inst->link, "fmi3SetFMUState", "_set_fmu_state",
                                                  slave_tuple(inst->link.py, 1, saved->state), NULL));
    if (status < SLAVE_ERROR) read_run(inst);
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    if (check_call(inst, "fmi3FreeFMUState", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!FMUState) {
        log_text(inst, fmi3Error, "fmi3FreeFMUState: FMUState is NULL");
        return fmi3Error;
    }
    if (*FMUState) {
        SavedState *saved = (SavedState *)*FMUState;
        int gil;
        if (!our_state(inst, "fmi3FreeFMUState", *FMUState)) return fmi3Error;
        gil = inst->link.py->PyGILState_Ensure();
        if (saved->state) inst->link.py->Py_DecRef(saved->state);
        inst->link.py->PyGILState_Release(gil);
        free(saved);
    }
    *FMUState = NULL;
    return fmi3OK;
}

/* The slave's bytes of a state (a new reference) with their address and length, or NULL (logged). */
static PyObject *state_bytes(Instance *inst, const char *function, const SavedState *saved, char **data,
                             ssize_t *length) {
    PyObject *bytes = NULL;
    inst->link.py->Py_IncRef(saved->state);
    if (slave_call(&inst->link, function, "_fmu_state_to_bytes", slave_tuple(inst->link.py, 1, saved->state),
                   &bytes) != SLAVE_OK)
        return NULL;
    if (inst->link.py->PyBytes_AsStringAndSize(bytes, data, length) != 0) {
        inst->link.py->Py_DecRef(bytes);
        slave_failure(&inst->link, function);
        return NULL;
    }
    return bytes;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    Instance *inst = (Instance *)instance;
    const SavedState *saved;
    PyObject *bytes;
    char *data;
    ssize_t length = 0;
    int gil, status = SLAVE_ERROR;
    if (check_call(inst, "fmi3SerializedFMUStateSize", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!(saved = our_state(inst, "fmi3SerializedFMUStateSize", FMUState))) return fmi3Error;
    if (!size) {
        log_text(inst, fmi3Error, "fmi3SerializedFMUStateSize: size is NULL");
        return fmi3Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if ((bytes = state_bytes(inst, "fmi3SerializedFMUStateSize", saved, &data, &length)) != NULL) {
        *size = (size_t)length;
        inst->link.py->Py_DecRef(bytes);
        status = SLAVE_OK;
    }
    status = slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    Instance *inst = (Instance *)instance;
    const SavedState *saved;
    PyObject *bytes;
    char *data;
    ssize_t length = 0;
    int gil, status = SLAVE_ERROR;
    if (check_call(inst, "fmi3SerializeFMUState", PHASE_ANY) != fmi3OK) return fmi3Error;
    if (!(saved = our_state(inst, "fmi3SerializeFMUState", FMUState))) return fmi3Error;
    if (!serializedState) {
        log_text(inst, fmi3Error, "fmi3SerializeFMUState: serializedState is NULL");
        return fmi3Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if ((bytes = state_bytes(inst, "fmi3SerializeFMUState", saved, &data, &length)) != NULL) {
        if (size < (size_t)length) {
            log_format(inst, fmi3Error, "fmi3SerializeFMUState: the buffer has %lu bytes, the state needs %lu",
                       (unsigned long)size, (unsigned long)length);
        } else {
            memcpy(serializedState, data, (size_t)length);
            status = SLAVE_OK;
        }
        inst->link.py->Py_DecRef(bytes);
    }
    status = slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    PyObject *state = NULL;
    int gil, status;
    if (check_call(inst, "fmi3DeserializeFMUState", PHASE_ANY & ~PHASE_ERROR) != fmi3OK) return fmi3Error;
    if (!serializedState || !FMUState) {
        log_text(inst, fmi3Error, "fmi3DeserializeFMUState: serializedState or FMUState is NULL");
        return fmi3Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = slave_settle(&inst->link, slave_call(&inst->link, "fmi3DeserializeFMUState", "_fmu_state_from_bytes",
                                                  slave_tuple(inst->link.py, 1, inst->link.py->PyBytes_FromStringAndSize(
                                                      (const char *)serializedState, (ssize_t)size)),
                                                  &state));
    if (status < SLAVE_ERROR) status = new_saved(inst, "fmi3DeserializeFMUState", state, FMUState);
    else if (state) inst->link.py->Py_DecRef(state);
    inst->link.py->PyGILState_Release(gil);
    return (fmi3Status)status;
}

/* ----- co-simulation ---------------------------------------------------------------------------------------------- */
/* The wrapper's own refusal, after an error it reported: discard, terminateSimulation true. */
static fmi3Status refuse_step(Instance *inst, const char *message, fmi3Boolean *terminateSimulation) {
    inst->link.failed = 1;
    emit(inst, fmi3Discard, "logStepRefused", message, 0);
    *terminateSimulation = fmi3True;
    return fmi3Discard;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    char message[MESSAGE_SIZE], t_text[40];
    const PythonApi *py;
    PyObject *done = NULL;
    int gil, status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (check_call(inst, "fmi3DoStep", PHASE_STEP) != fmi3OK) return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime) {
        log_text(inst, fmi3Error, "fmi3DoStep: an output argument is NULL");
        return fmi3Error;
    }
    *eventHandlingNeeded = *earlyReturn = *terminateSimulation = fmi3False;
    *lastSuccessfulTime = inst->last_successful_time;
    if (glue_step_problem(currentCommunicationPoint, communicationStepSize, message, sizeof message) != 0) {
        log_format(inst, fmi3Error, "fmi3DoStep: %s", message);
        return fmi3Error;
    }
    if (inst->link.failed) {
        py_repr(currentCommunicationPoint, t_text, sizeof t_text);
        snprintf(message, sizeof message, "step at t = %s refused: an earlier error stopped this instance", t_text);
        return refuse_step(inst, message, terminateSimulation);
    }
    py = inst->link.py;
    gil = py->PyGILState_Ensure();
    status = slave_call(&inst->link, "fmi3DoStep", "do_step", slave_tuple(py, 2, py->PyFloat_FromDouble(
                            currentCommunicationPoint), py->PyFloat_FromDouble(communicationStepSize)), &done);
    if (status == SLAVE_OK) {
        /* True, or an Fmi3StepResult (status, terminateSimulation), as pythonfmu3 reads it */
        PyObject *result_status = py->PyObject_GetAttrString(done, "status");
        PyObject *terminate = result_status ? py->PyObject_GetAttrString(done, "terminateSimulation") : NULL;
        if (result_status) {
            long value = py->PyLong_AsLong(result_status);
            status = value >= SLAVE_OK && value <= SLAVE_FATAL ? (int)value : SLAVE_ERROR;
            if (terminate && py->PyObject_IsTrue(terminate) == 1) *terminateSimulation = fmi3True;
        } else {
            int stepped;
            py->PyErr_Clear();
            stepped = py->PyObject_IsTrue(done);
            status = stepped < 0 ? slave_failure(&inst->link, "fmi3DoStep") : stepped ? SLAVE_OK : SLAVE_DISCARD;
        }
        if (py->PyErr_Occurred()) py->PyErr_Clear();
        if (result_status) py->Py_DecRef(result_status);
        if (terminate) py->Py_DecRef(terminate);
        py->Py_DecRef(done);
    }
    status = slave_settle(&inst->link, status);
    py->PyGILState_Release(gil);
    if (status <= SLAVE_WARNING) {
        inst->last_successful_time = *lastSuccessfulTime = currentCommunicationPoint + communicationStepSize;
    } else {
        inst->link.failed = 1;
        *terminateSimulation = fmi3True;
    }
    return (fmi3Status)status;
}
