//! HW5's smart cruise control: an upper level that turns set speed and clearance into a
//! desired acceleration, and a lower level that tracks it with a throttle PI or a brake
//! PI (one at a time, with hysteresis between them).
//!
//! Both levels are sampled at `t_k` with the plant's outputs at `t_k`; they are one
//! component (see [`KIND`]) but separate types, tested apart.

use cosim::typed::{params, ports, Model, Param};
use cosim::{ComponentError, Kind, Role, StepTiming};
use plant::longitudinal::{BRAKE_PRESSURE_MAX, THROTTLE_MAX};

pub const KIND: Kind = cosim::typed::kind::<SmartCruiseControl>();

cosim::parameters! {
    pub struct Params {
        with_lead: bool = params::boolean(
            "preceding_vehicle",
            "whether a vehicle ahead is followed (then s, s_p and v_p must be connected)",
        )
        .default(false),
        upper: UpperLevel = params::group().then(UpperLevel::checked),
        lower: LowerLevel = LowerLevel::parameters(),
    }
}

cosim::ports! {
    pub struct Inputs {
        v_set: f64 = ports::input("v_set", "m/s", "set speed"),
        v: f64 = ports::input("v", "m/s", "speed of the subject vehicle"),
        a_x: f64 = ports::input(
            "a_x",
            "m/s^2",
            "longitudinal acceleration of the subject vehicle",
        ),
        s: Option<f64> = ports::input("s", "m", "position of the subject vehicle").optional(),
        s_p: Option<f64> =
            ports::input("s_p", "m", "position of the preceding vehicle").optional(),
        v_p: Option<f64> =
            ports::input("v_p", "m/s", "speed of the preceding vehicle").optional(),
    }
}

cosim::ports! {
    #[derive(Debug)]
    pub struct Outputs {
        throttle: f64 = ports::output("throttle", "%", "throttle command"),
        p_b: f64 = ports::output("P_b", "Pa", "brake pressure command"),
        a_des: f64 = ports::output("a_des", "m/s^2", "desired acceleration (limited)"),
        mode: f64 = ports::output("mode", "1", "upper level: 0 speed mode, 1 distance mode")
            .labels(&[(0, "speed"), (1, "distance")]),
        actuator: f64 = ports::output("actuator", "1", "lower level: 0 throttle mode, 1 brake mode")
            .labels(&[(0, "throttle"), (1, "brake")]),
        clearance: f64 = ports::output(
            "clearance",
            "m",
            "c = s_p − s (0 without a preceding vehicle: outputs stay finite)",
        ),
        clearance_des: f64 =
            ports::output("clearance_des", "m", "desired clearance c_0 + time_gap·v"),
        a_des_speed: f64 =
            ports::output("a_des_speed", "m/s^2", "speed-mode demand before limiting"),
        a_des_distance: f64 = ports::output(
            "a_des_distance",
            "m/s^2",
            "distance-mode demand before limiting (0 without a preceding vehicle)",
        ),
        throttle_integral: f64 =
            ports::output("throttle_integral", "%", "integral part of the throttle PI"),
        brake_integral: f64 =
            ports::output("brake_integral", "Pa", "integral part of the brake PI"),
    }
}

/// Which demand the upper level passes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpacingMode {
    Speed,
    Distance,
}

/// What the upper level decides at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    pub a_des: f64,
    pub mode: SpacingMode,
    pub a_speed: f64,
    /// 0 without a preceding vehicle, like the clearance (the bench refuses non-finite
    /// outputs, so there is no NaN for "none").
    pub a_distance: f64,
    pub clearance: f64,
    pub clearance_des: f64,
}

/// The preceding vehicle as the subject's sensors see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lead {
    /// Clearance `s_p − s` [m].
    pub clearance: f64,
    pub speed: f64,
}

cosim::parameters! {
    /// Set speed and clearance → desired acceleration.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct UpperLevel {
        pub speed_gain: f64 = params::real(
            "speed_gain",
            "1/s",
            "speed mode: a_des = speed_gain·(v_set − v)",
        )
            .tunable()
            .range(0.0, 100.0)
        .positive(),
        pub standstill_distance: f64 = params::real(
            "standstill_distance",
            "m",
            "desired clearance at standstill c_0",
        )
            .range(0.0, 1000.0)
        .positive(),
        pub time_gap: f64 =
            params::real("time_gap", "s", "desired clearance c_des = c_0 + time_gap·v")
            .tunable()
            .range(0.0, 60.0)
                .positive(),
        pub clearance_gain: f64 = params::real(
            "clearance_gain",
            "1/s^2",
            "distance mode: a_des = clearance_gain·(c − c_des) + relative_speed_gain·(v_p − v)",
        )
            .tunable()
            .range(0.0, 100.0)
        .positive(),
        pub relative_speed_gain: f64 = params::real(
            "relative_speed_gain",
            "1/s",
            "distance mode: gain on the speed difference v_p − v",
        )
            .tunable()
            .range(0.0, 100.0)
        .positive(),
        pub a_min: f64 =
            params::real("a_des_min", "m/s^2", "lower limit of the desired acceleration")
            .range(-50.0, 0.0)
                .finite(),
        pub a_max: f64 =
            params::real("a_des_max", "m/s^2", "upper limit of the desired acceleration")
            .range(0.0, 50.0)
                .finite(),
    }
}

