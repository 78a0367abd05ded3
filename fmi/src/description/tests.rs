use super::*;

fn parse(xml: &str) -> Result<ModelDescription, FmuError> {
    ModelDescription::from_xml(xml, "test/modelDescription.xml")
}

fn invalid_at(error: FmuError) -> (u32, u32, String, String) {
    match error {
        FmuError::InvalidModelDescription {
            line,
            column,
            element,
            message,
            ..
        } => (line, column, element, message),
        other => panic!("not an invalid description: {other}"),
    }
}

const FMI2: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Car" guid="{123}" description="a car">
  <CoSimulation modelIdentifier="car" canHandleVariableCommunicationStepSize="true"
                canBeInstantiatedOnlyOncePerProcess="1" maxOutputDerivativeOrder="2"/>
  <UnitDefinitions>
    <Unit name="km/h"><BaseUnit m="1" s="-1" factor="0.2777777777777778"/></Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/><DisplayUnit name="degF" factor="1.8" offset="32"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Speed"><Real quantity="Velocity" unit="km/h"/></SimpleType>
    <SimpleType name="Gear">
      <Enumeration><Item name="park" value="0"/><Item name="drive" value="1" description="go"/></Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logAll" description="everything"/></LogCategories>
  <DefaultExperiment startTime="1" stopTime="10" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" description="speed">
      <Real declaredType="Speed"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="2" causality="parameter" variability="fixed">
      <Real start="1500" unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="gear" valueReference="1" causality="input">
      <Enumeration declaredType="Gear" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="count" valueReference="3">
      <Integer start="-7"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="4" causality="input"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="5" causality="parameter" variability="fixed">
      <String start="a b"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="6" variability="constant"><Real start="9.81"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"#;

#[test]
fn fmi2_description_reads_into_owned_types() {
    let description = parse(FMI2).expect("a valid description");
    assert_eq!(description.fmi_version, FmiVersion::Fmi2);
    assert_eq!(description.model_name, "Car");
    assert_eq!(description.instantiation_token, "{123}");
    assert_eq!(description.description.as_deref(), Some("a car"));
    assert!(!description.has_model_exchange);
    let cs = description.co_simulation.as_ref().expect("CS");
    assert_eq!(cs.model_identifier, "car");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_be_instantiated_only_once_per_process);
    assert_eq!(cs.max_output_derivative_order, 2);
    assert_eq!(
        description.default_experiment,
        DefaultExperiment {
            start_time: Some(1.0),
            stop_time: Some(10.0),
            tolerance: Some(1e-6),
            step_size: Some(0.001),
        }
    );
    let kmh = description.unit("km/h").expect("km/h");
    let base = kmh.base_unit.expect("a base unit");
    assert_eq!((base.m, base.s, base.kg), (1, -1, 0));
    assert_eq!(base.factor, 0.2777777777777778);
    let celsius = description.unit("degC").expect("degC");
    assert_eq!(celsius.base_unit.expect("base").offset, 273.15);
    assert_eq!(celsius.display_units[0].name, "degF");
    assert_eq!(description.unit("1").expect("1").base_unit, None);
    assert_eq!(description.log_categories[0].name, "logAll");
    let gear_type = description.type_definition("Gear").expect("Gear");
    assert_eq!(gear_type.base_type, VariableType::Enumeration);
    assert_eq!(gear_type.items[1].name, "drive");
    assert_eq!(gear_type.items[1].value, 1);

    let v = description.variable("v").expect("v");
    assert_eq!(v.causality, Causality::Output);
    assert_eq!(v.variability, Variability::Continuous);
    assert_eq!(
        v.initial,
        Some(Initial::Calculated),
        "the standard's default"
    );
    assert_eq!(v.unit.as_deref(), Some("km/h"), "from the declared type");
    assert_eq!(v.declared_type.as_deref(), Some("Speed"));
    assert_eq!(v.description.as_deref(), Some("speed"));
    assert!(v.start.is_empty());

    let m = description.variable("m").expect("m");
    assert_eq!(m.unit.as_deref(), Some("kg"));
    assert_eq!(m.start, [Value::Float64(1500.0)]);
    assert_eq!(m.initial, Some(Initial::Exact));

    let gear = description.variable("gear").expect("gear");
    assert_eq!(gear.variable_type, VariableType::Enumeration);
    assert_eq!(gear.variability, Variability::Discrete);
    assert_eq!(gear.start, [Value::Enumeration(1)]);
    assert_eq!(gear.initial, None, "inputs have no initial");

    let count = description.variable("count").expect("count");
    assert_eq!(count.variable_type, VariableType::Int32);
    assert_eq!(count.causality, Causality::Local);
    assert_eq!(count.variability, Variability::Discrete);
    assert_eq!(count.start, [Value::Int32(-7)]);
    assert_eq!(
        description.variable("on").expect("on").start,
        [Value::Boolean(true)]
    );
    assert_eq!(
        description.variable("label").expect("label").start,
        [Value::String("a b".into())]
    );
    let g = description.variable("g").expect("g");
    assert_eq!(g.initial, Some(Initial::Exact), "constants are exact");
    assert!(!g.is_array());
    assert_eq!(
        description.variables_with(Causality::Input).count(),
        2,
        "gear and on"
    );

    // A Real and an Integer (here an Enumeration) may share value reference 1 in FMI 2.
    let names = |access, vr| -> Vec<String> {
        description
            .by_reference(access, vr)
            .map(|v| v.name.clone())
            .collect()
    };
    assert_eq!(names(Access::Float64, 1), ["v"]);
    assert_eq!(names(Access::Int32, 1), ["gear"]);
}

