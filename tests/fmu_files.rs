//! FMUs as users bring them: an FMU's `min`/`max` bound what a config may set; each FMU
//! is unpacked once, into a private cache shared by `check`, the run and its processes;
//! what a killed run left is swept once, this user's only; a binary of another machine
//! and one made for a Python process are named as such; an FMU replaces a built-in
//! component in a variant of a scenario, and `parameters_from` reads its start values.

mod common;

use std::path::Path;

use common::fmu::fixture;
use common::Bounded;
use common::{orchestrator, repo, scratch, write};

/// `orchestrator ARGS` with the FMU cache in `cache`: (exit code, stderr).
fn orchestrate(cache: &Path, args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let output = orchestrator()
        .env("SIMBENCH_FMU_CACHE", cache)
        .args(args)
        .bounded_output()
        .expect("orchestrator runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn is_entry(name: &str) -> bool {
    name.len() == 64 && name.bytes().all(|b| b.is_ascii_hexdigit())
}

#[test]
fn an_fmu_s_max_bounds_the_start_a_config_gives() {
    let dir = scratch("fmu-range");
    let cache = dir.join("cache");
    for version in ["fmi2", "fmi3"] {
        let config = write(
            &dir,
            &format!("stair-{version}.toml"),
            &format!(
                "[run]\nstop_time = 1.0\n\n[components.stair]\nkind = \"fmu\"\nfmu = {:?}\nstart.counter = 12\n",
                fixture(version, "Stair").display().to_string()
            ),
        );
        let (code, stderr) = orchestrate(&cache, &["check".as_ref(), config.as_os_str()]);
        assert_eq!(code, Some(2), "{version}: {stderr}");
        assert!(
            stderr.contains(&format!(
                "stair-{version}.toml:7:17: key 'components.stair.start.counter': counter = 12 is above its plausible maximum 10"
            )),
            "{version}: {stderr}"
        );
        // Within the range it is valid.
        let valid = write(
            &dir,
            &format!("stair-{version}-ok.toml"),
            &std::fs::read_to_string(&config)
                .unwrap()
                .replace("= 12", "= 10"),
        );
        let (code, stderr) = orchestrate(&cache, &["check".as_ref(), valid.as_os_str()]);
        assert_eq!(code, Some(0), "{version}: {stderr}");
    }
    let output = orchestrator()
        .env("SIMBENCH_FMU_CACHE", &cache)
        .args(["describe", "--json"])
        .arg(fixture("fmi3", "Stair"))
        .bounded_output()
        .expect("describe runs");
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    let counter = json["variables"]
        .as_array()
        .expect("variables")
        .iter()
        .find(|v| v["name"] == "counter")
        .expect("counter")
        .clone();
    assert_eq!(counter["range"][1], 10.0, "{counter}");
}

/// `check`, then a run of processes, then a run in-process: one entry in the cache,
/// unpacked by `check`; the component process opens it; nothing else is left.
#[test]
fn each_fmu_is_unpacked_once_for_check_and_every_run() {
    let dir = scratch("fmu-cache");
    let cache = dir.join("cache");
    let config = write(
        &dir,
        "two.toml",
        &format!(
            "[run]\nstop_time = 0.05\n\n[components.a]\nkind = \"fmu\"\nfmu = {:?}\n\n[components.b]\nkind = \"fmu\"\nfmu = {:?}\n",
            fixture("fmi2", "Dahlquist").display().to_string(),
            fixture("fmi2", "Dahlquist").display().to_string(),
        ),
    );
    let (code, stderr) = orchestrate(&cache, &["check".as_ref(), config.as_os_str()]);
    assert_eq!(code, Some(0), "{stderr}");
    let entries = names(&cache);
    assert_eq!(entries.len(), 1, "two components, one FMU: {entries:?}");
    assert!(is_entry(&entries[0]), "{entries:?}");
    let entry = cache.join(&entries[0]);
    let marker = entry.join("fmu/simbench-test-marker");
    // Were it unpacked again, the marker would be gone.
    std::fs::write(&marker, "").unwrap();
    for (run, extra) in [("processes", None), ("in-process", Some("--in-process"))] {
        let out = dir.join(run);
        let mut args = vec![
            config.as_os_str(),
            "-q".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        args.extend(extra.map(std::ffi::OsStr::new));
        let (code, stderr) = orchestrate(&cache, &args);
        assert_eq!(code, Some(0), "{run}: {stderr}");
        assert!(marker.exists(), "{run}: the FMU was unpacked again");
        assert_eq!(names(&cache), entries, "{run}: {:?}", names(&cache));
    }
    // The cache is this user's only.
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&cache).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o700);
}

