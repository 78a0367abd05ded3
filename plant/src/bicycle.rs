//! The single-track ("bicycle") vehicle: parameters and the closed forms of its linear
//! model. Cornering stiffnesses are **per tire**; an axle has twice as much.

use cosim::typed::{params, ParameterSet};
use cosim::{ComponentError, Parameters};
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

/// The closest the CoG may be to either axle [m]: nearer, one axle carries next to
/// nothing and the single track is no car (`l_f = 1e-300` is a typo). Centimetres are
/// still far outside any vehicle, so every real one passes.
pub const MIN_AXLE_DISTANCE: f64 = 0.01;
/// Plausible cornering stiffness of one tire [N/rad]: from a toy car's to a truck's.
pub const MIN_STIFFNESS: f64 = 100.0;
pub const MAX_STIFFNESS: f64 = 1e7;

cosim::parameters! {
    /// The single-track vehicle as a config gives it, which every bicycle model declares:
    /// the CoG as `l_f` or from the front axle load. [`BicycleParams::new`] resolves it.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct VehicleParams {
        pub m: f64 = params::real("m", "kg", "vehicle mass")
            .range(10.0, 1e5).positive(),
        pub i_z: f64 = params::real("I_z", "kg*m^2", "yaw moment of inertia")
            .range(1.0, 1e7).positive(),
        pub l: f64 = params::real("L", "m", "wheelbase")
            .range(0.3, 30.0).positive(),
        pub l_f: Option<f64> =
            params::real("l_f", "m", "CoG to front axle (l_r = L - l_f)")
            .range(MIN_AXLE_DISTANCE, 30.0).optional(),
        pub c_f: f64 = params::real("C_f", "N/rad", "cornering stiffness of one front tire")
            .range(MIN_STIFFNESS, MAX_STIFFNESS)
            .alias("C_f_axle", 0.5)
            .positive(),
        pub c_r: f64 = params::real("C_r", "N/rad", "cornering stiffness of one rear tire")
            .range(MIN_STIFFNESS, MAX_STIFFNESS)
            .alias("C_r_axle", 0.5)
            .positive(),
        pub m_front: Option<f64> = params::real(
            "m_front",
            "kg",
            "front axle load, locates the CoG when l_f is not given",
        )
            .range(0.0, 1e5)
        .optional(),
    }
}

impl BicycleParams {
    /// The vehicle a config gives; the CoG comes from `l_f` or from the front axle load
    /// (`l_r = L·m_front/m`), one of the two: both would be two answers to one question.
    pub fn new(given: VehicleParams) -> Result<Self, ComponentError> {
        let l_f = match (given.l_f, given.m_front) {
            (Some(l_f), None) => l_f,
            (Some(l_f), Some(m_front)) => {
                return Err(ComponentError::new(format!(
                "'l_f' = {l_f} m and 'm_front' = {m_front} kg both locate the CoG: set one of them"
            )))
            }
            (None, Some(m_front)) => cog_from_axle_load(given.l, given.m, m_front),
            (None, None) => {
                return Err(ComponentError::new(
                    "set either 'l_f' or 'm_front' (the front axle load)",
                ))
            }
        };
        let params = BicycleParams {
            m: given.m,
            i_z: given.i_z,
            l: given.l,
            l_f,
            c_f: given.c_f,
            c_r: given.c_r,
        };
        if !inside_wheelbase(params.l_f, params.l) {
            return Err(ComponentError::new(format!(
                "l_f = {} m must lie inside the wheelbase (0, {} m), at least {MIN_AXLE_DISTANCE} m from either axle",
                params.l_f, params.l
            )));
        }
        Ok(params)
    }

