//! Helpers of the FMU tests: the Reference FMUs in tests/fixtures/fmus, FMPy (the peer
//! the bench is checked against), runs of the orchestrator in both hostings, `check` of
//! a config text, and FMUs of our own making compiled from C with the machine's compiler.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use super::{orchestrator, repo, write, Bounded};

/// The two hostings every FMU run is tried in: own processes, then in-process.
pub const HOSTINGS: [&[&str]; 2] = [&[], &["--in-process"]];

/// A Reference FMU: `version` is "fmi2" or "fmi3".
pub fn fixture(version: &str, model: &str) -> PathBuf {
    repo()
        .join("tests/fixtures/fmus")
        .join(version)
        .join(format!("{model}.fmu"))
}

/// The virtual environment with FMPy (tests/python/requirements.txt, in
/// target/python-venv); without it the test fails, saying so.
pub fn fmpy_python() -> PathBuf {
    static PYTHON: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    PYTHON
        .get_or_init(|| super::python::venv("python-venv", "requirements.txt", "FMPy"))
        .clone()
        .unwrap_or_else(|e| panic!("FMPy is needed by this test and could not be set up:\n{e}"))
}

/// FMPy's Model Exchange result (CVode, rtol 1e-10; tests/python/fmu_me_simulate.py):
/// rows of (time, outputs…), two rows of one time at each event.
pub fn fmpy_model_exchange(dir: &Path, fmu: &Path, stop: f64, interval: f64) -> Vec<Vec<f64>> {
    let result = dir.join(format!(
        "fmpy-{}.csv",
        fmu.to_string_lossy().replace('/', "_")
    ));
    let output = Command::new(fmpy_python())
        .arg(repo().join("tests/python/fmu_me_simulate.py"))
        .arg(fmu)
        .arg(&result)
        .args([
            stop.to_string(),
            interval.to_string(),
            "CVode".into(),
            "1e-10".into(),
        ])
        .bounded_output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "FMPy: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read_to_string(&result)
        .expect("FMPy's result")
        .lines()
        .skip(1)
        .map(|line| {
            line.split(',')
                .map(|c| c.parse().expect("a number"))
                .collect()
        })
        .collect()
}

/// Runs `config` with its results in `out` and `extra` arguments, failing the test
/// (naming `what`) unless the run succeeds.
pub fn run_ok(config: &Path, out: &Path, extra: &[&str], what: &str) -> Output {
    let output = orchestrator()
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        output.status.success(),
        "{what} {extra:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// `orchestrator check` on a config text written to `dir/name`: the exit code and stderr.
pub fn check(dir: &Path, name: &str, text: &str) -> (Option<i32>, String) {
    let path = write(dir, name, text);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// An FMU of our own making: its C source, description and where the library goes.
pub struct OwnFmu<'a> {
    /// The file name of the FMU and of its library, without extension.
    pub name: &'a str,
    pub source: &'a str,
    pub description: &'a str,
    /// The folder of the library inside the archive (FMI 2 `binaries/linux64`, FMI 3
    /// `binaries/x86_64-linux`).
    pub platform: &'a str,
    /// The library's file name (the model identifier with `.so`).
    pub library: &'a str,
}

impl OwnFmu<'_> {
    /// Compiles the library with the machine's C compiler and zips the FMU into `dir`,
    /// with a resource file of `resource_bytes` zeros besides when that is not 0.
    pub fn build(&self, dir: &Path, resource_bytes: usize) -> PathBuf {
        let source = dir.join(format!("{}.c", self.name));
        let library = dir.join(format!("{}.so", self.name));
        std::fs::write(&source, self.source).unwrap();
        let output = Command::new("cc")
            .args(["-shared", "-fPIC", "-O1", "-o"])
            .arg(&library)
            .arg(&source)
            .bounded_output()
            .expect("the C compiler runs");
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let fmu = dir.join(format!("{}.fmu", self.name));
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        zip.start_file("modelDescription.xml", options).unwrap();
        std::io::Write::write_all(&mut zip, self.description.as_bytes()).unwrap();
        zip.start_file(format!("{}/{}", self.platform, self.library), options)
            .unwrap();
        std::io::Write::write_all(&mut zip, &std::fs::read(&library).unwrap()).unwrap();
        if resource_bytes > 0 {
            zip.start_file("resources/large.bin", options).unwrap();
            let block = vec![0u8; 1 << 20];
            for _ in 0..resource_bytes.div_ceil(block.len()) {
                std::io::Write::write_all(&mut zip, &block).unwrap();
            }
        }
        zip.finish().unwrap();
        fmu
    }
}

/// A Van der Pol oscillator, FMI 2.0 Model Exchange only (tests/common/fmus/
/// van_der_pol.c): x0' = x1, x1' = mu ((1 − x0²) x1) − x0, mu = 1, x0 = 2, x1 = 0 at
/// the start; outputs x0 and x1.
pub fn van_der_pol(dir: &Path) -> PathBuf {
    OwnFmu {
        name: "VanDerPol",
        source: include_str!("fmus/van_der_pol.c"),
        description: include_str!("fmus/van_der_pol.xml"),
        platform: "binaries/linux64",
        library: "VanDerPol.so",
    }
    .build(dir, 0)
}

/// `orchestrator check` refuses the config text `name` (exit 2) with every one of
/// `expected` in its message, which names the file and line.
pub fn assert_refused(dir: &Path, name: &str, text: &str, expected: &[&str]) {
    let (code, stderr) = check(dir, &format!("{name}.toml"), text);
    assert_eq!(code, Some(2), "{name}: {stderr}");
    for part in expected {
        assert!(stderr.contains(part), "{name}: {part:?} in {stderr}");
    }
    assert!(
        stderr.contains(&format!("{name}.toml:")),
        "{name}: {stderr}"
    );
}

/// An FMI 3.0 Co-Simulation FMU with arrays of Int32, Int64, UInt8 and Boolean
/// (tests/common/fmus/integer_arrays.c says what each is).
pub fn integer_arrays(dir: &Path) -> PathBuf {
    OwnFmu {
        name: "IntegerArrays",
        source: include_str!("fmus/integer_arrays.c"),
        description: include_str!("fmus/integer_arrays.xml"),
        platform: "binaries/x86_64-linux",
        library: "IntegerArrays.so",
    }
    .build(dir, 0)
}
