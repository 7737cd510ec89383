/* The master's step loop in C (armcosim.master.c_step_loop): the same calls, in the same order, with
 * the same values as the Python loop of Master._run, for a plan whose exchanged values are all
 * FMI 2.0 Real or FMI 3.0 Float64 (scalars or arrays), FMUs of either version in one plan.
 *
 * Each step k runs the operations of the plan (fmi2GetReal / fmi2SetReal / fmi2DoStep(t_k, h), or
 * fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep(t_k, h)), copying between the FMUs' buffers and the
 * exchange vector where a channel is not in place, then records the row of the exchange vector. It
 * returns to Python at the first status other than OK (before a get's values are copied), at an
 * fmi3DoStep that raised eventHandlingNeeded, terminateSimulation or earlyReturn, at an error logged
 * by an FMU (before that step's row), or after `count` steps: Python handles statuses, events,
 * signals, sinks and progress as before.
 * C99, no global state. t_k = start + k h is computed as in Python (compile with -ffp-contract=off).
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef int (*fmi2_real_transfer)(void *component, const unsigned int *vrs, size_t count, double *values);
typedef int (*fmi2_do_step)(void *component, double t, double h, int no_set_prior);
typedef int (*fmi3_float64_transfer)(void *component, const unsigned int *vrs, size_t vr_count, double *values,
                                     size_t count);
typedef int (*fmi3_do_step)(void *component, double t, double h, bool no_set_prior, bool *event_handling_needed,
                            bool *terminate_simulation, bool *early_return, double *last_successful_time);

enum { OPERATION_GET = 0, OPERATION_SET = 1, OPERATION_STEP = 2 };

/* fmi3DoStep's output arguments (the FMI 3.0 adapter's StepFlags: Python reads them after a return). */
typedef struct {
    bool event_handling_needed;
    bool terminate_simulation;
    bool early_return;
    double last_successful_time;
} armcosim_step_flags;

typedef struct {
    int kind;
    int fmi_version;                /* 2 or 3: which signature `function` has */
    void *function;                 /* the FMU's get, set or doStep function */
    void *component;
    const unsigned int *vrs;
    size_t vr_count;                /* value references (FMI 3.0: an array is one reference, many values) */
    size_t count;                   /* values */
    double *values;                 /* the buffer passed to the FMU */
    const int64_t *positions;       /* where the values live in the exchange vector; NULL: in place */
    armcosim_step_flags *flags;     /* fmi3DoStep's outputs; NULL for any other operation */
} armcosim_operation;

typedef struct {
    long steps_done;                /* whole steps done (their rows recorded) */
    int stopped;                    /* 0: the loop ran `count` steps; 1: it returned within step steps_done */
    int operation;                  /* the operation it returned at; -1: an error was logged */
    int status;                     /* that operation's status */
} armcosim_loop_end;

/* One get or set call of `op`, by its FMI version's signature. */
static int transfer(const armcosim_operation *op)
{
    if (op->fmi_version == 3) {
        return ((fmi3_float64_transfer)op->function)(op->component, op->vrs, op->vr_count, op->values, op->count);
    }
    return ((fmi2_real_transfer)op->function)(op->component, op->vrs, op->count, op->values);
}

/* One doStep of `op`; *hand_back is set when Python must look at the step although it returned OK
 * (an FMI 3.0 event, terminate request or early return). */
static int do_step(const armcosim_operation *op, double t, double h, bool *hand_back)
{
    if (op->fmi_version == 3) {
        armcosim_step_flags *flags = op->flags;
        const int status = ((fmi3_do_step)op->function)(op->component, t, h, true, &flags->event_handling_needed,
                                                          &flags->terminate_simulation, &flags->early_return,
                                                          &flags->last_successful_time);
        *hand_back = flags->event_handling_needed || flags->terminate_simulation || flags->early_return;
        return status;
    }
    *hand_back = false;
    return ((fmi2_do_step)op->function)(op->component, t, h, 1);
}

void armcosim_step_loop(const armcosim_operation *operations, int operation_count, double start, double h,
                        long first_step, long count, double *current, double *rows, long row_width,
                        const int64_t *recorded, const volatile int *error_logged, armcosim_loop_end *end)
{
    end->stopped = 1;
    end->operation = 0;
    end->status = 0;
    for (long done = 0; done < count; ++done) {
        const double t = start + (double)(first_step + done) * h;
        for (int i = 0; i < operation_count; ++i) {
            const armcosim_operation *op = &operations[i];
            int status;
            bool hand_back = false;
            if (op->kind == OPERATION_STEP) {
                status = do_step(op, t, h, &hand_back);
            } else if (op->kind == OPERATION_GET) {
                status = transfer(op);
                if (status == 0 && op->positions != NULL) {
                    for (size_t j = 0; j < op->count; ++j) {
                        current[op->positions[j]] = op->values[j];
                    }
                }
            } else {
                if (op->positions != NULL) {
                    for (size_t j = 0; j < op->count; ++j) {
                        op->values[j] = current[op->positions[j]];
                    }
                }
                status = transfer(op);
            }
            if (status != 0 || hand_back) {
                end->steps_done = done;
                end->operation = i;
                end->status = status;
                return;
            }
        }
        if (*error_logged) {
            end->steps_done = done;
            end->operation = -1;
            return;
        }
        double *row = rows + done * row_width;
        for (long j = 0; j < row_width; ++j) {
            row[j] = current[recorded[j]];
        }
    }
    end->steps_done = count;
    end->stopped = 0;
}