const FMI3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{abc}">
  <ModelExchange modelIdentifier="arrays"/>
  <CoSimulation modelIdentifier="arrays" fixedInternalStepSize="1e-3" hasEventMode="true"
                mightReturnEarlyFromDoStep="true" canGetAndSetFMUState="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="1/m" inverse="true"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Length" unit="m" quantity="Length"/>
    <EnumerationType name="Mode"><Item name="a" value="1"/><Item name="b" value="2"/></EnumerationType>
    <ClockType name="Tick"/>
  </TypeDefinitions>
  <DefaultExperiment stopTime="2"/>
  <ModelVariables>
    <Float64 name="x" valueReference="1" causality="output" declaredType="Length"/>
    <Float32 name="f" valueReference="2" causality="input" start="0.5" unit="s"/>
    <Int8 name="i8" valueReference="3" causality="input" start="-128"/>
    <UInt64 name="u64" valueReference="4" causality="input" start="18446744073709551615"/>
    <Int64 name="i64" valueReference="5" causality="output"/>
    <UInt32 name="n" valueReference="6" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="matrix" valueReference="7" causality="parameter" variability="tunable" start="1 2 3 4 5 6">
      <Dimension start="2"/>
      <Dimension valueReference="6"/>
    </Float64>
    <String name="s" valueReference="8" causality="input"><Start value="hello"/></String>
    <Binary name="b" valueReference="9" causality="input"><Start value="666f6f"/></Binary>
    <Enumeration name="mode" valueReference="10" causality="parameter" variability="fixed" declaredType="Mode" start="2"/>
    <Clock name="tick" valueReference="11" causality="input" declaredType="Tick"/>
    <Boolean name="flag" valueReference="12" causality="local" initial="exact" start="false"/>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"#;

