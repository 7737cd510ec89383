/* The CPython that runs a Python FMU's slave (python_host.h). */
#define _GNU_SOURCE 1                    /* RTLD_DEFAULT, flockfile */
#include "python_host.h"

#include <ctype.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libm_versions.h"
/* glibc 2.34 moved dlopen, dlsym and dlerror into libc under a new version; bound to their first one
 * (in libdl before 2.34, which the library links), the binary loads on glibc 2.17 as the native FMUs do. */
#ifdef ARMCOSIM_LIBM_BASE
__asm__(".symver dlopen,dlopen@" ARMCOSIM_LIBM_BASE);
__asm__(".symver dlsym,dlsym@" ARMCOSIM_LIBM_BASE);
__asm__(".symver dlerror,dlerror@" ARMCOSIM_LIBM_BASE);
#endif

static int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    c = (char)tolower((unsigned char)c);
    return c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

int wrapper_resource_folder(const char *uri, char *path, size_t size) {
    const char *p;
    size_t n = 0;
    if (!uri || strncmp(uri, "file:", 5) != 0) return -1;
    p = uri + 5;
    if (strncmp(p, "//localhost/", 12) == 0) p += 11;
    else if (strncmp(p, "///", 3) == 0) p += 2;
    else if (strncmp(p, "//", 2) == 0) return -1;              /* another host's file */
    for (; *p; p++) {
        char c = *p;
        if (c == '%') {
            int high = hex_value(p[1]), low = high < 0 ? -1 : hex_value(p[2]);
            if (low < 0) return -1;
            c = (char)(high * 16 + low);
            p += 2;
        }
        if (n + 1 >= size) return -1;
        path[n++] = c;
    }
    while (n > 1 && path[n - 1] == '/') n--;                    /* "resources/" and "resources" alike */
    path[n] = '\0';
    return n ? 0 : -1;
}

static void copy_text(char *target, size_t size, const char *text) {
    snprintf(target, size, "%s", text);
}

int wrapper_read_settings(const char *resources, WrapperSettings *settings, char *problem, size_t size) {
    char file[WRAPPER_TEXT_SIZE + 64], line[WRAPPER_TEXT_SIZE + 64];
    FILE *f;
    memset(settings, 0, sizeof *settings);
    snprintf(file, sizeof file, "%s/" WRAPPER_SETTINGS_FILE, resources);
    f = fopen(file, "r");
    if (!f) {
        snprintf(problem, size, "cannot read %s", file);
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        char *value = strchr(line, ' ');
        size_t length = strlen(line);
        while (length && (line[length - 1] == '\n' || line[length - 1] == '\r')) line[--length] = '\0';
        if (!value) continue;
        *value++ = '\0';
        if (strcmp(line, "guid") == 0) copy_text(settings->guid, sizeof settings->guid, value);
        else if (strcmp(line, "module") == 0) copy_text(settings->module, sizeof settings->module, value);
        else if (strcmp(line, "class") == 0) copy_text(settings->class_name, sizeof settings->class_name, value);
        else if (strcmp(line, "libpython") == 0) copy_text(settings->libpython, sizeof settings->libpython, value);
        else if (strcmp(line, "sitedir") == 0 && settings->site_dir_count < WRAPPER_SITE_DIRS)
            copy_text(settings->site_dirs[settings->site_dir_count++], WRAPPER_TEXT_SIZE, value);
    }
    fclose(f);
    if (!settings->guid[0] || !settings->module[0] || !settings->class_name[0]) {
        snprintf(problem, size, "%s lacks the guid, module or class line", file);
        return -1;
    }
    return 0;
}

/* ----- the interpreter: one per process ------------------------------------------------------------ */
static PythonApi python_api;
static const PythonApi *python_ready;
static char python_problem[WRAPPER_TEXT_SIZE + 256];
static int python_tried;                          /* set by the first instance, under python_lock */

