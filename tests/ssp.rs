//! SSP systems run as scenarios: packages built here from the Modelica Reference FMUs
//! (nested systems, a CSV table, a linear transformation, a parameter set in a file with a prefix and a
//! mapping, a suppressed unit conversion, Model Exchange), checked against what the
//! bench's own wiring gives, laid under TOML scenarios, and broken on purpose.

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};

use common::{orchestrator, python, run, scratch, write, Bounded, Log};

const NAMESPACES: &str = r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
    xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd""#;

/// Dahlquist (x' = -k x) feeds a Feedthrough inside the nested system `SuT` through the
/// system's connector `u` with y = 2 x + 1; the nested system's output feeds a second
/// Feedthrough. `k` is bound inline; the nested Feedthrough's parameters come from
/// `params.ssv` bound at the top with prefix `SuT.`, one through `mapping.ssm` (× 10).
const CHAIN: &str = r#"
  <ssd:System name="Root">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="params.ssv" prefix="SuT.">
        <ssd:ParameterMapping source="mapping.ssm"/>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="source" source="resources/Dahlquist.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="source">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:System name="SuT">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="gain" source="resources/Feedthrough.fmu">
            <ssd:Connectors>
              <ssd:Connector name="Float64_continuous_input" kind="input"><ssc:Real/></ssd:Connector>
              <ssd:Connector name="Float64_continuous_output" kind="output"><ssc:Real/></ssd:Connector>
            </ssd:Connectors>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="u" endElement="gain" endConnector="Float64_continuous_input"/>
          <ssd:Connection startElement="gain" startConnector="Float64_continuous_output" endConnector="y"/>
        </ssd:Connections>
      </ssd:System>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="x" endElement="SuT" endConnector="u">
        <ssc:LinearTransformation factor="2" offset="1"/>
      </ssd:Connection>
      <ssd:Connection startElement="SuT" startConnector="y" endElement="sink" endConnector="Float64_continuous_input"/>
    </ssd:Connections>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.1"/></oms:SimulationInformation></oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>"#;

const PARAMS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="sut" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="gain.Float64_fixed_parameter"><ssv:Real value="3"/></ssv:Parameter>
    <ssv:Parameter name="gainK"><ssv:Real value="0.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

const MAPPING: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssm:ParameterMapping version="1.0" xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssm:MappingEntry source="SuT.gainK" target="SuT.gain.Float64_tunable_parameter">
    <ssc:LinearTransformation factor="10" offset="0"/>
  </ssm:MappingEntry>
</ssm:ParameterMapping>
"#;

fn ssd(body: &str) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription version=\"1.0\" name=\"test\"\n    {NAMESPACES}>{body}\n</ssd:SystemStructureDescription>\n"
    )
}

fn fixture(version: &str, model: &str) -> PathBuf {
    common::repo()
        .join("tests/fixtures/fmus")
        .join(version)
        .join(format!("{model}.fmu"))
}

/// A package folder: `SystemStructure.ssd` with `body`, the other files, and the FMI 2
/// Reference FMUs Dahlquist, Feedthrough and Stair under `resources/`.
fn package(dir: &Path, body: &str, files: &[(&str, &str)]) -> PathBuf {
    let root = dir.join("system");
    std::fs::create_dir_all(root.join("resources")).unwrap();
    for model in ["Dahlquist", "Feedthrough", "Stair"] {
        std::fs::copy(
            fixture("fmi2", model),
            root.join(format!("resources/{model}.fmu")),
        )
        .unwrap();
    }
    write(&root, "SystemStructure.ssd", &ssd(body));
    for (name, text) in files {
        write(&root, name, text);
    }
    root
}

/// The folder zipped as an `.ssp` archive beside it.
fn archive(folder: &Path) -> PathBuf {
    let path = folder.with_extension("ssp");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    let mut files = vec![];
    collect_files(folder, folder, &mut files);
    files.sort();
    for relative in files {
        zip.start_file(relative.to_string_lossy(), options).unwrap();
        zip.write_all(&std::fs::read(folder.join(&relative)).unwrap())
            .unwrap();
    }
    zip.finish().unwrap();
    path
}

