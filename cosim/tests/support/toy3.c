/* A small FMI 3.0 Co-Simulation FMU written against the standard's headers, as a
 * third-party tool would ship it. Variables (value references as in toy3.xml):
 *
 *   Float64     time (independent), T, x0 (parameters), u (continuous input),
 *               y (output)
 *   Int32       offset (discrete input, added to y), stop_after (parameter: the
 *               step with this number, 1-based, ends the simulation; 0 never),
 *               steps (output: fmi3DoStep calls so far), label_length (output)
 *   Boolean     positive (output: y > 0), hold (input: keeps x)
 *   String      label (parameter)
 *   Enumeration mode (parameter, Int64 on the wire: 1 lag, 2 integrator)
 *   Float32     y32 (output; a type the importer does not exchange)
 *
 * mode 1: x+ = u + (x - u) exp(-h / T); mode 2: x+ = x + u h; y = x + offset.
 * The step that ends the simulation computes its values first, as Stair of the
 * Modelica Reference FMUs does. Every function of the interface is exported; those
 * the description does not claim return fmi3Error. Compile-time option:
 * -DTOKEN="..." (the instantiation token it accepts). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#ifndef TOKEN
#define TOKEN "{toy3-token-0001}"
#endif

enum { VR_T = 0, VR_X0, VR_U, VR_Y, VR_OFFSET, VR_STOP_AFTER, VR_STEPS, VR_LABEL_LENGTH,
       VR_POSITIVE, VR_HOLD, VR_LABEL, VR_MODE, VR_Y32, VR_TIME };

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    double T, x0, u, x, time;
    int offset, stop_after, steps;
    fmi3Boolean hold;
    long long mode;
    char label[256];
} Toy;

#define LOG(t, status, ...) do { char m_[512]; snprintf(m_, sizeof m_, __VA_ARGS__); \
    if ((t)->log) (t)->log((t)->env, status, "logStatusError", m_); } while (0)

static double output_y(const Toy *t) { return t->x + t->offset; }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String c[]) {
    (void)i; (void)on; (void)n; (void)c;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean visible, fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    (void)name; (void)token; (void)res; (void)visible; (void)logging; (void)env; (void)log;
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
        fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    (void)name; (void)res; (void)visible; (void)logging; (void)earlyReturnAllowed; (void)required;
    (void)nRequired; (void)update;
    if (token == NULL || strcmp(token, TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiation token mismatch");
        return NULL;
    }
    if (eventModeUsed) {
        if (log) log(env, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    Toy *t = calloc(1, sizeof(Toy));
    if (t == NULL) return NULL;
    t->env = env; t->log = log;
    t->T = 1; t->mode = 1;
    strcpy(t->label, "toy");
    return t;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean visible, fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
        fmi3ClockUpdateCallback clock, fmi3LockPreemptionCallback lock, fmi3UnlockPreemptionCallback unlock) {
    (void)name; (void)token; (void)res; (void)visible; (void)logging; (void)env; (void)log;
    (void)clock; (void)lock; (void)unlock;
    return NULL;
}

void fmi3FreeInstance(fmi3Instance i) { free(i); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined, fmi3Float64 tol,
        fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
    Toy *t = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    t->time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Toy *t = i;
    t->x = t->x0;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3Terminate(fmi3Instance i) { (void)i; return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance i) {
    Toy *t = i;
    fmi3InstanceEnvironment env = t->env;
    fmi3LogMessageCallback log = t->log;
    memset(t, 0, sizeof *t);
    t->env = env; t->log = log; t->T = 1; t->mode = 1;
    strcpy(t->label, "toy");
    return fmi3OK;
}

#define CHECK_N() do { if (nv != nvr) { LOG(t, fmi3Error, "%zu values for %zu value references", nv, nvr); return fmi3Error; } } while (0)
#define UNKNOWN(what, vr) do { LOG(t, fmi3Error, "%s: no such variable with value reference %u", what, vr); return fmi3Error; } while (0)

fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case VR_T: v[k] = t->T; break;
        case VR_X0: v[k] = t->x0; break;
        case VR_U: v[k] = t->u; break;
        case VR_Y: v[k] = output_y(t); break;
        case VR_TIME: v[k] = t->time; break;
        default: UNKNOWN("fmi3GetFloat64", vr[k]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case VR_T: t->T = v[k]; break;
        case VR_X0: t->x0 = v[k]; break;
        case VR_U: t->u = v[k]; break;
        default: UNKNOWN("fmi3SetFloat64", vr[k]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case VR_OFFSET: v[k] = t->offset; break;
        case VR_STOP_AFTER: v[k] = t->stop_after; break;
        case VR_STEPS: v[k] = t->steps; break;
        case VR_LABEL_LENGTH: v[k] = (fmi3Int32)strlen(t->label); break;
        default: UNKNOWN("fmi3GetInt32", vr[k]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case VR_OFFSET: t->offset = v[k]; break;
        case VR_STOP_AFTER: t->stop_after = v[k]; break;
        default: UNKNOWN("fmi3SetInt32", vr[k]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_MODE) UNKNOWN("fmi3GetInt64", vr[k]);
        v[k] = t->mode;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_MODE) UNKNOWN("fmi3SetInt64", vr[k]);
        if (v[k] != 1 && v[k] != 2) { LOG(t, fmi3Error, "mode %lld is not 1 or 2", (long long)v[k]); return fmi3Error; }
        t->mode = v[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        switch (vr[k]) {
        case VR_POSITIVE: v[k] = output_y(t) > 0; break;
        case VR_HOLD: v[k] = t->hold; break;
        default: UNKNOWN("fmi3GetBoolean", vr[k]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_HOLD) UNKNOWN("fmi3SetBoolean", vr[k]);
        t->hold = v[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_LABEL) UNKNOWN("fmi3GetString", vr[k]);
        v[k] = t->label;
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3String v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_LABEL || v[k] == NULL || strlen(v[k]) >= sizeof t->label) UNKNOWN("fmi3SetString", vr[k]);
        strcpy(t->label, v[k]);
    }
    return fmi3OK;
}

fmi3Status fmi3GetFloat32(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Float32 v[], size_t nv) {
    Toy *t = i;
    CHECK_N();
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != VR_Y32) UNKNOWN("fmi3GetFloat32", vr[k]);
        v[k] = (float)output_y(t);
    }
    return fmi3OK;
}

/* The typed functions of variables the toy does not have. */
#define NO_VARIABLES(name, type) \
    fmi3Status name(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, type v[], size_t nv) { \
        Toy *t = i; (void)v; (void)nv; \
        if (nvr > 0) UNKNOWN(#name, vr[0]); \
        return fmi3OK; \
    }
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, size_t s[], fmi3Binary v[], size_t nv) {
    (void)i; (void)vr; (void)nvr; (void)s; (void)v; (void)nv; return fmi3Error;
}
fmi3Status fmi3SetBinary(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const size_t s[], const fmi3Binary v[], size_t nv) {
    (void)i; (void)vr; (void)nvr; (void)s; (void)v; (void)nv; return fmi3Error;
}
fmi3Status fmi3GetClock(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Clock v[]) {
    (void)i; (void)vr; (void)nvr; (void)v; return fmi3Error;
}
fmi3Status fmi3SetClock(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]) {
    (void)i; (void)vr; (void)nvr; (void)v; return fmi3Error;
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance i, fmi3ValueReference vr, size_t *n) {
    (void)i; (void)vr; (void)n; return fmi3Error;
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance i, fmi3ValueReference d, size_t e[], fmi3ValueReference ind[],
        size_t ei[], fmi3DependencyKind k[], size_t n) {
    (void)i; (void)d; (void)e; (void)ind; (void)ei; (void)k; (void)n; return fmi3Error;
}
fmi3Status fmi3GetFMUState(fmi3Instance i, fmi3FMUState *s) { (void)i; (void)s; return fmi3Error; }
fmi3Status fmi3SetFMUState(fmi3Instance i, fmi3FMUState s) { (void)i; (void)s; return fmi3Error; }
fmi3Status fmi3FreeFMUState(fmi3Instance i, fmi3FMUState *s) { (void)i; (void)s; return fmi3Error; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance i, fmi3FMUState s, size_t *n) { (void)i; (void)s; (void)n; return fmi3Error; }
fmi3Status fmi3SerializeFMUState(fmi3Instance i, fmi3FMUState s, fmi3Byte b[], size_t n) {
    (void)i; (void)s; (void)b; (void)n; return fmi3Error;
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance i, const fmi3Byte b[], size_t n, fmi3FMUState *s) {
    (void)i; (void)b; (void)n; (void)s; return fmi3Error;
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance i, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
        size_t nk, const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens) {
    (void)i; (void)u; (void)nu; (void)k; (void)nk; (void)seed; (void)ns; (void)sens; (void)nsens; return fmi3Error;
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance i, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
        size_t nk, const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens) {
    (void)i; (void)u; (void)nu; (void)k; (void)nk; (void)seed; (void)ns; (void)sens; (void)nsens; return fmi3Error;
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 iv[], fmi3IntervalQualifier q[]) {
    (void)i; (void)vr; (void)n; (void)iv; (void)q; return fmi3Error;
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[], fmi3IntervalQualifier q[]) {
    (void)i; (void)vr; (void)n; (void)c; (void)r; (void)q; return fmi3Error;
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]) {
    (void)i; (void)vr; (void)n; (void)s; return fmi3Error;
}
fmi3Status fmi3GetShiftFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]) {
    (void)i; (void)vr; (void)n; (void)c; (void)r; return fmi3Error;
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 iv[]) {
    (void)i; (void)vr; (void)n; (void)iv; return fmi3Error;
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    (void)i; (void)vr; (void)n; (void)c; (void)r; return fmi3Error;
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]) {
    (void)i; (void)vr; (void)n; (void)s; return fmi3Error;
}
fmi3Status fmi3SetShiftFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    (void)i; (void)vr; (void)n; (void)c; (void)r; return fmi3Error;
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance i, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *c, fmi3Boolean *d,
        fmi3Boolean *e, fmi3Float64 *f) {
    (void)i; (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; return fmi3Error;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance i, fmi3Boolean p, fmi3Boolean *e, fmi3Boolean *s) {
    (void)i; (void)p; (void)e; (void)s; return fmi3Error;
}
fmi3Status fmi3SetTime(fmi3Instance i, fmi3Float64 t) { (void)i; (void)t; return fmi3Error; }
fmi3Status fmi3SetContinuousStates(fmi3Instance i, const fmi3Float64 x[], size_t n) { (void)i; (void)x; (void)n; return fmi3Error; }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance i, fmi3Float64 d[], size_t n) { (void)i; (void)d; (void)n; return fmi3Error; }
fmi3Status fmi3GetEventIndicators(fmi3Instance i, fmi3Float64 e[], size_t n) { (void)i; (void)e; (void)n; return fmi3Error; }
fmi3Status fmi3GetContinuousStates(fmi3Instance i, fmi3Float64 x[], size_t n) { (void)i; (void)x; (void)n; return fmi3Error; }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance i, fmi3Float64 x[], size_t n) { (void)i; (void)x; (void)n; return fmi3Error; }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance i, size_t *n) { (void)i; (void)n; return fmi3Error; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance i, size_t *n) { (void)i; (void)n; return fmi3Error; }
fmi3Status fmi3EnterStepMode(fmi3Instance i) { (void)i; return fmi3Error; }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Int32 o[], fmi3Float64 v[], size_t nv) {
    (void)i; (void)vr; (void)n; (void)o; (void)v; (void)nv; return fmi3Error;
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance i, fmi3ValueReference c, fmi3Float64 t) { (void)i; (void)c; (void)t; return fmi3Error; }

fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t0, fmi3Float64 h, fmi3Boolean noSetPrior,
        fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
        fmi3Float64 *lastSuccessfulTime) {
    Toy *t = i;
    (void)noSetPrior;
    if (!t->hold) {
        if (t->mode == 1) t->x = t->u + (t->x - t->u) * exp(-h / t->T);
        else t->x = t->x + t->u * h;
    }
    t->time = t0 + h;
    t->steps += 1;
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = t->stop_after > 0 && t->steps >= t->stop_after;
    *lastSuccessfulTime = t->time;
    return fmi3OK;
}
