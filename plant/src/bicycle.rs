//! The single-track ("bicycle") vehicle: parameters and the closed forms of its linear
//! model. Cornering stiffnesses are **per tire**; an axle has twice as much.

use cosim::{ComponentError, Parameters, Variable};
use nalgebra::{Matrix2, Vector2};

/// Mass, inertia and geometry of a single-track vehicle, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BicycleParams {
    /// Mass [kg].
    pub m: f64,
    /// Yaw moment of inertia [kg·m²].
    pub i_z: f64,
    /// Wheelbase [m].
    pub l: f64,
    /// CoG to front axle [m].
    pub l_f: f64,
    /// Cornering stiffness of one front tire [N/rad].
    pub c_f: f64,
    /// Cornering stiffness of one rear tire [N/rad].
    pub c_r: f64,
}

/// A design target that the vehicle cannot meet.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignError(pub String);

impl From<DesignError> for ComponentError {
    fn from(e: DesignError) -> Self {
        ComponentError::new(e.0)
    }
}

/// The variables every bicycle model declares for its parameters.
pub fn parameter_variables() -> Vec<Variable> {
    vec![
        Variable::parameter("m", "kg", "vehicle mass"),
        Variable::parameter("I_z", "kg*m^2", "yaw moment of inertia"),
        Variable::parameter("L", "m", "wheelbase"),
        Variable::parameter("l_f", "m", "CoG to front axle (l_r = L - l_f)").default(f64::NAN),
        Variable::parameter("C_f", "N/rad", "cornering stiffness of one front tire")
            .alias("C_f_axle", 0.5),
        Variable::parameter("C_r", "N/rad", "cornering stiffness of one rear tire")
            .alias("C_r_axle", 0.5),
        Variable::parameter(
            "m_front",
            "kg",
            "front axle load, locates the CoG when l_f is not given",
        )
        .default(f64::NAN),
    ]
}

impl BicycleParams {
    /// Reads the parameters declared by [`parameter_variables`]; the CoG comes from `l_f`
    /// or, when that is not given, from the front axle load (`l_r = L·m_front/m`).
    pub fn from_parameters(p: &Parameters) -> Result<Self, ComponentError> {
        let m = p.positive("m")?;
        let l = p.positive("L")?;
        let l_f = match (p.real("l_f")?, p.real("m_front")?) {
            (l_f, _) if !l_f.is_nan() => l_f,
            (_, m_front) if !m_front.is_nan() => cog_from_axle_load(l, m, m_front),
            _ => {
                return Err(ComponentError::new(
                    "set either 'l_f' or 'm_front' (the front axle load)",
                ))
            }
        };
        let params = BicycleParams {
            m,
            i_z: p.positive("I_z")?,
            l,
            l_f,
            c_f: p.positive("C_f")?,
            c_r: p.positive("C_r")?,
        };
        if !(params.l_f > 0.0 && params.l_f < params.l) {
            return Err(ComponentError::new(format!(
                "l_f = {} m must lie inside the wheelbase (0, {} m)",
                params.l_f, params.l
            )));
        }
        Ok(params)
    }

    /// CoG to rear axle [m].
    pub fn l_r(&self) -> f64 {
        self.l - self.l_f
    }

    /// Understeer gradient `K_us = m/L·(l_r/(2C_f) − l_f/(2C_r))` [rad/(m/s²)], on the
    /// road-wheel angle: `δ_f = L/R + K_us·a_y`.
    pub fn understeer_gradient(&self) -> f64 {
        self.m / self.l * (self.l_r() / (2.0 * self.c_f) - self.l_f / (2.0 * self.c_r))
    }

    /// `ẋ = A x + b_δ δ_f + b_M M_z` of the state `[β, γ]` at speed `v_x`.
    pub fn lateral_matrices(&self, v_x: f64) -> (Matrix2<f64>, Vector2<f64>, Vector2<f64>) {
        let (m, i_z, l_f, l_r, c_f, c_r) =
            (self.m, self.i_z, self.l_f, self.l_r(), self.c_f, self.c_r);
        let a = Matrix2::new(
            -2.0 * (c_f + c_r) / (m * v_x),
            -1.0 - 2.0 * (l_f * c_f - l_r * c_r) / (m * v_x * v_x),
            -2.0 * (l_f * c_f - l_r * c_r) / i_z,
            -2.0 * (l_f * l_f * c_f + l_r * l_r * c_r) / (i_z * v_x),
        );
        let b_delta = Vector2::new(2.0 * c_f / (m * v_x), 2.0 * l_f * c_f / i_z);
        let b_moment = Vector2::new(0.0, 1.0 / i_z);
        (a, b_delta, b_moment)
    }

