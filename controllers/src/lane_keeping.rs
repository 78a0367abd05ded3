//! HW2's lane keeping controller: `δ_f = −K_LK·e_L`, saturated to `|δ_f| ≤ δ_max`.

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

pub const KIND: Kind = cosim::typed::kind::<LaneKeeping>();

cosim::parameters! {
    /// `K_LK` is positive: zero steers never, a negative gain steers away from the path.
    /// Below a milliradian per metre (or a limit below a milliradian) the command is
    /// under any steering's resolution.
    pub struct Params {
        k_lk: f64 =
            params::real("K_LK", "rad/m", "steering per metre of preview error")
            .range(1e-3, 10.0).finite(),
        delta_max: f64 =
            params::real("delta_max", "rad", "largest road-wheel angle commanded")
            .range(1e-3, std::f64::consts::FRAC_PI_2).positive(),
    }
}

cosim::ports! {
    pub struct Inputs {
        e_l: f64 = ports::input("e_L", "m", "preview distance error"),
    }
}

cosim::ports! {
    #[derive(Debug, PartialEq)]
    pub struct Outputs {
        delta_f: f64 = ports::output("delta_f", "rad", "front road-wheel angle command"),
        saturated: f64 =
            ports::output("saturated", "1", "1 while the command is at its limit, else 0"),
    }
}

/// `(δ_f, saturated)` for preview error `e_l`.
pub fn steering(k_lk: f64, delta_max: f64, e_l: f64) -> (f64, bool) {
    let wanted = -k_lk * e_l;
    // max/min rather than clamp: no panic for a bad limit passed by a caller.
    let delta_f = wanted.max(-delta_max).min(delta_max);
    (delta_f, delta_f != wanted)
}

pub struct LaneKeeping {
    k_lk: f64,
    delta_max: f64,
}

impl Model for LaneKeeping {
    const NAME: &'static str = "lane_keeping";
    const ROLE: Role = Role::Controller;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "proportional lane keeping on the preview error, saturated steering (HW2)";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        Ok(LaneKeeping {
            k_lk: p.k_lk,
            delta_max: p.delta_max,
        })
    }

    fn step(&mut self, _t: f64, _h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        if !u.e_l.is_finite() {
            return Err(ComponentError::new(format!("input e_L is {}", u.e_l)));
        }
        let (delta_f, at_limit) = steering(self.k_lk, self.delta_max, u.e_l);
        Ok(Outputs {
            delta_f,
            saturated: if at_limit { 1.0 } else { 0.0 },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_inside_and_saturated_outside() {
        assert_eq!(steering(0.04, 0.5, 5.0), (-0.2, false));
        assert_eq!(steering(0.04, 0.5, -5.0), (0.2, false));
        assert_eq!(steering(0.04, 0.5, 20.0), (-0.5, true));
        assert_eq!(steering(0.04, 0.5, -100.0), (0.5, true));
        assert_eq!(steering(0.04, 0.5, 0.0).0, 0.0);
    }

    #[test]
    fn model_outputs_and_refuses_bad_values() {
        let mut c = LaneKeeping {
            k_lk: 0.04,
            delta_max: 0.5,
        };
        let out = c.step(0.0, 1e-3, Inputs { e_l: 20.0 }).unwrap();
        assert_eq!(
            out,
            Outputs {
                delta_f: -0.5,
                saturated: 1.0
            }
        );
        assert!(c.step(0.0, 1e-3, Inputs { e_l: f64::INFINITY }).is_err());
        let mut p = cosim::Parameters::new();
        p.set("K_LK", cosim::Value::Real(0.04));
        p.set("delta_max", cosim::Value::Real(-0.5));
        assert!(LaneKeeping::from_parameters(&p).is_err());
        // A gain of zero, or one that steers away from the path, controls nothing.
        p.set("delta_max", cosim::Value::Real(0.5));
        assert!(LaneKeeping::from_parameters(&p).is_ok());
        for k_lk in [0.0, -0.04, 1e-300] {
            p.set("K_LK", cosim::Value::Real(k_lk));
            assert!(LaneKeeping::from_parameters(&p).is_err(), "{k_lk}");
        }
    }
}
