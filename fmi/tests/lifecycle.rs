//! The instance follows the standard's state machine with the Reference FMUs: calls out
//! of order and variables that may not be set are refused before they reach the FMU,
//! the FMU's own Error is reported with its message, and every value type passes through
//! exactly. Also: the reference model descriptions are read completely.

mod common;

use common::{fmu_path, fmu_with_description, Log};
use fmi::{
    Causality, Experiment, FmiVersion, Fmu, FmuError, Initial, InstanceState, Value, Variability,
    VariableType,
};

fn experiment(fmu: &Fmu) -> Experiment {
    Experiment::from_default(&fmu.description().default_experiment)
}

fn initialised(fmu: &Fmu, log: &Log) -> fmi::Instance {
    let mut instance = fmu
        .instantiate("test", log.callback())
        .expect("instantiate");
    instance
        .enter_initialization_mode(&experiment(fmu))
        .expect("enter");
    instance.exit_initialization_mode().expect("exit");
    instance
}

fn invalid_state(result: Result<impl std::fmt::Debug, FmuError>) -> (&'static str, InstanceState) {
    match result {
        Err(FmuError::InvalidState {
            operation, state, ..
        }) => (operation, state),
        other => panic!("not refused for its state: {other:?}"),
    }
}

#[test]
fn calls_out_of_order_are_refused_before_reaching_the_fmu() {
    for version in ["fmi2", "fmi3"] {
        let fmu = Fmu::unpack(fmu_path(version, "BouncingBall")).expect("unpack");
        let h = fmu.description().variable("h").expect("h").clone();
        let mut instance = fmu.instantiate("ball", |_| {}).expect("instantiate");
        assert_eq!(instance.state(), InstanceState::Instantiated);
        assert_eq!(
            invalid_state(instance.do_step(0.0, 0.01)),
            (
                if version == "fmi2" {
                    "fmi2DoStep"
                } else {
                    "fmi3DoStep"
                },
                InstanceState::Instantiated
            )
        );
        invalid_state(instance.get_f64(&h));
        invalid_state(instance.exit_initialization_mode());
        invalid_state(instance.terminate());

        instance
            .enter_initialization_mode(&experiment(&fmu))
            .expect("enter");
        invalid_state(instance.enter_initialization_mode(&experiment(&fmu)));
        instance.exit_initialization_mode().expect("exit");
        assert_eq!(instance.state(), InstanceState::StepMode);
        instance.do_step(0.0, 0.01).expect("a step");
        instance.terminate().expect("terminate");
        assert_eq!(
            invalid_state(instance.do_step(0.01, 0.01)).1,
            InstanceState::Terminated
        );
        assert!(instance.get_f64(&h).expect("readable after terminate") < 1.0);
        assert!(matches!(
            instance.do_step(f64::NAN, 0.01),
            Err(FmuError::InvalidState { .. })
        ));
    }
}

#[test]
fn bad_step_arguments_are_refused() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "Dahlquist")).expect("unpack");
    let mut instance = initialised(&fmu, &Log::default());
    for (t, h) in [
        (0.0, 0.0),
        (0.0, -0.1),
        (f64::NAN, 0.1),
        (0.0, f64::INFINITY),
    ] {
        assert!(
            matches!(
                instance.do_step(t, h),
                Err(FmuError::InvalidArgument { .. })
            ),
            "t = {t}, h = {h}"
        );
    }
    assert_eq!(instance.state(), InstanceState::StepMode);
    instance.do_step(0.0, 0.1).expect("still steps");
}