fn collect_files(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect_files(root, &path, out);
        } else {
            out.push(path.strip_prefix(root).unwrap().to_path_buf());
        }
    }
}

fn chain(dir: &Path) -> PathBuf {
    package(
        dir,
        CHAIN,
        &[("params.ssv", PARAMS), ("mapping.ssm", MAPPING)],
    )
}

/// FMPy reads (and validates against the SSP 1.0 schemas) the package, as another
/// tool would: the test packages are standard ones.
fn assert_fmpy_reads(ssp: &Path) {
    let python = python::venv("python-venv", "requirements.txt", "FMPy (the SSP schemas)")
        .expect("the test venv");
    let script = "import sys\nfrom fmpy.ssp.ssd import read_ssd\nread_ssd(sys.argv[1])\n";
    let output = std::process::Command::new(python)
        .args(["-c", script])
        .arg(ssp)
        .bounded_output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "FMPy does not read {}: {}",
        ssp.display(),
        String::from_utf8_lossy(&output.stderr)
    );
}

fn params_file(run_dir: &Path, component: &str) -> toml::Table {
    let text = std::fs::read_to_string(
        run_dir
            .join("components")
            .join(format!("{component}.params.toml")),
    )
    .unwrap();
    text.parse().unwrap()
}

/// Stair's counter (1, 2, 3, … one a second) feeds a Feedthrough's integer input through
/// an integer mapping; that Feedthrough's boolean output feeds a second one's boolean
/// input through a boolean mapping that inverts it. `stop` is the run's stop time.
fn mappings(stop: &str) -> String {
    format!(
        r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="stair" source="resources/Stair.fmu"/>
      <ssd:Component name="ft" source="resources/Feedthrough.fmu"/>
      <ssd:Component name="ft2" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="stair" startConnector="counter" endElement="ft" endConnector="Int32_input">
        <ssc:IntegerMappingTransformation>
          <ssc:MapEntry source="1" target="10"/>
          <ssc:MapEntry source="2" target="-20"/>
          <ssc:MapEntry source="3" target="30"/>
        </ssc:IntegerMappingTransformation>
      </ssd:Connection>
      <ssd:Connection startElement="ft" startConnector="Boolean_output" endElement="ft2" endConnector="Boolean_input">
        <ssc:BooleanMappingTransformation>
          <ssc:MapEntry source="false" target="true"/>
          <ssc:MapEntry source="true" target="false"/>
        </ssc:BooleanMappingTransformation>
      </ssd:Connection>
    </ssd:Connections>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.5"/></oms:SimulationInformation></oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}"/>"#
    )
}

