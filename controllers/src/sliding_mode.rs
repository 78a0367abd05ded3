//! HW4's vehicle stability control: a sliding-mode yaw moment controller.
//!
//! Desired yaw rate `γ_des = sat(v_x δ_f/(L + K_us v_x²), ±μ g/v_x)`, surface
//! `s1 = γ − γ_des` or `s2 = (γ − γ_des) + ρβ` (ρ < 0), yaw moment
//! `M_z = M_z,eq − I_z K sat(s/Φ)` limited to `±M_z,max`. The equivalent control cancels
//! the tire yaw moment that a model predicts: the HW3 tire model at the measured state and
//! μ (`nonlinear`), or the seed's linear single track (`linear`).

use cosim::typed::{params, ports, Model};
use cosim::units::STANDARD_GRAVITY;
use cosim::{ComponentError, Kind, Role, StepTiming};
use plant::nonlinear_bicycle::NonlinearSingleTrack;

pub const KIND: Kind = cosim::typed::kind::<SlidingModeYaw>();

/// Sliding gain `K` [rad/s²] (HW4 default).
pub const DEFAULT_K: f64 = 2.0;
/// Boundary layer `Φ` [rad/s] (HW4 default).
pub const DEFAULT_PHI: f64 = 0.05;
/// Body slip weight `ρ` of `s2` [1/s], negative (HW4 default).
pub const DEFAULT_RHO: f64 = -2.0;
/// Largest yaw moment the actuator gives [N·m] (HW4 default).
pub const DEFAULT_M_Z_MAX: f64 = 10_000.0;

/// `mode` output: the controller is disabled.
pub const MODE_OFF: f64 = 0.0;
/// `mode` output: reaching phase, `|s| > Φ`.
pub const MODE_REACHING: f64 = 1.0;
/// `mode` output: inside the boundary layer, `|s| ≤ Φ`.
pub const MODE_BOUNDARY_LAYER: f64 = 2.0;

cosim::choice! {
    pub enum Surface {
        /// `s1 = γ − γ_des`.
        YawRate = "s1",
        /// `s2 = (γ − γ_des) + ρβ`.
        YawRateAndSlip = "s2",
    }
}

cosim::choice! {
    pub enum EquivalentControl {
        /// Cancels the HW3 tire model's yaw moment at the measured state and μ.
        Nonlinear = "nonlinear",
        /// The seed's formulas from the linear single track.
        Linear = "linear",
    }
}

cosim::parameters! {
    /// The control law with its parameters.
    #[derive(Debug, Clone, PartialEq)]
    pub struct SlidingModeLaw {
        pub model: NonlinearSingleTrack = NonlinearSingleTrack::parameters(),
        pub v_x: f64 = params::real("v_x", "m/s", "vehicle speed (constant)")
            .range(0.1, 150.0).positive(),
        pub surface: Surface = params::choice(
            "surface",
            Surface::YawRate,
            "sliding surface: s1 = γ − γ_des, s2 = (γ − γ_des) + ρβ",
        ),
        pub equivalent: EquivalentControl = params::choice(
            "equivalent_control",
            EquivalentControl::Nonlinear,
            "model whose tire yaw moment M_z_eq cancels: the HW3 tires or the linear single track",
        ),
        pub k: f64 = params::real("K", "rad/s^2", "sliding gain")
            .range(0.0, 1e4)
            .tunable()
            .default(DEFAULT_K)
            .non_negative(),
        pub phi: f64 = params::real("Phi", "rad/s", "boundary layer width")
            .range(1e-6, 100.0)
            .tunable()
            .default(DEFAULT_PHI)
            .positive(),
        pub rho: f64 = params::real("rho", "1/s", "body slip weight of s2 (negative)")
            .range(-1e3, 0.0)
            .tunable()
            .default(DEFAULT_RHO)
            .finite(),
        pub m_z_max: f64 = params::real("M_z_max", "N*m", "yaw moment limit")
            .range(0.0, 1e6)
            .tunable()
            .default(DEFAULT_M_Z_MAX)
            .positive(),
        pub enabled: bool =
            params::boolean("enabled", "false: M_z = 0 and mode 0 (s still reported)")
                .default(true),
    }
}