/// A killed run's half-filled entry (many files) and an earlier version's unpack folder
/// are swept at the next run, once; a folder of another name, or of a live process, is
/// left alone.
#[test]
fn what_a_killed_run_left_is_swept_once_and_only_that() {
    let dir = scratch("fmu-sweep");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let cache = tmp.join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o700)).unwrap();
    // Pids above the kernel's largest (2^22) are never alive.
    let dead_fill = cache.join("fill-4194305-0");
    let legacy = tmp.join("simbench-fmu-4194306");
    let live = tmp.join(format!("simbench-fmu-{}", std::process::id()));
    let users = tmp.join("simbench-fmu-notes");
    for folder in [&dead_fill, &legacy, &live, &users] {
        let files = folder.join("fmu/resources");
        std::fs::create_dir_all(&files).unwrap();
        for k in 0..2000 {
            std::fs::write(files.join(k.to_string()), b"x").unwrap();
        }
    }
    let config = write(
        &dir,
        "one.toml",
        &format!(
            "[run]\nstop_time = 0.01\n\n[components.a]\nkind = \"fmu\"\nfmu = {:?}\n",
            fixture("fmi3", "Dahlquist").display().to_string()
        ),
    );
    let out = dir.join("run");
    let output = orchestrator()
        .env("TMPDIR", &tmp)
        .env("SIMBENCH_FMU_CACHE", &cache)
        .arg(&config)
        .args(["-q", "--out"])
        .arg(&out)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(!dead_fill.exists(), "the dead run's fill is swept");
    assert!(!legacy.exists(), "the dead run's unpack folder is swept");
    assert!(live.exists(), "a live process's folder is its own");
    assert!(
        users.exists(),
        "a folder of another name is not the bench's"
    );
    // What the sweep moved aside is removed in the background, and by the next run if
    // this one ended first; never found again by name.
    let listing = names(&cache);
    assert!(
        listing
            .iter()
            .all(|n| is_entry(n) || n.starts_with("trash-")),
        "{listing:?}"
    );
}

/// An FMU in a folder: `files` (path, bytes) zipped.
fn zip_fmu(path: &Path, files: &[(String, Vec<u8>)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default();
    for (name, bytes) in files {
        zip.start_file(name.as_str(), options).unwrap();
        std::io::Write::write_all(&mut zip, bytes).unwrap();
    }
    zip.finish().unwrap();
}

fn entries_of(fmu: &Path) -> Vec<(String, Vec<u8>)> {
    use std::io::Read;
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..archive.len())
        .filter_map(|i| {
            let mut entry = archive.by_index(i).unwrap();
            if entry.is_dir() {
                return None;
            }
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).unwrap();
            Some((entry.name().expect("a name").into_owned(), bytes))
        })
        .collect()
}

#[test]
fn a_binary_of_another_machine_is_named_by_its_elf_header() {
    let dir = scratch("fmu-aarch64");
    let mut files = entries_of(&fixture("fmi2", "BouncingBall"));
    let so = files
        .iter_mut()
        .find(|(name, _)| name == "binaries/linux64/BouncingBall.so")
        .expect("the linux64 binary");
    // e_machine 183: aarch64.
    so.1[18..20].copy_from_slice(&183u16.to_le_bytes());
    let fmu = dir.join("Arm.fmu");
    zip_fmu(&fmu, &files);
    let config = write(
        &dir,
        "arm.toml",
        "[run]\nstop_time = 1.0\n\n[components.ball]\nkind = \"fmu\"\nfmu = \"Arm.fmu\"\n",
    );
    let (code, stderr) = orchestrate(&dir.join("cache"), &["check".as_ref(), config.as_os_str()]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("arm.toml:6:7: key 'components.ball.fmu': ")
            && stderr.contains(
                "Arm.fmu/binaries/linux64/BouncingBall.so: is a 64-bit ARM (aarch64) shared object; this machine needs an x86-64 shared object"
            ),
        "{stderr}"
    );
    assert!(
        !names(&dir.join("cache"))
            .iter()
            .any(|n| n.starts_with("fill-")),
        "the refused fill is removed"
    );
}