    /// [`BicycleParams::new`] from the parameters of any component that declares
    /// [`VehicleParams`] (the steady-state analysis reads a plant's this way).
    pub fn from_parameters(p: &Parameters) -> Result<Self, ComponentError> {
        Self::new(VehicleParams::from_parameters(p)?)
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
        if inside_wheelbase(l_f, self.l) {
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
        let plausible = |c: f64| (MIN_STIFFNESS..=MAX_STIFFNESS).contains(&c);
        if plausible(c_f) && plausible(c_r) {
            Ok((c_f, c_r))
        } else {
            Err(DesignError(format!(
                "the split of C_f + C_r = {sum} N/rad for K_us = {k_us} rad/(m/s^2) is not two plausible stiffnesses ({MIN_STIFFNESS} to {MAX_STIFFNESS} N/rad): C_f = {c_f}, C_r = {c_r}"
            )))
        }
    }
}

/// Whether a CoG `l_f` from the front axle lies inside wheelbase `l`, at least
/// [`MIN_AXLE_DISTANCE`] from either axle (false for NaN).
fn inside_wheelbase(l_f: f64, l: f64) -> bool {
    l_f >= MIN_AXLE_DISTANCE && l - l_f >= MIN_AXLE_DISTANCE
}

/// CoG to front axle from the static axle loads: `l_f = L·m_rear/m`.
pub fn cog_from_axle_load(wheelbase: f64, mass: f64, front_axle_mass: f64) -> f64 {
    wheelbase * (mass - front_axle_mass) / mass
}

/// Ackermann (kinematic) road-wheel angle `L/R` [rad] for a circle of radius `radius` [m].
pub fn ackermann_angle(wheelbase: f64, radius: f64) -> f64 {
    wheelbase / radius
}

/// What the sign of the understeer gradient makes of the vehicle, and the speed that goes
/// with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandlingSpeed {
    /// Understeer (`K_us > 0`): the characteristic speed `sqrt(L/K_us)` [m/s], where the
    /// steady-state yaw-rate gain peaks, at half the neutral car's `v/L`.
    Characteristic(f64),
    /// Oversteer (`K_us < 0`): the critical speed `sqrt(L/|K_us|)` [m/s], above which the
    /// linear model has no stable steady state.
    Critical(f64),
    /// Neutral steer: neither exists.
    Neutral,
}

/// The free motion of the linear 2×2 lateral system `[β, γ]` at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralModes {
    /// `tr A` [1/s].
    pub trace: f64,
    /// `det A` [1/s²].
    pub determinant: f64,
    /// The two eigenvalues of `A` as `(re, im)` [1/s]; a complex pair has `im` of both signs.
    pub eigenvalues: [(f64, f64); 2],
    /// Undamped natural frequency `ω_n = sqrt(det A)` [rad/s]; `None` where `det A ≤ 0`
    /// (a saddle: above the critical speed).
    pub natural_frequency: Option<f64>,
    /// Damping ratio `ζ = −tr A/(2ω_n)` [1]; `None` where `ω_n` is.
    pub damping_ratio: Option<f64>,
}

impl LateralModes {
    /// Both eigenvalues in the open left half-plane.
    pub fn is_stable(&self) -> bool {
        self.eigenvalues.iter().all(|(re, _)| *re < 0.0)
    }
}

impl BicycleParams {
    /// Static axle loads as masses `(m·l_r/L, m·l_f/L)` [kg] (front, rear).
    pub fn static_axle_loads(&self) -> (f64, f64) {
        (self.m * self.l_r() / self.l, self.m * self.l_f / self.l)
    }

    /// Road-wheel angle [rad] needed in steady state on a circle of radius `radius` [m] at
    /// lateral acceleration `a_y` [m/s²]: `δ_f = L/R + K_us·a_y`.
    pub fn steering_angle_for(&self, radius: f64, a_y: f64) -> f64 {
        ackermann_angle(self.l, radius) + self.understeer_gradient() * a_y
    }

    /// The characteristic (understeer) or critical (oversteer) speed.
    /// How far from zero [`Self::understeer_gradient`] can be from round-off alone
    /// [rad/(m/s²)]: its two terms cancel for a neutral design (`l_f` computed for
    /// `K_us = 0`), leaving a few ulps of their size, and of `l_f`'s and `l_r`'s.
    pub fn understeer_round_off(&self) -> f64 {
        let terms = self.m * (1.0 / (2.0 * self.c_f) + 1.0 / (2.0 * self.c_r));
        64.0 * f64::EPSILON * terms.abs()
    }

    /// Understeer, oversteer, or neutral when the understeer gradient is within its
    /// round-off ([`Self::understeer_round_off`]) of zero.
    pub fn handling_speed(&self) -> HandlingSpeed {
        let k = self.understeer_gradient();
        let tolerance = self.understeer_round_off();
        if k > tolerance {
            HandlingSpeed::Characteristic((self.l / k).sqrt())
        } else if k < -tolerance {
            HandlingSpeed::Critical((self.l / -k).sqrt())
        } else {
            HandlingSpeed::Neutral
        }
    }

