//! Brake-torque allocation: a desired yaw moment `M_z` (a stability controller's, e.g.
//! [`crate::sliding_mode`]) as brake torques on the wheels of one side.
//!
//! Which wheels: the side whose braking turns the car the way `M_z` asks — in a frame
//! with z up (ISO 8855, y to the left) a positive `M_z` brakes the left wheels, with z
//! down (SAE J670, CommonRoad's multi-body model, y to the right) the right wheels. The
//! other side is not braked. How much: a wheel's brake torque `T_b` decelerates the car
//! through the tire's `F_x ≈ −T_b/R_w` (quasi-static: the wheel's own angular
//! acceleration and the steering angle's lever neglected), which yields `(T/2)·T_b/R_w`
//! about the centre of mass, so the front wheel takes `T_b,f = 2 R_w s |M_z|/T_f` and the
//! rear `T_b,r = 2 R_w (1 − s)|M_z|/T_r` for the front share `s`. The actuator: each
//! torque at most `T_b_max`, and changing at most `T_b_max/rise_time` per second
//! (hydraulic pressure build-up; `rise_time = 0` is an ideal actuator), so a sign change of `M_z` releases one side before the other
//! builds up.

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

pub const KIND: Kind = cosim::typed::kind::<BrakeAllocation>();

cosim::choice! {
    /// The direction of the vertical axis of the frame `M_z` is given in.
    pub enum YawAxis {
        /// SAE J670 (z down, y right): CommonRoad's multi-body model.
        Down = "z_down",
        /// ISO 8855 (z up, y left): the bench's single-track models.
        Up = "z_up",
    }
}

