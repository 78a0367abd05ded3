//! CommonRoad's Pacejka Magic Formula (`utils/tire_model.py`): pure and combined slip,
//! turn slip neglected, every scaling factor 1.

use crate::commonroad::parameters::TireParameters as TireParams;

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Pure longitudinal force at slip `kappa`, camber `gamma` and load `f_z` [N].
pub fn longitudinal(p: &TireParams, kappa: f64, gamma: f64, f_z: f64) -> f64 {
    // CommonRoad's coordinate change: braking slip is positive in its slip definition.
    let kappa = -kappa;
    let s_hx = p.p_hx1;
    let s_vx = f_z * p.p_vx1;
    let kappa_x = kappa + s_hx;
    let mu_x = p.p_dx1 * (1.0 - p.p_dx3 * gamma * gamma);
    let c_x = p.p_cx1;
    let d_x = mu_x * f_z;
    let e_x = p.p_ex1;
    let k_x = f_z * p.p_kx1;
    let b_x = k_x / (c_x * d_x);
    let bk = b_x * kappa_x;
    // S_vx inside the sine, as CommonRoad has it (Pacejka adds it outside); it is ~1e-5 F_z.
    d_x * (c_x * (bk - e_x * (bk - bk.atan())).atan() + s_vx).sin()
}

/// Pure lateral force and friction coefficient `(F_y0, μ_y)` at slip angle `alpha`.
pub fn lateral(p: &TireParams, alpha: f64, gamma: f64, f_z: f64) -> (f64, f64) {
    let s_hy = sign(gamma) * (p.p_hy1 + p.p_hy3 * gamma.abs());
    let s_vy = sign(gamma) * f_z * (p.p_vy1 + p.p_vy3 * gamma.abs());
    let alpha_y = alpha + s_hy;
    let mu_y = p.p_dy1 * (1.0 - p.p_dy3 * gamma * gamma);
    let c_y = p.p_cy1;
    let d_y = mu_y * f_z;
    let e_y = p.p_ey1;
    let k_y = f_z * p.p_ky1;
    let b_y = k_y / (c_y * d_y);
    let ba = b_y * alpha_y;
    let f_y = d_y * (c_y * (ba - e_y * (ba - ba.atan())).atan()).sin() + s_vy;
    (f_y, mu_y)
}

/// Longitudinal force under combined slip from the pure force `f0_x`.
pub fn longitudinal_combined(p: &TireParams, kappa: f64, alpha: f64, f0_x: f64) -> f64 {
    let s_hxalpha = p.r_hx1;
    let alpha_s = alpha + s_hxalpha;
    let b = p.r_bx1 * (p.r_bx2 * kappa).atan().cos();
    let c = p.r_cx1;
    let e = p.r_ex1;
    let shape = |a: f64| (c * (b * a - e * (b * a - (b * a).atan())).atan()).cos();
    f0_x / shape(s_hxalpha) * shape(alpha_s)
}

/// Lateral force under combined slip from the pure force `f0_y`.
pub fn lateral_combined(
    p: &TireParams,
    kappa: f64,
    alpha: f64,
    gamma: f64,
    mu_y: f64,
    f_z: f64,
    f0_y: f64,
) -> f64 {
    let s_hykappa = p.r_hy1;
    let kappa_s = kappa + s_hykappa;
    let b = p.r_by1 * (p.r_by2 * (alpha - p.r_by3)).atan().cos();
    let c = p.r_cy1;
    let e = p.r_ey1;
    let shape = |k: f64| (c * (b * k - e * (b * k - (b * k).atan())).atan()).cos();
    let d_vykappa = mu_y * f_z * (p.r_vy1 + p.r_vy3 * gamma) * (p.r_vy4 * alpha).atan().cos();
    let s_vykappa = d_vykappa * (p.r_vy5 * (p.r_vy6 * kappa).atan()).sin();
    f0_y / shape(s_hykappa) * shape(kappa_s) + s_vykappa
}