    /// Steady-state yaw-rate gain `γ/δ_f = v/(L + K_us·v²)` [1/s] at `v_x` [m/s]
    /// (infinite at the critical speed, negative above it, where it is not reached).
    pub fn yaw_rate_gain(&self, v_x: f64) -> f64 {
        v_x / (self.l + self.understeer_gradient() * v_x * v_x)
    }

    /// Steady-state body-slip gain `β/δ_f = (l_r − m·l_f·v²/(2C_r·L))/(L + K_us·v²)` [1].
    pub fn slip_angle_gain(&self, v_x: f64) -> f64 {
        let numerator = self.l_r() - self.m * self.l_f * v_x * v_x / (2.0 * self.c_r * self.l);
        numerator / (self.l + self.understeer_gradient() * v_x * v_x)
    }

    /// Steady-state lateral-acceleration gain `a_y/δ_f = v²/(L + K_us·v²)` [(m/s²)/rad].
    pub fn lateral_acceleration_gain(&self, v_x: f64) -> f64 {
        v_x * self.yaw_rate_gain(v_x)
    }

    /// The speed [m/s] where the steady-state body slip changes sign (positive below, the
    /// rear axle's slip then outgrowing the geometric angle): `sqrt(2C_r·L·l_r/(m·l_f))`.
    pub fn slip_sign_change_speed(&self) -> f64 {
        (2.0 * self.c_r * self.l * self.l_r() / (self.m * self.l_f)).sqrt()
    }

    /// Eigenvalues, natural frequency and damping of the lateral system at `v_x` [m/s].
    pub fn lateral_modes(&self, v_x: f64) -> LateralModes {
        let (a, _, _) = self.lateral_matrices(v_x);
        let trace = a.trace();
        let determinant = a.determinant();
        let discriminant = trace * trace / 4.0 - determinant;
        let eigenvalues = if discriminant >= 0.0 {
            let root = discriminant.sqrt();
            [(trace / 2.0 - root, 0.0), (trace / 2.0 + root, 0.0)]
        } else {
            let root = (-discriminant).sqrt();
            [(trace / 2.0, root), (trace / 2.0, -root)]
        };
        let natural_frequency = (determinant > 0.0).then(|| determinant.sqrt());
        LateralModes {
            trace,
            determinant,
            eigenvalues,
            natural_frequency,
            damping_ratio: natural_frequency.map(|w| -trace / (2.0 * w)),
        }
    }

    /// The front tire stiffness [N/rad] (all else kept) that gives understeer gradient
    /// `k_us` [rad/(m/s²)]: from `l_r/C_f = 2L·K_us/m + l_f/C_r`.
    pub fn c_f_for_understeer(&self, k_us: f64) -> Result<f64, DesignError> {
        let denominator = 2.0 * self.l * k_us / self.m + self.l_f / self.c_r;
        let c_f = self.l_r() / denominator;
        if denominator > 0.0 && c_f.is_finite() {
            Ok(c_f)
        } else {
            Err(DesignError(format!(
                "no front stiffness gives K_us = {k_us} rad/(m/s^2) with C_r = {} N/rad",
                self.c_r
            )))
        }
    }

    /// The rear tire stiffness [N/rad] (all else kept) that gives understeer gradient
    /// `k_us` [rad/(m/s²)]: from `l_f/C_r = l_r/C_f − 2L·K_us/m`.
    pub fn c_r_for_understeer(&self, k_us: f64) -> Result<f64, DesignError> {
        let denominator = self.l_r() / self.c_f - 2.0 * self.l * k_us / self.m;
        let c_r = self.l_f / denominator;
        if denominator > 0.0 && c_r.is_finite() {
            Ok(c_r)
        } else {
            Err(DesignError(format!(
                "no rear stiffness gives K_us = {k_us} rad/(m/s^2) with C_f = {} N/rad",
                self.c_f
            )))
        }
    }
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

