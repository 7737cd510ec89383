/* A C host with no Python of its own for one FMI 3.0 co-simulation FMU (tests/test_python_fmu_wrapper.py):
 * instantiate, initialise from START, step N times by H, then print the Float64 array OUTPUT_VR of
 * SIZE elements as hex floats, one a line; every message of status warning or worse on stderr.
 *
 *   fmi3_c_host LIBRARY.so TOKEN RESOURCE_PATH START H N OUTPUT_VR SIZE */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"

static void logger(fmi3InstanceEnvironment environment, fmi3Status status, fmi3String category, fmi3String message) {
    (void)environment; (void)category;
    if (status > fmi3Warning) fprintf(stderr, "FMU: %s\n", message);
}

#define LOAD(name) name##TYPE *name; *(void **)&name = dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 2; }

int main(int argc, char **argv) {
    void *lib;
    fmi3Instance c;
    fmi3Float64 values[64], start, h;
    fmi3ValueReference vr;
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    long n, k;
    size_t size, i;
    if (argc != 9) { fprintf(stderr, "usage: fmi3_c_host LIBRARY.so TOKEN RESOURCE_PATH START H N OUTPUT_VR SIZE\n"); return 2; }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
        LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3EnterInitializationMode) LOAD(fmi3ExitInitializationMode)
        LOAD(fmi3DoStep) LOAD(fmi3GetFloat64) LOAD(fmi3Terminate) LOAD(fmi3FreeInstance)
        start = strtod(argv[4], NULL);
        h = strtod(argv[5], NULL);
        n = strtol(argv[6], NULL, 10);
        vr = (fmi3ValueReference)strtoul(argv[7], NULL, 10);
        size = (size_t)strtoul(argv[8], NULL, 10);
        if (size > 64) return 2;
        c = fmi3InstantiateCoSimulation("c_host", argv[2], argv[3], fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                        NULL, logger, NULL);
        if (!c) { fprintf(stderr, "no instance\n"); return 3; }
        if (fmi3EnterInitializationMode(c, fmi3False, 0.0, start, fmi3False, 0.0) != fmi3OK
            || fmi3ExitInitializationMode(c) != fmi3OK) { fprintf(stderr, "initialisation failed\n"); return 4; }
        for (k = 0; k < n; k++)
            if (fmi3DoStep(c, start + (double)k * h, h, fmi3True, &event, &terminate, &early, &last) != fmi3OK) {
                fprintf(stderr, "step %ld failed\n", k);
                return 5;
            }
        if (fmi3GetFloat64(c, &vr, 1, values, size) != fmi3OK) { fprintf(stderr, "get failed\n"); return 6; }
        for (i = 0; i < size; i++) printf("%a\n", values[i]);
        fmi3Terminate(c);
        fmi3FreeInstance(c);
    }
    fflush(stdout);
    return 0;
}
