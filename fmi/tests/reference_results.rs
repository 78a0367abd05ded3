//! The Modelica Reference FMUs (FMI 2 and FMI 3 Co-Simulation), simulated with their
//! default experiments the way FMPy does, reproduce the reference results they ship
//! (`extra/org.fmi-standard.fmi-ls-ref/*_out.csv`, copied to the fixtures) exactly: every
//! row's time and every output, bit for bit.

mod common;

use common::{fmu_path, parse_value, simulate, Csv, Inputs, Setup};
use fmi::{Causality, Fmu, FmuError, Value};

/// The experiment FMPy would run, except where the reference was sampled otherwise.
///
/// Start and stop come from `<DefaultExperiment>`. The step is its `stepSize`, else FMI 3
/// `fixedInternalStepSize`, else the reference's own spacing: FMI 2 Feedthrough gives no
/// step at all (FMPy would pick 0.004 s, a grid the reference, sampled every 0.1 s, is not
/// on). FMPy 0.3.32 prefers `fixedInternalStepSize` over `stepSize`, which for FMI 3
/// BouncingBall (1e-3 vs 1e-2) gives 0.004 s and misses the reference too; the reference
/// follows `stepSize`.
fn reference_setup(fmu: &Fmu, reference: &Csv) -> Setup {
    let description = fmu.description();
    let experiment = &description.default_experiment;
    let times = reference.times();
    let step_size = experiment
        .step_size
        .or(description
            .co_simulation
            .as_ref()
            .and_then(|cs| cs.fixed_internal_step_size))
        .unwrap_or(times[1] - times[0]);
    Setup {
        start_time: experiment.start_time.unwrap_or(0.0),
        stop_time: experiment.stop_time.expect("a stop time"),
        step_size,
    }
}

/// Runs `model` and compares it with `reference`, after `expected` may replace cells
/// (row index, column name) → value. Returns the columns the FMU does not have.
fn compare(
    version: &str,
    model: &str,
    inputs: Option<&Csv>,
    expected: impl Fn(usize, &str) -> Option<Value>,
) -> Vec<String> {
    let fmu = Fmu::unpack(fmu_path(version, model)).expect("unpack");
    let reference = Csv::read(&format!("{model}_out.csv"));
    let setup = reference_setup(&fmu, &reference);
    let description = fmu.description();
    let (present, missing): (Vec<&String>, Vec<&String>) = reference.header[1..]
        .iter()
        .partition(|name| description.variable(name).is_some());
    let record: Vec<&str> = present.iter().map(|name| name.as_str()).collect();
    let inputs = inputs.map(|csv| Inputs::from_csv(csv, &fmu));
    let run = simulate(&fmu, &setup, inputs.as_ref(), &record);

    assert_eq!(
        run.rows.len(),
        reference.rows.len(),
        "{version} {model}: rows"
    );
    for (index, (row, reference_row)) in run.rows.iter().zip(&reference.rows).enumerate() {
        let reference_time: f64 = reference_row[0].parse().expect("a time");
        assert_eq!(
            row.time, reference_time,
            "{version} {model}: time of row {index}"
        );
        for (variable, value) in run.recorded.iter().zip(&row.values) {
            let column = reference.column(&variable.name).expect("a column");
            let wanted = expected(index, &variable.name)
                .unwrap_or_else(|| parse_value(variable, &reference_row[column]));
            assert_eq!(
                value, &wanted,
                "{version} {model}: {} at t = {} (row {index})",
                variable.name, row.time
            );
        }
    }
    missing.into_iter().cloned().collect()
}

#[test]
fn fmi2_bouncing_ball_matches_its_reference_exactly() {
    assert!(compare("fmi2", "BouncingBall", None, |_, _| None).is_empty());
}

#[test]
fn fmi3_bouncing_ball_matches_its_reference_exactly() {
    assert!(compare("fmi3", "BouncingBall", None, |_, _| None).is_empty());
}

#[test]
fn fmi2_dahlquist_matches_its_reference_exactly() {
    assert!(compare("fmi2", "Dahlquist", None, |_, _| None).is_empty());
}

#[test]
fn fmi3_dahlquist_matches_its_reference_exactly() {
    assert!(compare("fmi3", "Dahlquist", None, |_, _| None).is_empty());
}

/// The reference output is "the output of the default experiment" (its manifest says so):
/// no input file, every input at its start value.
#[test]
fn fmi3_feedthrough_matches_its_reference_exactly() {
    assert!(compare("fmi3", "Feedthrough", None, |_, _| None).is_empty());
}

#[test]
fn fmi2_feedthrough_matches_the_columns_it_has() {
    let missing = compare("fmi2", "Feedthrough", None, |_, _| None);
    // The reference was made with FMI 3 Feedthrough; FMI 2 has fewer types.
    assert_eq!(
        missing,
        [
            "Float32_continuous_output",
            "Float32_discrete_output",
            "Int8_output",
            "UInt8_output",
            "Int16_output",
            "UInt16_output",
            "UInt32_output",
            "Int64_output",
            "UInt64_output",
            "Binary_output",
        ]
    );
}