static int resolve(void *scope) {
#define X(result, name, arguments)                                                             \
    *(void **)(&python_api.name) = dlsym(scope, #name);                                        \
    if (!python_api.name) {                                                                    \
        snprintf(python_problem, sizeof python_problem, "the Python library has no %s", #name); \
        return -1;                                                                             \
    }
    PYTHON_FUNCTIONS(X)
#undef X
    python_api.none = (PyObject *)dlsym(scope, "_Py_NoneStruct");
    if (!python_api.none) {
        snprintf(python_problem, sizeof python_problem, "the Python library has no _Py_NoneStruct");
        return -1;
    }
    return 0;
}

/* The recorded site-packages folders, for an interpreter started here (a host's own Python has its own). */
static void add_site_dirs(const WrapperSettings *settings) {
    PyObject *site = python_api.PyImport_ImportModule("site");
    int i;
    if (!site) {
        python_api.PyErr_Clear();
        return;
    }
    for (i = 0; i < settings->site_dir_count; i++) {
        PyObject *arguments = python_api.PyTuple_New(1);
        PyObject *done;
        python_api.PyTuple_SetItem(arguments, 0, python_api.PyUnicode_FromString(settings->site_dirs[i]));
        done = wrapper_call_method(&python_api, site, "addsitedir", arguments);
        if (done) python_api.Py_DecRef(done);
        else python_api.PyErr_Clear();
    }
    python_api.Py_DecRef(site);
}

static void start_python(const WrapperSettings *settings) {
    void *handle;
    int (*is_initialized)(void);
    void *found = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    *(void **)(&is_initialized) = found;
    if (found && is_initialized()) {              /* a Python host: its interpreter, as it is */
        if (resolve(RTLD_DEFAULT) == 0) python_ready = &python_api;
        return;
    }
    if (found) {                                          /* libpython is loaded but not started */
        handle = RTLD_DEFAULT;
    } else {
        const char *library = getenv("ARMCOSIM_PYTHON_LIBRARY");
        if (!library || !library[0]) library = settings->libpython;
        if (!library[0]) {
            snprintf(python_problem, sizeof python_problem, "no Python in this process and no libpython recorded "
                     "in resources/" WRAPPER_SETTINGS_FILE " (set ARMCOSIM_PYTHON_LIBRARY)");
            return;
        }
        handle = dlopen(library, RTLD_NOW | RTLD_GLOBAL);
        if (!handle) {
            snprintf(python_problem, sizeof python_problem, "cannot load the Python library %s: %s", library,
                     dlerror());
            return;
        }
    }
    if (resolve(handle) != 0) return;
    python_api.Py_InitializeEx(0);
    add_site_dirs(settings);
    python_api.PyEval_SaveThread();                       /* the GIL is taken per call from now on */
    python_ready = &python_api;
}

/* The first instance of this library finds or starts the interpreter; its other instances wait for
 * it.  Each Python FMU of a process carries its own copy of this library (with its own statics), so
 * the start is also held under the one lock every copy shares, the C library's lock of stderr
 * (recursive, process-wide): two FMUs instantiated at once from two threads of a host with no
 * Python must not both start it. */
static pthread_mutex_t python_lock = PTHREAD_MUTEX_INITIALIZER;

const PythonApi *wrapper_python(const WrapperSettings *settings, char *problem, size_t size) {
    pthread_mutex_lock(&python_lock);
    if (!python_tried) {
        flockfile(stderr);
        start_python(settings);
        funlockfile(stderr);
    }
    python_tried = 1;
    pthread_mutex_unlock(&python_lock);
    if (!python_ready) snprintf(problem, size, "%s", python_problem);
    return python_ready;
}

void wrapper_exception_text(const PythonApi *py, char *text, size_t size) {
    PyObject *type = NULL, *value = NULL, *trace = NULL, *name, *message;
    const char *name_text = "exception", *message_text = "";
    text[0] = '\0';
    if (!py->PyErr_Occurred()) return;
    py->PyErr_Fetch(&type, &value, &trace);
    py->PyErr_NormalizeException(&type, &value, &trace);
    name = type ? py->PyObject_GetAttrString(type, "__name__") : NULL;
    if (!name) py->PyErr_Clear();
    message = value ? py->PyObject_Str(value) : NULL;
    if (!message) py->PyErr_Clear();
    if (name && !(name_text = py->PyUnicode_AsUTF8AndSize(name, NULL))) {
        py->PyErr_Clear();
        name_text = "exception";
    }
    if (message && !(message_text = py->PyUnicode_AsUTF8AndSize(message, NULL))) {
        py->PyErr_Clear();
        message_text = "";
    }
    snprintf(text, size, "%s: %s", name_text, message_text);
    if (name) py->Py_DecRef(name);
    if (message) py->Py_DecRef(message);
    if (type) py->Py_DecRef(type);
    if (value) py->Py_DecRef(value);
    if (trace) py->Py_DecRef(trace);
}

PyObject *wrapper_call_method(const PythonApi *py, PyObject *object, const char *name, PyObject *arguments) {
    PyObject *method = py->PyObject_GetAttrString(object, name), *result;
    if (!arguments) arguments = py->PyTuple_New(0);
    if (!method || !arguments) {
        if (method) py->Py_DecRef(method);
        if (arguments) py->Py_DecRef(arguments);
        return NULL;
    }
    result = py->PyObject_Call(method, arguments, NULL);
    py->Py_DecRef(method);
    py->Py_DecRef(arguments);
    return result;
}
