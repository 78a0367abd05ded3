//! `orchestrator analyze`: the steady-state numbers of a scenario's single-track vehicle —
//! axle loads and CoG, understeer gradient (K_us, EG at the road wheel and at the steering
//! wheel), characteristic or critical speed, Ackermann and steering angles on a circle,
//! the gains and modes of the linear 2×2 system by speed, the design inverses, and what
//! halves the understeer gradient.
//!
//! The physics is `plant::bicycle` (the same code the plants run); this file only lays the
//! numbers out. Each quantity is one row holding its value in every unit it is shown in,
//! printed as a table or as JSON (`{"label": …, "deg/g": 0.52, …}`), so the text and the
//! JSON always agree.

use cosim::display::format_number;
use cosim::units::STANDARD_GRAVITY;
use cosim::Value;
use plant::bicycle::{BicycleParams, HandlingSpeed};

use scenario::{ComponentSpec, Scenario};

mod table;
pub use table::{Cell, Column, Report, Row, Section, Table};

/// Speeds of the gain and mode table when none are given [km/h] (the config's own `v_x`
/// is always added).
pub const DEFAULT_SPEEDS_KPH: [f64; 5] = [30.0, 50.0, 70.0, 100.0, 130.0];
/// Circle radius of the Ackermann and steering-angle rows when none is given [m]: the
/// lecture's practice session (and its steady-circle test) uses 100 m.
pub const DEFAULT_RADIUS: f64 = 100.0;
/// Lateral acceleration of the steering-angle row when none is given [m/s²]: the lecture's
/// limit of the linear range ("valid up to ~4 m/s²").
pub const DEFAULT_LATERAL_ACCELERATION: f64 = 4.0;

const DEG: f64 = std::f64::consts::PI / 180.0;
const KPH: f64 = 1.0 / 3.6;

/// The choices of one analysis, SI. The default is the lecture's: the speeds of
/// [`DEFAULT_SPEEDS_KPH`], a 100 m circle at 4 m/s², the config's own ratio and targets.
#[derive(Debug, Clone)]
pub struct Options {
    pub component: String,
    /// [m/s]; the config's `v_x` is added.
    pub speeds: Vec<f64>,
    /// [m].
    pub radius: f64,
    /// [m/s²].
    pub lateral_acceleration: f64,
    pub steering_ratio: Option<f64>,
    /// [rad/(m/s²)]; `None`: neutral and the config's target.
    pub targets: Option<Vec<f64>>,
    /// [N/rad].
    pub stiffness_sum: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            component: "plant".into(),
            speeds: DEFAULT_SPEEDS_KPH.iter().map(|v| v * KPH).collect(),
            radius: DEFAULT_RADIUS,
            lateral_acceleration: DEFAULT_LATERAL_ACCELERATION,
            steering_ratio: None,
            targets: None,
            stiffness_sum: None,
        }
    }
}

// ---------------------------------------------------------------------------------------
// The report: sections of rows and tables of cells, each number with its units.

/// The vehicle the run uses: the config's parameters with any design result applied.
struct Vehicle {
    params: BicycleParams,
    /// `(what, unit, config value, used value)` for each designed parameter.
    designed: Vec<(&'static str, &'static str, f64, f64)>,
}

/// Why a scenario could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("{}: no component '{component}'; the scenario has: {}", config.display(), has.join(", "))]
    NoComponent {
        config: std::path::PathBuf,
        component: String,
        has: Vec<String>,
    },
    #[error(
        "{}: component '{component}' (kind {kind}) has no single-track vehicle parameters: {why}",
        config.display()
    )]
    NoVehicle {
        config: std::path::PathBuf,
        component: String,
        kind: String,
        why: String,
    },
    /// An option out of its range (`--radius must be > 0 m, got -1`).
    #[error("{0}")]
    Option(String),
}