/// What Feedthrough outputs with `Feedthrough_in.csv` applied: each `X_output` is the
/// `X_input` set at the start of the step, so the row at t_k shows the input held at
/// t_(k-1) (and the row at t_0 the input applied during initialisation). The reference
/// CSV was made without inputs, so it cannot serve for the driven columns; every other
/// column must still match it exactly.
fn driven_outputs(version: &str) -> impl Fn(usize, &str) -> Option<Value> {
    let fmu = Fmu::unpack(fmu_path(version, "Feedthrough")).expect("unpack");
    let inputs = Inputs::from_csv(&Csv::read("Feedthrough_in.csv"), &fmu);
    let reference = Csv::read("Feedthrough_out.csv");
    let times = reference.times();
    let held: Vec<Vec<(String, Value)>> = (0..times.len())
        .map(|row| {
            let t = times[row.saturating_sub(1)];
            inputs
                .at(t)
                .into_iter()
                .map(|(variable, value)| (variable.name.replace("_input", "_output"), value))
                .collect()
        })
        .collect();
    move |row, column| {
        held[row]
            .iter()
            .find(|(output, _)| output == column)
            .map(|(_, value)| value.clone())
    }
}

#[test]
fn fmi3_feedthrough_passes_inputs_through_exactly() {
    let inputs = Csv::read("Feedthrough_in.csv");
    compare("fmi3", "Feedthrough", Some(&inputs), driven_outputs("fmi3"));
}

#[test]
fn fmi2_feedthrough_passes_its_integer_input_through_exactly() {
    let inputs = Csv::read("Feedthrough_in.csv");
    compare("fmi2", "Feedthrough", Some(&inputs), driven_outputs("fmi2"));
}

/// 2^63 − 1 and 2^64 − 1 pass exactly through the typed accessors, and are refused, not
/// rounded, by the f64 ones, both ways.
#[test]
fn int64_values_beyond_f64_are_refused_as_f64_in_both_directions() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "Feedthrough")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name).clone();
    let (int64_in, int64_out) = (variable("Int64_input"), variable("Int64_output"));
    let (uint64_in, uint64_out) = (variable("UInt64_input"), variable("UInt64_output"));
    let mut instance = fmu.instantiate("feedthrough", |_| {}).expect("instantiate");
    instance
        .enter_initialization_mode(&fmi::Experiment::from_default(
            &description.default_experiment,
        ))
        .expect("enter");
    instance.exit_initialization_mode().expect("exit");

    match instance.set_f64(&int64_in, 9_223_372_036_854_775_807_f64) {
        Err(FmuError::NotRepresentable { variable, .. }) => assert_eq!(variable, "Int64_input"),
        other => panic!("2^63 set as Int64 gave {other:?}"),
    }
    instance
        .set_int64(&[int64_in.value_reference], &[i64::MAX])
        .expect("typed set");
    instance
        .set_uint64(&[uint64_in.value_reference], &[u64::MAX])
        .expect("typed set");
    instance.do_step(0.0, 0.1).expect("step");

    let mut exact = [0i64];
    instance
        .get_int64(&[int64_out.value_reference], &mut exact)
        .expect("typed get");
    assert_eq!(exact[0], i64::MAX);
    assert_eq!(
        instance.get_value(&uint64_out).expect("get"),
        Value::UInt64(u64::MAX)
    );
    for output in [&int64_out, &uint64_out] {
        let error = instance.get_f64(output).expect_err("not an exact f64");
        assert!(
            matches!(&error, FmuError::NotRepresentable { variable, .. } if *variable == output.name),
            "{error}"
        );
        assert!(error.to_string().contains(&output.name), "{error}");
    }

    // -2^63 is an exact f64: accepted both ways.
    instance
        .set_f64(&int64_in, -(2f64.powi(63)))
        .expect("-2^63 is exact");
    instance.do_step(0.1, 0.1).expect("step");
    assert_eq!(
        instance.get_f64(&int64_out).expect("exact"),
        -(2f64.powi(63))
    );
    assert!(description.variables_with(Causality::Input).count() > 10);
}

/// An FMI 3 array is one value reference read and written whole: StateSpace's `u`
/// (3 elements, from the structural parameter `m`) set at once reaches `y` (D = I,
/// C x = 0 at t_0); a slice of the wrong length, a scalar or an array of another FMU
/// through the array calls, are refused before the FMU sees them.
#[test]
fn fmi3_arrays_are_read_and_written_whole() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "StateSpace")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name).clone();
    let (u, y, a, m) = (variable("u"), variable("y"), variable("A"), variable("m"));
    assert_eq!(description.shape(&a), Ok(vec![3, 3]));
    assert_eq!(description.element_count(&u), Ok(3));
    let mut instance = fmu.instantiate("statespace", |_| {}).expect("instantiate");
    instance
        .enter_initialization_mode(&fmi::Experiment::from_default(
            &description.default_experiment,
        ))
        .expect("enter");
    instance.set_f64_array(&u, &[4.0, 5.0, 6.0]).expect("set u");
    instance.exit_initialization_mode().expect("exit");
    let mut out = [0.0; 3];
    instance.get_f64_array(&y, &mut out).expect("get y");
    assert_eq!(out, [4.0, 5.0, 6.0]);

    let error = instance
        .set_f64_array(&u, &[1.0, 2.0])
        .expect_err("two of three");
    assert!(error.to_string().contains("3 elements, not 2"), "{error}");
    let mut nine = [0.0; 9];
    let error = instance.get_f64_array(&m, &mut nine).expect_err("a scalar");
    assert!(matches!(error, FmuError::TypeMismatch { .. }), "{error}");
    let error = instance.get_f64(&y).expect_err("an array as a scalar");
    assert!(matches!(error, FmuError::ArrayVariable { .. }), "{error}");
}
