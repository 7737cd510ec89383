/* A plain C host for an armcosim native co-simulation FMU: no Python anywhere.
 *
 *   c_host LIBRARY.so run TABLE     step the FMU with the inputs of TABLE, print every output
 *   c_host LIBRARY.so cycles N GUID [VR VALUE]
 *                                   instantiate, (set Integer VR to VALUE,) initialise, step, save and
 *                                   restore the state, and free, N times (for a memory checker)
 *
 * TABLE (text; numbers as C99 hex floats, exact): the GUID; the count and value references of the
 * Integer parameters to set, then their values; the same for Real inputs and Real outputs; the
 * step size; the number of steps; then one row of input values per step.  `run` prints one line
 * per communication point (t_0 .. t_N) with every output as a hex float, and the FMU's messages
 * on stderr.  Exit status 0 on success.
 *
 * The FMU's resources folder is passed as fmuResourceLocation when LIBRARY.so sits in an unpacked FMU
 * (LIBRARY/../../resources is a folder: a Python FMU needs it), else "" (a native FMU needs none).
 */
#define _XOPEN_SOURCE 700                 /* realpath */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_VARIABLES 64

typedef struct {
    void *library;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
} Api;

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)environment;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *symbol(void *library, const char *name) {
    void *found = dlsym(library, name);
    if (!found) {
        fprintf(stderr, "c_host: %s not found: %s\n", name, dlerror());
        exit(3);
    }
    return found;
}

static void load(const char *path, Api *api) {
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "c_host: cannot load %s: %s\n", path, dlerror());
        exit(3);
    }
    api->library = library;
    *(void **)&api->instantiate = symbol(library, "fmi2Instantiate");
    *(void **)&api->free_instance = symbol(library, "fmi2FreeInstance");
    *(void **)&api->setup_experiment = symbol(library, "fmi2SetupExperiment");
    *(void **)&api->enter_initialization = symbol(library, "fmi2EnterInitializationMode");
    *(void **)&api->exit_initialization = symbol(library, "fmi2ExitInitializationMode");
    *(void **)&api->terminate = symbol(library, "fmi2Terminate");
    *(void **)&api->set_real = symbol(library, "fmi2SetReal");
    *(void **)&api->get_real = symbol(library, "fmi2GetReal");
    *(void **)&api->set_integer = symbol(library, "fmi2SetInteger");
    *(void **)&api->do_step = symbol(library, "fmi2DoStep");
    *(void **)&api->get_state = symbol(library, "fmi2GetFMUstate");
    *(void **)&api->set_state = symbol(library, "fmi2SetFMUstate");
    *(void **)&api->free_state = symbol(library, "fmi2FreeFMUstate");
}

static void check(fmi2Status status, const char *what) {
    if (status > fmi2Warning) {
        fprintf(stderr, "c_host: %s returned status %d\n", what, (int)status);
        exit(4);
    }
}

static double read_double(FILE *in) {
    char text[64];
    if (fscanf(in, "%63s", text) != 1) {
        fprintf(stderr, "c_host: the table ends early\n");
        exit(2);
    }
    return strtod(text, NULL);
}

static long read_count(FILE *in, long limit) {
    long n;
    if (fscanf(in, "%ld", &n) != 1 || n < 0 || n > limit) {
        fprintf(stderr, "c_host: bad count in the table\n");
        exit(2);
    }
    return n;
}

/* "file://<the unpacked FMU's resources folder>" beside LIBRARY (binaries/<platform>/LIBRARY), or "". */
static void resource_location(const char *library, char *uri, size_t size) {
    char path[4096], folder[4096];
    const char *slash = strrchr(library, '/');
    uri[0] = '\0';
    if (!slash || (size_t)(slash - library) + 20 > sizeof path) return;
    snprintf(path, sizeof path, "%.*s/../../resources", (int)(slash - library), library);
    if (realpath(path, folder)) snprintf(uri, size, "file://%s", folder);
}

