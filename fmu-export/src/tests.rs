//! The runtime without an importer: an FMU's resources unpacked into a folder, driven
//! through [`Instance`] and through the C API as an importer would, wrong calls included.

use std::ffi::{c_char, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::fmi3::*;
use crate::instance::{Instance, State};
use crate::layout::{FmiCausality, Initial, Variability};
use crate::package;
use crate::FmiVersion;

const SETTINGS: &[&str] = &["K_LK=0.04", "delta_max=0.5"];

/// A scratch folder, removed when the test is done with it.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Exports lane_keeping, unpacks its resources into a fresh folder; returns the folder
/// and the token of the description.
fn unpacked(version: FmiVersion, name: &str) -> (Scratch, String) {
    let settings: Vec<String> = SETTINGS.iter().map(|s| s.to_string()).collect();
    unpacked_kind("lane_keeping", &settings, version, name)
}

/// HW4's controller: the vehicle of configs/base/hw3_vehicle.toml at 100 km/h.
fn sliding_mode_settings() -> Vec<String> {
    let table = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sat_table.csv");
    let mut settings: Vec<String> = [
        "m=2450",
        "I_z=4331.6",
        "L=2.85",
        "l_f=1.07",
        "C_f=73305",
        "C_r=58850",
        "v_x=27.77777777777778",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    settings.push(format!("sat_table={:?}", table.display().to_string()));
    settings
}

/// Exports `kind` with `settings`, unpacks its resources into a fresh folder; returns the
/// folder and the token of the description.
fn unpacked_kind(
    kind: &str,
    settings: &[String],
    version: FmiVersion,
    name: &str,
) -> (Scratch, String) {
    crate::register_builtin_kinds();
    let fmu = package::export(kind, settings, version, b"library").unwrap();
    let dir = std::env::temp_dir().join(format!("simbench-fmu-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(fmu.bytes)).unwrap();
    for i in 0..archive.len() {
        let mut file = archive.by_index(i).unwrap();
        let path = dir.join(file.name().unwrap().to_string());
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    let attribute = match version {
        FmiVersion::V2 => "guid=\"",
        FmiVersion::V3 => "instantiationToken=\"",
    };
    let xml = &fmu.model_description;
    let start = xml.find(attribute).unwrap() + attribute.len();
    let token = xml[start..start + 38].to_string();
    (Scratch(dir), token)
}

fn vr(instance: &Instance, name: &str) -> u32 {
    let d = instance.description();
    // time, then the description's variables in order (lane_keeping has no locals).
    1 + d.variables.iter().position(|v| v.name == name).unwrap() as u32
}

#[test]
fn an_instance_runs_the_lifecycle_and_refuses_calls_out_of_order() {
    let (dir, token) = unpacked(FmiVersion::V2, "lifecycle");
    let resources = dir.join("resources");
    assert!(Instance::new(&resources, "{wrong}", FmiVersion::V2).is_err());
    assert!(
        Instance::new(&resources, &token, FmiVersion::V3).is_err(),
        "the token names the version"
    );
    let mut fmu = Instance::new(&resources, &token, FmiVersion::V2).unwrap();
    let (e_l, delta_f, k_lk) = (vr(&fmu, "e_L"), vr(&fmu, "delta_f"), vr(&fmu, "K_LK"));
    assert!(
        fmu.do_step(0.0, 0.001).is_err(),
        "a step before initialisation"
    );
    fmu.set_real(k_lk, 0.08).unwrap();
    fmu.setup(0.0).unwrap();
    fmu.enter_initialization().unwrap();
    fmu.set_real(e_l, 2.0).unwrap();
    fmu.exit_initialization().unwrap();
    assert_eq!(
        fmu.get_real(delta_f).unwrap(),
        0.0,
        "a discrete output before its first step"
    );
    assert!(fmu
        .set_real(k_lk, 1.0)
        .unwrap_err()
        .to_string()
        .contains("fixed once initialised"));
    fmu.do_step(0.0, 0.001).unwrap();
    assert_eq!(
        fmu.get_real(delta_f).unwrap(),
        -0.16,
        "-K_LK e_L with the K_LK set"
    );
    assert_eq!(fmu.get_real(0).unwrap(), 0.001, "time");
    assert!(fmu.set_real(delta_f, 1.0).is_err(), "an output");
    assert!(fmu.get_real(999).is_err());
    assert!(fmu.do_step(f64::NAN, 0.001).is_err());
    fmu.terminate().unwrap();
    assert_eq!(fmu.state(), State::Terminated);
    fmu.reset();
    assert_eq!(
        fmu.get_real(k_lk).unwrap(),
        0.04,
        "reset restores the exported value"
    );
    fmu.set_real(vr(&fmu, "delta_max"), -1.0).unwrap();
    fmu.enter_initialization().unwrap();
    let refused = fmu.exit_initialization().unwrap_err().to_string();
    assert!(
        refused.contains("lane_keeping refuses its parameters"),
        "{refused}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_kinds_tunable_parameters_are_tunable_in_the_fmu_and_only_those() {
    crate::register_builtin_kinds();
    let lane_keeping: Vec<String> = SETTINGS.iter().map(|s| s.to_string()).collect();
    for (kind, settings, tunable) in [
        (
            "sliding_mode_yaw",
            sliding_mode_settings(),
            &["K", "Phi", "rho", "M_z_max"][..],
        ),
        ("lane_keeping", lane_keeping, &[][..]),
    ] {
        for version in [FmiVersion::V2, FmiVersion::V3] {
            let fmu = package::export(kind, &settings, version, b"library").unwrap();
            let parameters: Vec<_> = fmu
                .variables
                .iter()
                .filter(|v| v.causality == FmiCausality::Parameter)
                .collect();
            let marked: Vec<&str> = parameters
                .iter()
                .filter(|v| v.variability == Variability::Tunable)
                .map(|v| v.name.as_str())
                .collect();
            assert_eq!(marked, tunable, "{kind} {version:?}");
            for v in &parameters {
                assert_eq!(v.initial, Some(Initial::Exact), "{}", v.name);
                if !tunable.contains(&v.name.as_str()) {
                    assert_eq!(v.variability, Variability::Fixed, "{}", v.name);
                }
            }
            // Nothing else is tunable: not a calculated parameter, a constant or a port.
            let anywhere = fmu
                .variables
                .iter()
                .filter(|v| v.variability == Variability::Tunable)
                .count();
            assert_eq!(anywhere, tunable.len());
            let xml = &fmu.model_description;
            assert_eq!(
                xml.matches("variability=\"tunable\"").count(),
                tunable.len(),
                "{kind} {version:?}"
            );
            for name in tunable {
                let at = xml.find(&format!("name=\"{name}\"")).unwrap();
                let element = &xml[at..at + xml[at..].find('>').unwrap()];
                assert!(
                    element.contains(
                        "causality=\"parameter\" variability=\"tunable\" initial=\"exact\""
                    ),
                    "{element}"
                );
            }
        }
    }
}

#[test]
fn a_tunable_parameter_set_while_stepping_acts_from_the_next_step() {
    let (dir, token) = unpacked_kind(
        "sliding_mode_yaw",
        &sliding_mode_settings(),
        FmiVersion::V2,
        "tunable",
    );
    let mut fmu = Instance::new(&dir.join("resources"), &token, FmiVersion::V2).unwrap();
    let vr = |fmu: &Instance, name: &str| vr(fmu, name);
    let (k, phi, i_z, v_x) = (
        vr(&fmu, "K"),
        vr(&fmu, "Phi"),
        vr(&fmu, "I_z"),
        vr(&fmu, "v_x"),
    );
    let (m_z, m_z_eq, s) = (vr(&fmu, "M_z"), vr(&fmu, "M_z_eq"), vr(&fmu, "s"));
    // Before initialisation ends a tunable parameter is a start value like the others.
    fmu.set_real(phi, 1.0).unwrap();
    fmu.setup(0.0).unwrap();
    fmu.enter_initialization().unwrap();
    for (name, x) in [
        ("beta", 0.0),
        ("gamma", 0.2),
        ("delta_f", 0.02),
        ("mu", 0.85),
    ] {
        fmu.set_real(vr(&fmu, name), x).unwrap();
    }
    fmu.exit_initialization().unwrap();
    let h = 0.001;
    let law = |fmu: &mut Instance| {
        let sat = (fmu.get_real(s).unwrap() / fmu.get_real(phi).unwrap()).clamp(-1.0, 1.0);
        fmu.get_real(m_z_eq).unwrap() - fmu.get_real(i_z).unwrap() * fmu.get_real(k).unwrap() * sat
    };
    fmu.do_step(0.0, h).unwrap();
    let before = fmu.get_real(m_z).unwrap();
    assert_eq!(before, law(&mut fmu));
    fmu.set_real(k, 3.0).unwrap();
    assert_eq!(fmu.get_real(k).unwrap(), 3.0, "reads as set");
    assert_eq!(
        fmu.get_real(m_z).unwrap(),
        before,
        "the outputs of the last step"
    );
    fmu.do_step(h, h).unwrap();
    let after = fmu.get_real(m_z).unwrap();
    assert_eq!(after, law(&mut fmu));
    // M_z_eq and s do not depend on K: M_z moves by -I_z ΔK s/Φ (ΔK = 1, Φ = 1).
    let moved = -fmu.get_real(i_z).unwrap() * fmu.get_real(s).unwrap();
    assert!(moved.abs() > 1.0, "{moved}");
    assert!(
        ((after - before) - moved).abs() <= 1e-9 * before.abs().max(1.0),
        "{before} -> {after}, expected a move of {moved}"
    );
    // Refused by the model: nothing changes, the next step is as before.
    let refused = fmu.set_real(k, -1.0).unwrap_err().to_string();
    assert!(
        refused.starts_with("sliding_mode_yaw refuses K = -1 while stepping: parameter K = -1"),
        "{refused}"
    );
    assert_eq!(fmu.get_real(k).unwrap(), 3.0);
    fmu.do_step(2.0 * h, h).unwrap();
    assert_eq!(fmu.get_real(m_z).unwrap(), after, "the model kept K = 3");
    // A fixed parameter stays fixed, and says what can be tuned.
    let fixed = fmu.set_real(v_x, 10.0).unwrap_err().to_string();
    assert_eq!(
        fixed,
        "'v_x' (parameter) cannot be set in Step: fixed parameters and start values are fixed once initialised (the tunable parameters can: K, Phi, rho, M_z_max)"
    );
    fmu.terminate().unwrap();
    assert!(fmu.set_real(k, 2.0).is_err(), "not once terminated");
    fmu.reset();
    assert_eq!(fmu.get_real(k).unwrap(), 2.0, "reset: the exported value");
}

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn log_message(
    _environment: *mut c_void,
    status: Fmi3Status,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the library passes a NUL-terminated message.
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(format!("{status}: {text}"));
}

fn logged() -> Vec<String> {
    std::mem::take(&mut *LOG.lock().unwrap())
}

fn instantiate(resources: &Path, token: &str) -> Fmi3Instance {
    let name = CString::new("lk").unwrap();
    let token = CString::new(token).unwrap();
    let path = CString::new(format!("{}/", resources.display())).unwrap();
    // SAFETY: valid strings, no intermediate variables, a logger of the right type.
    unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            path.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log_message),
            std::ptr::null(),
        )
    }
}

#[test]
fn the_c_api_checks_every_pointer_and_reports_through_the_logger() {
    let (dir, token) = unpacked(FmiVersion::V3, "c-api");
    let resources = dir.join("resources");
    logged();
    assert!(instantiate(&resources, "{not it}").is_null());
    assert!(logged()
        .iter()
        .any(|l| l.starts_with("3: fmi3InstantiateCoSimulation: the FMU's description has token")));
    let fmu = instantiate(&resources, &token);
    assert!(!fmu.is_null());
    // SAFETY: every call below passes either valid pointers or ones the API must refuse.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(fmu, false, 0.0, 0.0, false, 0.0),
            FMI3_OK
        );
        assert_eq!(fmi3ExitInitializationMode(fmu), FMI3_OK);
        let e_l = 3u32; // time, K_LK, delta_max, e_L
        assert_eq!(fmi3SetFloat64(fmu, &e_l, 1, &1.0, 1), FMI3_OK);
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
        let status = fmi3DoStep(
            fmu,
            0.0,
            0.001,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        );
        assert_eq!(status, FMI3_OK);
        assert_eq!(
            (event, terminate, early, last),
            (false, false, false, 0.001)
        );
        let (delta_f, mut value) = (4u32, f64::NAN);
        assert_eq!(fmi3GetFloat64(fmu, &delta_f, 1, &mut value, 1), FMI3_OK);
        assert_eq!(value, -0.04);
        // A NULL array, counts that do not match, an out-argument missing.
        assert_eq!(
            fmi3GetFloat64(fmu, std::ptr::null(), 1, &mut value, 1),
            FMI3_ERROR
        );
        assert!(logged()
            .iter()
            .any(|l| l.contains("fmi3GetFloat64: valueReferences is NULL")));
        assert_eq!(fmi3Reset(fmu), FMI3_OK);
        assert_eq!(fmi3GetFloat64(fmu, &delta_f, 1, &mut value, 2), FMI3_ERROR);
        assert_eq!(fmi3Reset(fmu), FMI3_OK);
        fmi3EnterInitializationMode(fmu, false, 0.0, 0.0, false, 0.0);
        fmi3ExitInitializationMode(fmu);
        let status = fmi3DoStep(
            fmu,
            0.0,
            0.001,
            true,
            std::ptr::null_mut(),
            &mut terminate,
            &mut early,
            &mut last,
        );
        assert_eq!(status, FMI3_ERROR);
        assert!(logged()
            .iter()
            .any(|l| l.contains("eventHandlingNeeded is NULL")));
        // What is not supported says so; setting a constant names it.
        assert_eq!(fmi3EnterEventMode(fmu), FMI3_ERROR);
        assert!(logged()
            .iter()
            .any(|l| l.contains("fmi3EnterEventMode: not supported")));
        // Pointers this library did not make, or has freed, are refused without use.
        let mut foreign = 0u64;
        let foreign = &mut foreign as *mut u64 as Fmi3Instance;
        assert_eq!(fmi3Reset(foreign), FMI3_ERROR);
        assert_eq!(fmi3Reset(std::ptr::null_mut()), FMI3_ERROR);
        fmi3FreeInstance(fmu);
        assert_eq!(fmi3Reset(fmu), FMI3_ERROR, "a freed instance");
        fmi3FreeInstance(fmu);
        assert!(
            logged().is_empty(),
            "nothing reaches a freed instance's logger"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn fmi2_refuses_model_exchange_and_foreign_pointers() {
    use crate::fmi2::*;
    let (dir, token) = unpacked(FmiVersion::V2, "fmi2");
    let uri = CString::new(format!("file://{}", dir.join("resources").display())).unwrap();
    let (name, guid) = (CString::new("lk").unwrap(), CString::new(token).unwrap());
    let callbacks = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: valid strings and callbacks; the pointers refused are never dereferenced.
    unsafe {
        let me = fmi2Instantiate(
            name.as_ptr(),
            0,
            guid.as_ptr(),
            uri.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(me.is_null(), "Model Exchange");
        let no_callbacks = fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(no_callbacks.is_null());
        let fmu = fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!fmu.is_null());
        assert_eq!(fmi2SetupExperiment(fmu, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(fmu), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(fmu), FMI2_OK);
        assert_eq!(fmi2DoStep(fmu, 0.0, 0.001, 1), FMI2_OK);
        let mut x = 0.0;
        assert_eq!(fmi2GetReal(fmu, &0, 1, &mut x), FMI2_OK);
        assert_eq!(x, 0.001);
        assert_eq!(fmi2GetReal(fmu, &0, 1, std::ptr::null_mut()), FMI2_ERROR);
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()), c"default");
        fmi2FreeInstance(fmu);
        assert_eq!(
            fmi2DoStep(fmu, 0.001, 0.001, 1),
            FMI2_ERROR,
            "a freed instance"
        );
        fmi2FreeInstance(std::ptr::null_mut());
    }
    std::fs::remove_dir_all(dir).unwrap();
}