#[test]
fn integer_and_boolean_mappings_map_each_value_in_both_hostings() {
    let dir = scratch("ssp-mappings");
    let folder = package(&dir, &mappings("2.5"), &[]);
    let ssp = archive(&folder);
    assert_fmpy_reads(&ssp);
    let processes = run(&ssp, &["-q"]);
    processes.assert_ok();
    let log = processes.log();
    let counter = log.column("stair.counter");
    let int = log.column("ft.Int32_output");
    let boolean = log.column("ft.Boolean_output");
    let inverted = log.column("ft2.Boolean_output");
    assert_eq!(counter.len(), 6, "{counter:?}");
    let map = |c: f64| match c as i64 {
        1 => 10.0,
        2 => -20.0,
        3 => 30.0,
        other => panic!("counter {other}"),
    };
    for k in 0..counter.len() - 1 {
        // Feedthrough's output after a step is the input it held.
        assert_eq!(
            int[k + 1],
            map(counter[k]),
            "step {k}: {int:?} from {counter:?}"
        );
        assert_eq!(boolean[k], 0.0);
        assert_eq!(inverted[k + 1], 1.0, "step {k}: {inverted:?}");
    }
    // All three counter values passed through.
    assert_eq!(counter[counter.len() - 1], 3.0, "{counter:?}");
    // The run's record of the input says how it was fed: the table, sorted by source.
    let inputs = std::fs::read_to_string(processes.dir.join("components/ft.inputs.toml")).unwrap();
    let table: toml::Table = inputs.parse().unwrap();
    let entries: Vec<Vec<f64>> = table["Int32_input"]["map"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            e.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(entries, [[1.0, 10.0], [2.0, -20.0], [3.0, 30.0]]);
    let in_process = run(&ssp, &["-q", "--in-process"]);
    in_process.assert_ok();
    assert_eq!(in_process.log_bytes(), processes.log_bytes());
}

#[test]
fn a_value_a_mapping_does_not_list_fails_the_run_naming_the_connection_and_value() {
    let dir = scratch("ssp-unmapped");
    // At 3 s the counter is 4, which the map does not list.
    let folder = package(&dir, &mappings("4"), &[]);
    for hosting in [&["-q"][..], &["-q", "--in-process"]] {
        let failed = run(&folder, hosting);
        assert_ne!(failed.code(), Some(0), "{hosting:?}: {}", failed.stderr());
        let stderr = failed.stderr();
        assert!(
            stderr.contains(
                "connection stair.counter -> ft.Int32_input: the value 4 is not in its mapping"
            ),
            "{hosting:?}: {stderr}"
        );
    }
}

#[test]
fn a_nested_system_runs_as_its_connections_and_parameters_say_from_folder_and_archive() {
    let dir = scratch("ssp-chain");
    let folder = chain(&dir);
    let ssp = archive(&folder);
    assert_fmpy_reads(&ssp);

    let from_folder = run(&folder, &["-q"]);
    from_folder.assert_ok();
    let log = from_folder.log();
    let time = log.column("time");
    // The step and stop time of the SSD: OMSimulator's FixedStepMaster and the default
    // experiment.
    assert_eq!(time.len(), 11, "{:?}", time);
    assert_eq!(*time.last().unwrap(), 1.0);
    let x = log.column("source.x");
    let gain = log.column("SuT.gain.Float64_continuous_output");
    let sink = log.column("sink.Float64_continuous_output");
    // k = 2 from the inline binding: Dahlquist's explicit Euler step, x_{k+1} = (1 - k h) x_k.
    assert!((x[1] - 0.8).abs() < 1e-12, "x = {x:?}");
    for k in 0..time.len() - 1 {
        // Feedthrough's output after a step is the input it held: the linear
        // transformation 2 x + 1 through SuT's connector u, then SuT.y to the sink.
        assert_eq!(gain[k + 1], 2.0 * x[k] + 1.0, "step {k}");
        assert_eq!(sink[k + 1], gain[k], "step {k}");
    }
    // SuT's output connector, logged under its system's name.
    assert_eq!(log.column("SuT.y"), gain);
    let gain_params = params_file(&from_folder.dir, "SuT.gain");
    assert_eq!(gain_params["Float64_fixed_parameter"].as_float(), Some(3.0));
    // 0.5 from params.ssv, mapped by mapping.ssm with factor 10.
    assert_eq!(
        gain_params["Float64_tunable_parameter"].as_float(),
        Some(5.0)
    );
    let source_params = params_file(&from_folder.dir, "source");
    assert_eq!(source_params["k"].as_float(), Some(2.0));

    let from_archive = run(&ssp, &["-q"]);
    from_archive.assert_ok();
    assert_eq!(
        from_archive.log_bytes(),
        from_folder.log_bytes(),
        "the archive and its folder give other logs"
    );
    let in_process = run(&ssp, &["-q", "--in-process"]);
    in_process.assert_ok();
    assert_eq!(in_process.log_bytes(), from_folder.log_bytes());
}

/// The chain in SSP 2.0: its namespaces and its typed elements (`ssc:Float64`,
/// `ssv:Float64`) give the same log as the 1.0 package.
#[test]
fn an_ssp_2_package_runs_as_its_1_0_twin() {
    let dir = scratch("ssp-2");
    let one = run(&chain(&dir.join("one")), &["-q"]);
    one.assert_ok();
    let to_2 = |text: &str| {
        text.replace("SSP1/", "SSP2/")
            .replace("<ssc:Real", "<ssc:Float64")
            .replace("<ssv:Real", "<ssv:Float64")
            .replace("version=\"1.0\"", "version=\"2.0\"")
            // The XML declaration stays XML 1.0.
            .replace("<?xml version=\"2.0\"", "<?xml version=\"1.0\"")
    };
    let root = dir.join("two").join("system");
    std::fs::create_dir_all(root.join("resources")).unwrap();
    for model in ["Dahlquist", "Feedthrough", "Stair"] {
        std::fs::copy(
            fixture("fmi2", model),
            root.join(format!("resources/{model}.fmu")),
        )
        .unwrap();
    }
    write(&root, "SystemStructure.ssd", &to_2(&ssd(CHAIN)));
    write(&root, "params.ssv", &to_2(PARAMS));
    write(&root, "mapping.ssm", &to_2(MAPPING));
    let two = run(&root, &["-q"]);
    two.assert_ok();
    assert_eq!(two.log_bytes(), one.log_bytes());
}

#[test]
fn a_scenario_lays_its_run_settings_values_and_verdicts_over_a_system() {
    let dir = scratch("ssp-layered");
    let folder = chain(&dir);
    archive(&folder);
    let config = write(
        &dir,
        "over.toml",
        r#"system = "system.ssp"

[run]
stop_time = 0.5

[components."SuT.gain"]
Float64_fixed_parameter = 7

[verdicts.sink_follows]
signal = "sink.Float64_continuous_output"
check = "max"
max = 3.0
"#,
    );
    let layered = run(&config, &["-q", "--set", "components.source.k=1"]);
    layered.assert_ok();
    assert_eq!(layered.log().column("time").len(), 6);
    assert_eq!(
        params_file(&layered.dir, "SuT.gain")["Float64_fixed_parameter"].as_float(),
        Some(7.0)
    );
    assert_eq!(
        params_file(&layered.dir, "source")["k"].as_float(),
        Some(1.0)
    );
    let verdicts = layered.summary()["verdicts"].clone();
    assert_eq!(verdicts[0]["status"], "pass", "{verdicts}");

    // A nested component's value by its quoted path, from the command line.
    let output = orchestrator()
        .args(["check"])
        .arg(&config)
        .args([
            "--set",
            r#"components."SuT.gain".Float64_fixed_parameter=8"#,
        ])
        .bounded_output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let output = orchestrator()
        .args(["check"])
        .arg(&config)
        .args(["--set", r#"components."SuT.gain".Float64_fixed_parametr=8"#])
        .bounded_output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("did you mean 'Float64_fixed_parameter'"),
        "{stderr}"
    );
}

#[test]
fn describe_shows_every_value_with_the_file_and_line_it_came_from() {
    let dir = scratch("ssp-describe");
    let folder = chain(&dir);
    let output = orchestrator()
        .arg("describe")
        .arg(&folder)
        .bounded_output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8_lossy(&output.stdout);
    for expected in [
        "SuT.gain",
        "Float64_fixed_parameter = 3.0  (params.ssv:4)",
        "Float64_tunable_parameter = 5.0  (params.ssv:5)",
        "k = 2.0  (SystemStructure.ssd:",
        "run.step_size = 0.1",
        "factor = 2.0, offset = 1.0",
        "\"SuT.gain.Float64_continuous_output -> sink.Float64_continuous_input\"",
    ] {
        assert!(text.contains(expected), "'{expected}' not in:\n{text}");
    }
}

#[test]
fn a_suppressed_unit_conversion_passes_the_number_as_it_is() {
    let dir = scratch("ssp-units");
    let body = r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="source" source="resources/Dahlquist.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="mm"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="converted" source="resources/Feedthrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="Float64_continuous_input" kind="input"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="raw" source="resources/Feedthrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="Float64_continuous_input" kind="input"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="x" endElement="converted" endConnector="Float64_continuous_input"/>
      <ssd:Connection startElement="source" startConnector="x" endElement="raw" endConnector="Float64_continuous_input" suppressUnitConversion="true"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0" stopTime="0.5"/>"#;
    let folder = package(&dir, body, &[]);
    assert_fmpy_reads(&archive(&folder));
    let config = write(
        &dir,
        "units.toml",
        "system = \"system\"\n[run]\nstep_size = 0.1\n",
    );
    let units = run(&config, &["-q"]);
    units.assert_ok();
    let log = units.log();
    let (x, converted, raw) = (
        log.column("source.x"),
        log.column("converted.Float64_continuous_output"),
        log.column("raw.Float64_continuous_output"),
    );
    for k in 0..x.len() - 1 {
        // Converted: the same length (SI inside); suppressed: the millimetres' number
        // taken as metres.
        assert_eq!(converted[k + 1], x[k], "step {k}");
        assert!(
            (raw[k + 1] - 1000.0 * x[k]).abs() <= 1e-9 * raw[k + 1].abs(),
            "step {k}: {} vs {}",
            raw[k + 1],
            1000.0 * x[k]
        );
    }
}

#[test]
fn model_exchange_implementation_gives_the_log_of_the_fmus_model_exchange_interface() {
    let dir = scratch("ssp-me");
    let root = dir.join("system");
    std::fs::create_dir_all(root.join("resources")).unwrap();
    std::fs::copy(
        fixture("fmi3", "BouncingBall"),
        root.join("resources/BouncingBall.fmu"),
    )
    .unwrap();
    write(
        &root,
        "SystemStructure.ssd",
        &ssd(r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="ball" source="resources/BouncingBall.fmu" implementation="ModelExchange"/>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="3"/>"#),
    );
    let over = write(
        &dir,
        "ssp.toml",
        "system = \"system\"\n[run]\nstep_size = 0.01\n",
    );
    let direct = write(
        &dir,
        "direct.toml",
        "[run]\nstop_time = 3.0\nstep_size = 0.01\n[components.ball]\nkind = \"fmu\"\nfmu = \"system/resources/BouncingBall.fmu\"\ninterface = \"model-exchange\"\n",
    );
    let from_ssp = run(&over, &["-q"]);
    from_ssp.assert_ok();
    let from_toml = run(&direct, &["-q"]);
    from_toml.assert_ok();
    assert_eq!(from_ssp.log_bytes(), from_toml.log_bytes());
    let interface = &from_ssp.summary()["components"][0];
    assert!(
        interface.to_string().contains("Model Exchange")
            || interface.to_string().contains("model-exchange"),
        "{interface}"
    );
}

/// Runs `check` on `path`; its exit code and stderr.
fn check(path: &Path) -> (Option<i32>, String, String) {
    let output = orchestrator()
        .arg("check")
        .arg(path)
        .bounded_output()
        .unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn what_the_bench_cannot_honour_is_refused_by_name_and_place() {
    let dir = scratch("ssp-refused");
    let cases: &[(&str, &str, &str)] = &[
        (
            "dictionary",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:SignalDictionaryReference name="bus" dictionary="signals"/>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssd:SignalDictionaryReference|<SignalDictionaryReference> is not supported",
        ),
        (
            "missing-element",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="nowhere" startConnector="x" endElement="sink" endConnector="Float64_continuous_input"/>
    </ssd:Connections>
  </ssd:System>"#,
            "<ssd:Connection startElement=\"nowhere\"|the connection names element 'nowhere', which system 'Root' does not have",
        ),
        (
            "unknown-parameter",
            r#"
  <ssd:System name="Root">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p">
            <ssv:Parameters>
              <ssv:Parameter name="nobody.k"><ssv:Real value="1"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssv:Real value=\"1\"/></ssv:Parameter>|parameter 'nobody.k' (bound to system 'Root' from inline) names no connector of it nor a variable of a component in it",
        ),
        (
            "not-an-fmu",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="model" type="application/x-ssp-package" source="resources/inner.ssp"/>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssd:Component name=\"model\"|component 'model' is of type 'application/x-ssp-package': the bench runs FMUs",
        ),
        (
            "wrong-variable",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="gian"><ssv:Real value="1"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssv:Real value=\"1\"/>|'gian'",
        ),
        (
            "missing-fmu",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="sink" source="resources/Gone.fmu"/>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssd:Component name=\"sink\"|Gone.fmu",
        ),
        (
            "unknown-connector",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="source" source="resources/Dahlquist.fmu"/>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="x" endElement="sink" endConnector="Float64_input"/>
    </ssd:Connections>
  </ssd:System>"#,
            "<ssd:Connection startElement=\"source\"|Float64_input",
        ),
        (
            "cycle",
            r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:System name="SuT">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="gain" source="resources/Feedthrough.fmu"/>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="u" endElement="gain" endConnector="Float64_continuous_input"/>
          <ssd:Connection startConnector="u" endConnector="y"/>
          <ssd:Connection startConnector="y" endConnector="u"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
  </ssd:System>"#,
            "<ssd:Connection startConnector=\"u\" endElement=\"gain\"|the connection is part of a loop of system connectors",
        ),
    ];
    // Each case: where the mistake is (the text that starts its line and column) and
    // what the message says.
    for (name, body, expected) in cases {
        let (place, message) = expected.split_once('|').unwrap();
        let text = ssd(body);
        let offset = text.find(place).unwrap();
        let line =
            text[..offset].lines().count().max(1) + usize::from(text[..offset].ends_with('\n'));
        let column = offset - text[..offset].rfind('\n').map_or(0, |n| n + 1) + 1;
        let folder = package(&dir.join(name), body, &[]);
        let (code, _, stderr) = check(&folder);
        assert_eq!(code, Some(2), "{name}: {stderr}");
        let at = format!("SystemStructure.ssd:{line}:{column}: ");
        assert!(stderr.contains(&at), "{name}: '{at}' not in: {stderr}");
        assert!(
            stderr.contains(message),
            "{name}: '{message}' not in: {stderr}"
        );
    }
    // Not XML, not an archive, no system structure.
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    write(&broken, "SystemStructure.ssd", "<ssd:System");
    let (code, _, stderr) = check(&broken);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("not well-formed XML"), "{stderr}");
    let not_zip = write(&dir, "junk.ssp", "this is no zip file");
    let (code, _, stderr) = check(&not_zip);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("not a readable SSP archive"), "{stderr}");
    let config = write(&dir, "names.toml", "system = \"configs-of-mine.txt\"\n");
    let (code, _, stderr) = check(&config);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("is not a system description this build reads"),
        "{stderr}"
    );
}

#[test]
fn an_annotation_of_another_tool_is_noted_not_dropped_silently() {
    let dir = scratch("ssp-note");
    let body = r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="sink" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Annotations>
      <ssc:Annotation type="com.example.layout"><placement x="1"/></ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.1"/>"#;
    let folder = package(&dir, body, &[]);
    let (code, stdout, stderr) = check(&folder);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stdout.contains("note: ")
            && stdout.contains("annotation of type 'com.example.layout' is not used by the bench"),
        "{stdout}"
    );
    // The run's step size must come from somewhere: here the bench's default.
    let log = Log::read(&run(&folder, &["-q"]).dir.join("log.csv"));
    assert!(log.column("time").len() >= 2);
}