cosim::ports! {
    #[derive(Debug, Default)]
    pub struct Calculated {
        k_us_lin: f64 = ports::calculated(
            "K_us_lin",
            "rad/(m/s^2)",
            "understeer gradient of the reference model",
        ),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        beta: f64 = ports::input("beta", "rad", "measured body slip angle"),
        gamma: f64 = ports::input("gamma", "rad/s", "measured yaw rate"),
        delta_f: f64 = ports::input("delta_f", "rad", "driver's front road-wheel angle"),
        mu: f64 = ports::input("mu", "1", "tire-road friction estimate")
            .range(0.0, 2.0),
    }
}

cosim::ports! {
    /// What the controller commands at one sample.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Command {
        /// Yaw moment [N·m], limited.
        pub m_z: f64 = ports::output("M_z", "N*m", "yaw moment command"),
        /// [`MODE_OFF`], [`MODE_REACHING`] or [`MODE_BOUNDARY_LAYER`].
        pub mode: f64 =
            ports::output("mode", "1", "0 off, 1 reaching (|s| > Phi), 2 boundary layer"),
        /// Sliding variable [rad/s].
        pub s: f64 = ports::output("s", "rad/s", "sliding variable"),
        /// Desired yaw rate [rad/s].
        pub gamma_des: f64 = ports::output("gamma_des", "rad/s", "desired yaw rate"),
        /// Equivalent control [N·m].
        pub m_z_eq: f64 = ports::output("M_z_eq", "N*m", "equivalent control"),
    }
}

fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

impl SlidingModeLaw {
    /// Refuses a law that cannot work: `s2` with `ρ ≥ 0`, or a speed above the reference
    /// model's critical speed.
    pub fn checked(self) -> Result<Self, ComponentError> {
        if self.surface == Surface::YawRateAndSlip && self.rho >= 0.0 {
            return Err(ComponentError::new(format!(
                "surface s2 needs rho < 0, got {}",
                self.rho
            )));
        }
        let (v, v_x) = (&self.model.vehicle, self.v_x);
        if v.l + v.understeer_gradient() * v_x * v_x <= 0.0 {
            return Err(ComponentError::new(format!(
                "v_x = {v_x} m/s is above the critical speed: the reference model has no steady state"
            )));
        }
        Ok(self)
    }

    /// `γ_des = sat(v_x δ_f/(L + K_us v_x²), ±μ g/v_x)` [rad/s].
    pub fn desired_yaw_rate(&self, delta_f: f64, mu: f64) -> f64 {
        let v = &self.model.vehicle;
        let v_x = self.v_x;
        let linear = v_x * delta_f / (v.l + v.understeer_gradient() * v_x * v_x);
        // max/min rather than clamp: no panic for a negative or NaN friction.
        let limit = (mu * STANDARD_GRAVITY / v_x).max(0.0);
        linear.max(-limit).min(limit)
    }

    /// The equivalent control at the measured state: the moment that makes `ṡ = 0` by the
    /// chosen model (with `γ̇_des = 0`).
    pub fn equivalent_control(&self, beta: f64, gamma: f64, delta_f: f64, mu: f64) -> f64 {
        let v_x = self.v_x;
        let i_z = self.model.vehicle.i_z;
        match self.equivalent {
            EquivalentControl::Nonlinear => {
                let tires = self.model.tires(v_x, beta, gamma, delta_f, mu);
                let cancel = -self.model.tire_yaw_moment(&tires);
                match self.surface {
                    Surface::YawRate => cancel,
                    // β̇ does not depend on the yaw moment, so it is the model's own.
                    Surface::YawRateAndSlip => {
                        cancel - i_z * self.rho * self.model.beta_dot(v_x, gamma, &tires)
                    }
                }
            }
            EquivalentControl::Linear => {
                let (a, b, _) = self.model.vehicle.lateral_matrices(v_x);
                match self.surface {
                    Surface::YawRate => {
                        -i_z * (a[(1, 0)] * beta + a[(1, 1)] * gamma + b[1] * delta_f)
                    }
                    Surface::YawRateAndSlip => {
                        let rho = self.rho;
                        -i_z * (rho * a[(0, 0)] + a[(1, 0)]) * beta
                            - i_z * (rho * a[(0, 1)] + a[(1, 1)]) * gamma
                            - i_z * (rho * b[0] + b[1]) * delta_f
                    }
                }
            }
        }
    }

