/* armcosim's FMI 2.0 co-simulation wrapper for a Python FMU: the fmi2 functions over the slave
 * object of the FMU's script (a pythonfmu Fmi2Slave), in place of pythonfmu's prebuilt binary.
 *
 * It calls the slave's methods as pythonfmu's wrapper does (setup_experiment, do_step, get_real,
 * _get_fmu_state, ..., the messages from its log queue), and answers with the standard's statuses:
 * the FMI 2.0 state machine with the native glue's states and messages (native/fmi/fmi2_glue.c),
 * the GUID checked, every pointer the standard lets an FMU check, value references checked against
 * the slave's registered variables before Python is called (an unknown one is fmi2Error, nothing
 * written), and a call's status the worst of what it returned and what the slave logged during it
 * (an error the slave logs is fmi2Error).  A Python exception never leaves a call: it becomes
 * fmi2Error and a message.  Every error stops the instance: later steps are refused (fmi2Discard,
 * fmi2Terminated true), with the native FMUs' texts.  fmi2FreeInstance drops the slave and frees
 * every block (python_host.h says how Python is reached). */
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "fmi2Functions.h"
#include "call_arguments.h"
#include "pyformat.h"
#include "python_host.h"
#include "slave_calls.h"

#define MESSAGE_SIZE SLAVE_MESSAGE_SIZE

enum {
    PHASE_INSTANTIATED = 1, PHASE_INITIALIZATION = 2, PHASE_STEP_COMPLETE = 4,
    PHASE_STEP_FAILED = 8, PHASE_TERMINATED = 16, PHASE_ERROR = 32
};
#define PHASE_ANY (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED \
                   | PHASE_TERMINATED | PHASE_ERROR)
#define GETTABLE (PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED | PHASE_TERMINATED | PHASE_ERROR)
#define SETTABLE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_STEP_FAILED)

/* The type of a registered variable, and whether a master may set it (a parameter or an input). */
enum { TYPE_NONE = 0, TYPE_REAL = 1, TYPE_INTEGER = 2, TYPE_BOOLEAN = 3, TYPE_STRING = 4, SETTABLE_FLAG = 8 };
static const char *const TYPE_NAMES[] = {"", "Real", "Integer", "Boolean", "String"};

#define STATE_MAGIC 0x50594D43u                 /* "CMYP": a saved state of this wrapper */

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    char *resources;
    fmi2Boolean logging_on, visible;
    int phase;
    double last_successful_time;
    SlaveLink link;                     /* link.failed: every later step is refused */
    unsigned char *types;               /* value reference -> TYPE_* | SETTABLE_FLAG */
    size_t type_count;
} Instance;

/* A saved FMU state: the slave's own state object (which holds where the run was: armcosim's
 * slaves save their parameters, flags and times with the model). */
typedef struct {
    uint32_t magic;
    PyObject *state;
} SavedState;

/* ----- messages ---------------------------------------------------------------------------------------- */
/* To the host's logger, which reads the text as a printf format: the wrapper's texts get '%' doubled
 * (the slave's come escaped); OK messages only with logging on, warnings and worse always. */
static void emit(void *owner, int status, const char *category, const char *text, int from_slave) {
    const Instance *inst = (const Instance *)owner;
    char escaped[2 * MESSAGE_SIZE];
    size_t i, j = 0;
    if (!inst->callbacks.logger) return;
    if (status == SLAVE_OK && !inst->logging_on) return;
    if (!from_slave) {
        for (i = 0; text[i] && j + 2 < sizeof escaped; i++) {
            if (text[i] == '%') escaped[j++] = '%';
            escaped[j++] = text[i];
        }
        escaped[j] = '\0';
        text = escaped;
    }
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, (fmi2Status)status, category, text);
}

/* Every error reported stops the instance: later steps are refused. */
static void log_text(Instance *inst, fmi2Status status, const char *text) {
    if (inst) slave_log(&inst->link, status, text);
}

#define log_format(inst, status, ...) slave_logf(&(inst)->link, (status), __VA_ARGS__)