/// libcosim's step: `ssd:DefaultExperiment`'s annotation of type
/// `com.opensimulationplatform` with `osp:Algorithm`/`osp:FixedStepAlgorithm
/// baseStepSize`. One that disagrees with OMSimulator's on the system is refused.
#[test]
fn the_osp_annotation_gives_the_step_size() {
    let dir = scratch("ssp-osp");
    let experiment = |step: &str| {
        format!(
            r#"
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
          <osp:FixedStepAlgorithm baseStepSize="{step}"/>
        </osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>"#
        )
    };
    let body = format!(
        r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="source" source="resources/Dahlquist.fmu"/>
    </ssd:Elements>
  </ssd:System>{}"#,
        experiment("0.25")
    );
    let folder = package(&dir.join("osp"), &body, &[]);
    assert_fmpy_reads(&archive(&folder));
    let done = run(&folder, &["-q"]);
    done.assert_ok();
    assert_eq!(done.log().column("time"), [0.0, 0.25, 0.5, 0.75, 1.0]);

    let both = format!(
        r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="source" source="resources/Dahlquist.fmu"/>
    </ssd:Elements>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.1"/></oms:SimulationInformation></oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>{}"#,
        experiment("0.2")
    );
    let (code, _, stderr) = check(&package(&dir.join("both"), &both, &[]));
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "the OSP annotation's step 0.2 s disagrees with OMSimulator's 0.1 s on the system"
        ),
        "{stderr}"
    );
}