fn vehicle_of(scenario: &Scenario, spec: &ComponentSpec) -> Result<Vehicle, AnalysisError> {
    let mut params =
        BicycleParams::from_parameters(&spec.parameters).map_err(|e| AnalysisError::NoVehicle {
            config: scenario.path.clone(),
            component: spec.name.clone(),
            kind: spec.kind.name().to_string(),
            why: e.to_string(),
        })?;
    let calculated = |name: &str| {
        spec.calculated
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .filter(|v| v.is_finite())
    };
    let mut designed = Vec::new();
    for (name, unit, used, field) in [
        ("l_f", "m", calculated("l_f_used"), &mut params.l_f),
        ("C_f", "N/rad", calculated("C_f_used"), &mut params.c_f),
        ("C_r", "N/rad", calculated("C_r_used"), &mut params.c_r),
    ] {
        if let Some(used) = used {
            if used != *field {
                designed.push((name, unit, *field, used));
                *field = used;
            }
        }
    }
    Ok(Vehicle { params, designed })
}

fn real_parameter(spec: &ComponentSpec, name: &str) -> Option<f64> {
    match spec.parameters.get(name)? {
        Value::Real(x) if x.is_finite() => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn check(condition: bool, message: impl FnOnce() -> String) -> Result<(), AnalysisError> {
    if condition {
        Ok(())
    } else {
        Err(AnalysisError::Option(message()))
    }
}

pub fn analyse(scenario: &Scenario, options: &Options) -> Result<Report, AnalysisError> {
    let path = scenario.path.display().to_string();
    let Some(spec) = scenario
        .components
        .iter()
        .find(|c| c.name == options.component)
    else {
        return Err(AnalysisError::NoComponent {
            config: scenario.path.clone(),
            component: options.component.clone(),
            has: scenario.components.iter().map(|c| c.name.clone()).collect(),
        });
    };
    let vehicle = vehicle_of(scenario, spec)?;
    let car = vehicle.params;

    check(options.radius.is_finite() && options.radius > 0.0, || {
        format!("--radius must be > 0 m, got {}", options.radius)
    })?;
    check(options.lateral_acceleration.is_finite(), || {
        format!("--ay must be finite, got {}", options.lateral_acceleration)
    })?;
    let (ratio, ratio_source) = match options.steering_ratio {
        Some(r) => {
            check(r.is_finite() && r > 0.0, || {
                format!("--steering-ratio must be > 0, got {r}")
            })?;
            (Some(r), "--steering-ratio".to_string())
        }
        None => scenario
            .components
            .iter()
            .find_map(|c| real_parameter(c, "i_s").map(|r| (Some(r), format!("{}.i_s", c.name))))
            .unwrap_or((None, "not given (--steering-ratio)".to_string())),
    };
    let config_speed = real_parameter(spec, "v_x");
    let mut speeds = options.speeds.clone();
    if let Some(v) = config_speed {
        if !speeds.iter().any(|x| (x - v).abs() < 1e-9) {
            speeds.push(v);
        }
    }
    speeds.sort_by(f64::total_cmp);
    check(speeds.iter().all(|v| v.is_finite() && *v > 0.0), || {
        "every speed of --speeds-kph must be > 0".to_string()
    })?;
    let config_target = real_parameter(spec, "K_us_target");
    let targets = match &options.targets {
        Some(t) => t.clone(),
        None => {
            let mut t = vec![0.0];
            if let Some(k) = config_target.filter(|k| *k != 0.0) {
                t.push(k);
            }
            t
        }
    };
    check(targets.iter().all(|k| k.is_finite()), || {
        "every target of --targets-deg-per-g must be finite".to_string()
    })?;
    let (sum, sum_source) = match options.stiffness_sum {
        Some(s) => (s, "--stiffness-sum"),
        None => match real_parameter(spec, "stiffness_sum") {
            Some(s) => (s, "the config's stiffness_sum"),
            None => (car.c_f + car.c_r, "the vehicle's C_f + C_r"),
        },
    };
    check(sum.is_finite() && sum > 0.0, || {
        format!("the stiffness sum must be > 0 N/rad, got {sum}")
    })?;

    let mut notes = Vec::new();
    for (name, unit, config, used) in &vehicle.designed {
        notes.push(format!(
            "the plant designs {name} at set-up: the numbers are for the vehicle as simulated ({name} = {} {unit} instead of the config's {} {unit})",
            format_number(*used),
            format_number(*config)
        ));
    }

    if let HandlingSpeed::Critical(v_crit) = car.handling_speed() {
        let above: Vec<String> = speeds
            .iter()
            .filter(|v| **v >= v_crit)
            .map(|v| format_number(v / KPH))
            .collect();
        if !above.is_empty() {
            notes.push(format!(
                "above the critical speed ({} km/h) the linear model's steady state is unstable: its gains at {} km/h are never reached",
                format_number(v_crit / KPH),
                above.join(", ")
            ));
        }
    }
    let sections = vec![
        vehicle_section(&car, ratio, &ratio_source),
        axle_load_section(&car),
        understeer_section(&car, ratio),
        cornering_section(&car, ratio, options.radius, options.lateral_acceleration),
        design_section(sum, sum_source),
    ];
    let mut tables = vec![
        gain_table(&car, ratio, &speeds),
        mode_table(&car, &speeds),
        design_table(&car, &targets, sum, &mut notes),
    ];
    match halving_table(&car, &mut notes) {
        Some(t) => tables.push(t),
        None => notes
            .push("the vehicle steers neutrally: there is no understeer gradient to halve".into()),
    }
    Ok(Report {
        scenario: scenario.name.clone(),
        config: path,
        component: spec.name.clone(),
        kind: spec.kind.name().to_string(),
        sections,
        tables,
        notes,
    })
}

fn per_deg(stiffness_per_rad: f64) -> f64 {
    stiffness_per_rad * DEG
}

fn vehicle_section(car: &BicycleParams, ratio: Option<f64>, ratio_source: &str) -> Section {
    let mut s = Section::new("vehicle", "vehicle (as simulated)");
    s.row("m", "mass m", Cell::one(car.m, "kg"))
        .row("I_z", "yaw inertia I_z", Cell::one(car.i_z, "kg*m^2"))
        .row("L", "wheelbase L", Cell::one(car.l, "m"))
        .row("l_f", "CoG to front axle l_f", Cell::one(car.l_f, "m"))
        .row("l_r", "CoG to rear axle l_r", Cell::one(car.l_r(), "m"))
        .row(
            "C_f",
            "front cornering stiffness per tire C_f",
            Cell::Quantity(vec![(car.c_f, "N/rad"), (per_deg(car.c_f), "N/deg")]),
        )
        .row(
            "C_r",
            "rear cornering stiffness per tire C_r",
            Cell::Quantity(vec![(car.c_r, "N/rad"), (per_deg(car.c_r), "N/deg")]),
        )
        .row(
            "C_f_axle",
            "front axle cornering stiffness 2C_f",
            Cell::Quantity(vec![
                (2.0 * car.c_f, "N/rad"),
                (per_deg(2.0 * car.c_f), "N/deg"),
            ]),
        )
        .row(
            "C_r_axle",
            "rear axle cornering stiffness 2C_r",
            Cell::Quantity(vec![
                (2.0 * car.c_r, "N/rad"),
                (per_deg(2.0 * car.c_r), "N/deg"),
            ]),
        )
        .row(
            "i_s",
            format!("steering ratio i_s (from {ratio_source})"),
            Cell::or_missing(ratio, "1"),
        );
    s
}

fn axle_load_section(car: &BicycleParams) -> Section {
    let (front, rear) = car.static_axle_loads();
    let g = STANDARD_GRAVITY;
    let mut s = Section::new("axle_loads", "static axle loads and CoG");
    s.row(
        "front",
        "front axle load m_FA = m*l_r/L",
        Cell::Quantity(vec![(front, "kg"), (front * g, "N")]),
    )
    .row(
        "rear",
        "rear axle load m_RA = m*l_f/L",
        Cell::Quantity(vec![(rear, "kg"), (rear * g, "N")]),
    )
    .row(
        "front_share",
        "front share of the mass",
        Cell::one(100.0 * front / car.m, "%"),
    )
    .row(
        "l_f",
        "CoG behind the front axle l_FA = L*m_RA/m",
        Cell::one(plant::bicycle::cog_from_axle_load(car.l, car.m, front), "m"),
    )
    .row(
        "l_r",
        "CoG ahead of the rear axle l_RA = L*m_FA/m",
        Cell::one(car.l * front / car.m, "m"),
    );
    s
}

fn gradient_cell(k: f64) -> Cell {
    Cell::Quantity(vec![
        (k, "rad/(m/s^2)"),
        (k / DEG, "deg/(m/s^2)"),
        (k / DEG * STANDARD_GRAVITY, "deg/g"),
    ])
}

fn speed_cell(v: f64) -> Cell {
    Cell::Quantity(vec![(v, "m/s"), (v / KPH, "km/h")])
}

fn understeer_section(car: &BicycleParams, ratio: Option<f64>) -> Section {
    let k = car.understeer_gradient();
    let mut s = Section::new("understeer", "understeer gradient (Eigenlenkgradient)");
    s.row(
        "K_us",
        "K_us = EG = m/L*(l_r/(2C_f) - l_f/(2C_r)), road wheel",
        gradient_cell(k),
    );
    s.row(
        "EG_steering_wheel",
        "EG_H = i_s*EG, steering wheel",
        match ratio {
            Some(r) => Cell::Quantity(vec![(r * k, "rad/(m/s^2)"), (r * k / DEG, "deg/(m/s^2)")]),
            None => Cell::text("needs i_s (--steering-ratio)"),
        },
    );
    let behaviour = match car.handling_speed() {
        HandlingSpeed::Characteristic(_) => "understeer (EG > 0)",
        HandlingSpeed::Critical(_) => "oversteer (EG < 0)",
        HandlingSpeed::Neutral => "neutral (EG = 0)",
    };
    s.row(
        "behaviour",
        "self-steering behaviour",
        Cell::text(behaviour),
    );
    match car.handling_speed() {
        HandlingSpeed::Characteristic(v) => {
            s.row(
                "characteristic_speed",
                "characteristic speed sqrt(L/EG)",
                speed_cell(v),
            );
        }
        HandlingSpeed::Critical(v) => {
            s.row(
                "critical_speed",
                "critical speed sqrt(L/|EG|)",
                speed_cell(v),
            );
        }
        HandlingSpeed::Neutral => {
            s.row(
                "characteristic_speed",
                "characteristic / critical speed",
                Cell::text("none (neutral steer)"),
            );
        }
    }
    s.row(
        "beta_sign_change_speed",
        "steady-state beta changes sign at sqrt(2C_r*L*l_r/(m*l_f))",
        speed_cell(car.slip_sign_change_speed()),
    );
    s
}

fn angle_cell(rad: f64) -> Cell {
    Cell::Quantity(vec![(rad, "rad"), (rad / DEG, "deg")])
}

fn steering_wheel_cell(rad: f64, ratio: Option<f64>) -> Cell {
    match ratio {
        Some(r) => angle_cell(r * rad),
        None => Cell::text("needs i_s (--steering-ratio)"),
    }
}

fn cornering_section(car: &BicycleParams, ratio: Option<f64>, radius: f64, a_y: f64) -> Section {
    let ackermann = plant::bicycle::ackermann_angle(car.l, radius);
    let needed = car.steering_angle_for(radius, a_y);
    let mut s = Section::new(
        "cornering",
        format!(
            "steady-state cornering on R = {} m at a_y = {} m/s^2",
            format_number(radius),
            format_number(a_y)
        ),
    );
    s.row("radius", "radius R", Cell::one(radius, "m"))
        .row("a_y", "lateral acceleration a_y", Cell::one(a_y, "m/s^2"))
        .row(
            "speed",
            "speed on that circle sqrt(a_y*R)",
            speed_cell((a_y.abs() * radius).sqrt()),
        )
        .row(
            "ackermann_road_wheel",
            "Ackermann angle L/R, road wheel",
            angle_cell(ackermann),
        )
        .row(
            "ackermann_steering_wheel",
            "Ackermann angle i_s*L/R, steering wheel",
            steering_wheel_cell(ackermann, ratio),
        )
        .row(
            "understeer_part",
            "understeer part EG*a_y, road wheel",
            angle_cell(needed - ackermann),
        )
        .row(
            "steering_road_wheel",
            "steering angle L/R + EG*a_y, road wheel",
            angle_cell(needed),
        )
        .row(
            "steering_steering_wheel",
            "steering angle i_s*(L/R + EG*a_y), steering wheel",
            steering_wheel_cell(needed, ratio),
        );
    s
}

fn design_section(sum: f64, source: &str) -> Section {
    let mut s = Section::new("design", "design inverses");
    s.row(
        "stiffness_sum",
        format!("C_f + C_r (per tire) kept by the split (from {source})"),
        Cell::one(sum, "N/rad"),
    );
    s
}

fn speed_cells(v: f64) -> Cell {
    Cell::Quantity(vec![(v / KPH, "km/h"), (v, "m/s")])
}

fn gain_table(car: &BicycleParams, ratio: Option<f64>, speeds: &[f64]) -> Table {
    let columns = vec![
        Column::new("v", "v"),
        Column::new("yaw_rate_gain", "gamma/delta_f"),
        Column::new("yaw_rate_gain_steering_wheel", "gamma/delta_sw"),
        Column::new("slip_gain", "beta/delta_f"),
        Column::new("lateral_acceleration_gain", "a_y/delta_f"),
    ];
    let rows = speeds
        .iter()
        .map(|&v| {
            let gain = car.yaw_rate_gain(v);
            vec![
                speed_cells(v),
                Cell::one(gain, "1/s"),
                match ratio {
                    Some(r) => Cell::one(gain / r, "1/s"),
                    None => Cell::Missing,
                },
                Cell::one(car.slip_angle_gain(v), "1"),
                Cell::one(car.lateral_acceleration_gain(v), "(m/s^2)/rad"),
            ]
        })
        .collect();
    Table {
        key: "gains",
        title: "steady-state gains by speed (gamma/delta = v/(L + EG*v^2))".into(),
        columns,
        rows,
    }
}

fn mode_table(car: &BicycleParams, speeds: &[f64]) -> Table {
    let columns = vec![
        Column::new("v", "v"),
        Column::new("natural_frequency", "omega_n"),
        Column::new("damping_ratio", "zeta"),
        Column::new("eigenvalues", "eigenvalues [1/s]"),
        Column::new("stable", "stable"),
    ];
    let rows = speeds
        .iter()
        .map(|&v| {
            let modes = car.lateral_modes(v);
            vec![
                speed_cells(v),
                match modes.natural_frequency {
                    Some(w) => {
                        Cell::Quantity(vec![(w, "rad/s"), (w / (2.0 * std::f64::consts::PI), "Hz")])
                    }
                    None => Cell::Missing,
                },
                Cell::or_missing(modes.damping_ratio, "1"),
                Cell::Complex(modes.eigenvalues.to_vec()),
                Cell::text(if modes.is_stable() { "yes" } else { "no" }),
            ]
        })
        .collect();
    Table {
        key: "modes",
        title: "free motion of the linear 2x2 system [beta, gamma] by speed".into(),
        columns,
        rows,
    }
}

fn design_table(car: &BicycleParams, targets: &[f64], sum: f64, notes: &mut Vec<String>) -> Table {
    let columns = vec![
        Column::new("target", "target K_us"),
        Column::new("l_f", "l_f (L, C kept)"),
        Column::new("l_r", "l_r"),
        Column::new("C_f", "C_f (split, l_f kept)"),
        Column::new("C_r", "C_r"),
    ];
    let rows = targets
        .iter()
        .map(|&k| {
            let mut cells = vec![Cell::Quantity(vec![
                (k / DEG * STANDARD_GRAVITY, "deg/g"),
                (k, "rad/(m/s^2)"),
            ])];
            match car.l_f_for_understeer(k) {
                Ok(l_f) => {
                    cells.push(Cell::one(l_f, "m"));
                    cells.push(Cell::one(car.l - l_f, "m"));
                }
                Err(e) => {
                    notes.push(e.0);
                    cells.extend([Cell::text("not reachable"), Cell::Missing]);
                }
            }
            match car.stiffness_split_for_understeer(k, sum) {
                Ok((c_f, c_r)) => {
                    cells.push(Cell::one(c_f, "N/rad"));
                    cells.push(Cell::one(c_r, "N/rad"));
                }
                Err(e) => {
                    notes.push(e.0);
                    cells.extend([Cell::text("not reachable"), Cell::Missing]);
                }
            }
            cells
        })
        .collect();
    Table {
        key: "designs",
        title: "design inverses: l_f, or the C_f/C_r split with C_f + C_r kept, for a target K_us"
            .into(),
        columns,
        rows,
    }
}

/// The changes of one parameter (or one pair) that halve the understeer gradient, each
/// checked by recomputing the gradient of the changed vehicle.
fn halving_table(car: &BicycleParams, notes: &mut Vec<String>) -> Option<Table> {
    let k = car.understeer_gradient();
    if car.handling_speed() == HandlingSpeed::Neutral {
        return None;
    }
    let half = k / 2.0;
    let mut rows = Vec::new();
    let change = |now: f64, needed: f64| Cell::one(100.0 * (needed - now) / now, "%");
    let eg_after = |c: &BicycleParams| Cell::one(c.understeer_gradient() / DEG, "deg/(m/s^2)");
    let mut row =
        |measure: &str, quantity: &str, now: f64, needed: f64, unit: &'static str, after: Cell| {
            rows.push(vec![
                Cell::text(measure),
                Cell::text(quantity),
                Cell::one(now, unit),
                Cell::one(needed, unit),
                change(now, needed),
                after,
            ]);
        };
    match car.l_f_for_understeer(half) {
        Ok(l_f) => {
            let changed = BicycleParams { l_f, ..*car };
            let measure = if l_f > car.l_f {
                "move the CoG rearward"
            } else {
                "move the CoG forward"
            };
            row(measure, "l_f", car.l_f, l_f, "m", eg_after(&changed));
            let (now_front, _) = car.static_axle_loads();
            let (front, _) = changed.static_axle_loads();
            row(
                measure,
                "front axle load",
                now_front,
                front,
                "kg",
                eg_after(&changed),
            );
        }
        Err(e) => notes.push(e.0),
    }
    let stiffer = |up: bool| if up { "stiffer" } else { "softer" };
    match car.c_f_for_understeer(half) {
        Ok(c_f) => {
            let changed = BicycleParams { c_f, ..*car };
            let measure = format!("{} front axle", stiffer(c_f > car.c_f));
            row(
                &measure,
                "C_f per tire",
                car.c_f,
                c_f,
                "N/rad",
                eg_after(&changed),
            );
            row(
                &measure,
                "C_f per axle",
                per_deg(2.0 * car.c_f),
                per_deg(2.0 * c_f),
                "N/deg",
                eg_after(&changed),
            );
        }
        Err(e) => notes.push(e.0),
    }
    match car.c_r_for_understeer(half) {
        Ok(c_r) => {
            let changed = BicycleParams { c_r, ..*car };
            let measure = format!("{} rear axle", stiffer(c_r > car.c_r));
            row(
                &measure,
                "C_r per tire",
                car.c_r,
                c_r,
                "N/rad",
                eg_after(&changed),
            );
            row(
                &measure,
                "C_r per axle",
                per_deg(2.0 * car.c_r),
                per_deg(2.0 * c_r),
                "N/deg",
                eg_after(&changed),
            );
        }
        Err(e) => notes.push(e.0),
    }
    match car.stiffness_split_for_understeer(half, car.c_f + car.c_r) {
        Ok((c_f, c_r)) => {
            let changed = BicycleParams { c_f, c_r, ..*car };
            let measure = if c_f > car.c_f {
                "shift stiffness to the front (sum kept)"
            } else {
                "shift stiffness to the rear (sum kept)"
            };
            row(
                measure,
                "C_f per tire",
                car.c_f,
                c_f,
                "N/rad",
                eg_after(&changed),
            );
            row(
                measure,
                "C_r per tire",
                car.c_r,
                c_r,
                "N/rad",
                eg_after(&changed),
            );
            row(
                measure,
                "C_f per axle",
                per_deg(2.0 * car.c_f),
                per_deg(2.0 * c_f),
                "N/deg",
                eg_after(&changed),
            );
            row(
                measure,
                "C_r per axle",
                per_deg(2.0 * car.c_r),
                per_deg(2.0 * c_r),
                "N/deg",
                eg_after(&changed),
            );
        }
        Err(e) => notes.push(e.0),
    }
    notes.push(
        "in practice the stiffness changes come from tires and the roll-stiffness split: more roll stiffness at an axle (a stiffer anti-roll bar) moves lateral load transfer there and lowers its effective cornering stiffness".into(),
    );
    Some(Table {
        key: "halve_eg",
        title: format!(
            "what halves the understeer gradient: EG {} -> {} deg/(m/s^2), one change at a time",
            format_number(k / DEG),
            format_number(half / DEG)
        ),
        columns: vec![
            Column::new("measure", "measure"),
            Column::new("quantity", "quantity"),
            Column::new("now", "now"),
            Column::new("needed", "needed"),
            Column::new("change", "change"),
            Column::new("EG_after", "EG after"),
        ],
        rows,
    })
}
