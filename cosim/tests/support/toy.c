/* A small FMI 2.0 Co-Simulation FMU written directly against the C ABI, as a
 * third-party tool would ship it. Self-contained: it declares the FMI 2.0 types
 * it needs instead of including the standard headers.
 *
 * kind 1: first-order lag x' = (u - x) / T, y = x, stepped with the exact
 *         zero-order-hold solution x+ = u + (x - u) exp(-h / T);
 * kind 2: clock, y = t at the communication point;
 * kind 3: integrator with held input, x+ = x + u h, y = x.
 *
 * Faults for the importer's tests, at step number k (0-based, counted by doStep):
 * fail_at_step -> fmi2Error, fatal_at_step -> fmi2Fatal, hang_at_step -> never
 * returns, discard_at_step -> fmi2Discard with fmi2Terminated true.
 *
 * It exports every function of the FMI 2.0 Co-Simulation interface, as the standard
 * asks of a binary (importers such as fmpy load them all); the capabilities its
 * description does not claim (FMU state, directional and input/output derivatives)
 * return fmi2Error.
 *
 * Compile-time options: -DGUID="..." (the GUID it accepts), -DOMIT_DOSTEP (leaves
 * fmi2DoStep out of the binary), -DCRASH_ON_FAIL (fail_at_step calls abort()
 * instead, as a failed assertion in native code does: the importing process dies
 * with SIGABRT). */
#include <math.h>
#include <stdlib.h>
#include <stddef.h>
#include <string.h>
#include <unistd.h>

#ifndef GUID
#define GUID "{toy-guid-0001}"
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))

enum { VR_T, VR_X0, VR_U, VR_Y, VR_KIND, VR_FAIL, VR_HANG, VR_FATAL, VR_DISCARD, VR_POSITIVE, VR_STEPS, NVR };

typedef struct {
    const fmi2CallbackFunctions *cb;
    char name[128];
    double T, x0, u, x, time, last_ok;
    int kind, fail_at, hang_at, fatal_at, discard_at;
    int steps, terminated;
} Toy;

#define LOG(c, status, cat, ...) (c)->cb->logger((c)->cb->componentEnvironment, (c)->name, status, cat, __VA_ARGS__)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)visible; (void)logging; (void)resources;
    if (cb == NULL || cb->logger == NULL || cb->allocateMemory == NULL) return NULL;
    if (type != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "only Co-Simulation is supported");
        return NULL;
    }
    if (guid == NULL || strcmp(guid, GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "GUID mismatch: this binary is %s, the importer passed %s", GUID, guid ? guid : "NULL");
        return NULL;
    }
    Toy *c = (Toy *)cb->allocateMemory(1, sizeof(Toy));
    if (c == NULL) return NULL;
    c->cb = cb;
    strncpy(c->name, name ? name : "", sizeof c->name - 1);
    c->T = 1.0; c->x0 = 0.0; c->u = 0.0; c->x = 0.0;
    c->kind = 1; c->fail_at = -1; c->hang_at = -1; c->fatal_at = -1; c->discard_at = -1;
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Toy *t = (Toy *)c;
    if (t) t->cb->freeMemory(t);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Toy *)c)->time = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Toy *t = (Toy *)c;
    if (t->T <= 0) {
        LOG(t, fmi2Error, "logStatusError", "parameter T = %g must be positive", t->T);
        return fmi2Error;
    }
    t->x = t->kind == 2 ? t->time : t->x0;
    t->last_ok = t->time;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Toy *t = (Toy *)c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_T: v[i] = t->T; break;
        case VR_X0: v[i] = t->x0; break;
        case VR_U: v[i] = t->u; break;
        case VR_Y: v[i] = t->x; break;
        default:
            LOG(t, fmi2Error, "logStatusError", "fmi2GetReal: no Real variable with value reference %u", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Toy *t = (Toy *)c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_T: t->T = v[i]; break;
        case VR_X0: t->x0 = v[i]; break;
        case VR_U: t->u = v[i]; break;
        default:
            LOG(t, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u cannot be set", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Toy *t = (Toy *)c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_KIND: v[i] = t->kind; break;
        case VR_FAIL: v[i] = t->fail_at; break;
        case VR_HANG: v[i] = t->hang_at; break;
        case VR_FATAL: v[i] = t->fatal_at; break;
        case VR_DISCARD: v[i] = t->discard_at; break;
        case VR_STEPS: v[i] = t->steps; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Toy *t = (Toy *)c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_KIND: t->kind = v[i]; break;
        case VR_FAIL: t->fail_at = v[i]; break;
        case VR_HANG: t->hang_at = v[i]; break;
        case VR_FATAL: t->fatal_at = v[i]; break;
        case VR_DISCARD: t->discard_at = v[i]; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Toy *t = (Toy *)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_POSITIVE) return fmi2Error;
        v[i] = t->x > 0;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

#ifndef OMIT_DOSTEP
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t0, fmi2Real h, fmi2Boolean noSetPrior) {
    Toy *t = (Toy *)c;
    (void)noSetPrior;
    int k = t->steps;
    if (k == t->fail_at) {
#ifdef CRASH_ON_FAIL
        abort();
#endif
        LOG(t, fmi2Error, "logStatusError", "injected failure at step %d (t = %g)", k, t0);
        return fmi2Error;
    }
    if (k == t->fatal_at) {
        LOG(t, fmi2Fatal, "logStatusError", "injected fatal error at step %d", k);
        return fmi2Fatal;
    }
    if (k == t->hang_at) {
        for (;;) sleep(1);
    }
    if (k == t->discard_at) {
        t->terminated = 1;
        LOG(t, fmi2Discard, "logStatusWarning", "stopping at t = %g", t0);
        return fmi2Discard;
    }
    switch (t->kind) {
    case 1: t->x = t->u + (t->x - t->u) * exp(-h / t->T); break;
    case 2: t->x = t0 + h; break;
    default: t->x = t->x + t->u * h; break;
    }
    t->time = t0 + h;
    t->last_ok = t->time;
    t->steps = k + 1;
    return fmi2OK;
}
#endif

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s; *v = fmi2OK;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Toy *t = (Toy *)c;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = t->last_ok;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    Toy *t = (Toy *)c;
    if (s != fmi2Terminated) return fmi2Discard;
    *v = t->terminated;
    return fmi2OK;
}

#ifndef OMIT_STRING_STATUS
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
#endif


/* Capabilities the description does not claim: present, refusing. */
#define UNSUPPORTED(c, fn)                                                                 \
    do {                                                                                   \
        LOG((Toy *)(c), fmi2Error, "logStatusError", fn " is not supported by this FMU"); \
        return fmi2Error;                                                                  \
    } while (0)

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    UNSUPPORTED(c, "fmi2GetFMUstate");
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    UNSUPPORTED(c, "fmi2SetFMUstate");
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    UNSUPPORTED(c, "fmi2FreeFMUstate");
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s; (void)size;
    UNSUPPORTED(c, "fmi2SerializedFMUstateSize");
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size) {
    (void)s; (void)bytes; (void)size;
    UNSUPPORTED(c, "fmi2SerializeFMUstate");
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *s) {
    (void)bytes; (void)size; (void)s;
    UNSUPPORTED(c, "fmi2DeSerializeFMUstate");
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                               const fmi2ValueReference vKnown[], size_t nKnown,
                                               const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    UNSUPPORTED(c, "fmi2GetDirectionalDerivative");
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    UNSUPPORTED(c, "fmi2SetRealInputDerivatives");
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    UNSUPPORTED(c, "fmi2GetRealOutputDerivatives");
}