static void log_before_instance(const fmi2CallbackFunctions *functions, const char *name, const char *text) {
    if (functions->logger)
        functions->logger(functions->componentEnvironment, name ? name : "?", fmi2Error, "logStatusError", "%s", text);
}

/* The types of the slave's registered variables, read from its `vars` (pythonfmu's Real, Integer,
 * Boolean and String; parameters and inputs settable). */
static int read_variable_types(Instance *inst) {
    const PythonApi *py = inst->link.py;
    PyObject *variables = py->PyObject_GetAttrString(inst->link.slave, "vars");
    PyObject *module = py->PyImport_ImportModule("pythonfmu.variables");
    PyObject *kinds[5] = {NULL, NULL, NULL, NULL, NULL};
    PyObject *key, *variable;
    ssize_t position = 0;
    unsigned long highest = 0;
    int ok = variables && module, k;
    for (k = 1; ok && k <= 4; k++) ok = (kinds[k] = py->PyObject_GetAttrString(module, TYPE_NAMES[k])) != NULL;
    while (ok && py->PyDict_Next(variables, &position, &key, &variable)) {
        long vr = py->PyLong_AsLong(key);
        if (vr < 0 || vr > 0xFFFFFF) { ok = 0; break; }
        if ((unsigned long)vr + 1 > highest) highest = (unsigned long)vr + 1;
    }
    if (ok) {
        inst->type_count = (size_t)highest;
        inst->types = (unsigned char *)inst->callbacks.allocateMemory(highest ? highest : 1, 1);
        ok = inst->types != NULL;
    }
    position = 0;
    while (ok && py->PyDict_Next(variables, &position, &key, &variable)) {
        long vr = py->PyLong_AsLong(key);
        unsigned char type = TYPE_NONE;
        PyObject *causality = py->PyObject_GetAttrString(variable, "causality");
        PyObject *causality_name = causality ? py->PyObject_GetAttrString(causality, "name") : NULL;
        const char *name = causality_name ? py->PyUnicode_AsUTF8AndSize(causality_name, NULL) : NULL;
        for (k = 1; k <= 4; k++)
            if (py->PyObject_IsInstance(variable, kinds[k]) == 1) type = (unsigned char)k;
        if (name && (strcmp(name, "parameter") == 0 || strcmp(name, "input") == 0)) type |= SETTABLE_FLAG;
        inst->types[vr] = type;
        if (causality) py->Py_DecRef(causality);
        if (causality_name) py->Py_DecRef(causality_name);
        if (py->PyErr_Occurred()) ok = 0;
    }
    for (k = 1; k <= 4; k++)
        if (kinds[k]) py->Py_DecRef(kinds[k]);
    if (module) py->Py_DecRef(module);
    if (variables) py->Py_DecRef(variables);
    return ok ? 0 : -1;
}

static void drop_slave(Instance *inst) {
    slave_drop(&inst->link);
    if (inst->types) inst->callbacks.freeMemory(inst->types);
    inst->types = NULL;
    inst->type_count = 0;
}

/* A new slave object (Instantiate, Reset) and its variables' types; the GIL held. */
static fmi2Status make_slave(Instance *inst, const char *function) {
    int status = slave_make(&inst->link, function, inst->name, inst->resources, inst->visible);
    if (status == SLAVE_OK && read_variable_types(inst) != 0) {
        status = slave_failure(&inst->link, function);
        drop_slave(inst);
    }
    return (fmi2Status)slave_settle(&inst->link, status);
}

/* ----- call checks ----------------------------------------------------------------------------------------- */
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