#[test]
fn fmi3_description_reads_every_type_and_flags_arrays() {
    let description = parse(FMI3).expect("a valid description");
    assert_eq!(description.fmi_version, FmiVersion::Fmi3);
    assert_eq!(description.instantiation_token, "{abc}");
    assert!(description.has_model_exchange);
    let cs = description.co_simulation.as_ref().expect("CS");
    assert_eq!(cs.fixed_internal_step_size, Some(1e-3));
    assert!(
        cs.has_event_mode && cs.might_return_early_from_do_step && cs.can_get_and_set_fmu_state
    );
    assert_eq!(description.default_experiment.stop_time, Some(2.0));
    assert_eq!(description.default_experiment.step_size, None);
    assert!(description.unit("m").expect("m").display_units[0].inverse);

    let x = description.variable("x").expect("x");
    assert_eq!(
        (x.variable_type, x.unit.as_deref()),
        (VariableType::Float64, Some("m"))
    );
    assert_eq!(x.variability, Variability::Continuous);
    let f = description.variable("f").expect("f");
    assert_eq!(f.start, [Value::Float32(0.5)]);
    assert_eq!(f.unit.as_deref(), Some("s"));
    assert_eq!(
        description.variable("i8").expect("i8").start,
        [Value::Int8(-128)]
    );
    let u64_input = description.variable("u64").expect("u64");
    assert_eq!(u64_input.start, [Value::UInt64(u64::MAX)]);
    assert_eq!(
        u64_input.variability,
        Variability::Discrete,
        "non-floats default to discrete"
    );
    assert_eq!(
        description.variable("n").expect("n").causality,
        Causality::StructuralParameter
    );

    let matrix = description.variable("matrix").expect("matrix");
    assert!(matrix.is_array());
    assert_eq!(
        matrix.dimensions,
        [Dimension::Fixed(2), Dimension::Variable(6)]
    );
    assert_eq!(matrix.start.len(), 6);
    assert_eq!(matrix.start[5], Value::Float64(6.0));
    // The second dimension is the structural parameter n's start value.
    assert_eq!(description.shape(matrix), Ok(vec![2, 3]));
    assert_eq!(description.element_count(matrix), Ok(6));
    assert_eq!(description.shape(x), Ok(vec![]));
    assert_eq!(description.element_count(x), Ok(1));

    assert_eq!(
        description.variable("s").expect("s").start,
        [Value::String("hello".into())]
    );
    assert_eq!(
        description.variable("b").expect("b").start,
        [Value::Binary(b"foo".to_vec())]
    );
    let mode = description.variable("mode").expect("mode");
    assert_eq!(mode.start, [Value::Enumeration(2)]);
    assert_eq!(
        description.by_reference(Access::Int64, 10).next(),
        Some(mode)
    );
    assert_eq!(
        description.variable("tick").expect("tick").variable_type,
        VariableType::Clock
    );
    let flag = description.variable("flag").expect("flag");
    assert_eq!(flag.initial, Some(Initial::Exact));
    assert_eq!(flag.start, [Value::Boolean(false)]);
}