/// An enumeration value is written by its item's name, as the FMU's type definition
/// names it: the SSV's `Option 2` is the Feedthrough's item 2, here and in a TOML start
/// value; a name the type does not have is refused with the names it has.
#[test]
fn an_enumeration_value_by_name_is_the_fmus_item() {
    let dir = scratch("ssp-enumeration");
    let body = r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="ft" source="resources/Feedthrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="Enumeration_input" kind="input"><ssc:Enumeration name="Option"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="ft">
                <ssv:Parameters>
                  <ssv:Parameter name="Enumeration_input"><ssv:Enumeration value="Option 2"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:Enumerations>
    <ssc:Enumeration name="Option"><ssc:Item name="Option 1" value="1"/><ssc:Item name="Option 2" value="2"/></ssc:Enumeration>
  </ssd:Enumerations>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2"/>"#;
    let folder = package(&dir, body, &[]);
    assert_fmpy_reads(&archive(&folder));
    let ran = run(&folder, &["-q", "--set", "run.step_size=0.1"]);
    ran.assert_ok();
    // The item's number (the default is item 1), at every step.
    assert_eq!(ran.log().column("ft.Enumeration_output"), [2.0, 2.0, 2.0]);

    let fmu = folder.join("resources/Feedthrough.fmu");
    let toml = |value: &str| {
        format!(
            "[run]\nstop_time = 0.2\nstep_size = 0.1\n\n[components.ft]\nkind = \"fmu\"\n\
             fmu = {:?}\n\n[components.ft.start]\nEnumeration_input = {value}\n",
            fmu.display().to_string()
        )
    };
    let by_name = write(&dir, "by_name.toml", &toml("\"Option 2\""));
    let by_number = write(&dir, "by_number.toml", &toml("2"));
    let a = run(&by_name, &["-q"]);
    a.assert_ok();
    let b = run(&by_number, &["-q"]);
    b.assert_ok();
    assert_eq!(a.log_bytes(), b.log_bytes());

    let misspelt = write(&dir, "misspelt.toml", &toml("\"Option2\""));
    let (code, _, stderr) = check(&misspelt);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("misspelt.toml:10:21")
            && stderr.contains(
                "'Option2' is no value of Enumeration_input: it takes one of \"Option 1\" (1), \"Option 2\" (2) or its number; did you mean 'Option 2'?"
            ),
        "{stderr}"
    );
}

