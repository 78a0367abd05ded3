//! An FMI 3.0 Co-Simulation FMU that misbehaves on purpose from step `fail_at` on, as
//! its `mode` says: 0 crashes (SIGSEGV), 1 returns Error, 2 never returns from `doStep`
//! (asleep), 3 never returns (a busy loop). Built from C with the machine's compiler.

use std::path::{Path, PathBuf};

use super::fmu::OwnFmu;

const CRASHING: &str = r#"
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

typedef void (*log_message)(void *env, int status, const char *category, const char *message);
typedef struct { void *env; log_message log; double fail_at; double mode; double steps; } Model;

const char *fmi3GetVersion(void) { return "3.0"; }
void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
    bool visible, bool logging_on, bool event_mode, bool early_return,
    const uint32_t *required, size_t n_required, void *env, log_message log, void *update) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging_on;
    (void)event_mode; (void)early_return; (void)required; (void)n_required; (void)update;
    Model *m = calloc(1, sizeof(Model));
    m->env = env; m->log = log; m->fail_at = 1e9;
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
    if (m->steps >= m->fail_at) {
        if (m->mode == 0) { volatile int *nowhere = NULL; *nowhere = 1; }
        if (m->mode == 2) { for (;;) sleep(1000); }
        if (m->mode == 3) { for (volatile unsigned long k = 0;; k++) {} }
        m->log(m->env, 3, "logStatusError", "the model gave up");
        return 3;
    }
    m->steps += 1;
    return 0;
}
int fmi3GetFloat64(void *instance, const uint32_t *vr, size_t n, double *values, size_t nv) {
    (void)nv;
    Model *m = instance;
    for (size_t k = 0; k < n; k++)
        values[k] = vr[k] == 1 ? m->fail_at : vr[k] == 2 ? m->mode : m->steps;
    return 0;
}
int fmi3SetFloat64(void *instance, const uint32_t *vr, size_t n, const double *values, size_t nv) {
    (void)nv;
    Model *m = instance;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 1) m->fail_at = values[k];
        if (vr[k] == 2) m->mode = values[k];
    }
    return 0;
}
"#;

const CRASHING_DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Crashing" instantiationToken="{crashing}">
  <CoSimulation modelIdentifier="Crashing"/>
  <ModelVariables>
    <Float64 name="fail_at" valueReference="1" causality="parameter" variability="fixed" start="1e9"/>
    <Float64 name="mode" valueReference="2" causality="parameter" variability="fixed" start="0" description="0: crash (SIGSEGV); 1: return Error; 2: never return (asleep); 3: never return (a busy loop)"/>
    <Float64 name="steps" valueReference="3" causality="output" variability="discrete" initial="exact" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
  </ModelStructure>
</fmiModelDescription>
"#;

fn crashing<'a>(name: &'a str, source: &'a str) -> OwnFmu<'a> {
    OwnFmu {
        name,
        source,
        description: CRASHING_DESCRIPTION,
        platform: "binaries/x86_64-linux",
        library: "Crashing.so",
    }
}

/// Compiles the misbehaving FMU with the machine's C compiler and zips it into `dir`.
pub fn build(dir: &Path) -> PathBuf {
    build_with_resource(dir, 0)
}

/// The same FMU with a resource file of `bytes` zeros besides (a large FMU, seconds to
/// unpack).
pub fn build_with_resource(dir: &Path, bytes: usize) -> PathBuf {
    let name = if bytes > 0 { "Large" } else { "Crashing" };
    crashing(name, CRASHING).build(dir, bytes)
}

/// The same FMU made as pythonfmu makes one: its library uses Python's C API
/// (`_Py_NoneStruct`) without linking libpython, to be loaded into a Python process.
pub fn build_needing_python(dir: &Path) -> PathBuf {
    let python =
        "\nextern char _Py_NoneStruct;\nvoid *simbench_none(void) { return &_Py_NoneStruct; }\n";
    crashing("NeedsPython", &format!("{CRASHING}{python}")).build(dir, 0)
}
