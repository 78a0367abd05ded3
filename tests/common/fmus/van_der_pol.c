/* A Van der Pol oscillator as an FMI 2.0 Model Exchange FMU, written for the bench's
   tests: x0' = x1, x1' = mu ((1 - x0^2) x1) - x0. */
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error */
typedef unsigned int fmi2ValueReference;
typedef int fmi2Boolean;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
        nextEventTimeDefined;
    double nextEventTime;
} fmi2EventInfo;
typedef struct { double x0, x1, mu, time; } Model;

enum { X0 = 0, DER_X0 = 1, X1 = 2, DER_X1 = 3, MU = 4 };

static void start(Model *m) { m->x0 = 2; m->x1 = 0; m->mu = 1; m->time = 0; }
static double der_x1(const Model *m) { return m->mu * ((1 - m->x0 * m->x0) * m->x1) - m->x0; }

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const char *const *cs) {
    (void)c; (void)on; (void)n; (void)cs; return 0;
}
fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *resources,
    const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name; (void)resources; (void)functions; (void)visible; (void)logging;
    /* Model Exchange only (fmi2ModelExchange = 0), and only this model's description. */
    if (type != 0 || strcmp(guid, "{5f3a41c2-8e0b-4d6c-9a27-van-der-pol}") != 0) return NULL;
    Model *m = calloc(1, sizeof(Model));
    if (m) start(m);
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, double tol, double t0,
    fmi2Boolean sd, double stop) {
    (void)td; (void)tol; (void)sd; (void)stop; ((Model *)c)->time = t0; return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2Reset(fmi2Component c) { start(c); return 0; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, double *v) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) {
        switch (vr[k]) {
        case X0: v[k] = m->x0; break;
        case DER_X0: v[k] = m->x1; break;
        case X1: v[k] = m->x1; break;
        case DER_X1: v[k] = der_x1(m); break;
        case MU: v[k] = m->mu; break;
        default: return 3;
        }
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const double *v) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) {
        switch (vr[k]) {
        case X0: m->x0 = v[k]; break;
        case X1: m->x1 = v[k]; break;
        case MU: m->mu = v[k]; break;
        default: return 3;
        }
    }
    return 0;
}
/* No variables of these types: any reference is an error. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, int *v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Boolean *v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const char **v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const char *const *v) {
    (void)c; (void)vr; (void)v; return n ? 3 : 0;
}
/* Optional capabilities the description does not claim. */
fmi2Status fmi2GetFMUstate(fmi2Component c, void **s) { (void)c; (void)s; return 3; }
fmi2Status fmi2SetFMUstate(fmi2Component c, void *s) { (void)c; (void)s; return 3; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, void **s) { (void)c; (void)s; return 3; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, void *s, size_t *n) { (void)c; (void)s; (void)n; return 3; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, void *s, char *b, size_t n) { (void)c; (void)s; (void)b; (void)n; return 3; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const char *b, size_t n, void **s) { (void)c; (void)b; (void)n; (void)s; return 3; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference *u, size_t nu,
    const fmi2ValueReference *z, size_t nz, const double *dv, double *df) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)df; return 3;
}

/* Model Exchange: no events, two states. */
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)c; memset(info, 0, sizeof *info); return 0;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior, fmi2Boolean *enter,
    fmi2Boolean *terminate) {
    (void)c; (void)no_prior; *enter = 0; *terminate = 0; return 0;
}
fmi2Status fmi2SetTime(fmi2Component c, double t) { ((Model *)c)->time = t; return 0; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const double *x, size_t n) {
    Model *m = c;
    if (n != 2) return 3;
    m->x0 = x[0]; m->x1 = x[1]; return 0;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, double *dx, size_t n) {
    Model *m = c;
    if (n != 2) return 3;
    dx[0] = m->x1; dx[1] = der_x1(m); return 0;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, double *z, size_t n) {
    (void)c; (void)z; return n ? 3 : 0;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, double *x, size_t n) {
    Model *m = c;
    if (n != 2) return 3;
    x[0] = m->x0; x[1] = m->x1; return 0;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, double *x, size_t n) {
    (void)c;
    for (size_t k = 0; k < n; k++) x[k] = 1;
    return n == 2 ? 0 : 3;
}