static int run(const Api *api, const char *table_path, const char *resources) {
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference int_vr[MAX_VARIABLES], in_vr[MAX_VARIABLES], out_vr[MAX_VARIABLES];
    fmi2Integer int_value[MAX_VARIABLES];
    fmi2Real inputs[MAX_VARIABLES], outputs[MAX_VARIABLES], h;
    char guid[128];
    long n_int, n_in, n_out, steps, i, k;
    fmi2Component c;
    FILE *in = fopen(table_path, "r");
    if (!in || fscanf(in, "%127s", guid) != 1) {
        fprintf(stderr, "c_host: cannot read %s\n", table_path);
        return 2;
    }
    n_int = read_count(in, MAX_VARIABLES);
    for (i = 0; i < n_int; i++) int_vr[i] = (fmi2ValueReference)read_count(in, 1000000);
    for (i = 0; i < n_int; i++) int_value[i] = (fmi2Integer)read_count(in, 1000000);
    n_in = read_count(in, MAX_VARIABLES);
    for (i = 0; i < n_in; i++) in_vr[i] = (fmi2ValueReference)read_count(in, 1000000);
    n_out = read_count(in, MAX_VARIABLES);
    for (i = 0; i < n_out; i++) out_vr[i] = (fmi2ValueReference)read_count(in, 1000000);
    h = read_double(in);
    steps = read_count(in, 100000000);
    c = api->instantiate("c_host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "c_host: fmi2Instantiate failed\n");
        return 4;
    }
    check(api->set_integer(c, int_vr, (size_t)n_int, int_value), "fmi2SetInteger");
    check(api->setup_experiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    check(api->enter_initialization(c), "fmi2EnterInitializationMode");
    check(api->exit_initialization(c), "fmi2ExitInitializationMode");
    for (k = 0; k <= steps; k++) {
        check(api->get_real(c, out_vr, (size_t)n_out, outputs), "fmi2GetReal");
        for (i = 0; i < n_out; i++) printf(i ? " %a" : "%a", outputs[i]);
        putchar('\n');
        if (k == steps) break;
        for (i = 0; i < n_in; i++) inputs[i] = read_double(in);
        check(api->set_real(c, in_vr, (size_t)n_in, inputs), "fmi2SetReal");
        check(api->do_step(c, (double)k * h, h, fmi2True), "fmi2DoStep");
    }
    check(api->terminate(c), "fmi2Terminate");
    api->free_instance(c);
    fclose(in);
    return 0;
}

static int cycles(const Api *api, const char *resources, long count, const char *guid, int set_integer,
                  fmi2ValueReference vr, fmi2Integer value) {
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    long k;
    int j;
    for (k = 0; k < count; k++) {
        fmi2FMUstate state = NULL;
        fmi2Component c = api->instantiate("cycle", fmi2CoSimulation, guid, resources, &callbacks, fmi2False,
                                           fmi2False);
        if (!c) return 4;
        if (set_integer) check(api->set_integer(c, &vr, 1, &value), "fmi2SetInteger");
        check(api->setup_experiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
        check(api->enter_initialization(c), "fmi2EnterInitializationMode");
        check(api->exit_initialization(c), "fmi2ExitInitializationMode");
        for (j = 0; j < 3; j++) check(api->do_step(c, j * 0.001, 0.001, fmi2True), "fmi2DoStep");
        check(api->get_state(c, &state), "fmi2GetFMUstate");
        check(api->do_step(c, 0.003, 0.001, fmi2True), "fmi2DoStep");
        check(api->set_state(c, state), "fmi2SetFMUstate");
        check(api->free_state(c, &state), "fmi2FreeFMUstate");
        check(api->terminate(c), "fmi2Terminate");
        api->free_instance(c);
    }
    printf("%ld cycles\n", count);
    return 0;
}

int main(int argc, char **argv) {
    Api api;
    char resources[4200] = "";
    int code;
    if (argc >= 2) resource_location(argv[1], resources, sizeof resources);
    if (argc >= 4 && strcmp(argv[2], "run") == 0) {
        load(argv[1], &api);
        code = run(&api, argv[3], resources);
        dlclose(api.library);
        return code;
    }
    if (argc >= 5 && strcmp(argv[2], "cycles") == 0) {
        load(argv[1], &api);
        code = cycles(&api, resources, strtol(argv[3], NULL, 10), argv[4], argc >= 7,
                      argc >= 7 ? (fmi2ValueReference)strtoul(argv[5], NULL, 10) : 0,
                      argc >= 7 ? (fmi2Integer)strtol(argv[6], NULL, 10) : 0);
        dlclose(api.library);
        return code;
    }
    fprintf(stderr, "usage: c_host LIBRARY.so run TABLE | c_host LIBRARY.so cycles N GUID\n");
    return 2;
}