    /// A design for K_us = 0 leaves a round-off gradient (±1e-18): it is neutral, with no
    /// characteristic or critical speed; a gradient just above the round-off is not.
    #[test]
    fn neutral_designs_are_neutral_despite_round_off() {
        let mut round_off_seen = false;
        for l in [2.5, 2.6, 2.7, 2.8, 2.9, 3.1] {
            let base = BicycleParams { l, ..HW1 };
            let l_f = base.l_f_for_understeer(0.0).unwrap();
            let (c_f, c_r) = base.stiffness_split_for_understeer(0.0, 1.2e5).unwrap();
            for car in [
                BicycleParams { l_f, ..base },
                BicycleParams { c_f, c_r, ..base },
            ] {
                round_off_seen |= car.understeer_gradient() != 0.0;
                assert_eq!(car.handling_speed(), HandlingSpeed::Neutral, "{car:?}");
            }
        }
        assert!(
            round_off_seen,
            "no design left a round-off gradient to classify"
        );
        let tolerance = HW1.understeer_round_off();
        assert!(tolerance < 1e-14, "{tolerance}");
        // 1e-6 deg/g is still a (very slightly) understeering car.
        let k = 1e-6f64.to_radians() / 9.80665;
        let l_f = HW1.l_f_for_understeer(k).unwrap();
        assert!(matches!(
            BicycleParams { l_f, ..HW1 }.handling_speed(),
            HandlingSpeed::Characteristic(_)
        ));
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
        // A split that leaves one axle a stiffness no tire has is no design.
        assert!(HW1.stiffness_split_for_understeer(0.0, 150.0).is_err());
    }

    /// A CoG on (or a hair from) an axle is refused, given or found from the axle loads.
    #[test]
    fn the_cog_lies_well_inside_the_wheelbase() {
        let given = |l_f: Option<f64>, m_front: Option<f64>| {
            BicycleParams::new(VehicleParams {
                m: HW1.m,
                i_z: HW1.i_z,
                l: HW1.l,
                l_f,
                c_f: HW1.c_f,
                c_r: HW1.c_r,
                m_front,
            })
        };
        assert!(given(Some(1.24), None).is_ok());
        assert!(given(Some(0.01), None).is_ok());
        for l_f in [1e-300, 0.009, 2.695, 2.7, f64::NAN] {
            let e = given(Some(l_f), None).unwrap_err();
            assert!(
                e.message.contains("at least 0.01 m from either axle"),
                "{e:?}"
            );
        }
        // All but 1 g on the front axle puts the CoG 1.6 µm from it.
        assert!(given(None, Some(HW1.m - 1e-3)).is_err());
    }

    #[test]
    fn cog_from_the_lecture_axle_loads() {
        // 1600 kg with 880 kg on the front axle, wheelbase 2.54 m: l_f = 2.54·720/1600.
        assert!(relative(cog_from_axle_load(2.54, 1600.0, 880.0), 1.143) < 1e-12);
    }
}

#[cfg(test)]
mod steady_state_tests {
    use super::*;

    const HW1: BicycleParams = BicycleParams {
        m: 1723.8,
        i_z: 4175.0,
        l: 2.7,
        l_f: 1.24,
        c_f: 67248.0,
        c_r: 53248.0,
    };

