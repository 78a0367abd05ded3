//! What every single-track plant shares: the planar state `[β, γ, X, Y, ψ]`, its
//! trajectory kinematics, and the number of RK4 sub-steps.

use cosim::typed::{params, ports, Param};
use cosim::ComponentError;
use nalgebra::{SVector, Vector2};

/// `[β, γ, X, Y, ψ]`.
pub type PlanarState = SVector<f64, 5>;
pub const BETA: usize = 0;
pub const GAMMA: usize = 1;
pub const X: usize = 2;
pub const Y: usize = 3;
pub const PSI: usize = 4;

cosim::ports! {
    /// The planar state as outputs, each with a settable start value (0 by default).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct PlanarOutputs {
        pub beta: f64 = ports::output("beta", "rad", "body slip angle")
            .range(-std::f64::consts::PI, std::f64::consts::PI).state(0.0),
        pub gamma: f64 = ports::output("gamma", "rad/s", "yaw rate")
            .range(-10.0, 10.0).state(0.0),
        pub x: f64 = ports::output("X", "m", "global position, x")
            .range(-1e9, 1e9).state(0.0),
        pub y: f64 = ports::output("Y", "m", "global position, y")
            .range(-1e9, 1e9).state(0.0),
        pub psi: f64 = ports::output("psi", "rad", "yaw angle")
            .range(-1e4, 1e4).state(0.0),
    }
}

impl PlanarOutputs {
    pub fn of(x: &PlanarState) -> Self {
        PlanarOutputs {
            beta: x[BETA],
            gamma: x[GAMMA],
            x: x[X],
            y: x[Y],
            psi: x[PSI],
        }
    }

    /// The state these outputs show (the start state, as [`params::start_values`] reads
    /// it).
    pub fn state(&self) -> PlanarState {
        PlanarState::from([self.beta, self.gamma, self.x, self.y, self.psi])
    }
}

/// `ẋ` of the planar state from the lateral rates `[β̇, γ̇]`: `Ẋ = v_x cosψ − v_y sinψ`,
/// `Ẏ = v_x sinψ + v_y cosψ`, `ψ̇ = γ`, with `v_y = v_x·β` (the Conventions).
pub fn rates(v_x: f64, x: &PlanarState, lateral: &Vector2<f64>) -> PlanarState {
    let (sin_psi, cos_psi) = x[PSI].sin_cos();
    let v_y = v_x * x[BETA];
    PlanarState::from([
        lateral[0],
        lateral[1],
        v_x * cos_psi - v_y * sin_psi,
        v_x * sin_psi + v_y * cos_psi,
        x[GAMMA],
    ])
}

/// The most RK4 sub-steps of one communication step. At the default step of 1 ms that is
/// an inner step of 0.1 µs, four orders below the fastest time constant of the plants,
/// and a step that costs milliseconds of CPU (a sub-step takes tenths of a microsecond); a
/// finer integration is a smaller `step_size`. Beyond it a step's cost is absurd: 1e8
/// sub-steps kept one step busy for a minute.
pub const MAX_SUBSTEPS: i64 = 10_000;

/// The `substeps` parameter every plant declares: RK4 steps per communication step.
pub fn substeps() -> Param<usize> {
    params::integer("substeps", "1", "RK4 steps per communication step")
        .default(1)
        .range(1, MAX_SUBSTEPS)
        .then(|n| {
            usize::try_from(n)
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| ComponentError::new("substeps must be at least 1"))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substeps_are_bounded() {
        let read = |n: i64| {
            let mut p = cosim::Parameters::new();
            p.set("substeps", cosim::Value::Integer(n));
            substeps().read(&p)
        };
        assert_eq!(read(1), Ok(1));
        assert_eq!(read(MAX_SUBSTEPS), Ok(10_000));
        for n in [0, -1, MAX_SUBSTEPS + 1, i64::MAX] {
            let e = read(n).unwrap_err();
            assert!(
                e.message.contains(&format!(
                    "substeps = {n} is outside its plausible range 1 to 10000"
                )),
                "{e:?}"
            );
        }
    }

    #[test]
    fn heading_turns_the_velocity() {
        let x = PlanarState::from([0.1, 0.2, 0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let r = rates(10.0, &x, &Vector2::new(0.0, 0.0));
        // Facing +Y: forward speed goes to Y, the lateral v_y = 1 m/s to −X.
        assert!((r[X] + 1.0).abs() < 1e-12 && (r[Y] - 10.0).abs() < 1e-12);
        assert_eq!(r[PSI], 0.2);
    }
}