#[test]
fn malformed_xml_names_line_and_column() {
    let broken = FMI2.replace("<ModelStructure/>", "<ModelStructure>");
    match parse(&broken) {
        Err(FmuError::Xml {
            file, line, column, ..
        }) => {
            assert_eq!(file, Path::new("test/modelDescription.xml"));
            assert_eq!(
                (line, column),
                (39, 1),
                "at the closing tag that does not match"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_attribute_names_the_element_and_its_line() {
    let broken = FMI2.replace(r#"name="count" valueReference="3""#, r#"name="count""#);
    let (line, column, element, message) = invalid_at(parse(&broken).expect_err("invalid"));
    assert_eq!((line, column), (29, 5));
    assert_eq!(element, "ScalarVariable");
    assert_eq!(message, "the attribute 'valueReference' is missing");
}

#[test]
fn unknown_values_are_refused_where_they_are() {
    let cases = [
        (
            FMI2.replace(
                r#"causality="output" description"#,
                r#"causality="out" description"#,
            ),
            "unknown causality \"out\"",
        ),
        (
            FMI2.replace(
                r#"variability="fixed">
      <Real"#,
                r#"variability="sometimes">
      <Real"#,
            ),
            "unknown variability \"sometimes\"",
        ),
        (
            FMI2.replace(r#"<Real start="1500""#, r#"<Real start="heavy""#),
            "\"heavy\" is not a valid Float64 value",
        ),
        (
            FMI2.replace(r#"declaredType="Speed""#, r#"declaredType="Velocity""#),
            "the declared type 'Velocity' is not defined",
        ),
        (
            FMI2.replace(
                r#"<Real declaredType="Speed"/>"#,
                r#"<Integer declaredType="Speed"/>"#,
            ),
            "the declared type 'Speed' is a Float64 type, the variable is Int32",
        ),
        (
            FMI2.replace(r#"name="count""#, r#"name="m""#),
            "two variables are named 'm'",
        ),
        (
            FMI3.replace(r#"<Dimension start="2"/>"#, "<Dimension/>"),
            "a Dimension needs exactly one of 'start' and 'valueReference'",
        ),
        (
            FMI3.replace(
                r#"<Int8 name="i8" valueReference="3" causality="input" start="-128"/>"#,
                r#"<Int8 name="i8" valueReference="3" causality="input" start="-129"/>"#,
            ),
            "\"-129\" is not a valid Int8 value",
        ),
        (
            FMI3.replace("<Boolean name=\"flag\"", "<Bool name=\"flag\""),
            "unknown variable element <Bool>",
        ),
    ];
    for (xml, expected) in cases {
        let (_, _, _, message) = invalid_at(parse(&xml).expect_err(expected));
        assert_eq!(message, expected);
    }
}

#[test]
fn only_fmi_2_and_3_with_co_simulation_or_model_exchange_are_accepted() {
    for version in ["1.0", "2.1", "3.1", "3.0-beta.2", ""] {
        let xml = FMI2.replace(r#"fmiVersion="2.0""#, &format!(r#"fmiVersion="{version}""#));
        match parse(&xml) {
            Err(FmuError::UnsupportedFmiVersion { version: found, .. }) => {
                assert_eq!(found, version)
            }
            other => panic!("{version}: {other:?}"),
        }
    }
    assert!(parse(&FMI3.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.0.2""#)).is_ok());

    let model_exchange_only = FMI3.replace(
        r#"<CoSimulation modelIdentifier="arrays" fixedInternalStepSize="1e-3" hasEventMode="true"
                mightReturnEarlyFromDoStep="true" canGetAndSetFMUState="true"/>"#,
        "",
    );
    let description = parse(&model_exchange_only).expect("Model Exchange only");
    assert!(description.co_simulation.is_none());
    assert_eq!(description.interfaces(), "Model Exchange");
    assert_eq!(description.model_identifier(), "arrays");

    let neither = model_exchange_only.replace("<ModelExchange", "<ScheduledExecution");
    match parse(&neither) {
        Err(error @ FmuError::NoSupportedInterface { .. }) => assert_eq!(
            error.to_string(),
            "test/modelDescription.xml: the FMU has neither a Co-Simulation nor a Model \
             Exchange interface (it has: Scheduled Execution); only those two are supported"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn text_that_is_not_utf8_is_refused_with_its_position() {
    let bytes = b"<?xml version=\"1.0\"?>\n<fmi \xff/>";
    match utf8(bytes, Path::new("m.xml")) {
        Err(FmuError::Xml { line, column, .. }) => assert_eq!((line, column), (2, 6)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn an_array_dimension_naming_no_scalar_variable_has_no_shape() {
    let description = parse(&FMI3.replace(
        r#"<Dimension valueReference="6"/>"#,
        r#"<Dimension valueReference="99"/>"#,
    ))
    .expect("a valid description");
    let matrix = description.variable("matrix").expect("matrix");
    let why = description.shape(matrix).expect_err("no shape");
    assert!(why.to_string().contains("value reference 99"), "{why}");
}