    /// The lecture's practice-session car: 3000 N/deg per axle, so 1500 N/deg per tire,
    /// CoG from 880 kg of 1600 kg on the front axle.
    fn lecture() -> BicycleParams {
        let per_tire = 1500.0 / 1f64.to_radians();
        BicycleParams {
            m: 1600.0,
            i_z: 2800.0,
            l: 2.54,
            l_f: cog_from_axle_load(2.54, 1600.0, 880.0),
            c_f: per_tire,
            c_r: per_tire,
        }
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn axle_loads_give_back_the_cog() {
        let car = lecture();
        let (front, rear) = car.static_axle_loads();
        assert!(relative(front, 880.0) < 1e-12 && relative(rear, 720.0) < 1e-12);
    }

    #[test]
    fn lecture_eg_is_the_axle_load_over_axle_stiffness_difference() {
        // EG = m_FA/C_FA − m_RA/C_RA with C per axle in N/deg gives deg/(m/s²).
        let expected = (880.0 - 720.0) / 3000.0;
        let eg_deg = lecture().understeer_gradient().to_degrees();
        assert!(relative(eg_deg, expected) < 1e-12, "{eg_deg}");
        match lecture().handling_speed() {
            HandlingSpeed::Characteristic(v) => {
                assert!(relative(v, (2.54 / lecture().understeer_gradient()).sqrt()) < 1e-12)
            }
            other => panic!("the lecture car understeers, got {other:?}"),
        }
    }

    #[test]
    fn steering_angle_adds_the_understeer_to_ackermann() {
        let car = lecture();
        let delta = car.steering_angle_for(100.0, 4.0);
        let expected = 2.54 / 100.0 + ((880.0 - 720.0) / 3000.0 * 4.0f64).to_radians();
        assert!(relative(delta, expected) < 1e-12);
        assert_eq!(ackermann_angle(2.54, 100.0), 0.0254);
    }

    #[test]
    fn gains_match_the_steady_state_of_the_matrices() {
        for car in [HW1, lecture()] {
            for v in [5.0, 10.0, 20.0, 30.0] {
                let ss = car.steady_state(v, 1.0).unwrap();
                assert!(relative(car.slip_angle_gain(v), ss[0]) < 1e-10, "{v}");
                assert!(relative(car.yaw_rate_gain(v), ss[1]) < 1e-10, "{v}");
                assert!(relative(car.lateral_acceleration_gain(v), v * ss[1]) < 1e-10);
            }
        }
    }

    #[test]
    fn slip_changes_sign_where_the_gain_vanishes() {
        for car in [HW1, lecture()] {
            let v = car.slip_sign_change_speed();
            assert!(car.slip_angle_gain(v).abs() < 1e-12);
            assert!(car.slip_angle_gain(0.9 * v) > 0.0 && car.slip_angle_gain(1.1 * v) < 0.0);
        }
    }

    #[test]
    fn modes_match_the_closed_form_determinant_and_trace() {
        // det A = 4C_fC_rL²/(m I_z v²) + 2(l_r C_r − l_f C_f)/I_z,
        // tr A = −2(C_f + C_r)/(m v) − 2(l_f²C_f + l_r²C_r)/(I_z v).
        for car in [HW1, lecture()] {
            let (m, i, l, lf, lr, cf, cr) =
                (car.m, car.i_z, car.l, car.l_f, car.l_r(), car.c_f, car.c_r);
            for v in [10.0, 20.0, 40.0] {
                let modes = car.lateral_modes(v);
                let det = 4.0 * cf * cr * l * l / (m * i * v * v) + 2.0 * (lr * cr - lf * cf) / i;
                let tr = -2.0 * (cf + cr) / (m * v) - 2.0 * (lf * lf * cf + lr * lr * cr) / (i * v);
                assert!(relative(modes.determinant, det) < 1e-10);
                assert!(relative(modes.trace, tr) < 1e-12);
                let w = modes.natural_frequency.unwrap();
                assert!(relative(w * w, det) < 1e-10);
                assert!(relative(modes.damping_ratio.unwrap(), -tr / (2.0 * w)) < 1e-12);
                let sum: f64 = modes.eigenvalues.iter().map(|e| e.0).sum();
                assert!(relative(sum, tr) < 1e-12);
                assert!(modes.is_stable());
            }
        }
    }

    #[test]
    fn the_oversteering_car_loses_stability_at_its_critical_speed() {
        let HandlingSpeed::Critical(v) = HW1.handling_speed() else {
            panic!("the hw1 car oversteers");
        };
        assert!(HW1.lateral_modes(v).determinant.abs() < 1e-9);
        assert!(HW1.lateral_modes(0.95 * v).is_stable());
        let above = HW1.lateral_modes(1.05 * v);
        assert!(!above.is_stable() && above.natural_frequency.is_none());
    }

    #[test]
    fn stiffness_inverses_round_trip() {
        for car in [HW1, lecture()] {
            for k in [-1e-3, 0.0, 5e-4, 2e-3] {
                let c_f = car.c_f_for_understeer(k).unwrap();
                let designed = BicycleParams { c_f, ..car };
                assert!((designed.understeer_gradient() - k).abs() < 1e-15, "{k}");
                let c_r = car.c_r_for_understeer(k).unwrap();
                let designed = BicycleParams { c_r, ..car };
                assert!((designed.understeer_gradient() - k).abs() < 1e-15, "{k}");
            }
        }
        // A rear stiffness for K_us = 1 rad/(m/s²) would have to be negative.
        assert!(lecture().c_r_for_understeer(1.0).is_err());
    }
}