#[test]
fn an_fmu_made_for_a_python_process_says_so() {
    let dir = scratch("fmu-python");
    let fmu = common::misbehaving_fmu::build_needing_python(&dir);
    let config = write(
        &dir,
        "python.toml",
        &format!(
            "[run]\nstop_time = 0.01\n\n[components.model]\nkind = \"fmu\"\nfmu = {:?}\n",
            fmu.display().to_string()
        ),
    );
    for hosting in [None, Some("--in-process")] {
        let out = dir.join(format!("run-{}", hosting.is_some()));
        let mut args = vec![config.as_os_str(), "--out".as_ref(), out.as_os_str()];
        args.extend(hosting.map(std::ffi::OsStr::new));
        let (code, stderr) = orchestrate(&dir.join("cache"), &args);
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
        let said = format!("{stderr}\n{summary}");
        assert_eq!(code, Some(1), "{hosting:?}: {said}");
        assert!(
            said.contains("needs the Python interpreter's symbol _Py_NoneStruct")
                && said.contains("made by pythonfmu or a similar tool"),
            "{hosting:?}: {said}"
        );
    }
}

/// HW4 with its plant replaced by the same plant exported as an FMU: the base's keys of
/// the built-in plant (`sat_table`, `start.beta` …) are not the FMU's, and the
/// controller's `parameters_from = "plant"` reads the FMU's start values.
#[test]
fn an_fmu_replaces_a_built_in_component_in_a_variant() {
    let dir = scratch("fmu-variant");
    let fmu = dir.join("plant.fmu");
    let sat_table = repo().join("configs/sat_table.csv");
    let mut export = orchestrator();
    export
        .args(["export-fmu", "nonlinear_bicycle", "--out"])
        .arg(&fmu);
    for set in [
        "m=2450",
        "I_z=4331.6",
        "L=2.85",
        "l_f=1.070",
        "C_f=73305",
        "C_r=58850",
        "v_x_kph=100",
        &format!("sat_table={:?}", sat_table.display().to_string()),
    ] {
        export.args(["--set", set]);
    }
    common::succeed(&mut export);
    let variant = write(
        &dir,
        "hw4_s1_fmu.toml",
        &format!(
            "extends = {:?}\n\n[components.plant]\nkind = \"fmu\"\nfmu = \"plant.fmu\"\n\n[components.controller]\nsat_table = {:?}\n",
            common::config("hw4_s1").display().to_string(),
            sat_table.display().to_string()
        ),
    );
    let cache = dir.join("cache");
    let (code, stderr) = orchestrate(&cache, &["check".as_ref(), variant.as_os_str()]);
    assert_eq!(code, Some(0), "{stderr}");
    let out = dir.join("run");
    let (code, stderr) = orchestrate(
        &cache,
        &[
            variant.as_os_str(),
            "-q".as_ref(),
            "--in-process".as_ref(),
            "--set".as_ref(),
            "run.stop_time=0.01".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
    );
    // hw4_s1 fails its beta verdict by design, not in 0.01 s.
    assert!(matches!(code, Some(0) | Some(4)), "{stderr}");
    let given = std::fs::read_to_string(out.join("components/controller.params.toml"))
        .expect("what the controller was given");
    let table: toml::Table = given.parse().expect("TOML");
    assert_eq!(table["m"].as_float(), Some(2450.0), "{given}");
    assert_eq!(table["C_f"].as_float(), Some(73305.0), "{given}");
}
