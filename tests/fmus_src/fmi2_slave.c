/* A minimal FMI 2.0 co-simulation slave for armcosim's tests: the FMI functions around a model
 * file that defines NR, NI, NB, NS (how many Real, Integer/Enumeration, Boolean, String variables;
 * the value reference is the index in its type's array) and model_start, model_outputs, model_step.
 * Compiled by tests/fmus_src/build.py as  gcc -shared -fPIC -DMODEL=\"gain.c\" fmi2_slave.c
 * The FMUs have no FMU state (fmi2GetFMUstate and the like return fmi2Error). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define MAX_VARIABLES 8          /* per type; the model's NR, NI, NB, NS bound the value references */

typedef struct {
    fmi2Real r[MAX_VARIABLES];
    fmi2Integer i[MAX_VARIABLES];
    fmi2Boolean b[MAX_VARIABLES];
    char *s[MAX_VARIABLES];
    fmi2Real time;
    fmi2Boolean terminated;
    int pending_polls;            /* fmi2GetStatus(fmi2DoStepStatus) answers pending this many more times */
    fmi2CallbackFunctions cb;
    char name[128];
} Model;

static void say(Model *m, fmi2Status status, const char *format, ...) {
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, status, "logAll", "%s", text);
}

static void set_text(Model *m, int k, const char *value) {
    free(m->s[k]);
    m->s[k] = strdup(value ? value : "");
}

#include MODEL

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Model *m = calloc(1, sizeof(Model));
    if (!m || type != fmi2CoSimulation) { free(m); return NULL; }
    m->cb = *cb;
    snprintf(m->name, sizeof m->name, "%s", name ? name : "?");
    for (int k = 0; k < MAX_VARIABLES; k++) m->s[k] = strdup("");
    model_start(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *m = c;
    if (!m) return;
    for (int k = 0; k < MAX_VARIABLES; k++) free(m->s[k]);
    free(m);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { ((Model *)c)->time = start; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { model_start(c); return fmi2OK; }

#define RANGE_CHECK(count) \
    for (size_t k = 0; k < n; k++) if (vr[k] >= (count)) { say(c, fmi2Error, "value reference %u out of range", vr[k]); return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Model *m = c; RANGE_CHECK(NR) model_outputs(m);
    for (size_t k = 0; k < n; k++) v[k] = m->r[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Model *m = c; RANGE_CHECK(NI) model_outputs(m);
    for (size_t k = 0; k < n; k++) v[k] = m->i[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Model *m = c; RANGE_CHECK(NB) model_outputs(m);
    for (size_t k = 0; k < n; k++) v[k] = m->b[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    Model *m = c; RANGE_CHECK(NS) model_outputs(m);
    for (size_t k = 0; k < n; k++) v[k] = m->s[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Model *m = c; RANGE_CHECK(NR)
    for (size_t k = 0; k < n; k++) m->r[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Model *m = c; RANGE_CHECK(NI)
    for (size_t k = 0; k < n; k++) m->i[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Model *m = c; RANGE_CHECK(NB)
    for (size_t k = 0; k < n; k++) m->b[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    Model *m = c; RANGE_CHECK(NS)
    for (size_t k = 0; k < n; k++) set_text(m, vr[k], v[k]);
    return fmi2OK;
}

static fmi2Status no_state(fmi2Component c) { say(c, fmi2Error, "this FMU has no FMU state"); return fmi2Error; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return no_state(c); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return no_state(c); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return no_state(c); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return no_state(c); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return no_state(c); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return no_state(c); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    return no_state(c);
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) { return fmi2Error; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    return model_step(c, t, h);
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Model *m = c;
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = m->pending_polls > 0 ? fmi2Pending : fmi2OK;
    if (m->pending_polls > 0) m->pending_polls--;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Model *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s != fmi2Terminated) return fmi2Discard;
    *value = ((Model *)c)->terminated;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) { return fmi2Discard; }