#[test]
fn only_what_the_standard_allows_can_be_set() {
    let fmu = Fmu::unpack(fmu_path("fmi2", "BouncingBall")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name);
    let not_settable = |result: Result<(), FmuError>| match result {
        Err(FmuError::NotSettable { reason, .. }) => reason,
        other => panic!("{other:?}"),
    };
    let mut instance = fmu.instantiate("ball", |_| {}).expect("instantiate");
    instance.set_f64(variable("h"), 2.0).expect("h is exact");
    instance
        .set_f64(variable("g"), -9.0)
        .expect("g is a parameter");
    assert_eq!(
        not_settable(instance.set_f64(variable("v_min"), 0.2)),
        "it is a constant"
    );
    assert_eq!(
        not_settable(instance.set_f64(variable("time"), 1.0)),
        "it is the independent variable"
    );
    assert!(
        not_settable(instance.set_f64(variable("der(h)"), 1.0)).contains("initial exact or approx")
    );

    instance
        .enter_initialization_mode(&experiment(&fmu))
        .expect("enter");
    assert_eq!(instance.get_f64(variable("h")).expect("h"), 2.0);
    assert_eq!(instance.get_f64(variable("g")).expect("g"), -9.0);
    instance.exit_initialization_mode().expect("exit");

    instance
        .set_f64(variable("e"), 0.6)
        .expect("e is a tunable parameter");
    for fixed in ["g", "h", "v"] {
        assert!(
            not_settable(instance.set_f64(variable(fixed), 1.0)).contains("tunable parameters"),
            "{fixed}"
        );
    }
    assert_eq!(
        instance.state(),
        InstanceState::StepMode,
        "refusals change nothing"
    );
    instance.do_step(0.0, 0.01).expect("step");
    let h = instance.get_f64(variable("h")).expect("h");
    // Ten explicit Euler steps of 1 ms from h = 2, v = 0 with g = −9: h = 2 − 9·45·10⁻⁶.
    assert!(
        (h - 1.999595).abs() < 1e-12,
        "h = {h}: the set h and g were used"
    );
}

#[test]
fn the_fmus_own_error_is_reported_with_its_message_and_ends_the_instance() {
    for (version, function) in [("fmi2", "fmi2DoStep"), ("fmi3", "fmi3DoStep")] {
        let fmu = Fmu::unpack(fmu_path(version, "BouncingBall")).expect("unpack");
        let log = Log::default();
        let h = fmu.description().variable("h").expect("h").clone();
        let mut instance = initialised(&fmu, &log);
        // The FMU is at t = 0; a step from 0.5 breaks its rule.
        let error = instance.do_step(0.5, 0.01).expect_err("the FMU refuses");
        assert_eq!(
            error.to_string(),
            format!(
                "{function} returned Error at t = 0.5: \
                 Expected currentCommunicationPoint = 0 but was 0.5."
            )
        );
        assert_eq!(instance.state(), InstanceState::Error);
        assert_eq!(
            invalid_state(instance.do_step(0.0, 0.01)).1,
            InstanceState::Error
        );
        assert_eq!(instance.get_f64(&h).expect("for diagnostics"), 1.0);
        let messages = log.messages();
        assert!(
            messages
                .iter()
                .any(|m| m.starts_with("[test] Error logStatusError: Expected")),
            "{messages:?}"
        );
    }
}

#[test]
fn every_value_type_passes_through_fmi3_exactly() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "Feedthrough")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name);
    let mut instance = initialised(&fmu, &Log::default());
    let cases = [
        ("Float32_continuous", Value::Float32(0.1)),
        ("Float64_continuous", Value::Float64(0.1)),
        ("Int8", Value::Int8(i8::MIN)),
        ("UInt8", Value::UInt8(u8::MAX)),
        ("Int16", Value::Int16(i16::MIN)),
        ("UInt16", Value::UInt16(u16::MAX)),
        ("Int32", Value::Int32(i32::MIN)),
        ("UInt32", Value::UInt32(u32::MAX)),
        ("Int64", Value::Int64(i64::MIN + 1)),
        ("UInt64", Value::UInt64(u64::MAX - 1)),
        ("Boolean", Value::Boolean(true)),
        ("String", Value::String("grüß dich".to_string())),
        ("Binary", Value::Binary(vec![0, 1, 2, 255])),
        ("Enumeration", Value::Enumeration(2)),
    ];
    for (name, value) in &cases {
        instance
            .set_value(variable(&format!("{name}_input")), value)
            .unwrap_or_else(|error| panic!("{name}: {error}"));
    }
    instance.do_step(0.0, 0.1).expect("step");
    for (name, value) in &cases {
        assert_eq!(
            &instance
                .get_value(variable(&format!("{name}_output")))
                .expect("get"),
            value,
            "{name}"
        );
    }
    // The signal view of the same outputs.
    assert_eq!(
        instance
            .get_f64(variable("Float32_continuous_output"))
            .expect("f32"),
        f64::from(0.1f32)
    );
    assert_eq!(
        instance.get_f64(variable("Int8_output")).expect("i8"),
        -128.0
    );
    assert_eq!(
        instance.get_f64(variable("Boolean_output")).expect("bool"),
        1.0
    );
    assert_eq!(
        instance
            .get_f64(variable("Enumeration_output"))
            .expect("enum"),
        2.0
    );

    let mut strings = instance
        .get_string(&[variable("String_output").value_reference])
        .expect("typed strings");
    assert_eq!(strings.pop().as_deref(), Some("grüß dich"));
    let mut bytes = [0u8];
    instance
        .get_uint8(&[variable("UInt8_output").value_reference], &mut bytes)
        .expect("typed u8");
    assert_eq!(bytes, [255]);
}

