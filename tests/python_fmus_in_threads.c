/* A C host with no Python of its own: the FMI 2.0 Python FMUs given on the command line, each
 * instantiated, initialised, stepped 100 times and freed in a thread of its own, all threads started
 * at once (tests/test_python_fmu_wrapper.py).  Prints "<steps> <the Real OUTPUT_VR after them>" per FMU,
 * as a hex float.
 *
 *   python_fmus_in_threads LIBRARY.so GUID RESOURCE_URI OUTPUT_VR [LIBRARY.so GUID RESOURCE_URI OUTPUT_VR ...] */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define MAX_FMUS 8

typedef struct {
    const char *library, *guid, *resources;
    fmi2ValueReference vr;
    int steps;
    double output;
    const char *problem;
} Job;

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)c;
    if (s > fmi2Warning) fprintf(stderr, "%s: %s\n", n, m);
}

static void *run(void *argument) {
    Job *job = (Job *)argument;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    void *lib = dlopen(job->library, RTLD_NOW | RTLD_LOCAL);
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *leave;
    fmi2DoStepTYPE *step;
    fmi2GetRealTYPE *get;
    fmi2FreeInstanceTYPE *release;
    fmi2Component c;
    if (!lib) { job->problem = "dlopen failed"; return NULL; }
    *(void **)&instantiate = dlsym(lib, "fmi2Instantiate");
    *(void **)&setup = dlsym(lib, "fmi2SetupExperiment");
    *(void **)&enter = dlsym(lib, "fmi2EnterInitializationMode");
    *(void **)&leave = dlsym(lib, "fmi2ExitInitializationMode");
    *(void **)&step = dlsym(lib, "fmi2DoStep");
    *(void **)&get = dlsym(lib, "fmi2GetReal");
    *(void **)&release = dlsym(lib, "fmi2FreeInstance");
    c = instantiate("thread", fmi2CoSimulation, job->guid, job->resources, &callbacks, fmi2False, fmi2False);
    if (!c) { job->problem = "fmi2Instantiate failed"; return NULL; }
    if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || enter(c) != fmi2OK || leave(c) != fmi2OK) {
        job->problem = "initialisation failed";
        return NULL;
    }
    for (job->steps = 0; job->steps < 100; job->steps++)
        if (step(c, job->steps * 0.001, 0.001, fmi2True) != fmi2OK) break;
    if (get(c, &job->vr, 1, &job->output) != fmi2OK) job->problem = "fmi2GetReal failed";
    release(c);
    return NULL;
}

int main(int argc, char **argv) {
    pthread_t threads[MAX_FMUS];
    Job jobs[MAX_FMUS];
    int n = (argc - 1) / 4, i, failed = 0;
    if (argc < 5 || (argc - 1) % 4 || n > MAX_FMUS) {
        fprintf(stderr, "usage: python_fmus_in_threads LIBRARY.so GUID RESOURCE_URI OUTPUT_VR ...\n");
        return 2;
    }
    for (i = 0; i < n; i++) {
        memset(&jobs[i], 0, sizeof jobs[i]);
        jobs[i].library = argv[1 + 4 * i];
        jobs[i].guid = argv[2 + 4 * i];
        jobs[i].resources = argv[3 + 4 * i];
        jobs[i].vr = (fmi2ValueReference)strtoul(argv[4 + 4 * i], NULL, 10);
        pthread_create(&threads[i], NULL, run, &jobs[i]);
    }
    for (i = 0; i < n; i++) pthread_join(threads[i], NULL);
    for (i = 0; i < n; i++) {
        if (jobs[i].problem) { fprintf(stderr, "%s: %s\n", jobs[i].library, jobs[i].problem); failed = 1; }
        else printf("%d %a\n", jobs[i].steps, jobs[i].output);
    }
    fflush(stdout);
    return failed ? 1 : 0;
}
