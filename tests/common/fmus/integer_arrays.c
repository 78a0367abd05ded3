/* An FMI 3.0 Co-Simulation FMU with arrays of integers and Booleans, written for the
   bench's tests. At step count s (0 at the start, 1 after the first doStep …):
   n = k * s (Int32[3]), v = u * 10^12 (Int64[2]), w = (s, 255 - s) (UInt8[2]),
   flags = (s even, s >= 3) (Boolean[2]), nb = not b (Boolean[2]). */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct { int32_t k[3]; int32_t u[2]; bool b[2]; int32_t steps; } Model;

enum { K = 1, U = 2, N = 3, V = 4, W = 5, FLAGS = 6, B = 7, NB = 8 };

const char *fmi3GetVersion(void) { return "3.0"; }
void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
    bool visible, bool logging_on, bool event_mode, bool early_return,
    const uint32_t *required, size_t n_required, void *env, void *log, void *update) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging_on;
    (void)event_mode; (void)early_return; (void)required; (void)n_required; (void)env;
    (void)log; (void)update;
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->k[0] = 1; m->k[1] = 2; m->k[2] = 3; m->b[1] = true;
    return m;
}
void fmi3FreeInstance(void *m) { free(m); }
int fmi3EnterInitializationMode(void *i, bool td, double t, double s, bool sd, double e) {
    (void)i; (void)td; (void)t; (void)s; (void)sd; (void)e; return 0;
}
int fmi3ExitInitializationMode(void *i) { (void)i; return 0; }
int fmi3Terminate(void *i) { (void)i; return 0; }
int fmi3DoStep(void *instance, double t, double h, bool no_set, bool *event, bool *terminate,
    bool *early, double *last) {
    (void)no_set;
    Model *m = instance;
    *event = false; *terminate = false; *early = false; *last = t + h;
    m->steps += 1;
    return 0;
}
/* Each getter and setter takes one array variable at a time, whole (3: Error). */
int fmi3GetInt32(void *instance, const uint32_t *vr, size_t n, int32_t *values, size_t nv) {
    Model *m = instance;
    if (n != 1) return 3;
    if (vr[0] == K && nv == 3) { for (int i = 0; i < 3; i++) values[i] = m->k[i]; return 0; }
    if (vr[0] == U && nv == 2) { for (int i = 0; i < 2; i++) values[i] = m->u[i]; return 0; }
    if (vr[0] == N && nv == 3) { for (int i = 0; i < 3; i++) values[i] = m->k[i] * m->steps; return 0; }
    return 3;
}
int fmi3SetInt32(void *instance, const uint32_t *vr, size_t n, const int32_t *values, size_t nv) {
    Model *m = instance;
    if (n != 1) return 3;
    if (vr[0] == K && nv == 3) { for (int i = 0; i < 3; i++) m->k[i] = values[i]; return 0; }
    if (vr[0] == U && nv == 2) { for (int i = 0; i < 2; i++) m->u[i] = values[i]; return 0; }
    return 3;
}
int fmi3GetInt64(void *instance, const uint32_t *vr, size_t n, int64_t *values, size_t nv) {
    Model *m = instance;
    if (n != 1 || vr[0] != V || nv != 2) return 3;
    for (int i = 0; i < 2; i++) values[i] = (int64_t)m->u[i] * 1000000000000LL;
    return 0;
}
int fmi3GetUInt8(void *instance, const uint32_t *vr, size_t n, uint8_t *values, size_t nv) {
    Model *m = instance;
    if (n != 1 || vr[0] != W || nv != 2) return 3;
    values[0] = (uint8_t)m->steps; values[1] = (uint8_t)(255 - m->steps);
    return 0;
}
int fmi3GetBoolean(void *instance, const uint32_t *vr, size_t n, bool *values, size_t nv) {
    Model *m = instance;
    if (n != 1 || nv != 2) return 3;
    if (vr[0] == FLAGS) { values[0] = m->steps % 2 == 0; values[1] = m->steps >= 3; return 0; }
    if (vr[0] == B) { values[0] = m->b[0]; values[1] = m->b[1]; return 0; }
    if (vr[0] == NB) { values[0] = !m->b[0]; values[1] = !m->b[1]; return 0; }
    return 3;
}
int fmi3SetBoolean(void *instance, const uint32_t *vr, size_t n, const bool *values, size_t nv) {
    Model *m = instance;
    if (n != 1 || vr[0] != B || nv != 2) return 3;
    m->b[0] = values[0]; m->b[1] = values[1];
    return 0;
}
