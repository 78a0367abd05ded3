//! HW5's longitudinal vehicle: one mass on driven, braked wheels with an automatic
//! gearbox ([`crate::powertrain`]).
//!
//! `M·v̇ = T_e·i_g·i_0·η/r − K_brake·P_b/r − c_aero·v² − f_r·M·g` while `v > 0`; at
//! standstill the brakes and the rolling resistance hold the car (they cannot push it
//! backwards), so it only moves off when the drive force exceeds both. State `[v, s]`;
//! the gear is chosen at the start of each step from that step's throttle and held over
//! the step.

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};
use nalgebra::SVector;

use crate::integrate::rk4;
use crate::powertrain::{Powertrain, ShiftSchedule};

/// The actuators' physical ranges: throttle [%] and brake pressure [Pa]. The plant clamps
/// its inputs to them and the cruise controller limits its outputs and integrators to them.
pub const THROTTLE_MAX: f64 = 100.0;
pub const BRAKE_PRESSURE_MAX: f64 = 20e6;

type State = SVector<f64, 2>;
const V: usize = 0;
const S: usize = 1;

pub const KIND: Kind = cosim::typed::kind::<LongitudinalVehicle>();

cosim::parameters! {
    /// The body, wheels and brakes (everything but the powertrain).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Body {
        pub mass: f64 = params::real("m", "kg", "vehicle mass M")
            .range(10.0, 1e5).positive(),
        pub wheel_radius: f64 =
            params::real("wheel_radius", "m", "dynamic wheel radius r")
            .range(0.05, 2.0).positive(),
        pub k_brake: f64 = params::real(
            "K_brake",
            "N*m/Pa",
            "brake torque per brake pressure, all wheels",
        )
            .range(0.0, 0.1)
        .positive(),
        pub c_aero: f64 =
            params::real("c_aero", "kg/m", "aerodynamic drag: force = c_aero·v²")
            .range(0.0, 100.0).non_negative(),
        pub f_r: f64 = params::real(
            "f_r",
            "1",
            "rolling resistance coefficient: force = f_r·M·g",
        )
            .range(0.0, 0.5)
        .non_negative(),
    }
}

/// Actuator inputs after clamping to their ranges.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuation {
    /// [%]
    pub throttle: f64,
    /// [Pa]
    pub brake_pressure: f64,
}

/// Everything that follows from the speed, the gear and the actuation at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operating {
    pub engine_speed: f64,
    pub engine_torque: f64,
    pub drive_force: f64,
    pub brake_force: f64,
    pub acceleration: f64,
}

cosim::parameters! {
    /// The vehicle's physics, separate from the component plumbing (used by tests too).
    #[derive(Debug, Clone, PartialEq)]
    pub struct Vehicle {
        pub body: Body = params::group(),
        pub powertrain: Powertrain = params::group(),
        pub shifts: ShiftSchedule = ShiftSchedule::parameters(),
    }
}

impl Vehicle {
    /// Rolling resistance [N].
    pub fn rolling_force(&self) -> f64 {
        self.body.f_r * self.body.mass * cosim::units::STANDARD_GRAVITY
    }

    /// Forces and `v̇` at speed `v` in `gear`. A negative `v` (an RK4 stage past a stop)
    /// counts as standstill.
    pub fn operating(&self, v: f64, gear: usize, u: Actuation) -> Operating {
        let b = &self.body;
        let v = v.max(0.0);
        let engine_speed = self.powertrain.engine_speed(v / b.wheel_radius, gear);
        let engine_torque = self.powertrain.engine_torque(u.throttle, engine_speed);
        let drive_force = engine_torque * self.powertrain.torque_ratio(gear) / b.wheel_radius;
        let brake_force = b.k_brake * u.brake_pressure / b.wheel_radius;
        let acceleration = if v > 0.0 {
            (drive_force - brake_force - b.c_aero * v * v - self.rolling_force()) / b.mass
        } else {
            // Brakes and rolling resistance are static friction here: they hold the car
            // up to their limit and never drive it backwards.
            (drive_force - brake_force - self.rolling_force()).max(0.0) / b.mass
        };
        Operating {
            engine_speed,
            engine_torque,
            drive_force,
            brake_force,
            acceleration,
        }
    }

    /// The throttle [%] that holds speed `v` > 0 in `gear` without braking (road load).
    pub fn road_load_throttle(&self, v: f64, gear: usize) -> f64 {
        let b = &self.body;
        let force = b.c_aero * v * v + self.rolling_force();
        let wheel_torque = force * b.wheel_radius;
        let engine_torque = wheel_torque / self.powertrain.torque_ratio(gear);
        let engine_speed = self.powertrain.engine_speed(v / b.wheel_radius, gear);
        self.powertrain.throttle_for(engine_torque, engine_speed)
    }
}