    /// The command for measured `β`, `γ`, the driver's `δ_f` and the friction `μ`.
    pub fn command(&self, beta: f64, gamma: f64, delta_f: f64, mu: f64) -> Command {
        let gamma_des = self.desired_yaw_rate(delta_f, mu);
        let s = match self.surface {
            Surface::YawRate => gamma - gamma_des,
            Surface::YawRateAndSlip => (gamma - gamma_des) + self.rho * beta,
        };
        let m_z_eq = self.equivalent_control(beta, gamma, delta_f, mu);
        let (m_z, mode) = if self.enabled {
            let wanted = m_z_eq - self.model.vehicle.i_z * self.k * sat(s / self.phi);
            let mode = if s.abs() > self.phi {
                MODE_REACHING
            } else {
                MODE_BOUNDARY_LAYER
            };
            (wanted.max(-self.m_z_max).min(self.m_z_max), mode)
        } else {
            (0.0, MODE_OFF)
        };
        Command {
            m_z,
            m_z_eq,
            s,
            gamma_des,
            mode,
        }
    }
}

pub struct SlidingModeYaw {
    law: SlidingModeLaw,
}

impl Model for SlidingModeYaw {
    const NAME: &'static str = "sliding_mode_yaw";
    const ROLE: Role = Role::Controller;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "sliding-mode yaw moment control on s1 = γ − γ_des or s2 = s1 + ρβ (HW4)";
    type Params = SlidingModeLaw;
    type Calculated = Calculated;
    type Inputs = Inputs;
    type Outputs = Command;

    fn new(law: SlidingModeLaw) -> Result<Self, ComponentError> {
        Ok(SlidingModeYaw {
            law: law.checked()?,
        })
    }

    fn calculated(&self) -> Calculated {
        Calculated {
            k_us_lin: self.law.model.vehicle.understeer_gradient(),
        }
    }

    /// K, Phi, rho and M_z_max between samples (the law keeps no state of its own),
    /// checked as at set-up.
    fn retune(&mut self, law: SlidingModeLaw) -> Result<(), ComponentError> {
        self.law = law.checked()?;
        Ok(())
    }

    fn step(&mut self, _t: f64, _h: f64, u: Inputs) -> Result<Command, ComponentError> {
        let Inputs {
            beta,
            gamma,
            delta_f,
            mu,
        } = u;
        if !(beta.is_finite() && gamma.is_finite() && delta_f.is_finite()) {
            return Err(ComponentError::new(format!(
                "inputs must be finite: beta = {beta}, gamma = {gamma}, delta_f = {delta_f}"
            )));
        }
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(ComponentError::new(format!(
                "input mu must be finite and >= 0, got {mu}"
            )));
        }
        Ok(self.law.command(beta, gamma, delta_f, mu))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::typed::{Adapter, ParameterSet};
    use cosim::{Component, Parameters, Value};
    use plant::nonlinear_bicycle::{LateralInputs, Vector2};

    const V_X: f64 = 100.0 / 3.6;
    const G: f64 = 9.80665;

    fn hw3_parameters(surface: &str, equivalent: &str) -> Parameters {
        let mut p = cosim::typed::describe::<SlidingModeYaw>().default_parameters();
        for (name, x) in [
            ("m", 2450.0),
            ("I_z", 4331.6),
            ("L", 2.85),
            ("l_f", 1.070),
            ("C_f", 73305.0),
            ("C_r", 58850.0),
            ("v_x", V_X),
        ] {
            p.set(name, Value::Real(x));
        }
        let table =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sat_table.csv");
        p.set("sat_table", Value::Text(table.display().to_string()));
        p.set("surface", Value::Text(surface.into()));
        p.set("equivalent_control", Value::Text(equivalent.into()));
        p
    }