cosim::parameters! {
    pub struct Params {
        t_f: f64 = params::real("T_f", "m", "front track width").range(0.5, 3.0).positive(),
        t_r: f64 = params::real("T_r", "m", "rear track width").range(0.5, 3.0).positive(),
        r_w: f64 = params::real("R_w", "m", "effective wheel radius").range(0.1, 1.0).positive(),
        front_share: f64 = params::real(
            "front_share",
            "1",
            "share of |M_z| the front wheel makes (the rest the rear one)",
        )
        .default(0.7)
        .range(0.0, 1.0),
        t_b_max: f64 = params::real("T_b_max", "N*m", "largest brake torque of one wheel")
            .range(0.0, 1e5)
            .positive(),
        rise_time: f64 = params::real(
            "rise_time",
            "s",
            "time one wheel's brake torque takes from 0 to T_b_max at the fastest (pressure build-up)",
        )
        .default(0.15)
        .range(0.0, 10.0)
        .non_negative(),
        yaw_axis: YawAxis = params::choice(
            "yaw_axis",
            YawAxis::Down,
            "frame of M_z: z_down (SAE, CommonRoad MB: M_z > 0 brakes the right wheels) or z_up (ISO: the left wheels)",
        ),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        m_z: f64 = ports::input("M_z", "N*m", "desired yaw moment").range(-1e6, 1e6),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Outputs {
        pub t_b_lf: f64 = ports::output("T_b_LF", "N*m", "brake torque, left front"),
        pub t_b_rf: f64 = ports::output("T_b_RF", "N*m", "brake torque, right front"),
        pub t_b_lr: f64 = ports::output("T_b_LR", "N*m", "brake torque, left rear"),
        pub t_b_rr: f64 = ports::output("T_b_RR", "N*m", "brake torque, right rear"),
        pub m_z_applied: f64 = ports::output(
            "M_z_applied",
            "N*m",
            "yaw moment the torques give by the quasi-static estimate",
        ),
        pub limited: f64 = ports::output(
            "limited",
            "1",
            "1 when a torque is at T_b_max or rate-limited, else 0",
        ),
    }
}

pub struct BrakeAllocation {
    p: Params,
    /// The torques commanded last (LF, RF, LR, RR) [N·m].
    torque: [f64; 4],
}

impl BrakeAllocation {
    /// The torques `M_z` asks for, before the actuator's limits.
    fn wanted(&self, m_z: f64) -> [f64; 4] {
        let p = &self.p;
        let front = 2.0 * p.r_w * p.front_share * m_z.abs() / p.t_f;
        let rear = 2.0 * p.r_w * (1.0 - p.front_share) * m_z.abs() / p.t_r;
        let right = (m_z > 0.0) == (p.yaw_axis == YawAxis::Down);
        match (m_z == 0.0, right) {
            (true, _) => [0.0; 4],
            (false, true) => [0.0, front, 0.0, rear],
            (false, false) => [front, 0.0, rear, 0.0],
        }
    }

    /// The yaw moment of `torque` by the same estimate, in the frame of `M_z`.
    fn moment(&self, torque: &[f64; 4]) -> f64 {
        let p = &self.p;
        let right = torque[1] * p.t_f / 2.0 + torque[3] * p.t_r / 2.0;
        let left = torque[0] * p.t_f / 2.0 + torque[2] * p.t_r / 2.0;
        let towards_right = (right - left) / p.r_w;
        match p.yaw_axis {
            YawAxis::Down => towards_right,
            YawAxis::Up => -towards_right,
        }
    }

    fn command(&mut self, m_z: f64, h: f64) -> Outputs {
        let wanted = self.wanted(m_z);
        let step = if self.p.rise_time > 0.0 {
            self.p.t_b_max / self.p.rise_time * h
        } else {
            f64::INFINITY
        };
        let mut limited = false;
        for (now, want) in self.torque.iter_mut().zip(wanted) {
            let capped = want.min(self.p.t_b_max);
            let next = capped.max(*now - step).min(*now + step);
            limited |= capped < want || next != capped;
            *now = next;
        }
        let [t_b_lf, t_b_rf, t_b_lr, t_b_rr] = self.torque;
        Outputs {
            t_b_lf,
            t_b_rf,
            t_b_lr,
            t_b_rr,
            m_z_applied: self.moment(&self.torque),
            limited: if limited { 1.0 } else { 0.0 },
        }
    }
}

impl Model for BrakeAllocation {
    const NAME: &'static str = "brake_allocation";
    const ROLE: Role = Role::Controller;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "a yaw moment as brake torques on one side's wheels, with a torque and a rate limit";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        Ok(BrakeAllocation {
            p,
            torque: [0.0; 4],
        })
    }

    fn step(&mut self, _t: f64, h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        if !u.m_z.is_finite() {
            return Err(ComponentError::new(format!(
                "input M_z must be finite, got {}",
                u.m_z
            )));
        }
        Ok(self.command(u.m_z, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn allocation(yaw_axis: YawAxis, rise_time: f64) -> BrakeAllocation {
        BrakeAllocation::new(Params {
            t_f: 1.4,
            t_r: 1.5,
            r_w: 0.35,
            front_share: 0.7,
            t_b_max: 1000.0,
            rise_time,
            yaw_axis,
        })
        .unwrap()
    }

    #[test]
    fn a_moment_brakes_the_side_that_gives_it() {
        let mut a = allocation(YawAxis::Down, 0.0);
        let out = a.command(1000.0, 1e-3);
        // 2·0.35·0.7·1000/1.4 = 350 front, 2·0.35·0.3·1000/1.5 = 140 rear, right side.
        assert!((out.t_b_rf - 350.0).abs() < 1e-9 && (out.t_b_rr - 140.0).abs() < 1e-9);
        assert_eq!((out.t_b_lf, out.t_b_lr), (0.0, 0.0));
        assert!((out.m_z_applied - 1000.0).abs() < 1e-9);
        assert_eq!(out.limited, 0.0);
        let out = a.command(-1000.0, 1e-3);
        assert!((out.t_b_lf - 350.0).abs() < 1e-9 && out.t_b_rf == 0.0);
        assert!((out.m_z_applied + 1000.0).abs() < 1e-9);
        // z up: the other side.
        let out = allocation(YawAxis::Up, 0.0).command(1000.0, 1e-3);
        assert!((out.t_b_lf - 350.0).abs() < 1e-9 && out.t_b_rf == 0.0);
        assert!((out.m_z_applied - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn the_actuator_limits_torque_and_rate() {
        let mut a = allocation(YawAxis::Down, 0.0);
        let out = a.command(1e5, 1e-3);
        assert_eq!(out.t_b_rf, 1000.0);
        assert_eq!(out.limited, 1.0);
        // 1000 N·m in 50 ms at 1 ms: 20 N·m per step up, and as fast down.
        let mut a = allocation(YawAxis::Down, 0.05);
        let out = a.command(1000.0, 1e-3);
        assert!((out.t_b_rf - 20.0).abs() < 1e-12 && (out.t_b_rr - 20.0).abs() < 1e-12);
        assert_eq!(out.limited, 1.0);
        let out = a.command(-1000.0, 1e-3);
        assert_eq!((out.t_b_rf, out.t_b_rr), (0.0, 0.0));
        assert!((out.t_b_lf - 20.0).abs() < 1e-12);
    }

    #[test]
    fn a_non_finite_moment_is_refused() {
        let mut a = allocation(YawAxis::Down, 0.0);
        let e = a.step(0.0, 1e-3, Inputs { m_z: f64::NAN }).unwrap_err();
        assert!(e.message.contains("M_z must be finite"), "{e:?}");
    }
}