/// Clamps `x` to `[0, max]`; says whether it had to.
fn clamp_input(name: &str, x: f64, max: f64) -> Result<(f64, bool), ComponentError> {
    if x.is_nan() {
        return Err(ComponentError::new(format!("input '{name}' is NaN")));
    }
    let clamped = x.clamp(0.0, max);
    Ok((clamped, clamped != x))
}

cosim::parameters! {
    pub struct Params {
        vehicle: Vehicle = params::group(),
        throttle_max: f64 = params::real(
            "throttle_max",
            "%",
            "throttle range is [0, throttle_max]; inputs beyond are clamped and counted",
        )
            .range(0.0, 100.0)
        .default(THROTTLE_MAX)
        .positive(),
        brake_max: f64 = params::real(
            "brake_pressure_max",
            "Pa",
            "brake pressure range is [0, brake_pressure_max]; inputs beyond are clamped and counted",
        )
            .range(0.0, 1e8)
        .default(BRAKE_PRESSURE_MAX)
        .positive(),
        substeps: usize = crate::planar::substeps(),
        start: Motion = params::start_values(),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        // Wide: the model clamps what is beyond its actuators and counts it.
        pub throttle: f64 = ports::input("throttle", "%", "throttle angle θ")
            .range(-1000.0, 1000.0)
            .default(0.0),
        pub p_b: f64 = ports::input("P_b", "Pa", "brake pressure")
            .range(-1e9, 1e9)
            .default(0.0),
    }
}

cosim::ports! {
    /// The state: speed and distance, whose start values a config may set.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Motion {
        pub v: f64 = ports::output("v", "m/s", "speed (never below 0)")
            .range(0.0, 150.0).state(0.0),
        pub s: f64 = ports::output("s", "m", "distance travelled")
            .range(-1e9, 1e9).state(0.0),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Outputs {
        pub a_x: f64 = ports::output(
            "a_x",
            "m/s^2",
            "longitudinal acceleration v̇ (inputs of the last step)",
        ),
        pub motion: Motion = ports::group(),
        pub gear: f64 = ports::output("gear", "1", "engaged gear (1 = lowest)").labels(&[
            (1, "1st"),
            (2, "2nd"),
            (3, "3rd"),
            (4, "4th"),
            (5, "5th"),
            (6, "6th"),
            (7, "7th"),
            (8, "8th"),
        ]),
        pub n_e: f64 = ports::output("n_e", "rad/s", "engine speed"),
        pub t_e: f64 = ports::output("T_e", "N*m", "engine torque"),
        pub shaft_torque: f64 =
            ports::output("shaft_torque", "N*m", "gearbox output torque T_e·i_g"),
        pub f_drive: f64 =
            ports::output("F_drive", "N", "drive force at the wheels T_e·i_g·i_0·η/r"),
        pub f_brake: f64 = ports::output("F_brake", "N", "brake force K_brake·P_b/r"),
        pub throttle_applied: f64 =
            ports::output("throttle_applied", "%", "throttle after clamping to its range"),
        pub p_b_applied: f64 =
            ports::output("P_b_applied", "Pa", "brake pressure after clamping to its range"),
        pub throttle_clamped: f64 = ports::output(
            "throttle_clamped",
            "1",
            "steps whose throttle input was out of range",
        ),
        pub brake_clamped: f64 = ports::output(
            "brake_clamped",
            "1",
            "steps whose brake pressure input was out of range",
        ),
    }
}

pub struct LongitudinalVehicle {
    vehicle: Vehicle,
    throttle_max: f64,
    brake_max: f64,
    substeps: usize,
    state: State,
    gear: usize,
    last_shift: Option<f64>,
    throttle_clamped: u64,
    brake_clamped: u64,
}

impl LongitudinalVehicle {
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The held inputs, clamped; `count` says whether to count the clamping (steps only).
    fn actuation(&mut self, u: Inputs, count: bool) -> Result<Actuation, ComponentError> {
        let (throttle, t_clamped) = clamp_input("throttle", u.throttle, self.throttle_max)?;
        let (brake_pressure, b_clamped) = clamp_input("P_b", u.p_b, self.brake_max)?;
        if count {
            self.throttle_clamped += u64::from(t_clamped);
            self.brake_clamped += u64::from(b_clamped);
        }
        Ok(Actuation {
            throttle,
            brake_pressure,
        })
    }