    fn law(surface: &str, equivalent: &str) -> SlidingModeLaw {
        SlidingModeLaw::from_parameters(&hw3_parameters(surface, equivalent)).unwrap()
    }

    /// K_us,lin = m/L·(l_r/(2C_f) − l_f/(2C_r)) for the hw3 set.
    fn k_us() -> f64 {
        2450.0 / 2.85 * ((2.85 - 1.070) / (2.0 * 73305.0) - 1.070 / (2.0 * 58850.0))
    }

    #[test]
    fn desired_yaw_rate_is_the_linear_steady_state_limited_by_friction() {
        let l = law("s1", "nonlinear");
        let small = 0.5f64.to_radians();
        let expected = V_X * small / (2.85 + k_us() * V_X * V_X);
        assert!((l.desired_yaw_rate(small, 0.85) - expected).abs() < 1e-15);
        // 6 deg at 100 km/h asks for ~0.6 rad/s: friction caps it at μg/v_x.
        let six = 6f64.to_radians();
        assert!(V_X * six / (2.85 + k_us() * V_X * V_X) > 0.59);
        assert_eq!(l.desired_yaw_rate(six, 0.85), 0.85 * G / V_X);
        assert_eq!(l.desired_yaw_rate(-six, 0.5), -(0.5 * G / V_X));
        assert_eq!(l.desired_yaw_rate(six, 0.0), 0.0);
    }

    #[test]
    fn nonlinear_equivalent_control_makes_s_stationary() {
        // With M_z = M_z,eq the model gives ṡ1 = γ̇ = 0 and ṡ2 = γ̇ + ρβ̇ = 0.
        let (beta, gamma, delta_f, mu) = (0.1, 0.25, 6f64.to_radians(), 0.85);
        for surface in ["s1", "s2"] {
            let l = law(surface, "nonlinear");
            let m_z = l.equivalent_control(beta, gamma, delta_f, mu);
            let u = LateralInputs { delta_f, mu, m_z };
            let rate = l.model.derivative(V_X, &Vector2::new(beta, gamma), &u);
            let s_dot = match surface {
                "s1" => rate[1],
                _ => rate[1] + l.rho * rate[0],
            };
            assert!(s_dot.abs() < 1e-12, "{surface}: {s_dot}");
        }
    }

    #[test]
    fn linear_equivalent_control_follows_the_seed() {
        let (m, i_z, l_f, c_f, c_r) = (2450.0, 4331.6, 1.070, 73305.0, 58850.0);
        let l_r = 2.85 - l_f;
        let (beta, gamma, delta_f, rho) = (0.3, 0.3, 6f64.to_radians(), -2.0);
        let s1 = i_z
            * (2.0 * (l_f * c_f - l_r * c_r) / i_z * beta
                + 2.0 * (l_f * l_f * c_f + l_r * l_r * c_r) / (i_z * V_X) * gamma
                - 2.0 * l_f * c_f / i_z * delta_f);
        let got = law("s1", "linear").equivalent_control(beta, gamma, delta_f, 0.85);
        assert!((got - s1).abs() < 1e-9 * s1.abs(), "{got} {s1}");
        let a11 = -2.0 * (c_f + c_r) / (m * V_X);
        let a12 = -1.0 - 2.0 * (l_f * c_f - l_r * c_r) / (m * V_X * V_X);
        let a21 = -2.0 * (l_f * c_f - l_r * c_r) / i_z;
        let a22 = -2.0 * (l_f * l_f * c_f + l_r * l_r * c_r) / (i_z * V_X);
        let s2 = -i_z * (rho * a11 + a21) * beta
            - i_z * (rho * a12 + a22) * gamma
            - i_z * (rho * 2.0 * c_f / (m * V_X) + 2.0 * l_f * c_f / i_z) * delta_f;
        let got = law("s2", "linear").equivalent_control(beta, gamma, delta_f, 0.85);
        assert!((got - s2).abs() < 1e-9 * s2.abs(), "{got} {s2}");
        // The spec's warning: from the HW4 start state the linear model predicts a tire
        // moment about 20 times the HW3 tires' one.
        let nonlinear = law("s1", "nonlinear").equivalent_control(beta, gamma, delta_f, 0.85);
        let ratio = s1 / nonlinear;
        assert!(
            ratio > 10.0 && ratio < 40.0,
            "ratio {ratio}: {s1} vs {nonlinear}"
        );
    }