#[test]
fn wrong_types_and_inexact_values_are_refused() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "Feedthrough")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name);
    let mut instance = initialised(&fmu, &Log::default());
    assert!(matches!(
        instance.set_f64(variable("String_input"), 1.0),
        Err(FmuError::TypeMismatch { .. })
    ));
    assert!(matches!(
        instance.get_f64(variable("Binary_output")),
        Err(FmuError::TypeMismatch { .. })
    ));
    assert!(matches!(
        instance.set_value(variable("Int8_input"), &Value::Int16(1)),
        Err(FmuError::TypeMismatch { .. })
    ));
    for (name, value) in [
        ("UInt8_input", 256.0),
        ("UInt8_input", -1.0),
        ("Int32_input", 1.5),
        ("Int16_input", f64::NAN),
        ("Boolean_input", 0.5),
    ] {
        match instance.set_f64(variable(name), value) {
            Err(FmuError::NotRepresentable { variable, .. }) => assert_eq!(variable, name),
            other => panic!("{name} = {value}: {other:?}"),
        }
    }
    // Value reference 19 is an Int32, not a Float64.
    let mut values = [0.0];
    match instance.get_float64(&[19], &mut values) {
        Err(error @ FmuError::UnknownValueReference { .. }) => {
            assert_eq!(
                error.to_string(),
                "no Float64 variable has value reference 19"
            )
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        instance.set_float64(&[7, 9], &[1.0]),
        Err(FmuError::InvalidArgument { .. })
    ));
    assert!(matches!(
        instance.set_string(&[29], &["a\0b"]),
        Err(FmuError::InvalidArgument { .. })
    ));
    assert_eq!(
        instance.state(),
        InstanceState::StepMode,
        "nothing reached the FMU"
    );

    let other = Fmu::unpack(fmu_path("fmi3", "Dahlquist")).expect("unpack");
    let foreign = other.description().variable("x").expect("x");
    assert!(matches!(
        instance.get_f64(foreign),
        Err(FmuError::ForeignVariable { .. })
    ));
}

#[test]
fn fmi2_booleans_strings_and_enumerations_pass_through() {
    let fmu = Fmu::unpack(fmu_path("fmi2", "Feedthrough")).expect("unpack");
    let description = fmu.description();
    let variable = |name: &str| description.variable(name).expect(name);
    let mut instance = initialised(&fmu, &Log::default());
    instance
        .set_f64(variable("Boolean_input"), 1.0)
        .expect("bool");
    instance
        .set_value(variable("String_input"), &Value::String("héllo".into()))
        .expect("string");
    instance
        .set_f64(variable("Enumeration_input"), 2.0)
        .expect("enum");
    instance.set_int32(&[19], &[-5]).expect("typed integer");
    instance.do_step(0.0, 0.1).expect("step");
    assert_eq!(
        instance
            .get_value(variable("Boolean_output"))
            .expect("bool"),
        Value::Boolean(true)
    );
    let mut booleans = [false];
    instance
        .get_boolean(&[28], &mut booleans)
        .expect("typed bool");
    assert_eq!(booleans, [true]);
    assert_eq!(
        instance
            .get_value(variable("String_output"))
            .expect("string"),
        Value::String("héllo".into())
    );
    assert_eq!(
        instance
            .get_value(variable("Enumeration_output"))
            .expect("enum"),
        Value::Enumeration(2)
    );
    assert_eq!(
        instance.get_f64(variable("Int32_output")).expect("int"),
        -5.0
    );
    assert!(
        description.variable("Binary_output").is_none(),
        "FMI 2 has no Binary"
    );
}

