#include <math.h>
#include <stdio.h>

#include "call_arguments.h"
#include "pyformat.h"

int glue_experiment_problem(double start_time, int stop_time_defined, double stop_time, char *problem, size_t size) {
    char start[40], stop[40];
    if (isfinite(start_time) && !(stop_time_defined && !(stop_time >= start_time))) return 0;
    py_repr(start_time, start, sizeof start);
    py_repr(stop_time, stop, sizeof stop);
    snprintf(problem, size, "startTime = %s must be finite and stopTime = %s not before it", start, stop);
    return -1;
}

int glue_step_problem(double t, double h, char *problem, size_t size) {
    char t_text[40], h_text[40];
    if (isfinite(t) && h > 0.0 && isfinite(h)) return 0;
    py_repr(t, t_text, sizeof t_text);
    py_repr(h, h_text, sizeof h_text);
    snprintf(problem, size, "currentCommunicationPoint = %s must be finite and communicationStepSize = %s finite "
             "and > 0", t_text, h_text);
    return -1;
}