/// An enumeration mapping on a connection maps item names: the SSD's enumeration types
/// give each name its integer. The Feedthrough's item 1 ("Option 1", its default) becomes
/// the second Feedthrough's "Option 2", and so on, in both hostings.
#[test]
fn an_enumeration_mapping_maps_item_names_by_the_ssds_types() {
    let dir = scratch("ssp-enumeration-map");
    let connectors = |kind: &str, name: &str| {
        format!(
            "<ssd:Connectors><ssd:Connector name=\"{name}\" kind=\"{kind}\"><ssc:Enumeration name=\"Option\"/></ssd:Connector></ssd:Connectors>"
        )
    };
    let body = format!(
        r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="ft" source="resources/Feedthrough.fmu">{}</ssd:Component>
      <ssd:Component name="ft2" source="resources/Feedthrough.fmu">{}</ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="ft" startConnector="Enumeration_output" endElement="ft2" endConnector="Enumeration_input">
        <ssc:EnumerationMappingTransformation>
          <ssc:MapEntry source="Option 1" target="Option 2"/>
          <ssc:MapEntry source="Option 2" target="Option 1"/>
        </ssc:EnumerationMappingTransformation>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:Enumerations>
    <ssc:Enumeration name="Option"><ssc:Item name="Option 1" value="1"/><ssc:Item name="Option 2" value="2"/></ssc:Enumeration>
  </ssd:Enumerations>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2"/>"#,
        connectors("output", "Enumeration_output"),
        connectors("input", "Enumeration_input"),
    );
    let folder = package(&dir, &body, &[]);
    let ssp = archive(&folder);
    assert_fmpy_reads(&ssp);
    let processes = run(&ssp, &["-q", "--set", "run.step_size=0.1"]);
    processes.assert_ok();
    let log = processes.log();
    assert_eq!(log.column("ft.Enumeration_output"), [1.0, 1.0, 1.0]);
    // Feedthrough's output after a step is the input it held.
    assert_eq!(log.column("ft2.Enumeration_output")[1..], [2.0, 2.0]);
    let in_process = run(&ssp, &["-q", "--in-process", "--set", "run.step_size=0.1"]);
    in_process.assert_ok();
    assert_eq!(in_process.log_bytes(), processes.log_bytes());

    // Without the connectors' types the names have no numbers: refused at the connection.
    let untyped = body
        .replace("<ssc:Enumeration name=\"Option\"/>", "<ssc:Integer/>")
        .replace(
            "resources/Feedthrough.fmu\">",
            "resources/Feedthrough.fmu\" >",
        );
    let folder = package(&scratch("ssp-enumeration-untyped"), &untyped, &[]);
    let (code, _, stderr) = check(&folder);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("SystemStructure.ssd:14:7:")
            && stderr
                .contains("needs its start connector 'Enumeration_output' typed as an enumeration"),
        "{stderr}"
    );
}