    fn outputs(&self, u: Actuation) -> Outputs {
        let op = self.vehicle.operating(self.state[V], self.gear, u);
        Outputs {
            a_x: op.acceleration,
            motion: Motion {
                v: self.state[V],
                s: self.state[S],
            },
            gear: self.gear as f64,
            n_e: op.engine_speed,
            t_e: op.engine_torque,
            shaft_torque: op.engine_torque * self.vehicle.powertrain.ratio(self.gear),
            f_drive: op.drive_force,
            f_brake: op.brake_force,
            throttle_applied: u.throttle,
            p_b_applied: u.brake_pressure,
            throttle_clamped: self.throttle_clamped as f64,
            brake_clamped: self.brake_clamped as f64,
        }
    }
}

impl Model for LongitudinalVehicle {
    const NAME: &'static str = "longitudinal_vehicle";
    const ROLE: Role = Role::Plant;
    const TIMING: StepTiming = StepTiming::Continuous;
    const SUMMARY: &'static str =
        "longitudinal vehicle with engine map, 6-speed automatic gearbox and brakes (HW5)";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        let Motion { v, s } = p.start;
        if v < 0.0 {
            return Err(ComponentError::new(format!(
                "start value of 'v' must be >= 0, got {v}"
            )));
        }
        let vehicle = p.vehicle;
        let gear = vehicle
            .shifts
            .start_gear(&vehicle.powertrain, v / vehicle.body.wheel_radius);
        Ok(LongitudinalVehicle {
            vehicle,
            throttle_max: p.throttle_max,
            brake_max: p.brake_max,
            substeps: p.substeps,
            state: State::from([v, s]),
            gear,
            last_shift: None,
            throttle_clamped: 0,
            brake_clamped: 0,
        })
    }

    fn initialize(&mut self, _t0: f64, u: Inputs) -> Result<Option<Outputs>, ComponentError> {
        let u = self.actuation(u, false)?;
        Ok(Some(self.outputs(u)))
    }

    fn step(&mut self, t: f64, h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        let u = self.actuation(u, true)?;
        let vehicle = &self.vehicle;
        let pt = &vehicle.powertrain;
        let engine_speed = pt.engine_speed(self.state[V] / vehicle.body.wheel_radius, self.gear);
        let gear = vehicle.shifts.next_gear(
            self.gear,
            pt.gears(),
            engine_speed,
            u.throttle,
            t,
            self.last_shift,
        );
        if gear != self.gear {
            self.gear = gear;
            self.last_shift = Some(t);
        }
        self.state = rk4(&self.state, h, self.substeps, |x| {
            State::from([vehicle.operating(x[V], gear, u).acceleration, x[V].max(0.0)])
        });
        // A stop inside the step: RK4 overshoots past v = 0, the brakes hold at 0.
        self.state[V] = self.state[V].max(0.0);
        Ok(self.outputs(u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::typed::Adapter;
    use cosim::{Component, Parameters, Value};

    const KPH: f64 = 1.0 / 3.6;

    /// The HW5 vehicle (SCENARIOS.md) in SI, as configs/base/hw5_vehicle.toml gives it.
    fn hw5(v0: f64) -> Parameters {
        let mut p = cosim::typed::describe::<LongitudinalVehicle>().default_parameters();
        for (name, value) in crate::powertrain::fixtures::hw5().iter() {
            p.set(name.clone(), value.clone());
        }
        for (name, x) in [
            ("m", 1640.0),
            ("wheel_radius", 0.32),
            ("K_brake", 9.6e-4),
            ("c_aero", 0.4224),
            ("f_r", 0.012),
            ("v", v0),
        ] {
            p.set(name, Value::Real(x));
        }
        p
    }

    fn plant(p: &Parameters) -> Result<LongitudinalVehicle, ComponentError> {
        LongitudinalVehicle::from_parameters(p)
    }

    fn inputs(throttle: f64, p_b: f64) -> Inputs {
        Inputs { throttle, p_b }
    }

    fn vehicle(v0: f64) -> (LongitudinalVehicle, Outputs) {
        let mut plant = plant(&hw5(v0)).unwrap();
        let out = plant.initialize(0.0, inputs(0.0, 0.0)).unwrap().unwrap();
        (plant, out)
    }

    /// Runs `seconds` at 1 ms with fixed inputs; calls `check` after every step.
    fn run(
        plant: &mut LongitudinalVehicle,
        out: &mut Outputs,
        u: Inputs,
        seconds: f64,
        mut check: impl FnMut(&Outputs),
    ) {
        let h = 1e-3;
        let steps = (seconds / h).round() as u64;
        for k in 0..steps {
            *out = plant.step(k as f64 * h, h, u).unwrap();
            check(out);
        }
    }

    #[test]
    fn road_load_throttle_holds_60_kph() {
        let (mut plant, mut out) = vehicle(60.0 * KPH);
        assert_eq!(out.gear, 5.0);
        let throttle = plant.vehicle().road_load_throttle(60.0 * KPH, 5);
        assert!(throttle > 0.0 && throttle < 100.0, "{throttle}");
        run(&mut plant, &mut out, inputs(throttle, 0.0), 10.0, |o| {
            assert!(o.a_x.abs() < 1e-3, "a_x = {}", o.a_x);
            assert_eq!(o.gear, 5.0);
        });
        assert!(
            (out.motion.v - 60.0 * KPH).abs() < 1e-6,
            "v = {}",
            out.motion.v
        );
        assert!((out.motion.s - 10.0 * 60.0 * KPH).abs() < 1e-4);
    }

    #[test]
    fn full_brake_stops_and_holds_the_car() {
        let (mut plant, mut out) = vehicle(100.0 * KPH);
        let mut stopped_at = None;
        let mut t = 0.0;
        let mut s_last = 0.0;
        run(
            &mut plant,
            &mut out,
            inputs(0.0, BRAKE_PRESSURE_MAX),
            5.0,
            |o| {
                t += 1e-3;
                assert!(o.motion.v >= 0.0);
                assert!(o.motion.s >= s_last);
                s_last = o.motion.s;
                if stopped_at.is_none() && o.motion.v == 0.0 {
                    stopped_at = Some(t);
                }
                if stopped_at.is_some() {
                    assert_eq!(o.motion.v, 0.0);
                    assert_eq!(o.a_x, 0.0);
                }
            },
        );
        // About 60 kN of brake force on 1640 kg: well under a second from 100 km/h.
        let stop = stopped_at.expect("the car stops");
        assert!(stop < 1.0, "stopped after {stop} s");
        assert_eq!(out.brake_clamped, 0.0);
    }

    #[test]
    fn throttle_drives_off_from_standstill_but_a_light_throttle_does_not() {
        let (mut plant, mut out) = vehicle(0.0);
        assert_eq!(out.gear, 1.0);
        // Closed throttle: engine drag and rolling resistance, the car stays put.
        run(&mut plant, &mut out, inputs(0.0, 0.0), 1.0, |o| {
            assert_eq!(o.motion.v, 0.0);
        });
        // Throttle against a held brake: still put.
        run(&mut plant, &mut out, inputs(30.0, 2e6), 1.0, |o| {
            assert_eq!(o.motion.v, 0.0);
        });
        run(&mut plant, &mut out, inputs(30.0, 0.0), 3.0, |_| {});
        assert!(out.motion.v > 1.0, "v = {}", out.motion.v);
    }

    #[test]
    fn out_of_range_inputs_are_clamped_and_counted() {
        let (mut plant, mut out) = vehicle(20.0);
        let (mut reference, mut expected) = vehicle(20.0);
        let h = 1e-3;
        for k in 0..10 {
            let t = k as f64 * h;
            out = plant.step(t, h, inputs(150.0, -1.0)).unwrap();
            expected = reference.step(t, h, inputs(100.0, 0.0)).unwrap();
        }
        assert_eq!(out.throttle_clamped, 10.0);
        assert_eq!(out.brake_clamped, 10.0);
        assert_eq!(out.motion.v, expected.motion.v);
        let out = plant.step(0.01, h, inputs(50.0, 3e7)).unwrap();
        assert_eq!(out.throttle_clamped, 10.0);
        assert_eq!(out.brake_clamped, 11.0);
        assert!(plant.step(0.011, h, inputs(f64::NAN, 0.0)).is_err());
    }

    #[test]
    fn bad_start_values_are_refused() {
        assert!(plant(&hw5(-1.0)).is_err());
        let mut p = hw5(10.0);
        p.set("m", Value::Real(0.0));
        assert!(plant(&p).is_err());
        let mut out = vec![0.0; <Outputs as cosim::typed::PortValue>::LEN];
        assert!(Adapter::<LongitudinalVehicle>::default()
            .do_step(0.0, 1e-3, &[0.0, 0.0], &mut out)
            .is_err());
    }

    #[test]
    fn accelerating_upshifts_at_least_one_dwell_apart() {
        let (mut plant, mut out) = vehicle(10.0 * KPH);
        let (mut gear, mut t, mut last_change) = (out.gear, 0.0, None::<f64>);
        run(&mut plant, &mut out, inputs(100.0, 0.0), 30.0, |o| {
            t += 1e-3;
            if o.gear != gear {
                assert_eq!(o.gear, gear + 1.0);
                if let Some(last) = last_change {
                    assert!(t - last > 1.0 - 1e-6, "shift after {} s", t - last);
                }
                last_change = Some(t);
                gear = o.gear;
            }
        });
        assert!(gear >= 4.0, "gear {gear}");
    }
}
