//! The sine-with-dwell steering maneuver of FMVSS 126 and UN R140 (ESC): a sine of the
//! steering-wheel angle at `f` (0.7 Hz) that stops at its second peak, holds it for the
//! dwell (500 ms), then finishes the last quarter period. With `t` measured from the
//! beginning of steer `t_0`:
//!
//! ```text
//! δ_sw = A·sin(2πf·t)              for 0 ≤ t < 3/(4f)
//!      = −A                        for 3/(4f) ≤ t < 3/(4f) + T_dwell
//!      = A·sin(2πf·(t − T_dwell))  for 3/(4f) + T_dwell ≤ t ≤ 1/f + T_dwell
//!      = 0                         otherwise
//! ```
//!
//! The times the standard's criteria refer to are calculated parameters: the steering
//! reversal (`t_0 + 1/(2f)`, where the angle first changes sign) and the completion of
//! steer (`t_0 + 1/f + T_dwell`).

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

pub const KIND: Kind = cosim::typed::kind::<SineWithDwell>();

cosim::parameters! {
    pub struct Params {
        ratio: f64 = params::real(
            "i_s",
            "1",
            "steering ratio δ_sw/δ_f (1: the amplitude is the road-wheel angle)",
        )
        .default(1.0)
        .range(0.1, 100.0)
        .positive(),
        amplitude: f64 = params::real(
            "amplitude",
            "rad",
            "steering-wheel amplitude A (positive: left first)",
        )
        .range(-50.0, 50.0)
        .finite(),
        // A frequency near 0 puts the completion of steer beyond any run.
        frequency: f64 = params::real("frequency", "1/s", "sine frequency f")
            .default(0.7)
            .range(0.01, 100.0)
            .positive(),
        dwell: f64 = params::real("dwell", "s", "hold at the second peak T_dwell")
            .default(0.5)
            .range(0.0, 60.0)
            .non_negative(),
        start_time: f64 = params::real("start_time", "s", "beginning of steer t_0")
            .default(1.0)
            .range(-1e9, 1e9)
            .finite(),
    }
}

cosim::ports! {
    #[derive(Debug, Default)]
    pub struct Calculated {
        reversal: f64 = ports::calculated(
            "reversal_time",
            "s",
            "where the steering angle first changes sign, t_0 + 1/(2f)",
        ),
        completion: f64 = ports::calculated(
            "completion_time",
            "s",
            "completion of steer, t_0 + 1/f + T_dwell",
        ),
    }
}

cosim::ports! {
    pub struct Outputs {
        delta_sw: f64 = ports::output("delta_sw", "rad", "steering-wheel angle"),
        delta_f: f64 = ports::output("delta_f", "rad", "front road-wheel angle"),
    }
}

/// The maneuver as configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineWithDwell {
    ratio: f64,
    amplitude: f64,
    frequency: f64,
    dwell: f64,
    start: f64,
}

impl SineWithDwell {
    /// The steering-wheel angle at `t`.
    pub fn angle(&self, t: f64) -> f64 {
        let tau = t - self.start;
        let period = 1.0 / self.frequency;
        let second_peak = 0.75 * period;
        let omega = 2.0 * std::f64::consts::PI * self.frequency;
        if tau < 0.0 || tau > period + self.dwell {
            0.0
        } else if tau < second_peak {
            self.amplitude * (omega * tau).sin()
        } else if tau < second_peak + self.dwell {
            -self.amplitude
        } else {
            self.amplitude * (omega * (tau - self.dwell)).sin()
        }
    }

    pub fn reversal_time(&self) -> f64 {
        self.start + 0.5 / self.frequency
    }

    pub fn completion_time(&self) -> f64 {
        self.start + 1.0 / self.frequency + self.dwell
    }
}

impl Model for SineWithDwell {
    const NAME: &'static str = "sine_with_dwell";
    const ROLE: Role = Role::Source;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "FMVSS 126 / UN R140 sine with dwell: a sine steer held at its second peak";
    type Params = Params;
    type Calculated = Calculated;
    type Inputs = ();
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        Ok(SineWithDwell {
            ratio: p.ratio,
            amplitude: p.amplitude,
            frequency: p.frequency,
            dwell: p.dwell,
            start: p.start_time,
        })
    }

    fn calculated(&self) -> Calculated {
        Calculated {
            reversal: self.reversal_time(),
            completion: self.completion_time(),
        }
    }

    fn step(&mut self, t: f64, _h: f64, _inputs: ()) -> Result<Outputs, ComponentError> {
        let delta_sw = self.angle(t);
        Ok(Outputs {
            delta_sw,
            delta_f: delta_sw / self.ratio,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maneuver() -> SineWithDwell {
        SineWithDwell {
            ratio: 15.0,
            amplitude: 2.0,
            frequency: 0.7,
            dwell: 0.5,
            start: 1.0,
        }
    }

    #[test]
    fn the_shape_is_the_standards() {
        let m = maneuver();
        let period = 1.0 / 0.7;
        assert_eq!(m.angle(0.99), 0.0);
        assert_eq!(m.angle(1.0), 0.0);
        // First peak at a quarter period, the reversal at half a period.
        assert!((m.angle(1.0 + 0.25 * period) - 2.0).abs() < 1e-12);
        assert!(m.angle(m.reversal_time() - 1e-6) > 0.0);
        assert!(m.angle(m.reversal_time() + 1e-6) < 0.0);
        // The dwell at the second peak.
        let second_peak = 1.0 + 0.75 * period;
        for t in [second_peak, second_peak + 0.25, second_peak + 0.4999] {
            assert_eq!(m.angle(t), -2.0, "{t}");
        }
        // Continuous where the dwell ends, and back to 0 at completion.
        let after = m.angle(second_peak + 0.5 + 1e-9);
        assert!((after + 2.0).abs() < 1e-6, "{after}");
        assert!(m.angle(m.completion_time()).abs() < 1e-12);
        assert_eq!(m.angle(m.completion_time() + 1e-6), 0.0);
        assert!((m.completion_time() - (1.0 + period + 0.5)).abs() < 1e-15);
    }
}