    /// Steady state `[β, γ]` of the linear model for a constant `δ_f` at `v_x`
    /// (`None` where the model has no steady state, above the critical speed).
    pub fn steady_state(&self, v_x: f64, delta_f: f64) -> Option<Vector2<f64>> {
        let (a, b_delta, _) = self.lateral_matrices(v_x);
        a.try_inverse()
            .map(|inverse| -(inverse * b_delta) * delta_f)
    }

    /// The `l_f` (wheelbase and stiffnesses kept) that gives understeer gradient `k_us`
    /// [rad/(m/s²)]: from `2L·K_us/m = (L − l_f)/C_f − l_f/C_r`.
    pub fn l_f_for_understeer(&self, k_us: f64) -> Result<f64, DesignError> {
        let l_f =
            (self.l / self.c_f - 2.0 * self.l * k_us / self.m) / (1.0 / self.c_f + 1.0 / self.c_r);
        if l_f > 0.0 && l_f < self.l {
            Ok(l_f)
        } else {
            Err(DesignError(format!(
                "no CoG position inside the wheelbase gives K_us = {k_us} rad/(m/s^2) (l_f would be {l_f} m)"
            )))
        }
    }

    /// The per-tire stiffnesses `(C_f, C_r)` with `C_f + C_r = sum` (geometry kept) that
    /// give understeer gradient `k_us` [rad/(m/s²)]. With `k = 2L·K_us/m`,
    /// `k·C_f² − (k·sum + L)·C_f + l_r·sum = 0`; the root taken is the one that is
    /// continuous through neutral steer, written in the form that stays exact at `k = 0`.
    pub fn stiffness_split_for_understeer(
        &self,
        k_us: f64,
        sum: f64,
    ) -> Result<(f64, f64), DesignError> {
        let k = 2.0 * self.l * k_us / self.m;
        let b = k * sum + self.l;
        let discriminant = b * b - 4.0 * k * self.l_r() * sum;
        if discriminant < 0.0 {
            return Err(DesignError(format!(
                "no split of C_f + C_r = {sum} N/rad gives K_us = {k_us} rad/(m/s^2)"
            )));
        }
        let c_f = 2.0 * self.l_r() * sum / (b + discriminant.sqrt());
        let c_r = sum - c_f;
        if c_f > 0.0 && c_r > 0.0 {
            Ok((c_f, c_r))
        } else {
            Err(DesignError(format!(
                "the split of C_f + C_r = {sum} N/rad for K_us = {k_us} rad/(m/s^2) is not positive (C_f = {c_f})"
            )))
        }
    }
}

/// CoG to front axle from the static axle loads: `l_f = L·m_rear/m`.
pub fn cog_from_axle_load(wheelbase: f64, mass: f64, front_axle_mass: f64) -> f64 {
    wheelbase * (mass - front_axle_mass) / mass
}

#[cfg(test)]
mod tests {
    use super::*;

    const HW1: BicycleParams = BicycleParams {
        m: 1723.8,
        i_z: 4175.0,
        l: 2.7,
        l_f: 1.24,
        c_f: 67248.0,
        c_r: 53248.0,
    };

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn design_inverses_round_trip() {
        for k in [-3e-3, -1e-3, 0.0, 1e-3, 4e-3] {
            let l_f = HW1.l_f_for_understeer(k).unwrap();
            let designed = BicycleParams { l_f, ..HW1 };
            assert!((designed.understeer_gradient() - k).abs() < 1e-15, "{k}");
            let (c_f, c_r) = HW1.stiffness_split_for_understeer(k, 1.2e5).unwrap();
            assert!((c_f + c_r - 1.2e5).abs() < 1e-9);
            let designed = BicycleParams { c_f, c_r, ..HW1 };
            assert!((designed.understeer_gradient() - k).abs() < 1e-15, "{k}");
        }
    }

    #[test]
    fn neutral_steer_balances_the_axles() {
        let l_f = HW1.l_f_for_understeer(0.0).unwrap();
        assert!(relative(l_f * HW1.c_f, (HW1.l - l_f) * HW1.c_r) < 1e-12);
    }

    #[test]
    fn steady_state_yaw_rate_follows_the_understeer_gradient() {
        // γ_ss = v·δ/(L + K_us·v²) for the linear single track.
        let (v, delta) = (50.0 / 3.6, 0.01);
        let ss = HW1.steady_state(v, delta).unwrap();
        let expected = v * delta / (HW1.l + HW1.understeer_gradient() * v * v);
        assert!(relative(ss[1], expected) < 1e-12);
    }

    #[test]
    fn impossible_designs_are_refused() {
        // Moving the CoG within the wheelbase cannot make this car understeer by 1 rad/(m/s²).
        assert!(HW1.l_f_for_understeer(1.0).is_err());
    }

    #[test]
    fn cog_from_the_lecture_axle_loads() {
        // 1600 kg with 880 kg on the front axle, wheelbase 2.54 m: l_f = 2.54·720/1600.
        assert!(relative(cog_from_axle_load(2.54, 1600.0, 880.0), 1.143) < 1e-12);
    }
}
