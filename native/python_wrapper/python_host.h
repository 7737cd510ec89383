/* The CPython that runs a Python FMU's slave, reached without linking libpython.
 *
 * The wrapper library links no libpython: inside a Python host (fmpy, libcosimpy, ecospy) the
 * interpreter's symbols are already in the process and are used as they are; in a host with no
 * Python, the libpython recorded at build time is loaded with RTLD_GLOBAL (its extension modules,
 * numpy's too, resolve against it), started once (Py_InitializeEx(0): no signal handlers of
 * Python's in the host), given the site-packages folders of the Python that built the FMU, and its
 * GIL released; it is never finalised (numpy cannot be initialised twice in one process).  Every
 * call into Python takes the GIL with PyGILState_Ensure and gives it back with PyGILState_Release.
 *
 * The functions are looked up with dlsym into one table per process (`python_api`), filled by
 * the first instance under a mutex: the interpreter is one per process, so this is the only state the wrapper
 * keeps outside its instances. */
#ifndef ARMCOSIM_PYTHON_HOST_H
#define ARMCOSIM_PYTHON_HOST_H

#include <stddef.h>
#include <sys/types.h>

typedef struct _object PyObject;         /* opaque: no Python header is needed to build the wrapper */

#define PYTHON_FUNCTIONS(X)                                                              \
    X(int, Py_IsInitialized, (void))                                                     \
    X(void, Py_InitializeEx, (int))                                                      \
    X(void *, PyEval_SaveThread, (void))                                                 \
    X(int, PyGILState_Ensure, (void))                                                    \
    X(void, PyGILState_Release, (int))                                                   \
    X(PyObject *, PyImport_ImportModule, (const char *))                                 \
    X(PyObject *, PyObject_GetAttrString, (PyObject *, const char *))                    \
    X(PyObject *, PyObject_Call, (PyObject *, PyObject *, PyObject *))                   \
    X(PyObject *, PyObject_Str, (PyObject *))                                            \
    X(int, PyObject_IsTrue, (PyObject *))                                                \
    X(int, PyObject_IsInstance, (PyObject *, PyObject *))                                \
    X(PyObject *, PyTuple_New, (ssize_t))                                                \
    X(int, PyTuple_SetItem, (PyObject *, ssize_t, PyObject *))                           \
    X(PyObject *, PyDict_New, (void))                                                    \
    X(int, PyDict_SetItemString, (PyObject *, const char *, PyObject *))                 \
    X(int, PyDict_Next, (PyObject *, ssize_t *, PyObject **, PyObject **))               \
    X(PyObject *, PyList_New, (ssize_t))                                                 \
    X(int, PyList_SetItem, (PyObject *, ssize_t, PyObject *))                            \
    X(int, PyList_Insert, (PyObject *, ssize_t, PyObject *))                             \
    X(int, PyList_SetSlice, (PyObject *, ssize_t, ssize_t, PyObject *))                  \
    X(ssize_t, PySequence_Size, (PyObject *))                                            \
    X(PyObject *, PySequence_GetItem, (PyObject *, ssize_t))                             \
    X(int, PySequence_Contains, (PyObject *, PyObject *))                                \
    X(PyObject *, PyLong_FromUnsignedLong, (unsigned long))                              \
    X(PyObject *, PyLong_FromLong, (long))                                               \
    X(long, PyLong_AsLong, (PyObject *))                                                 \
    X(PyObject *, PyFloat_FromDouble, (double))                                          \
    X(double, PyFloat_AsDouble, (PyObject *))                                            \
    X(PyObject *, PyBool_FromLong, (long))                                               \
    X(PyObject *, PyUnicode_FromString, (const char *))                                  \
    X(const char *, PyUnicode_AsUTF8AndSize, (PyObject *, ssize_t *))                    \
    X(PyObject *, PyBytes_FromStringAndSize, (const char *, ssize_t))                    \
    X(int, PyBytes_AsStringAndSize, (PyObject *, char **, ssize_t *))                    \
    X(PyObject *, PyErr_Occurred, (void))                                                \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **))                        \
    X(void, PyErr_NormalizeException, (PyObject **, PyObject **, PyObject **))           \
    X(void, PyErr_Clear, (void))                                                         \
    X(void, Py_IncRef, (PyObject *))                                                     \
    X(void, Py_DecRef, (PyObject *))

typedef struct {
#define X(result, name, arguments) result (*name) arguments;
    PYTHON_FUNCTIONS(X)
#undef X
    PyObject *none;                       /* Py_None (_Py_NoneStruct) */
} PythonApi;

/* What armcosim's builder recorded for the FMU in resources/armcosim_wrapper.txt. */
#define WRAPPER_SETTINGS_FILE "armcosim_wrapper.txt"
#define WRAPPER_TEXT_SIZE 4096
#define WRAPPER_SITE_DIRS 8
typedef struct {
    char guid[128];                       /* the modelDescription's guid / instantiationToken */
    char module[256];                     /* the slave script's module (resources/slavemodule.txt) */
    char class_name[256];                 /* the slave class in it: the model identifier */
    char libpython[WRAPPER_TEXT_SIZE];    /* the libpython of the Python that built the FMU */
    char site_dirs[WRAPPER_SITE_DIRS][WRAPPER_TEXT_SIZE];   /* its site-packages folders */
    int site_dir_count;
} WrapperSettings;

/* The local folder of a file: URI (file:///a/b, file:/a/b, file://localhost/a/b, %-escapes) in
 * `path`: 0, or -1 when it is no such URI or does not fit. */
int wrapper_resource_folder(const char *uri, char *path, size_t size);

/* Read <resources>/armcosim_wrapper.txt: 0, or -1 with the reason in `problem`. */
int wrapper_read_settings(const char *resources, WrapperSettings *settings, char *problem, size_t size);

/* The interpreter, found or started (once per process): its table, or NULL with the reason in
 * `problem`.  The caller takes the GIL through the table for every call into Python. */
const PythonApi *wrapper_python(const WrapperSettings *settings, char *problem, size_t size);

/* The Python exception being raised, cleared, as "Type: message" in `text` (nothing if none). */
void wrapper_exception_text(const PythonApi *py, char *text, size_t size);

/* object.name(*arguments) (arguments: a tuple, stolen; NULL for none); a new reference, or NULL with
 * the exception set. */
PyObject *wrapper_call_method(const PythonApi *py, PyObject *object, const char *name, PyObject *arguments);

#endif
