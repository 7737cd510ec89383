/* A minimal FMI 3.0 co-simulation FMU for armcosim's tests: the FMI functions around a model file
 * (tests/fmus_src/fmi3_<model>.c) that lists its variables in VARIABLES (value reference, type,
 * place in the Model's array of that type, element count) and defines model_start, model_outputs,
 * model_step and model_update. Compiled by tests/fmus_src/build_fmi3.py with fmpy's FMI 3.0 headers
 * and native/fmi/fmi3_unsupported.c. The FMUs have no FMU state (those functions return fmi3Error). */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

#define SLOTS 16           /* values per type */
#define BINARY_BYTES 64    /* bytes per Binary value */

enum { T_F32, T_F64, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_I64, T_U64, T_BOOL, T_STR, T_BIN };

typedef struct { fmi3ValueReference vr; int type; int offset; int count; } Var;

typedef struct {
    fmi3Float32 f32[SLOTS]; fmi3Float64 f64[SLOTS];
    fmi3Int8 i8[SLOTS]; fmi3UInt8 u8[SLOTS]; fmi3Int16 i16[SLOTS]; fmi3UInt16 u16[SLOTS];
    fmi3Int32 i32[SLOTS]; fmi3UInt32 u32[SLOTS]; fmi3Int64 i64[SLOTS]; fmi3UInt64 u64[SLOTS];
    fmi3Boolean b[SLOTS];
    char *s[SLOTS];
    fmi3Byte bin[SLOTS][BINARY_BYTES]; size_t bin_size[SLOTS];
    fmi3Float64 time;
    fmi3Float64 next_event;
    int steps;
    fmi3Boolean event_mode;
    fmi3Boolean early_return;              /* set by model_step: doStep returns early */
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment environment;
    char name[128];
} Model;

static void set_text(Model *m, int k, const char *value) {
    free(m->s[k]);
    m->s[k] = strdup(value ? value : "");
}

static void set_binary(Model *m, int k, const fmi3Byte *value, size_t size) {
    m->bin_size[k] = size < BINARY_BYTES ? size : BINARY_BYTES;
    if (m->bin_size[k]) memcpy(m->bin[k], value, m->bin_size[k]);
}

#include MODEL

static const Var *find(fmi3ValueReference vr, int type) {
    for (size_t k = 0; k < sizeof VARIABLES / sizeof VARIABLES[0]; k++)
        if (VARIABLES[k].vr == vr) return VARIABLES[k].type == type ? &VARIABLES[k] : NULL;
    return NULL;
}

static fmi3Status refuse(Model *m, const char *function, fmi3ValueReference vr) {
    char text[160];
    snprintf(text, sizeof text, "%s: value reference %u is not of this type, or nValues does not fit", function, vr);
    if (m->log) m->log(m->environment, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

#define ACCESSORS(Name, T, field, tag)                                                                        \
fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T values[], size_t n) {  \
    Model *m = c; size_t k = 0;                                                                              \
    model_outputs(m);                                                                                        \
    for (size_t i = 0; i < nvr; i++) {                                                                       \
        const Var *v = find(vr[i], tag);                                                                     \
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3Get" #Name, vr[i]);                        \
        for (int j = 0; j < v->count; j++) values[k++] = m->field[v->offset + j];                            \
    }                                                                                                        \
    return k == n ? fmi3OK : refuse(m, "fmi3Get" #Name, 0);                                                  \
}                                                                                                            \
fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T values[],        \
                         size_t n) {                                                                         \
    Model *m = c; size_t k = 0;                                                                              \
    for (size_t i = 0; i < nvr; i++) {                                                                       \
        const Var *v = find(vr[i], tag);                                                                     \
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3Set" #Name, vr[i]);                        \
        for (int j = 0; j < v->count; j++) m->field[v->offset + j] = values[k++];                            \
    }                                                                                                        \
    return k == n ? fmi3OK : refuse(m, "fmi3Set" #Name, 0);                                                  \
}

ACCESSORS(Float32, fmi3Float32, f32, T_F32)
ACCESSORS(Float64, fmi3Float64, f64, T_F64)
ACCESSORS(Int8, fmi3Int8, i8, T_I8)
ACCESSORS(UInt8, fmi3UInt8, u8, T_U8)
ACCESSORS(Int16, fmi3Int16, i16, T_I16)
ACCESSORS(UInt16, fmi3UInt16, u16, T_U16)
ACCESSORS(Int32, fmi3Int32, i32, T_I32)
ACCESSORS(UInt32, fmi3UInt32, u32, T_U32)
ACCESSORS(Int64, fmi3Int64, i64, T_I64)
ACCESSORS(UInt64, fmi3UInt64, u64, T_U64)
ACCESSORS(Boolean, fmi3Boolean, b, T_BOOL)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t n) {
    Model *m = c; size_t k = 0;
    model_outputs(m);
    for (size_t i = 0; i < nvr; i++) {
        const Var *v = find(vr[i], T_STR);
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3GetString", vr[i]);
        for (int j = 0; j < v->count; j++) values[k++] = m->s[v->offset + j];
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t n) {
    Model *m = c; size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Var *v = find(vr[i], T_STR);
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3SetString", vr[i]);
        for (int j = 0; j < v->count; j++) set_text(m, v->offset + j, values[k++]);
    }
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[],
                         fmi3Binary values[], size_t n) {
    Model *m = c; size_t k = 0;
    model_outputs(m);
    for (size_t i = 0; i < nvr; i++) {
        const Var *v = find(vr[i], T_BIN);
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3GetBinary", vr[i]);
        for (int j = 0; j < v->count; j++, k++) { values[k] = m->bin[v->offset + j]; sizes[k] = m->bin_size[v->offset + j]; }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                         const fmi3Binary values[], size_t n) {
    Model *m = c; size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Var *v = find(vr[i], T_BIN);
        if (!v || k + (size_t)v->count > n) return refuse(m, "fmi3SetBinary", vr[i]);
        for (int j = 0; j < v->count; j++, k++) set_binary(m, v->offset + j, values[k], sizes[k]);
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]) { return fmi3OK; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->log = log;
    m->environment = environment;
    m->event_mode = eventModeUsed;
    snprintf(m->name, sizeof m->name, "%s", name ? name : "?");
    for (int k = 0; k < SLOTS; k++) m->s[k] = strdup("");
    model_start(m);
    return m;
}

void fmi3FreeInstance(fmi3Instance c) {
    Model *m = c;
    if (!m) return;
    for (int k = 0; k < SLOTS; k++) free(m->s[k]);
    free(m);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    ((Model *)c)->time = startTime;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) {
    Model *m = c;
    for (int k = 0; k < SLOTS; k++) set_text(m, k, "");
    m->time = 0.0; m->steps = 0;
    model_start(m);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextTimeDefined, fmi3Float64 *nextTime) {
    Model *m = c;
    *needUpdate = fmi3False; *nominalsChanged = fmi3False; *valuesChanged = fmi3False;
    *terminate = model_update(m);
    *nextTimeDefined = m->next_event > 0; *nextTime = m->next_event;
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Model *m = c;
    *eventHandlingNeeded = fmi3False; *terminateSimulation = fmi3False;
    m->early_return = fmi3False;
    fmi3Status status = model_step(m, t, h, eventHandlingNeeded, terminateSimulation);
    *earlyReturn = m->early_return;
    *lastSuccessfulTime = m->time;
    return status;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) { return fmi3Error; }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) { return fmi3Error; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) { return fmi3Error; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) { return fmi3Error; }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte out[], size_t size) { return fmi3Error; }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte in[], size_t size, fmi3FMUState *state) {
    return fmi3Error;
}