impl UpperLevel {
    /// Refuses an acceleration range that does not contain 0.
    fn checked(self) -> Result<Self, ComponentError> {
        if !(self.a_min < 0.0 && self.a_max > 0.0) {
            return Err(ComponentError::new(format!(
                "the desired acceleration range [{}, {}] m/s^2 must contain 0 inside",
                self.a_min, self.a_max
            )));
        }
        Ok(self)
    }

    /// Speed mode alone, or the smaller of speed and distance mode with a lead; limited.
    pub fn demand(&self, v_set: f64, v: f64, lead: Option<Lead>) -> Demand {
        let a_speed = self.speed_gain * (v_set - v);
        let clearance_des = self.standstill_distance + self.time_gap * v;
        let (mode, unlimited, a_distance, clearance) = match lead {
            None => (SpacingMode::Speed, a_speed, 0.0, 0.0),
            Some(lead) => {
                let a_distance = self.clearance_gain * (lead.clearance - clearance_des)
                    + self.relative_speed_gain * (lead.speed - v);
                if a_distance < a_speed {
                    (
                        SpacingMode::Distance,
                        a_distance,
                        a_distance,
                        lead.clearance,
                    )
                } else {
                    (SpacingMode::Speed, a_speed, a_distance, lead.clearance)
                }
            }
        };
        Demand {
            a_des: unlimited.clamp(self.a_min, self.a_max),
            mode,
            a_speed,
            a_distance,
            clearance,
            clearance_des,
        }
    }
}

/// Which actuator the lower level drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Actuator {
    #[default]
    Throttle,
    Brake,
}

/// The lower level's commands at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub throttle: f64,
    pub brake_pressure: f64,
}

/// A PI whose integral part lives in actuator units, limited to `[0, max]` (anti-windup).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    pub k_p: f64,
    pub k_i: f64,
    pub max: f64,
    /// `k_i·∫ error dt`, forward Euler.
    pub integral: f64,
}

impl Pi {
    /// The output for `error` with the integral so far, then the integral advanced over
    /// `h` (forward Euler: the output at `t_k` uses the integral up to `t_k`).
    pub fn step(&mut self, error: f64, h: f64) -> f64 {
        let output = (self.k_p * error + self.integral).clamp(0.0, self.max);
        self.integral = (self.integral + self.k_i * error * h).clamp(0.0, self.max);
        output
    }

    pub fn reset(&mut self) {
        self.integral = 0.0;
    }
}

/// Desired acceleration → throttle or brake pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowerLevel {
    /// Error sign folded in: the throttle PI runs on `a_des − a_x`, the brake PI on
    /// `a_x − a_des`, so both gains are positive.
    pub throttle: Pi,
    pub brake: Pi,
    pub brake_on: f64,
    pub brake_off: f64,
    pub actuator: Actuator,
}

cosim::parameters! {
    /// The lower level's settings as a config gives them.
    struct LowerParams {
        brake_on: f64 =
            params::real("brake_mode_on", "m/s^2", "to brake mode when a_des is below this")
            .range(-50.0, 50.0)
                .finite(),
        brake_off: f64 = params::real(
            "brake_mode_off",
            "m/s^2",
            "back to throttle mode when a_des is at or above this",
        )
            .range(-50.0, 50.0)
        .finite(),
        k_p_throttle: f64 = params::real(
            "K_P_throttle",
            "%/(m/s^2)",
            "throttle PI: θ = −K_P·(a_x − a_des) − K_I·∫(a_x − a_des)",
        )
            .range(0.0, 1e4)
        .positive(),
        k_i_throttle: f64 =
            params::real("K_I_throttle", "%/(m/s)", "throttle PI integral gain")
            .range(0.0, 1e4).positive(),
        k_p_brake: f64 = params::real(
            "K_P_brake",
            "Pa/(m/s^2)",
            "brake PI: P_b = K_P·(a_x − a_des) + K_I·∫(a_x − a_des)",
        )
            .range(0.0, 1e9)
        .positive(),
        k_i_brake: f64 =
            params::real("K_I_brake", "Pa/(m/s)", "brake PI integral gain")
            .range(0.0, 1e9).positive(),
        throttle_max: f64 = params::real(
            "throttle_max",
            "%",
            "throttle range [0, throttle_max]: output and integrator limit",
        )
            .range(0.0, 100.0)
        .default(THROTTLE_MAX)
        .positive(),
        brake_max: f64 = params::real(
            "brake_pressure_max",
            "Pa",
            "brake range [0, brake_pressure_max]: output and integrator limit",
        )
            .range(0.0, 1e8)
        .default(BRAKE_PRESSURE_MAX)
        .positive(),
    }
}

