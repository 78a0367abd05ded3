//! HW2's tracking error calculator for a straight reference path along X (seed Fig. 3):
//! the reference point `X_R = X + tan(ψ)·Y`, `Y_R = 0`, the lateral position error
//! `y_r = ±sqrt((X − X_R)² + Y²)` with the sign of `Y`, and the preview error
//! `e_L = y_r + L_p·sin(ψ − ψ_d)`.

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

pub const KIND: Kind = cosim::typed::kind::<TrackingError>();

cosim::parameters! {
    pub struct Params {
        // A preview of 0 leaves the heading out of e_L: the loop has no damping.
        l_p: f64 = params::real("L_p", "m", "preview distance")
            .range(0.1, 1000.0).positive(),
        psi_d: f64 =
            params::real("psi_d", "rad", "heading of the desired path")
            .range(-std::f64::consts::TAU, std::f64::consts::TAU).default(0.0).finite(),
    }
}

cosim::ports! {
    pub struct Inputs {
        x: f64 = ports::input("X", "m", "vehicle position, x"),
        y: f64 = ports::input("Y", "m", "vehicle position, y (the path is Y = 0)"),
        psi: f64 = ports::input("psi", "rad", "vehicle yaw angle"),
    }
}

cosim::ports! {
    /// The errors of position `(x, y)` and heading `psi` to the path `Y = 0`.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Errors {
        pub y_r: f64 = ports::output("y_r", "m", "lateral position error, signed like Y"),
        pub e_l: f64 =
            ports::output("e_L", "m", "preview distance error y_r + L_p·sin(ψ − ψ_d)"),
        pub x_r: f64 = ports::output("X_R", "m", "reference point on the path, x"),
    }
}

/// HW2's calculator, term by term as the seed writes it.
pub fn tracking_errors(x: f64, y: f64, psi: f64, l_p: f64, psi_d: f64) -> Errors {
    let x_r = x + psi.tan() * y;
    let distance = ((x - x_r).powi(2) + y.powi(2)).sqrt();
    let y_r = if y >= 0.0 { distance } else { -distance };
    Errors {
        y_r,
        e_l: y_r + l_p * (psi - psi_d).sin(),
        x_r,
    }
}

pub struct TrackingError {
    l_p: f64,
    psi_d: f64,
}

impl Model for TrackingError {
    const NAME: &'static str = "tracking_error";
    const ROLE: Role = Role::Controller;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "lateral position and preview errors to a straight path along X (HW2)";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Errors;

    fn new(p: Params) -> Result<Self, ComponentError> {
        Ok(TrackingError {
            l_p: p.l_p,
            psi_d: p.psi_d,
        })
    }

    fn step(&mut self, _t: f64, _h: f64, u: Inputs) -> Result<Errors, ComponentError> {
        let Inputs { x, y, psi } = u;
        if !(x.is_finite() && y.is_finite() && psi.is_finite()) {
            return Err(ComponentError::new(format!(
                "inputs must be finite: X = {x}, Y = {y}, psi = {psi}"
            )));
        }
        Ok(tracking_errors(x, y, psi, self.l_p, self.psi_d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_follows_y() {
        let left = tracking_errors(3.0, 5.0, 0.0, 10.0, 0.0);
        assert_eq!(left.y_r, 5.0);
        assert_eq!(left.e_l, 5.0);
        assert_eq!(left.x_r, 3.0);
        let right = tracking_errors(3.0, -2.0, 0.0, 10.0, 0.0);
        assert_eq!(right.y_r, -2.0);
        assert_eq!(tracking_errors(1.0, 0.0, 0.3, 10.0, 0.0).y_r, 0.0);
    }

    #[test]
    fn heading_gives_the_distance_along_the_body_and_the_preview() {
        // Y = 5 m, heading −0.2 rad toward the path: X_R = X + tan(ψ)·Y, the distance to
        // (X_R, 0) is Y/cos ψ, and the preview adds L_p·sin ψ.
        let (y, psi, l_p) = (5.0, -0.2f64, 10.0);
        let e = tracking_errors(0.0, y, psi, l_p, 0.0);
        assert!((e.x_r - y * psi.tan()).abs() < 1e-15);
        assert!((e.y_r - y / psi.cos()).abs() < 1e-12);
        assert!((e.e_l - (y / psi.cos() + l_p * psi.sin())).abs() < 1e-12);
        // A desired heading shifts the preview only.
        let shifted = tracking_errors(0.0, y, psi, l_p, psi);
        assert_eq!(shifted.y_r, e.y_r);
        assert_eq!(shifted.e_l, e.y_r);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut c = TrackingError {
            l_p: 5.0,
            psi_d: 0.0,
        };
        let at = |x, y, psi| Inputs { x, y, psi };
        assert!(c.step(0.0, 1e-3, at(0.0, f64::NAN, 0.0)).is_err());
        let e = c.step(0.0, 1e-3, at(0.0, 1.0, 0.0)).unwrap();
        assert_eq!((e.y_r, e.e_l, e.x_r), (1.0, 1.0, 0.0));
    }
}