static fmi2Status check_call(Instance *inst, const char *function, int allowed) {
    if (!inst) return fmi2Error;
    if (!(inst->phase & allowed)) {
        log_format(inst, fmi2Error, "%s must not be called in state %s", function, phase_name(inst->phase));
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status check_arrays(Instance *inst, const char *function, size_t nvr, const void *vr, const void *values) {
    if (nvr > 0 && (!vr || !values)) {
        log_format(inst, fmi2Error, "%s: vr or value is NULL for nvr = %lu", function, (unsigned long)nvr);
        return fmi2Error;
    }
    return fmi2OK;
}

/* Every reference a variable of `type` (settable ones only for a set): fmi2OK, or the native glue's error. */
static fmi2Status check_references(Instance *inst, const char *function, const fmi2ValueReference vr[], size_t nvr,
                                   int type, int set) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        int known = vr[i] < inst->type_count ? inst->types[vr[i]] : TYPE_NONE;
        if ((known & 7) != type || (set && !(known & SETTABLE_FLAG))) {
            log_format(inst, fmi2Error, "%s: %u is not the value reference of a%s %s %s", function, (unsigned)vr[i],
                       type == TYPE_INTEGER ? "n" : "", TYPE_NAMES[type], set ? "parameter or input" : "variable");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* ----- inquiry, creation and destruction ---------------------------------------------------------------------- */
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

static char *copy_string(const fmi2CallbackFunctions *functions, const char *text) {
    size_t length = strlen(text);
    char *copy = (char *)functions->allocateMemory(length + 1, 1);
    if (copy) memcpy(copy, text, length + 1);
    return copy;
}

static void free_instance(Instance *inst) {
    fmi2CallbackFreeMemory release = inst->callbacks.freeMemory;
    if (inst->link.py) {
        int gil = inst->link.py->PyGILState_Ensure();
        drop_slave(inst);
        if (inst->link.slave_class) inst->link.py->Py_DecRef(inst->link.slave_class);
        inst->link.py->PyGILState_Release(gil);
    }
    if (inst->resources) release(inst->resources);
    if (inst->name) release(inst->name);
    release(inst);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    WrapperSettings settings;
    char folder[WRAPPER_TEXT_SIZE], problem[MESSAGE_SIZE], text[MESSAGE_SIZE + 256];
    int gil;
    fmi2Status status;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    if (!instanceName || !instanceName[0]) {
        log_before_instance(functions, NULL, "fmi2Instantiate: instanceName is NULL or empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_before_instance(functions, instanceName, "fmi2Instantiate: this is a co-simulation FMU only");
        return NULL;
    }
    if (wrapper_resource_folder(fmuResourceLocation, folder, sizeof folder) != 0) {
        snprintf(text, sizeof text, "fmi2Instantiate: fmuResourceLocation %s is not a file: URI of the FMU's "
                 "resources folder", fmuResourceLocation ? fmuResourceLocation : "(NULL)");
        log_before_instance(functions, instanceName, text);
        return NULL;
    }
    if (wrapper_read_settings(folder, &settings, problem, sizeof problem) != 0) {
        snprintf(text, sizeof text, "fmi2Instantiate: %s", problem);
        log_before_instance(functions, instanceName, text);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, settings.guid) != 0) {
        snprintf(text, sizeof text, "fmi2Instantiate: the GUID %s does not match %s's modelDescription.xml (%s)",
                 fmuGUID ? fmuGUID : "(NULL)", settings.class_name, settings.guid);
        log_before_instance(functions, instanceName, text);
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!inst) return NULL;
    memset(inst, 0, sizeof *inst);
    inst->callbacks = *functions;
    inst->logging_on = loggingOn;
    inst->visible = visible;
    inst->phase = PHASE_INSTANTIATED;
    inst->link.emit = emit;
    inst->link.owner = inst;
    inst->name = copy_string(functions, instanceName);
    inst->resources = copy_string(functions, folder);
    if (!inst->name || !inst->resources) {
        log_before_instance(functions, instanceName, "fmi2Instantiate: out of memory");
        free_instance(inst);
        return NULL;
    }
    inst->link.py = wrapper_python(&settings, problem, sizeof problem);
    if (!inst->link.py) {
        snprintf(text, sizeof text, "fmi2Instantiate: no Python to run the slave: %s", problem);
        log_before_instance(functions, instanceName, text);
        free_instance(inst);
        return NULL;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if (slave_load_class(&inst->link, inst->resources, &settings) != 0) {
        status = (fmi2Status)slave_failure(&inst->link, "fmi2Instantiate");
    } else {
        status = make_slave(inst, "fmi2Instantiate");
    }
    inst->link.py->PyGILState_Release(gil);
    if (status >= fmi2Error) {
        free_instance(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) free_instance((Instance *)c);
}

/* ----- one call into the slave --------------------------------------------------------------------------------- */
/* slave.<method>(arguments) in `function`, the GIL held, the log drained: the call's status. */
static fmi2Status call_and_settle(Instance *inst, const char *function, const char *method, PyObject *arguments) {
    int gil = inst->link.py->PyGILState_Ensure();
    int status = slave_settle(&inst->link, slave_call(&inst->link, function, method, arguments, NULL));
    inst->link.py->PyGILState_Release(gil);
    return (fmi2Status)status;
}

/* ----- initialisation, termination, reset --------------------------------------------------------------------- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    char problem[160];
    int gil;
    fmi2Status status;
    if (check_call(inst, "fmi2SetupExperiment", PHASE_INSTANTIATED) != fmi2OK) return fmi2Error;
    if (glue_experiment_problem(startTime, stopTimeDefined, stopTime, problem, sizeof problem) != 0) {
        log_format(inst, fmi2Error, "fmi2SetupExperiment: %s", problem);
        return fmi2Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = (fmi2Status)slave_call(&inst->link, "fmi2SetupExperiment", "setup_experiment",
                        slave_tuple(inst->link.py, 3, inst->link.py->PyFloat_FromDouble(startTime),
                                 slave_optional_float(inst->link.py, stopTimeDefined, stopTime),
                                 slave_optional_float(inst->link.py, toleranceDefined, tolerance)), NULL);
    status = (fmi2Status)slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    if (status < fmi2Error) inst->last_successful_time = startTime;
    return status;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2EnterInitializationMode", PHASE_INSTANTIATED) != fmi2OK) return fmi2Error;
    inst->phase = PHASE_INITIALIZATION;
    return call_and_settle(inst, "fmi2EnterInitializationMode", "enter_initialization_mode", NULL);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2ExitInitializationMode", PHASE_INITIALIZATION) != fmi2OK) return fmi2Error;
    inst->phase = PHASE_STEP_COMPLETE;
    return call_and_settle(inst, "fmi2ExitInitializationMode", "exit_initialization_mode", NULL);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2Terminate", PHASE_STEP_COMPLETE | PHASE_STEP_FAILED) != fmi2OK) return fmi2Error;
    inst->phase = PHASE_TERMINATED;
    return call_and_settle(inst, "fmi2Terminate", "terminate", NULL);
}

/* A fresh slave object, the run back at its start (pythonfmu's reset makes a new instance too). */
fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    int gil;
    fmi2Status status;
    if (check_call(inst, "fmi2Reset", PHASE_ANY) != fmi2OK) return fmi2Error;
    gil = inst->link.py->PyGILState_Ensure();
    drop_slave(inst);
    inst->link.failed = 0;
    inst->last_successful_time = 0.0;
    status = make_slave(inst, "fmi2Reset");
    inst->link.py->PyGILState_Release(gil);
    inst->phase = inst->link.slave ? PHASE_INSTANTIATED : PHASE_ERROR;
    if (inst->link.slave) inst->link.failed = 0;
    return status;
}

/* ----- values ------------------------------------------------------------------------------------------------- */
/* slave.<getter>(vr) into `value`, one element at a time by `store`: the call's status. */
typedef int (*StoreValue)(Instance *inst, PyObject *item, void *values, size_t index);

static int store_real(Instance *inst, PyObject *item, void *values, size_t index) {
    double value = inst->link.py->PyFloat_AsDouble(item);
    if (value == -1.0 && inst->link.py->PyErr_Occurred()) return -1;
    ((fmi2Real *)values)[index] = value;
    return 0;
}

static int store_integer(Instance *inst, PyObject *item, void *values, size_t index) {
    long value = inst->link.py->PyLong_AsLong(item);
    if (value == -1 && inst->link.py->PyErr_Occurred()) return -1;
    ((fmi2Integer *)values)[index] = (fmi2Integer)value;
    return 0;
}

static int store_boolean(Instance *inst, PyObject *item, void *values, size_t index) {
    int value = inst->link.py->PyObject_IsTrue(item);
    if (value < 0) return -1;
    ((fmi2Boolean *)values)[index] = value ? fmi2True : fmi2False;
    return 0;
}

static int store_string(Instance *inst, PyObject *item, void *values, size_t index) {
    const char *value = inst->link.py->PyUnicode_AsUTF8AndSize(item, NULL);   /* alive while inst->link.strings holds item */
    if (!value) return -1;
    ((fmi2String *)values)[index] = value;
    return 0;
}

static fmi2Status get_values(Instance *inst, const char *function, const char *method, int type,
                             const fmi2ValueReference vr[], size_t nvr, void *values, StoreValue store) {
    const PythonApi *py;
    PyObject *returned = NULL;
    fmi2Status status;
    int gil;
    size_t i;
    if (check_call(inst, function, GETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, function, nvr, vr, values) != fmi2OK) return fmi2Error;
    if (check_references(inst, function, vr, nvr, type, 0) != fmi2OK) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    py = inst->link.py;
    gil = py->PyGILState_Ensure();
    status = (fmi2Status)slave_call(&inst->link, function, method, slave_tuple(py, 1, slave_references(py, vr, nvr)), &returned);
    if (status == fmi2OK) {
        ssize_t count = py->PySequence_Size(returned);
        if (count != (ssize_t)nvr) {
            if (count < 0) py->PyErr_Clear();
            log_format(inst, fmi2Error, "%s: the slave gave %ld values for %lu value references", function,
                       (long)count, (unsigned long)nvr);
            status = fmi2Error;
        }
        for (i = 0; status == fmi2OK && i < nvr; i++) {
            PyObject *item = py->PySequence_GetItem(returned, (ssize_t)i);
            if (!item || store(inst, item, values, i) != 0) status = (fmi2Status)slave_failure(&inst->link, function);
            if (item) py->Py_DecRef(item);
        }
        if (type == TYPE_STRING && status == fmi2OK) {
            if (inst->link.strings) py->Py_DecRef(inst->link.strings);
            inst->link.strings = returned;             /* the strings stay valid until the next call */
            returned = NULL;
        }
    }
    if (returned) py->Py_DecRef(returned);
    status = (fmi2Status)slave_settle(&inst->link, status);
    py->PyGILState_Release(gil);
    return status;
}

typedef PyObject *(*MakeValue)(const PythonApi *py, const void *values, size_t index);

static PyObject *make_real(const PythonApi *py, const void *values, size_t index) {
    return py->PyFloat_FromDouble(((const fmi2Real *)values)[index]);
}

static PyObject *make_integer(const PythonApi *py, const void *values, size_t index) {
    return py->PyLong_FromLong(((const fmi2Integer *)values)[index]);
}

static PyObject *make_boolean(const PythonApi *py, const void *values, size_t index) {
    return py->PyBool_FromLong(((const fmi2Boolean *)values)[index] != fmi2False);
}

static PyObject *make_string(const PythonApi *py, const void *values, size_t index) {
    const char *text = ((const fmi2String *)values)[index];
    return py->PyUnicode_FromString(text ? text : "");
}

static fmi2Status set_values(Instance *inst, const char *function, const char *method, int type,
                             const fmi2ValueReference vr[], size_t nvr, const void *values, MakeValue make) {
    const PythonApi *py;
    PyObject *list;
    fmi2Status status;
    int gil;
    size_t i;
    if (check_call(inst, function, SETTABLE) != fmi2OK) return fmi2Error;
    if (check_arrays(inst, function, nvr, vr, values) != fmi2OK) return fmi2Error;
    if (check_references(inst, function, vr, nvr, type, 1) != fmi2OK) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    py = inst->link.py;
    gil = py->PyGILState_Ensure();
    list = py->PyList_New((ssize_t)nvr);
    for (i = 0; list && i < nvr; i++) py->PyList_SetItem(list, (ssize_t)i, make(py, values, i));
    status = (fmi2Status)slave_call(&inst->link, function, method, slave_tuple(py, 2, slave_references(py, vr, nvr), list), NULL);
    status = (fmi2Status)slave_settle(&inst->link, status);
    py->PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values((Instance *)c, "fmi2GetReal", "get_real", TYPE_REAL, vr, nvr, value, store_real);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values((Instance *)c, "fmi2GetInteger", "get_integer", TYPE_INTEGER, vr, nvr, value, store_integer);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values((Instance *)c, "fmi2GetBoolean", "get_boolean", TYPE_BOOLEAN, vr, nvr, value, store_boolean);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values((Instance *)c, "fmi2GetString", "get_string", TYPE_STRING, vr, nvr, (void *)value,
                      store_string);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values((Instance *)c, "fmi2SetReal", "set_real", TYPE_REAL, vr, nvr, value, make_real);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values((Instance *)c, "fmi2SetInteger", "set_integer", TYPE_INTEGER, vr, nvr, value, make_integer);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values((Instance *)c, "fmi2SetBoolean", "set_boolean", TYPE_BOOLEAN, vr, nvr, value, make_boolean);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return set_values((Instance *)c, "fmi2SetString", "set_string", TYPE_STRING, vr, nvr, (const void *)value,
                      make_string);
}

/* ----- FMU state ------------------------------------------------------------------------------------------------ */
static void free_saved(Instance *inst, SavedState *saved) {
    int gil = inst->link.py->PyGILState_Ensure();
    if (saved->state) inst->link.py->Py_DecRef(saved->state);
    inst->link.py->PyGILState_Release(gil);
    inst->callbacks.freeMemory(saved);
}

static fmi2Status new_saved(Instance *inst, const char *function, PyObject *state, fmi2FMUstate *FMUstate) {
    SavedState *saved = (SavedState *)inst->callbacks.allocateMemory(1, sizeof(SavedState));
    if (!saved) {
        inst->link.py->Py_DecRef(state);
        log_format(inst, fmi2Error, "%s: out of memory", function);
        return fmi2Error;
    }
    saved->magic = STATE_MAGIC;
    saved->state = state;
    if (*FMUstate && ((SavedState *)*FMUstate)->magic == STATE_MAGIC) {   /* a state of ours overwritten */
        SavedState *old = (SavedState *)*FMUstate;
        if (old->state) inst->link.py->Py_DecRef(old->state);
        inst->callbacks.freeMemory(old);
    }
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    PyObject *state = NULL;
    fmi2Status status;
    int gil;
    if (check_call(inst, "fmi2GetFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!FMUstate) {
        log_text(inst, fmi2Error, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = (fmi2Status)slave_call(&inst->link, "fmi2GetFMUstate", "_get_fmu_state", NULL, &state);
    status = (fmi2Status)slave_settle(&inst->link, status);
    if (status < fmi2Error)
        status = new_saved(inst, "fmi2GetFMUstate", state, FMUstate);
    else if (state)
        inst->link.py->Py_DecRef(state);
    inst->link.py->PyGILState_Release(gil);
    return status;
}

static const SavedState *our_state(Instance *inst, const char *function, fmi2FMUstate FMUstate) {
    const SavedState *saved = (const SavedState *)FMUstate;
    if (!saved) {
        log_format(inst, fmi2Error, "%s: FMUstate is NULL", function);
        return NULL;
    }
    if (saved->magic != STATE_MAGIC) {
        log_format(inst, fmi2Error, "%s: not an FMU state of this FMU", function);
        return NULL;
    }
    return saved;
}

/* Where the restored slave's run is (the slave base's rule: a restored instance is instantiated or
 * stepping), the GIL held. */
static void read_run(Instance *inst) {
    int initialized, failed;
    double next_time;
    if (slave_read_run(&inst->link, &initialized, &failed, &next_time) != 0) return;
    inst->link.failed = failed;
    inst->phase = !initialized ? PHASE_INSTANTIATED : failed ? PHASE_STEP_FAILED : PHASE_STEP_COMPLETE;
    inst->last_successful_time = next_time;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = (Instance *)c;
    const SavedState *saved;
    fmi2Status status;
    int gil;
    if (check_call(inst, "fmi2SetFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!(saved = our_state(inst, "fmi2SetFMUstate", FMUstate))) return fmi2Error;
    gil = inst->link.py->PyGILState_Ensure();
    inst->link.py->Py_IncRef(saved->state);
    status = (fmi2Status)slave_call(&inst->link, "fmi2SetFMUstate", "_set_fmu_state", slave_tuple(inst->link.py, 1, saved->state), NULL);
    status = (fmi2Status)slave_settle(&inst->link, status);
    if (status < fmi2Error) read_run(inst);
    inst->link.py->PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2FreeFMUstate", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!FMUstate) {
        log_text(inst, fmi2Error, "fmi2FreeFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (*FMUstate) {
        if (!our_state(inst, "fmi2FreeFMUstate", *FMUstate)) return fmi2Error;
        free_saved(inst, (SavedState *)*FMUstate);
    }
    *FMUstate = NULL;
    return fmi2OK;
}

/* The slave's bytes of a state (new reference), or NULL with the failure logged. */
static PyObject *state_bytes(Instance *inst, const char *function, const SavedState *saved) {
    PyObject *bytes = NULL;
    char *data;
    ssize_t length;
    inst->link.py->Py_IncRef(saved->state);
    if ((fmi2Status)slave_call(&inst->link, function, "_fmu_state_to_bytes", slave_tuple(inst->link.py, 1, saved->state), &bytes) != fmi2OK)
        return NULL;
    if (inst->link.py->PyBytes_AsStringAndSize(bytes, &data, &length) != 0) {
        inst->link.py->Py_DecRef(bytes);
        (fmi2Status)slave_failure(&inst->link, function);
        return NULL;
    }
    return bytes;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *inst = (Instance *)c;
    const SavedState *saved;
    PyObject *bytes;
    char *data;
    ssize_t length = 0;
    fmi2Status status = fmi2Error;
    int gil;
    if (check_call(inst, "fmi2SerializedFMUstateSize", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!(saved = our_state(inst, "fmi2SerializedFMUstateSize", FMUstate))) return fmi2Error;
    if (!size) {
        log_text(inst, fmi2Error, "fmi2SerializedFMUstateSize: size is NULL");
        return fmi2Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if ((bytes = state_bytes(inst, "fmi2SerializedFMUstateSize", saved)) != NULL) {
        inst->link.py->PyBytes_AsStringAndSize(bytes, &data, &length);
        *size = (size_t)length;
        inst->link.py->Py_DecRef(bytes);
        status = fmi2OK;
    }
    status = (fmi2Status)slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    return status;
}

/* The slave's own bytes (armcosim's: the state as JSON), as pythonfmu serializes it. */
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *inst = (Instance *)c;
    const SavedState *saved;
    PyObject *bytes;
    char *data;
    ssize_t length = 0;
    fmi2Status status = fmi2Error;
    int gil;
    if (check_call(inst, "fmi2SerializeFMUstate", PHASE_ANY) != fmi2OK) return fmi2Error;
    if (!(saved = our_state(inst, "fmi2SerializeFMUstate", FMUstate))) return fmi2Error;
    if (!serializedState) {
        log_text(inst, fmi2Error, "fmi2SerializeFMUstate: serializedState is NULL");
        return fmi2Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    if ((bytes = state_bytes(inst, "fmi2SerializeFMUstate", saved)) != NULL) {
        inst->link.py->PyBytes_AsStringAndSize(bytes, &data, &length);
        if (size < (size_t)length) {
            log_format(inst, fmi2Error, "fmi2SerializeFMUstate: the buffer has %lu bytes, the state needs %lu",
                       (unsigned long)size, (unsigned long)length);
        } else {
            memcpy(serializedState, data, (size_t)length);
            status = fmi2OK;
        }
        inst->link.py->Py_DecRef(bytes);
    }
    status = (fmi2Status)slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    return status;
}

/* Any bytes: the slave reads them (a state it cannot read is refused when it is set). */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    PyObject *state = NULL;
    fmi2Status status;
    int gil;
    if (check_call(inst, "fmi2DeSerializeFMUstate", PHASE_ANY & ~PHASE_ERROR) != fmi2OK) return fmi2Error;
    if (!serializedState || !FMUstate) {
        log_text(inst, fmi2Error, "fmi2DeSerializeFMUstate: serializedState or FMUstate is NULL");
        return fmi2Error;
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = (fmi2Status)slave_call(&inst->link, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes",
                        slave_tuple(inst->link.py, 1, inst->link.py->PyBytes_FromStringAndSize(serializedState, (ssize_t)size)),
                        &state);
    status = (fmi2Status)slave_settle(&inst->link, status);
    if (status < fmi2Error)
        status = new_saved(inst, "fmi2DeSerializeFMUstate", state, FMUstate);
    else if (state)
        inst->link.py->Py_DecRef(state);
    inst->link.py->PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    log_text((Instance *)c, fmi2Error, "fmi2GetDirectionalDerivative: not provided "
             "(providesDirectionalDerivative is false)");
    return fmi2Error;
}

/* ----- co-simulation ---------------------------------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_text((Instance *)c, fmi2Error, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_text((Instance *)c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

/* A refused step: fmi2Discard with fmi2Terminated true, logged with status discard in logStepRefused
 * (the slave logs its own refusals there; this is the wrapper's own, after an error it reported). */
static fmi2Status refuse_step(Instance *inst, const char *message) {
    inst->link.failed = 1;
    emit(inst, fmi2Discard, "logStepRefused", message, 0);
    inst->phase = PHASE_STEP_FAILED;
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    char message[MESSAGE_SIZE], t_text[40];
    PyObject *done = NULL;
    fmi2Status status;
    int gil, stepped = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (check_call(inst, "fmi2DoStep", PHASE_STEP_COMPLETE | PHASE_STEP_FAILED) != fmi2OK) return fmi2Error;
    if (glue_step_problem(currentCommunicationPoint, communicationStepSize, message, sizeof message) != 0) {
        log_format(inst, fmi2Error, "fmi2DoStep: %s", message);
        return fmi2Error;
    }
    if (inst->link.failed) {
        py_repr(currentCommunicationPoint, t_text, sizeof t_text);
        snprintf(message, sizeof message, "step at t = %s refused: an earlier error stopped this instance", t_text);
        return refuse_step(inst, message);
    }
    gil = inst->link.py->PyGILState_Ensure();
    status = (fmi2Status)slave_call(&inst->link, "fmi2DoStep", "do_step",
                        slave_tuple(inst->link.py, 2, inst->link.py->PyFloat_FromDouble(currentCommunicationPoint),
                                 inst->link.py->PyFloat_FromDouble(communicationStepSize)), &done);
    if (status == fmi2OK) {
        stepped = inst->link.py->PyObject_IsTrue(done);
        if (stepped < 0) status = (fmi2Status)slave_failure(&inst->link, "fmi2DoStep");
        inst->link.py->Py_DecRef(done);
    }
    if (status == fmi2OK && !stepped) status = fmi2Discard;           /* the slave refused: it logged why */
    status = (fmi2Status)slave_settle(&inst->link, status);
    inst->link.py->PyGILState_Release(gil);
    if (status <= fmi2Warning) {
        inst->phase = PHASE_STEP_COMPLETE;
        inst->last_successful_time = currentCommunicationPoint + communicationStepSize;
    } else {
        inst->link.failed = 1;
        inst->phase = PHASE_STEP_FAILED;
    }
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (check_call(inst, "fmi2CancelStep", PHASE_STEP_COMPLETE) != fmi2OK) return fmi2Error;
    log_text(inst, fmi2Error, "fmi2CancelStep: doStep always completes synchronously");
    return fmi2Error;
}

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
        *value = inst->phase == PHASE_STEP_FAILED ? fmi2Discard : fmi2OK;
        return fmi2OK;
    }
    log_text(inst, fmi2Discard, "fmi2GetStatus: only fmi2DoStepStatus is provided");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (check_status_call(inst, "fmi2GetRealStatus", value) != fmi2OK) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->last_successful_time;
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
        *value = inst->link.failed ? fmi2True : fmi2False;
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