impl LowerLevel {
    /// The lower level as a parameter, starting in throttle mode with empty integrators.
    pub fn parameters() -> Param<Self> {
        params::group().then(|p: LowerParams| {
            if p.brake_on >= p.brake_off {
                return Err(ComponentError::new(format!(
                    "brake_mode_on ({} m/s^2) must be below brake_mode_off ({} m/s^2), or the modes chatter",
                    p.brake_on, p.brake_off
                )));
            }
            let pi = |k_p, k_i, max| Pi {
                k_p,
                k_i,
                max,
                integral: 0.0,
            };
            Ok(LowerLevel {
                throttle: pi(p.k_p_throttle, p.k_i_throttle, p.throttle_max),
                brake: pi(p.k_p_brake, p.k_i_brake, p.brake_max),
                brake_on: p.brake_on,
                brake_off: p.brake_off,
                actuator: Actuator::Throttle,
            })
        })
    }

    /// Switches mode on `a_des` (hysteresis), then runs the active PI; the other
    /// actuator is 0 and its integrator held at 0.
    pub fn step(&mut self, a_des: f64, a_x: f64, h: f64) -> Command {
        self.actuator = match self.actuator {
            Actuator::Throttle if a_des < self.brake_on => Actuator::Brake,
            Actuator::Brake if a_des >= self.brake_off => Actuator::Throttle,
            same => same,
        };
        let error = a_x - a_des;
        match self.actuator {
            Actuator::Throttle => {
                self.brake.reset();
                Command {
                    throttle: self.throttle.step(-error, h),
                    brake_pressure: 0.0,
                }
            }
            Actuator::Brake => {
                self.throttle.reset();
                Command {
                    throttle: 0.0,
                    brake_pressure: self.brake.step(error, h),
                }
            }
        }
    }
}

pub struct SmartCruiseControl {
    upper: UpperLevel,
    lower: LowerLevel,
    with_lead: bool,
}

fn finite_input(name: &str, x: f64) -> Result<f64, ComponentError> {
    connected(name, Some(x))
}

/// The value of an input that must be connected (and finite).
fn connected(name: &str, x: Option<f64>) -> Result<f64, ComponentError> {
    match x {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(ComponentError::new(format!(
            "input '{name}' is {}; is it connected?",
            x.unwrap_or(f64::NAN)
        ))),
    }
}

