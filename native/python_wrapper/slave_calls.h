/* What the FMI 2.0 and FMI 3.0 wrappers (fmi2_python.c, fmi3_python.c) share: one Python slave
 * object of the FMU's script, the calls of its methods with the GIL held, its log queue handed to
 * the host, exceptions turned into messages.  Statuses are the standard's numbers, the same in both
 * versions (0 OK, 1 warning, 2 discard, 3 error, 4 fatal). */
#ifndef ARMCOSIM_SLAVE_CALLS_H
#define ARMCOSIM_SLAVE_CALLS_H

#include <stddef.h>

#include "python_host.h"

enum { SLAVE_OK = 0, SLAVE_WARNING = 1, SLAVE_DISCARD = 2, SLAVE_ERROR = 3, SLAVE_FATAL = 4 };
#define SLAVE_MESSAGE_SIZE 2048

/* Hands a message to the host's logger; `from_slave`: the slave's own text (for FMI 2.0 already
 * escaped as a printf format), else the wrapper's. */
typedef void (*SlaveEmit)(void *owner, int status, const char *category, const char *text, int from_slave);

typedef struct {
    const PythonApi *py;
    PyObject *slave_class, *slave, *log_queue;
    PyObject *strings;                  /* the last string get's values: the host reads them till the next call */
    SlaveEmit emit;
    void *owner;
    int failed;                         /* an error was reported: every later step is refused */
} SlaveLink;

/* The category of a message of `status` without one of its own. */
const char *slave_category(int status);
/* A message of the wrapper's; an error stops the instance. */
void slave_log(SlaveLink *link, int status, const char *text);
void slave_logf(SlaveLink *link, int status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The slave's module imported (the resources folder put on sys.path once) and its class taken. */
int slave_load_class(SlaveLink *link, const char *resources, const WrapperSettings *settings);
/* A new slave object: its class called with instance_name, resources and visible, as pythonfmu does;
 * SLAVE_OK or SLAVE_ERROR (the exception logged, no slave).  The GIL is held by the caller. */
int slave_make(SlaveLink *link, const char *function, const char *name, const char *resources, int visible);
/* The slave and what hangs on it released (the GIL held). */
void slave_drop(SlaveLink *link);

/* slave.<method>(arguments) (a tuple, stolen; NULL: none): SLAVE_OK with *result (if given) the new
 * reference, or SLAVE_ERROR with the exception logged.  The GIL is held by the caller. */
int slave_call(SlaveLink *link, const char *function, const char *method, PyObject *arguments, PyObject **result);
/* The exception being raised, logged as an error of `function`: SLAVE_ERROR. */
int slave_failure(SlaveLink *link, const char *function);
/* The status of a finished call: the worse of `status` and what the slave logged (its log queue
 * handed to the host and emptied; a logged discard counts only for a step). */
int slave_settle(SlaveLink *link, int status);

/* A tuple of `count` new references (stolen), or NULL. */
PyObject *slave_tuple(const PythonApi *py, int count, ...);
/* A list of value references. */
PyObject *slave_references(const PythonApi *py, const unsigned int vr[], size_t count);
/* None or a float. */
PyObject *slave_optional_float(const PythonApi *py, int defined, double value);

/* Where the restored slave's run is: an armcosim slave's `initialized`, `failed` and `next_time` (an
 * FMI 3.0 slave's inner FMI 2.0 slave's): 0 with the three written, or -1 when it has none. */
int slave_read_run(SlaveLink *link, int *initialized, int *failed, double *next_time);

#endif
