/* One Python slave of a Python FMU, for both FMI versions (slave_calls.h). */
#include "slave_calls.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *slave_category(int status) {
    switch (status) {
    case SLAVE_OK: return "logAll";
    case SLAVE_WARNING: return "logStatusWarning";
    case SLAVE_DISCARD: return "logStatusDiscard";
    case SLAVE_ERROR: return "logStatusError";
    default: return "logStatusFatal";
    }
}

void slave_log(SlaveLink *link, int status, const char *text) {
    if (status >= SLAVE_ERROR) link->failed = 1;
    link->emit(link->owner, status, slave_category(status), text, 0);
}

void slave_logf(SlaveLink *link, int status, const char *format, ...) {
    char text[SLAVE_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    slave_log(link, status, text);
}

int slave_failure(SlaveLink *link, const char *function) {
    char text[SLAVE_MESSAGE_SIZE];
    wrapper_exception_text(link->py, text, sizeof text);
    slave_logf(link, SLAVE_ERROR, "%s: the slave raised %s", function, text[0] ? text : "an exception");
    return SLAVE_ERROR;
}

/* Every message of the slave's log queue to the host, the queue emptied; the worst status among them. */
static int drain_log(SlaveLink *link) {
    const PythonApi *py = link->py;
    int worst = SLAVE_OK;
    ssize_t i, count;
    if (!link->log_queue) return SLAVE_OK;
    count = py->PySequence_Size(link->log_queue);
    for (i = 0; i < count; i++) {
        PyObject *message = py->PySequence_GetItem(link->log_queue, i);
        PyObject *status = message ? py->PyObject_GetAttrString(message, "status") : NULL;
        PyObject *category = message ? py->PyObject_GetAttrString(message, "category") : NULL;
        PyObject *text = message ? py->PyObject_GetAttrString(message, "msg") : NULL;
        long level = status ? py->PyLong_AsLong(status) : -1;
        const char *category_text = category && category != py->none ? py->PyUnicode_AsUTF8AndSize(category, NULL)
                                                                       : NULL;
        const char *message_text = text ? py->PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
        if (py->PyErr_Occurred()) py->PyErr_Clear();
        if (level < SLAVE_OK || level > SLAVE_FATAL) level = SLAVE_ERROR;
        if (message_text) {
            link->emit(link->owner, (int)level, category_text ? category_text : slave_category((int)level),
                       message_text, 1);
            if (level > worst) worst = (int)level;
        }
        if (message) py->Py_DecRef(message);
        if (status) py->Py_DecRef(status);
        if (category) py->Py_DecRef(category);
        if (text) py->Py_DecRef(text);
    }
    if (count > 0 && py->PyList_SetSlice(link->log_queue, 0, count, NULL) != 0) py->PyErr_Clear();
    if (count < 0) py->PyErr_Clear();
    if (worst >= SLAVE_ERROR) link->failed = 1;
    return worst;
}

int slave_settle(SlaveLink *link, int status) {
    int logged = drain_log(link);
    if (logged == SLAVE_DISCARD && status == SLAVE_OK) logged = SLAVE_OK;      /* a discard is a step's answer */
    return logged > status ? logged : status;
}

int slave_call(SlaveLink *link, const char *function, const char *method, PyObject *arguments, PyObject **result) {
    PyObject *returned;
    if (!link->slave) {                                  /* a failed reset left none */
        if (arguments) link->py->Py_DecRef(arguments);
        slave_logf(link, SLAVE_ERROR, "%s: the instance has no slave (its reset failed)", function);
        return SLAVE_ERROR;
    }
    returned = wrapper_call_method(link->py, link->slave, method, arguments);
    if (!returned) return slave_failure(link, function);
    if (result) *result = returned;
    else link->py->Py_DecRef(returned);
    return SLAVE_OK;
}

PyObject *slave_tuple(const PythonApi *py, int count, ...) {
    PyObject *tuple = py->PyTuple_New(count);
    va_list items;
    int i;
    va_start(items, count);
    for (i = 0; i < count; i++) {
        PyObject *item = va_arg(items, PyObject *);
        if (tuple) py->PyTuple_SetItem(tuple, i, item);
        else if (item) py->Py_DecRef(item);
    }
    va_end(items);
    return tuple;
}

PyObject *slave_references(const PythonApi *py, const unsigned int vr[], size_t count) {
    PyObject *list = py->PyList_New((ssize_t)count);
    size_t i;
    if (!list) return NULL;
    for (i = 0; i < count; i++) py->PyList_SetItem(list, (ssize_t)i, py->PyLong_FromUnsignedLong(vr[i]));
    return list;
}

PyObject *slave_optional_float(const PythonApi *py, int defined, double value) {
    if (defined) return py->PyFloat_FromDouble(value);
    py->Py_IncRef(py->none);
    return py->none;
}

int slave_load_class(SlaveLink *link, const char *resources, const WrapperSettings *settings) {
    const PythonApi *py = link->py;
    PyObject *sys = py->PyImport_ImportModule("sys"), *path = sys ? py->PyObject_GetAttrString(sys, "path") : NULL;
    PyObject *folder = py->PyUnicode_FromString(resources), *module = NULL;
    int ok = path && folder;
    if (ok && py->PySequence_Contains(path, folder) != 1) ok = py->PyList_Insert(path, 0, folder) == 0;
    if (ok) ok = (module = py->PyImport_ImportModule(settings->module)) != NULL;
    if (ok) ok = (link->slave_class = py->PyObject_GetAttrString(module, settings->class_name)) != NULL;
    if (module) py->Py_DecRef(module);
    if (folder) py->Py_DecRef(folder);
    if (path) py->Py_DecRef(path);
    if (sys) py->Py_DecRef(sys);
    return ok ? 0 : -1;
}

int slave_make(SlaveLink *link, const char *function, const char *name, const char *resources, int visible) {
    const PythonApi *py = link->py;
    PyObject *arguments = py->PyTuple_New(0), *keywords = py->PyDict_New();
    PyObject *name_object = py->PyUnicode_FromString(name), *folder = py->PyUnicode_FromString(resources);
    PyObject *visible_object = py->PyBool_FromLong(visible);
    int ok = arguments && keywords && name_object && folder && visible_object
             && py->PyDict_SetItemString(keywords, "instance_name", name_object) == 0
             && py->PyDict_SetItemString(keywords, "resources", folder) == 0
             && py->PyDict_SetItemString(keywords, "visible", visible_object) == 0;
    if (ok) link->slave = py->PyObject_Call(link->slave_class, arguments, keywords);
    if (arguments) py->Py_DecRef(arguments);
    if (keywords) py->Py_DecRef(keywords);
    if (name_object) py->Py_DecRef(name_object);
    if (folder) py->Py_DecRef(folder);
    if (visible_object) py->Py_DecRef(visible_object);
    if (!link->slave) return slave_failure(link, function);
    link->log_queue = py->PyObject_GetAttrString(link->slave, "log_queue");
    if (!link->log_queue) {
        int status = slave_failure(link, function);
        slave_drop(link);
        return status;
    }
    return SLAVE_OK;
}

void slave_drop(SlaveLink *link) {
    const PythonApi *py = link->py;
    if (link->strings) py->Py_DecRef(link->strings);
    if (link->log_queue) py->Py_DecRef(link->log_queue);
    if (link->slave) py->Py_DecRef(link->slave);
    link->strings = link->log_queue = link->slave = NULL;
}

int slave_read_run(SlaveLink *link, int *initialized, int *failed, double *next_time) {
    const PythonApi *py = link->py;
    PyObject *inner = py->PyObject_GetAttrString(link->slave, "inner");     /* an FMI 3.0 slave's FMI 2.0 one */
    PyObject *owner = inner ? inner : link->slave;
    PyObject *stepping, *stopped, *time;
    int done = -1;
    if (!inner) py->PyErr_Clear();
    stepping = py->PyObject_GetAttrString(owner, "initialized");
    stopped = py->PyObject_GetAttrString(owner, "failed");
    time = py->PyObject_GetAttrString(owner, "next_time");
    if (stepping && stopped && time) {
        double t = py->PyFloat_AsDouble(time);
        int a = py->PyObject_IsTrue(stepping), b = py->PyObject_IsTrue(stopped);
        if (a >= 0 && b >= 0 && !py->PyErr_Occurred()) {
            *initialized = a;
            *failed = b;
            *next_time = t;
            done = 0;
        }
    }
    if (py->PyErr_Occurred()) py->PyErr_Clear();
    if (stepping) py->Py_DecRef(stepping);
    if (stopped) py->Py_DecRef(stopped);
    if (time) py->Py_DecRef(time);
    if (inner) py->Py_DecRef(inner);
    return done;
}
