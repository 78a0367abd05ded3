//! CommonRoad's Pacejka Magic Formula (`vehiclemodels/utils/tire_model.py`): pure and
//! combined slip, turn slip neglected, every scaling factor 1.
//!
//! These follow CommonRoad's code, not its paper, where the two differ, so that the check
//! against the package holds to rounding: the longitudinal vertical shift `S_vx` is added
//! inside the sine (the paper adds it to the force), and the slip ratio's sign is turned
//! (`κ = −s`) before the formula.

use super::parameters::TireParameters;

/// `x − E·(x − atan x)`, the curvature term every Magic Formula shares.
fn curved(b_x: f64, e: f64) -> f64 {
    b_x - e * (b_x - b_x.atan())
}

/// `sign(x)` as CommonRoad's: 0 at 0.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Pure-slip longitudinal force [N] at slip `s = 1 − R_w ω/u` (CommonRoad's sign), camber
/// `gamma` and load `f_z`.
pub fn longitudinal(s: f64, gamma: f64, f_z: f64, p: &TireParameters) -> f64 {
    let kappa = -s;
    let s_hx = p.p_hx1;
    let s_vx = f_z * p.p_vx1;
    let kappa_x = kappa + s_hx;
    let mu_x = p.p_dx1 * (1.0 - p.p_dx3 * gamma * gamma);
    let c_x = p.p_cx1;
    let d_x = mu_x * f_z;
    let k_x = f_z * p.p_kx1;
    let b_x = k_x / (c_x * d_x);
    d_x * (c_x * curved(b_x * kappa_x, p.p_ex1).atan() + s_vx).sin()
}

/// Pure-slip lateral force [N] and friction `μ_y` at slip angle `alpha`, camber `gamma`,
/// load `f_z`.
pub fn lateral(alpha: f64, gamma: f64, f_z: f64, p: &TireParameters) -> (f64, f64) {
    let s_hy = sign(gamma) * (p.p_hy1 + p.p_hy3 * gamma.abs());
    let s_vy = sign(gamma) * f_z * (p.p_vy1 + p.p_vy3 * gamma.abs());
    let alpha_y = alpha + s_hy;
    let mu_y = p.p_dy1 * (1.0 - p.p_dy3 * gamma * gamma);
    let c_y = p.p_cy1;
    let d_y = mu_y * f_z;
    let k_y = f_z * p.p_ky1;
    let b_y = k_y / (c_y * d_y);
    let f_y = d_y * (c_y * curved(b_y * alpha_y, p.p_ey1).atan()).sin() + s_vy;
    (f_y, mu_y)
}

/// Combined-slip longitudinal force [N] from the pure-slip force `f0_x`.
pub fn longitudinal_combined(s: f64, alpha: f64, f0_x: f64, p: &TireParameters) -> f64 {
    let s_h = p.r_hx1;
    let alpha_s = alpha + s_h;
    let b = p.r_bx1 * (p.r_bx2 * s).atan().cos();
    let (c, e) = (p.r_cx1, p.r_ex1);
    let d = f0_x / (c * curved(b * s_h, e).atan()).cos();
    d * (c * curved(b * alpha_s, e).atan()).cos()
}

/// Combined-slip lateral force [N] from the pure-slip force `f0_y` and its `mu_y`.
pub fn lateral_combined(
    s: f64,
    alpha: f64,
    gamma: f64,
    mu_y: f64,
    f_z: f64,
    f0_y: f64,
    p: &TireParameters,
) -> f64 {
    let s_h = p.r_hy1;
    let kappa_s = s + s_h;
    let b = p.r_by1 * (p.r_by2 * (alpha - p.r_by3)).atan().cos();
    let (c, e) = (p.r_cy1, p.r_ey1);
    let d = f0_y / (c * curved(b * s_h, e).atan()).cos();
    let d_v = mu_y * f_z * (p.r_vy1 + p.r_vy3 * gamma) * (p.r_vy4 * alpha).atan().cos();
    let s_v = d_v * (p.r_vy5 * (p.r_vy6 * s).atan()).sin();
    d * (c * curved(b * kappa_s, e).atan()).cos() + s_v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_have_their_physical_signs_and_saturate() {
        let p = TireParameters::commonroad();
        let f_z = 4000.0;
        // Driving (wheel faster than the ground): s < 0, force forward, near μ F_z at most.
        let drive = longitudinal(-0.1, 0.0, f_z, &p);
        assert!(
            drive > 0.8 * p.p_dx1 * f_z && drive <= p.p_dx1 * f_z,
            "{drive}"
        );
        assert!(longitudinal(0.1, 0.0, f_z, &p) < 0.0);
        // A positive slip angle (CommonRoad's axes) pushes to the right.
        let (f_y, mu_y) = lateral(0.2, 0.0, f_z, &p);
        assert!(f_y < -0.8 * p.p_dy1 * f_z && f_y >= -p.p_dy1 * f_z, "{f_y}");
        assert_eq!(mu_y, p.p_dy1);
        // Combined slip takes from the pure-slip forces.
        let f_x = longitudinal_combined(-0.1, 0.2, drive, &p);
        assert!(f_x > 0.0 && f_x < drive, "{f_x} vs {drive}");
        let f_yc = lateral_combined(-0.1, 0.2, 0.0, mu_y, f_z, f_y, &p);
        assert!(f_yc < 0.0 && f_yc.abs() < f_y.abs(), "{f_yc} vs {f_y}");
    }
}