#[test]
fn an_fmu_instantiable_once_per_process_is_instantiated_once() {
    let folder = tempfile::tempdir().expect("temp");
    let once = folder.path().join("once.fmu");
    fmu_with_description("fmi2", "Dahlquist", &once, |xml| {
        xml.replacen(
            "<CoSimulation",
            r#"<CoSimulation canBeInstantiatedOnlyOncePerProcess="true""#,
            1,
        )
    });
    let fmu = Fmu::unpack(&once).expect("unpack");
    assert!(
        fmu.description()
            .co_simulation
            .as_ref()
            .expect("CS")
            .can_be_instantiated_only_once_per_process
    );
    let first = fmu.instantiate("first", |_| {}).expect("first");
    assert!(matches!(
        fmu.instantiate("second", |_| {}),
        Err(FmuError::AlreadyInstantiated { .. })
    ));
    drop(first);
    fmu.instantiate("third", |_| {})
        .expect("after the first is gone");
}

#[test]
fn reference_descriptions_are_read_completely() {
    let ball2 = Fmu::unpack(fmu_path("fmi2", "BouncingBall")).expect("unpack");
    let d = ball2.description();
    assert_eq!(d.fmi_version, FmiVersion::Fmi2);
    assert_eq!(d.model_name, "BouncingBall");
    assert_eq!(
        d.instantiation_token,
        "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}"
    );
    let cs = d.co_simulation.as_ref().expect("CS");
    assert_eq!(cs.model_identifier, "BouncingBall");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state);
    assert!(d.has_model_exchange);
    let me = d.model_exchange.as_ref().expect("ME");
    assert_eq!(me.model_identifier, "BouncingBall");
    assert!(me.needs_completed_integrator_step);
    assert_eq!(
        (
            me.number_of_continuous_states,
            me.number_of_event_indicators
        ),
        (2, 1)
    );
    assert_eq!(d.default_experiment.step_size, Some(0.01));
    let acceleration = d.unit("m/s2").expect("m/s2").base_unit.expect("base");
    assert_eq!(
        (acceleration.m, acceleration.s, acceleration.factor),
        (1, -2, 1.0)
    );
    assert_eq!(
        d.type_definition("Position").expect("type").unit.as_deref(),
        Some("m")
    );
    let h = d.variable("h").expect("h");
    assert_eq!(
        (h.value_reference, h.causality, h.variability, h.initial),
        (
            1,
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Exact)
        )
    );
    assert_eq!(h.unit.as_deref(), Some("m"));
    assert_eq!(h.start, [Value::Float64(1.0)]);
    assert_eq!(h.description.as_deref(), Some("Position of the ball"));
    let g = d.variable("g").expect("g");
    assert_eq!(
        (g.causality, g.variability),
        (Causality::Parameter, Variability::Fixed)
    );
    assert_eq!(g.unit.as_deref(), Some("m/s2"));
    assert_eq!(d.variable("e").expect("e").unit, None);
    assert_eq!(
        d.variable("time").expect("time").causality,
        Causality::Independent
    );
    assert_eq!(d.variables().len(), 8);

    let feed3 = Fmu::unpack(fmu_path("fmi3", "Feedthrough")).expect("unpack");
    let d = feed3.description();
    assert_eq!(d.fmi_version, FmiVersion::Fmi3);
    let cs = d.co_simulation.as_ref().expect("CS");
    assert_eq!(cs.fixed_internal_step_size, Some(0.1));
    assert!(cs.has_event_mode && cs.provides_intermediate_update);
    for (name, variable_type) in [
        ("Float32_continuous_input", VariableType::Float32),
        ("Int8_input", VariableType::Int8),
        ("UInt64_output", VariableType::UInt64),
        ("Binary_input", VariableType::Binary),
        ("Enumeration_input", VariableType::Enumeration),
    ] {
        assert_eq!(d.variable(name).expect(name).variable_type, variable_type);
    }
    assert_eq!(
        d.variable("Binary_input").expect("b").start,
        [Value::Binary(b"foo".to_vec())]
    );
    assert_eq!(
        d.variable("String_input").expect("s").start,
        [Value::String("Set me!".into())]
    );
    assert_eq!(d.type_definition("Option").expect("Option").items.len(), 2);
    assert!(d.variables().iter().all(|variable| !variable.is_array()));
}