    #[test]
    fn mode_saturation_and_limit() {
        let l = law("s1", "nonlinear");
        let (delta_f, mu) = (6f64.to_radians(), 0.85);
        let gamma_des = l.desired_yaw_rate(delta_f, mu);
        // Far above the surface: reaching, full switching term.
        let c = l.command(0.0, gamma_des + 0.2, delta_f, mu);
        assert_eq!(c.mode, MODE_REACHING);
        assert!((c.s - 0.2).abs() < 1e-15);
        let expected = (c.m_z_eq - 4331.6 * 2.0).clamp(-1e4, 1e4);
        assert_eq!(c.m_z, expected);
        // Inside the boundary layer: proportional switching term.
        let c = l.command(0.0, gamma_des + 0.02, delta_f, mu);
        assert_eq!(c.mode, MODE_BOUNDARY_LAYER);
        let expected = c.m_z_eq - 4331.6 * 2.0 * (c.s / 0.05);
        assert!((c.m_z - expected).abs() < 1e-9);
        // The actuator limit.
        let big = law("s1", "linear").command(0.3, 0.3, delta_f, mu);
        assert_eq!(big.m_z, -DEFAULT_M_Z_MAX);
        // s2 weights β with ρ.
        let c = law("s2", "nonlinear").command(0.1, gamma_des, delta_f, mu);
        assert!((c.s - (-2.0 * 0.1)).abs() < 1e-15);
    }

    #[test]
    fn disabled_commands_nothing_but_reports() {
        let mut p = hw3_parameters("s2", "nonlinear");
        p.set("enabled", Value::Boolean(false));
        let mut c = SlidingModeYaw::from_parameters(&p).unwrap();
        let u = Inputs {
            beta: 0.3,
            gamma: 0.3,
            delta_f: 0.1,
            mu: 0.85,
        };
        let out = c.step(0.0, 1e-3, u).unwrap();
        assert_eq!(out.m_z, 0.0);
        assert_eq!(out.mode, MODE_OFF);
        assert!(out.s != 0.0 && out.gamma_des > 0.0);
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        let mut p = hw3_parameters("s2", "nonlinear");
        p.set("rho", Value::Real(1.0));
        assert!(SlidingModeYaw::from_parameters(&p).is_err());
        let mut p = hw3_parameters("s1", "nonlinear");
        p.set("Phi", Value::Real(0.0));
        assert!(SlidingModeLaw::from_parameters(&p).is_err());
        let mut p = hw3_parameters("s1", "nonlinear");
        p.set("sat_table", Value::Text("/nonexistent.csv".into()));
        assert!(SlidingModeLaw::from_parameters(&p).is_err());
        let mut c = Adapter::<SlidingModeYaw>::default();
        let mut out = [0.0; 5];
        assert!(c.do_step(0.0, 1e-3, &[0.0; 4], &mut out).is_err());
        c.set_parameters(&hw3_parameters("s1", "nonlinear"))
            .unwrap();
        assert!(c
            .do_step(0.0, 1e-3, &[0.0, 0.0, 0.0, -1.0], &mut out)
            .is_err());
        assert!(c
            .do_step(0.0, 1e-3, &[f64::NAN, 0.0, 0.0, 0.5], &mut out)
            .is_err());
        assert!(c.do_step(0.0, 1e-3, &[0.0, 0.0, 0.0], &mut out).is_err());
    }
}