/// A CSV table in the package (`type="text/csv"`) is a boundary condition: it plays the
/// columns its output connectors name, zero-order hold, into the FMUs it is connected to.
#[test]
fn a_csv_table_in_the_package_feeds_its_columns() {
    let dir = scratch("ssp-csv");
    let body = r#"
  <ssd:System name="Root">
    <ssd:Elements>
      <ssd:Component name="profile" type="text/csv" source="resources/profile.csv">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="ft" source="resources/Feedthrough.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="profile" startConnector="u" endElement="ft" endConnector="Float64_continuous_input"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.4"/>"#;
    let csv = "time [s],u [1]\n0,1.5\n0.2,-2\n0.3,4\n";
    let folder = package(&dir, body, &[("resources/profile.csv", csv)]);
    let ssp = archive(&folder);
    assert_fmpy_reads(&ssp);
    let ran = run(&ssp, &["-q", "--set", "run.step_size=0.1"]);
    ran.assert_ok();
    let log = ran.log();
    assert_eq!(log.column("profile.u"), [1.5, 1.5, -2.0, 4.0, 4.0]);
    // Feedthrough's output after a step is the input it held.
    assert_eq!(
        log.column("ft.Float64_continuous_output")[1..],
        log.column("profile.u")[..4]
    );

    // A table has nothing to set, and outputs only.
    let bound = body.replace(
        r#"<ssd:Component name="profile" type="text/csv" source="resources/profile.csv">"#,
        r#"<ssd:Component name="profile" type="text/csv" source="resources/profile.csv">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="gain"><ssv:Real value="2"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#,
    );
    let folder = package(
        &scratch("ssp-csv-bound"),
        &bound,
        &[("resources/profile.csv", csv)],
    );
    let (code, _, stderr) = check(&folder);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("'gain' is bound to the CSV table 'profile', which has no parameters"),
        "{stderr}"
    );
    let input = body.replace(r#"name="u" kind="output""#, r#"name="u" kind="input""#);
    let folder = package(
        &scratch("ssp-csv-input"),
        &input,
        &[("resources/profile.csv", csv)],
    );
    let (code, _, stderr) = check(&folder);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "connector 'u' of the CSV table 'profile': a table has output connectors only"
        ),
        "{stderr}"
    );
}
