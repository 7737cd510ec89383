/* A plain C host for benchmarks/bench_python_fmu_cycles.py: instantiate, initialise, step 10 times, terminate and
 * free one FMI 2.0 FMU N times in one process; print the resident memory after 100 cycles and at the end. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)n; (void)c;
    if (s > fmi2Warning) fprintf(stderr, "FMU: %s\n", m);
}

static long resident_kib(void) {
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f || fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = -1;
    if (f) fclose(f);
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 2; }

int main(int argc, char **argv) {
    void *lib;
    long n, k, warm = 100, start = 0;
    int j;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    if (argc != 5) { fprintf(stderr, "usage: cycle_host LIB.so GUID RESOURCE_URI N\n"); return 2; }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2DoStep) LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    n = strtol(argv[4], NULL, 10);
    for (k = 0; k < n; k++) {
        fmi2Component c;
        if (k == warm) start = resident_kib();
        c = fmi2Instantiate("cycle", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2False);
        if (!c) { fprintf(stderr, "no instance at cycle %ld\n", k); return 3; }
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        for (j = 0; j < 10; j++) fmi2DoStep(c, j * 0.001, 0.001, fmi2True);
        fmi2Terminate(c);
        fmi2FreeInstance(c);
    }
    printf("%ld cycles: %ld KiB after %ld, %ld KiB at the end: %.2f KiB per cycle\n", n, start, warm, resident_kib(),
           (double)(resident_kib() - start) / (double)(n - warm));
    fflush(stdout);
    _exit(0);            /* pythonfmu's exit-time finalizer can abort a normal exit (docs/other-tools.md) */
}