impl Model for SmartCruiseControl {
    const NAME: &'static str = "smart_cruise_control";
    const ROLE: Role = Role::Controller;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "smart cruise control (HW5): speed/distance upper level, throttle/brake PI lower level";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        Ok(SmartCruiseControl {
            upper: p.upper,
            lower: p.lower,
            with_lead: p.with_lead,
        })
    }

    /// The upper level's gains and time gap between samples; the lower level (its mode
    /// and integrators) keeps its state.
    fn retune(&mut self, p: Params) -> Result<(), ComponentError> {
        self.upper = p.upper;
        Ok(())
    }

    fn step(&mut self, _t: f64, h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        let v_set = finite_input("v_set", u.v_set)?;
        let v = finite_input("v", u.v)?;
        let a_x = finite_input("a_x", u.a_x)?;
        let lead = if self.with_lead {
            let s = connected("s", u.s)?;
            Some(Lead {
                clearance: connected("s_p", u.s_p)? - s,
                speed: connected("v_p", u.v_p)?,
            })
        } else {
            // Without a preceding vehicle its inputs are not read: an importer of the
            // exported FMU holds them at their (finite) start values.
            None
        };
        let demand = self.upper.demand(v_set, v, lead);
        let command = self.lower.step(demand.a_des, a_x, h);
        let lower = &self.lower;
        Ok(Outputs {
            throttle: command.throttle,
            p_b: command.brake_pressure,
            a_des: demand.a_des,
            mode: match demand.mode {
                SpacingMode::Speed => 0.0,
                SpacingMode::Distance => 1.0,
            },
            actuator: match lower.actuator {
                Actuator::Throttle => 0.0,
                Actuator::Brake => 1.0,
            },
            clearance: demand.clearance,
            clearance_des: demand.clearance_des,
            a_des_speed: demand.a_speed,
            a_des_distance: demand.a_distance,
            throttle_integral: lower.throttle.integral,
            brake_integral: lower.brake.integral,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::typed::{Adapter, ParameterSet, PortValue};
    use cosim::{Component, Parameters, Value};

    /// The HW5 numbers (SCENARIOS.md), in SI.
    fn hw5(preceding: bool) -> Parameters {
        let mut p = cosim::typed::describe::<SmartCruiseControl>().default_parameters();
        for (name, x) in [
            ("speed_gain", 0.4),
            ("standstill_distance", 5.0),
            ("time_gap", 1.4),
            ("clearance_gain", 0.2),
            ("relative_speed_gain", 0.6),
            ("a_des_min", -3.0),
            ("a_des_max", 1.5),
            ("brake_mode_on", -0.5),
            ("brake_mode_off", 0.0),
            ("K_P_throttle", 20.0),
            ("K_I_throttle", 200.0),
            ("K_P_brake", 0.5e6),
            ("K_I_brake", 3e6),
        ] {
            p.set(name, Value::Real(x));
        }
        p.set("preceding_vehicle", Value::Boolean(preceding));
        p
    }

    fn levels() -> (UpperLevel, LowerLevel) {
        let p = hw5(true);
        (
            UpperLevel::from_parameters(&p).unwrap(),
            LowerLevel::parameters().read(&p).unwrap(),
        )
    }

    #[test]
    fn upper_level_takes_the_smaller_demand_and_limits_it() {
        let (upper, _) = levels();
        // Speed mode: 0.4·(25 − 20) = 2 → limited to 1.5.
        let d = upper.demand(25.0, 20.0, None);
        assert_eq!((d.mode, d.a_des), (SpacingMode::Speed, 1.5));
        assert_eq!((d.clearance, d.a_distance), (0.0, 0.0));
        let d = upper.demand(20.0, 21.0, None);
        assert!((d.a_des + 0.4).abs() < 1e-12);
        // Distance: c_des = 5 + 1.4·20 = 33; 0.2·(40 − 33) + 0.6·(22 − 20) = 2.6 vs 0.4.
        let lead = Lead {
            clearance: 40.0,
            speed: 22.0,
        };
        let d = upper.demand(21.0, 20.0, Some(lead));
        assert_eq!(d.mode, SpacingMode::Speed);
        assert!((d.a_des - 0.4).abs() < 1e-12 && (d.a_distance - 2.6).abs() < 1e-12);
        assert!((d.clearance_des - 33.0).abs() < 1e-12);
        // A slower lead, closer: 0.2·(20 − 33) + 0.6·(15 − 20) = −5.6 → limited to −3.
        let lead = Lead {
            clearance: 20.0,
            speed: 15.0,
        };
        let d = upper.demand(30.0, 20.0, Some(lead));
        assert_eq!((d.mode, d.a_des), (SpacingMode::Distance, -3.0));
        assert_eq!(d.clearance, 20.0);
    }

    #[test]
    fn pi_follows_the_seed_signs_and_winds_up_no_further_than_its_range() {
        let (_, mut lower) = levels();
        let h = 1e-3;
        // Throttle: a_x below a_des by 0.1 → θ = 20·0.1 = 2 % at first, integral grows
        // by 200·0.1·h per step.
        let c = lower.step(0.5, 0.4, h);
        assert!((c.throttle - 2.0).abs() < 1e-12 && c.brake_pressure == 0.0);
        assert!((lower.throttle.integral - 200.0 * 0.1 * h).abs() < 1e-12);
        // A long shortfall saturates the integral at 100 %, never beyond.
        for _ in 0..100_000 {
            lower.step(1.0, 0.0, h);
        }
        assert_eq!(lower.throttle.integral, 100.0);
        // It unwinds at once when the error turns: no windup beyond the range.
        let c = lower.step(0.1, 0.2, h);
        assert!((c.throttle - (100.0 - 20.0 * 0.1)).abs() < 1e-9);
        // And it never goes below 0 either.
        for _ in 0..10_000 {
            lower.step(0.0, 0.5, h);
        }
        assert_eq!(lower.throttle.integral, 0.0);
        // Brake: a_x above a_des by 1 → P_b = 0.5 MPa + integral.
        let c = lower.step(-1.0, 0.0, h);
        assert_eq!(lower.actuator, Actuator::Brake);
        assert_eq!(c.throttle, 0.0);
        assert!((c.brake_pressure - 0.5e6).abs() < 1e-6);
        assert!((lower.brake.integral - 3e6 * h).abs() < 1e-6);
        for _ in 0..100_000 {
            lower.step(-3.0, 5.0, h);
        }
        assert_eq!(lower.brake.integral, 20e6);
        assert_eq!(lower.step(-3.0, 5.0, h).brake_pressure, 20e6);
    }

    #[test]
    fn modes_switch_with_hysteresis_and_the_idle_integrator_is_reset() {
        let (_, mut lower) = levels();
        let h = 1e-3;
        for _ in 0..100 {
            lower.step(0.5, 0.0, h);
        }
        assert!(lower.throttle.integral > 0.0);
        // Between −0.5 and 0 the throttle mode holds (coasting is about −0.3 m/s²).
        let c = lower.step(-0.3, 0.0, h);
        assert_eq!(lower.actuator, Actuator::Throttle);
        assert_eq!(c.brake_pressure, 0.0);
        let c = lower.step(-0.5, 0.0, h);
        assert_eq!(lower.actuator, Actuator::Throttle);
        assert_eq!(c.brake_pressure, 0.0);
        // Below −0.5: brake mode, throttle 0 and its integrator reset.
        let c = lower.step(-0.51, 0.0, h);
        assert_eq!(lower.actuator, Actuator::Brake);
        assert_eq!((c.throttle, lower.throttle.integral), (0.0, 0.0));
        assert!(c.brake_pressure > 0.0 && lower.brake.integral > 0.0);
        // Back up to −0.1: still brake mode; at 0: throttle mode, brake integrator reset.
        lower.step(-0.1, -0.5, h);
        assert_eq!(lower.actuator, Actuator::Brake);
        let c = lower.step(0.0, -0.5, h);
        assert_eq!(lower.actuator, Actuator::Throttle);
        assert_eq!((c.brake_pressure, lower.brake.integral), (0.0, 0.0));
        // The throttle PI starts from a zero integral: θ = 20·0.5 = 10 %.
        assert!((c.throttle - 10.0).abs() < 1e-12);
    }

    #[test]
    fn model_checks_its_wiring() {
        let inputs = |s, s_p, v_p| Inputs {
            v_set: 20.0,
            v: 20.0,
            a_x: 0.0,
            s,
            s_p,
            v_p,
        };
        let mut scc = SmartCruiseControl::from_parameters(&hw5(false)).unwrap();
        let out = scc.step(0.0, 1e-3, inputs(None, None, None)).unwrap();
        assert_eq!(out.mode, 0.0);
        // Without a preceding vehicle its inputs are not read, whatever they hold.
        let wired = inputs(Some(0.0), Some(40.0), Some(20.0));
        assert_eq!(scc.step(0.0, 1e-3, wired).unwrap().mode, 0.0);
        let mut scc = SmartCruiseControl::from_parameters(&hw5(true)).unwrap();
        assert!(scc.step(0.0, 1e-3, inputs(Some(0.0), None, None)).is_err());
        let following = Inputs {
            v_set: 25.0,
            ..inputs(Some(0.0), Some(10.0), Some(10.0))
        };
        let out = scc.step(0.0, 1e-3, following).unwrap();
        assert_eq!(out.mode, 1.0);
        assert_eq!(out.clearance, 10.0);
        let mut p = hw5(true);
        p.set("brake_mode_on", Value::Real(0.1));
        assert!(SmartCruiseControl::from_parameters(&p).is_err());
    }

    #[test]
    fn an_unconnected_input_is_nan_on_the_wire() {
        let nan = f64::NAN;
        let mut out = vec![0.0; Outputs::LEN];
        let mut scc = Adapter::<SmartCruiseControl>::default();
        assert!(scc.do_step(0.0, 1e-3, &[0.0; 6], &mut out).is_err());
        scc.set_parameters(&hw5(false)).unwrap();
        scc.do_step(0.0, 1e-3, &[20.0, 20.0, 0.0, nan, nan, nan], &mut out)
            .unwrap();
        // Without a preceding vehicle, what its inputs hold is not read.
        let mut held = vec![0.0; Outputs::LEN];
        scc.set_parameters(&hw5(false)).unwrap();
        scc.do_step(0.0, 1e-3, &[20.0, 20.0, 0.0, 0.0, 40.0, 0.0], &mut held)
            .unwrap();
        assert_eq!(out, held);
    }
}
