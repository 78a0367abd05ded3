//! The parameter sets of CommonRoad's vehicle models (Althoff, M. and Würsching, G.,
//! "CommonRoad: Vehicle Models", 2020; the package `commonroad-vehicle-models` 3.0.2,
//! `vehiclemodels/parameters/*.yaml`): the Ford Escort (vehicle 1), the BMW 320i (2) and
//! the VW Vanagon (3), all in SI already.
//!
//! [`VehicleParameters`] holds every field of CommonRoad's `VehicleParameters` but the
//! trailer's (vehicle 4 only), so that every CommonRoad kind (STD, MB) declares the same
//! parameters and `configs/vehicles/*.toml` is a base of any of them. Config names are
//! CommonRoad's; its nested `steering.*` become `steering_*` (their `v_min`/`v_max` would
//! clash with the longitudinal ones), except `kappa_dot_max`/`kappa_dot_dot_max`.

use cosim::typed::params;

cosim::parameters! {
    /// Steering limits (CommonRoad `steering.*`; config names `steering_*` except the curvature limits).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct SteeringParameters {
        /// Minimum steering angle [rad].
        pub min: f64 = params::real("steering_min", "rad", "minimum steering angle").finite(),
        /// Maximum steering angle [rad].
        pub max: f64 = params::real("steering_max", "rad", "maximum steering angle").finite(),
        /// Minimum steering rate [rad/s].
        pub v_min: f64 = params::real("steering_v_min", "rad/s", "minimum steering rate").finite(),
        /// Maximum steering rate [rad/s].
        pub v_max: f64 = params::real("steering_v_max", "rad/s", "maximum steering rate").finite(),
        /// Maximum curvature rate [1/(m*s)].
        pub kappa_dot_max: f64 = params::real("kappa_dot_max", "1/(m*s)", "maximum curvature rate").positive(),
        /// Maximum curvature acceleration [1/(m*s^2)].
        pub kappa_dot_dot_max: f64 = params::real("kappa_dot_dot_max", "1/(m*s^2)", "maximum curvature acceleration").positive(),
    }
}

cosim::parameters! {
    /// Longitudinal limits (CommonRoad `longitudinal.*`, config names as CommonRoad's).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct LongitudinalParameters {
        /// Minimum speed (reverse) [m/s].
        pub v_min: f64 = params::real("v_min", "m/s", "minimum speed (reverse)").finite(),
        /// Maximum speed [m/s].
        pub v_max: f64 = params::real("v_max", "m/s", "maximum speed").positive(),
        /// Speed above which the drive force, not the friction, limits the acceleration [m/s].
        pub v_switch: f64 = params::real("v_switch", "m/s", "speed above which the drive force, not the friction, limits the acceleration").positive(),
        /// Maximum absolute acceleration [m/s^2].
        pub a_max: f64 = params::real("a_max", "m/s^2", "maximum absolute acceleration").positive(),
        /// Maximum longitudinal jerk [m/s^3].
        pub j_max: f64 = params::real("j_max", "m/s^3", "maximum longitudinal jerk").positive(),
        /// Maximum change of longitudinal jerk [m/s^4].
        pub j_dot_max: f64 = params::real("j_dot_max", "m/s^4", "maximum change of longitudinal jerk").positive(),
    }
}

cosim::parameters! {
    /// Pacejka Magic Formula coefficients (CommonRoad `parameters_tire.yaml`, from the ADAMS handbook; the same for all three cars), all scaling factors 1.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct TireParameters {
        /// Shape factor C_x [1].
        pub p_cx1: f64 = params::real("p_cx1", "1", "shape factor C_x").finite(),
        /// Peak friction mu_x [1].
        pub p_dx1: f64 = params::real("p_dx1", "1", "peak friction mu_x").finite(),
        /// Camber dependence of mu_x [1].
        pub p_dx3: f64 = params::real("p_dx3", "1", "camber dependence of mu_x").finite(),
        /// Curvature E_x [1].
        pub p_ex1: f64 = params::real("p_ex1", "1", "curvature E_x").finite(),
        /// Slip stiffness K_x/F_z [1].
        pub p_kx1: f64 = params::real("p_kx1", "1", "slip stiffness K_x/F_z").finite(),
        /// Horizontal shift S_hx [1].
        pub p_hx1: f64 = params::real("p_hx1", "1", "horizontal shift S_hx").finite(),
        /// Vertical shift S_vx/F_z [1].
        pub p_vx1: f64 = params::real("p_vx1", "1", "vertical shift S_vx/F_z").finite(),
        /// Combined-slip stiffness factor [1].
        pub r_bx1: f64 = params::real("r_bx1", "1", "combined-slip stiffness factor").finite(),
        /// Combined-slip stiffness variation with slip ratio [1].
        pub r_bx2: f64 = params::real("r_bx2", "1", "combined-slip stiffness variation with slip ratio").finite(),
        /// Combined-slip shape factor [1].
        pub r_cx1: f64 = params::real("r_cx1", "1", "combined-slip shape factor").finite(),
        /// Combined-slip curvature [1].
        pub r_ex1: f64 = params::real("r_ex1", "1", "combined-slip curvature").finite(),
        /// Combined-slip horizontal shift [1].
        pub r_hx1: f64 = params::real("r_hx1", "1", "combined-slip horizontal shift").finite(),
        /// Shape factor C_y [1].
        pub p_cy1: f64 = params::real("p_cy1", "1", "shape factor C_y").finite(),
        /// Peak friction mu_y [1].
        pub p_dy1: f64 = params::real("p_dy1", "1", "peak friction mu_y").finite(),
        /// Camber dependence of mu_y [1].
        pub p_dy3: f64 = params::real("p_dy3", "1", "camber dependence of mu_y").finite(),
        /// Curvature E_y [1].
        pub p_ey1: f64 = params::real("p_ey1", "1", "curvature E_y").finite(),
        /// Cornering stiffness K_y/F_z (sign: CommonRoad axes) [1].
        pub p_ky1: f64 = params::real("p_ky1", "1", "cornering stiffness K_y/F_z (sign: CommonRoad axes)").finite(),
        /// Horizontal shift S_hy [1].
        pub p_hy1: f64 = params::real("p_hy1", "1", "horizontal shift S_hy").finite(),
        /// Camber dependence of S_hy [1].
        pub p_hy3: f64 = params::real("p_hy3", "1", "camber dependence of S_hy").finite(),
        /// Vertical shift S_vy/F_z [1].
        pub p_vy1: f64 = params::real("p_vy1", "1", "vertical shift S_vy/F_z").finite(),
        /// Camber dependence of S_vy [1].
        pub p_vy3: f64 = params::real("p_vy3", "1", "camber dependence of S_vy").finite(),
        /// Combined-slip stiffness factor [1].
        pub r_by1: f64 = params::real("r_by1", "1", "combined-slip stiffness factor").finite(),
        /// Combined-slip stiffness variation with slip angle [1].
        pub r_by2: f64 = params::real("r_by2", "1", "combined-slip stiffness variation with slip angle").finite(),
        /// Combined-slip slip-angle shift [1].
        pub r_by3: f64 = params::real("r_by3", "1", "combined-slip slip-angle shift").finite(),
        /// Combined-slip shape factor [1].
        pub r_cy1: f64 = params::real("r_cy1", "1", "combined-slip shape factor").finite(),
        /// Combined-slip curvature [1].
        pub r_ey1: f64 = params::real("r_ey1", "1", "combined-slip curvature").finite(),
        /// Combined-slip horizontal shift [1].
        pub r_hy1: f64 = params::real("r_hy1", "1", "combined-slip horizontal shift").finite(),
        /// Slip-induced side force S_vyk/(mu_y F_z) [1].
        pub r_vy1: f64 = params::real("r_vy1", "1", "slip-induced side force S_vyk/(mu_y F_z)").finite(),
        /// Camber dependence of S_vyk [1].
        pub r_vy3: f64 = params::real("r_vy3", "1", "camber dependence of S_vyk").finite(),
        /// Slip-angle dependence of S_vyk [1].
        pub r_vy4: f64 = params::real("r_vy4", "1", "slip-angle dependence of S_vyk").finite(),
        /// Slip-ratio shape of S_vyk [1].
        pub r_vy5: f64 = params::real("r_vy5", "1", "slip-ratio shape of S_vyk").finite(),
        /// Slip-ratio dependence of S_vyk [1].
        pub r_vy6: f64 = params::real("r_vy6", "1", "slip-ratio dependence of S_vyk").finite(),
    }
}

cosim::parameters! {
    /// One CommonRoad vehicle: body, limits, suspension, unsprung masses, wheels, tires.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct VehicleParameters {
        /// Vehicle length [m].
        pub l: f64 = params::real("l", "m", "vehicle length").positive(),
        /// Vehicle width [m].
        pub w: f64 = params::real("w", "m", "vehicle width").positive(),
        /// Steering limits.
        pub steering: SteeringParameters = params::group(),
        /// Longitudinal limits.
        pub longitudinal: LongitudinalParameters = params::group(),
        /// Vehicle mass (MASS) [kg].
        pub m: f64 = params::real("m", "kg", "vehicle mass (MASS)").positive(),
        /// Sprung mass (SMASS) [kg].
        pub m_s: f64 = params::real("m_s", "kg", "sprung mass (SMASS)").positive(),
        /// Unsprung mass, front (UMASSF) [kg].
        pub m_uf: f64 = params::real("m_uf", "kg", "unsprung mass of the front axle (UMASSF)").positive(),
        /// Unsprung mass, rear (UMASSR) [kg].
        pub m_ur: f64 = params::real("m_ur", "kg", "unsprung mass of the rear axle (UMASSR)").positive(),
        /// CoG to front axle (LENA) [m].
        pub a: f64 = params::real("a", "m", "CoG to front axle (LENA)").positive(),
        /// CoG to rear axle (LENB) [m].
        pub b: f64 = params::real("b", "m", "CoG to rear axle (LENB)").positive(),
        /// Roll moment of inertia of the sprung mass (IXS) [kg*m^2].
        pub i_phi_s: f64 = params::real("I_Phi_s", "kg*m^2", "roll moment of inertia of the sprung mass (IXS)").positive(),
        /// Pitch moment of inertia of the sprung mass (IYS) [kg*m^2].
        pub i_y_s: f64 = params::real("I_y_s", "kg*m^2", "pitch moment of inertia of the sprung mass (IYS)").positive(),
        /// Yaw moment of inertia (IZZ) [kg*m^2].
        pub i_z: f64 = params::real("I_z", "kg*m^2", "yaw moment of inertia (IZZ)").positive(),
        /// Roll-yaw product of inertia of the sprung mass (IXZ) [kg*m^2].
        pub i_xz_s: f64 = params::real("I_xz_s", "kg*m^2", "roll-yaw product of inertia of the sprung mass (IXZ)").finite(),
        /// Suspension spring rate, front (KSF) [N/m].
        pub k_sf: f64 = params::real("K_sf", "N/m", "suspension spring rate, front (KSF)").positive(),
        /// Suspension damping rate, front (KSDF) [N*s/m].
        pub k_sdf: f64 = params::real("K_sdf", "N*s/m", "suspension damping rate, front (KSDF)").positive(),
        /// Suspension spring rate, rear (KSR) [N/m].
        pub k_sr: f64 = params::real("K_sr", "N/m", "suspension spring rate, rear (KSR)").positive(),
        /// Suspension damping rate, rear (KSDR) [N*s/m].
        pub k_sdr: f64 = params::real("K_sdr", "N*s/m", "suspension damping rate, rear (KSDR)").positive(),
        /// Track width, front (TRWF) [m].
        pub t_f: f64 = params::real("T_f", "m", "track width, front (TRWF)").positive(),
        /// Track width, rear (TRWB) [m].
        pub t_r: f64 = params::real("T_r", "m", "track width, rear (TRWB)").positive(),
        /// Lateral spring rate of the compliant pin joint between sprung and unsprung masses (KRAS) [N/m].
        pub k_ras: f64 = params::real("K_ras", "N/m", "lateral spring rate of the compliant pin joint between sprung and unsprung masses (KRAS)").positive(),
        /// Auxiliary torsion roll stiffness, front, normally negative (KTSF) [N*m/rad].
        pub k_tsf: f64 = params::real("K_tsf", "N*m/rad", "auxiliary torsion roll stiffness, front, normally negative (KTSF)").finite(),
        /// Auxiliary torsion roll stiffness, rear, normally negative (KTSR) [N*m/rad].
        pub k_tsr: f64 = params::real("K_tsr", "N*m/rad", "auxiliary torsion roll stiffness, rear, normally negative (KTSR)").finite(),
        /// Damping rate of the compliant pin joint (KRADP) [N*s/m].
        pub k_rad: f64 = params::real("K_rad", "N*s/m", "damping rate of the compliant pin joint (KRADP)").positive(),
        /// Vertical spring rate of one tire (KZT) [N/m].
        pub k_zt: f64 = params::real("K_zt", "N/m", "vertical spring rate of one tire (KZT)").positive(),
        /// CoG height of the total mass (HCG) [m].
        pub h_cg: f64 = params::real("h_cg", "m", "CoG height of the total mass (HCG)").positive(),
        /// Roll axis height above ground, front (HRAF) [m].
        pub h_raf: f64 = params::real("h_raf", "m", "roll axis height above ground, front (HRAF)").finite(),
        /// Roll axis height above ground, rear (HRAR) [m].
        pub h_rar: f64 = params::real("h_rar", "m", "roll axis height above ground, rear (HRAR)").finite(),
        /// CoG height of the sprung mass (HS) [m].
        pub h_s: f64 = params::real("h_s", "m", "CoG height of the sprung mass (HS)").positive(),
        /// Roll moment of inertia of the unsprung mass, front (IXUF) [kg*m^2].
        pub i_uf: f64 = params::real("I_uf", "kg*m^2", "roll moment of inertia of the unsprung mass, front (IXUF)").positive(),
        /// Roll moment of inertia of the unsprung mass, rear (IXUR) [kg*m^2].
        pub i_ur: f64 = params::real("I_ur", "kg*m^2", "roll moment of inertia of the unsprung mass, rear (IXUR)").positive(),
        /// Spin moment of inertia of one wheel [kg*m^2].
        pub i_y_w: f64 = params::real("I_y_w", "kg*m^2", "spin moment of inertia of one wheel").positive(),
        /// Lateral compliance of tire, wheel and suspension, per tire (KLT) [m/N].
        pub k_lt: f64 = params::real("K_lt", "m/N", "lateral compliance of tire, wheel and suspension, per tire (KLT)").positive(),
        /// Effective wheel radius (rolling radius RR) [m].
        pub r_w: f64 = params::real("R_w", "m", "effective wheel radius (rolling radius RR)").positive(),
        /// Share of the brake torque on the front axle [1].
        pub t_sb: f64 = params::real("T_sb", "1", "share of the brake torque on the front axle").range(0.0, 1.0),
        /// Share of the drive torque on the front axle (1 front, 0 rear drive) [1].
        pub t_se: f64 = params::real("T_se", "1", "share of the drive torque on the front axle (1 front, 0 rear drive)").range(0.0, 1.0),
        /// Camber change per suspension travel, front (DF) [rad/m].
        pub d_f: f64 = params::real("D_f", "rad/m", "camber change per suspension travel, front (DF)").finite(),
        /// Camber change per suspension travel, rear (DR) [rad/m].
        pub d_r: f64 = params::real("D_r", "rad/m", "camber change per suspension travel, rear (DR)").finite(),
        /// Quadratic camber change per suspension travel, front (EF) [rad/m^2].
        pub e_f: f64 = params::real("E_f", "rad/m^2", "quadratic camber change per suspension travel, front (EF)").finite(),
        /// Quadratic camber change per suspension travel, rear (ER) [rad/m^2].
        pub e_r: f64 = params::real("E_r", "rad/m^2", "quadratic camber change per suspension travel, rear (ER)").finite(),
        /// Tire coefficients.
        pub tire: TireParameters = params::group(),
    }
}

impl VehicleParameters {
    /// CommonRoad's vehicle `id` (1, 2 or 3).
    pub fn commonroad(id: u8) -> Option<Self> {
        match id {
            1 => Some(Self::ford_escort()),
            2 => Some(Self::bmw_320i()),
            3 => Some(Self::vw_vanagon()),
            _ => None,
        }
    }

    /// Wheelbase `a + b` [m].
    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// CommonRoad vehicle 1, the Ford Escort (`parameters_vehicle1.yaml`).
    pub fn ford_escort() -> Self {
        VehicleParameters {
            l: 4.298,
            w: 1.674,
            steering: SteeringParameters {
                min: -0.91,
                max: 0.91,
                v_min: -0.4,
                v_max: 0.4,
                kappa_dot_max: 0.4,
                kappa_dot_dot_max: 20.0,
            },
            longitudinal: LongitudinalParameters {
                v_min: -13.9,
                v_max: 45.8,
                v_switch: 4.755,
                a_max: 11.5,
                j_max: 10000.0,
                j_dot_max: 10000.0,
            },
            m: 1225.8878467253344,
            m_s: 1094.542720290477,
            m_uf: 65.67256321742863,
            m_ur: 65.67256321742863,
            a: 0.88392,
            b: 1.50876,
            i_phi_s: 244.04723069965206,
            i_y_s: 1342.2597688480864,
            i_z: 1538.8533713561394,
            i_xz_s: 0.0,
            k_sf: 21898.332429625985,
            k_sdf: 1459.3902937206362,
            k_sr: 21898.332429625985,
            k_sdr: 1459.3902937206362,
            t_f: 1.389888,
            t_r: 1.423416,
            k_ras: 175186.65943700788,
            k_tsf: -12880.270509148304,
            k_tsr: 0.0,
            k_rad: 10215.732056044453,
            k_zt: 189785.5477234252,
            h_cg: 0.5577840000000001,
            h_raf: 0.0,
            h_rar: 0.0,
            h_s: 0.59436,
            i_uf: 32.53963075995361,
            i_ur: 32.53963075995361,
            i_y_w: 1.7,
            k_lt: 1.0278264878518764e-05,
            r_w: 0.344,
            t_sb: 0.76,
            t_se: 1.0,
            d_f: -0.6233595800524934,
            d_r: -0.20997375328083986,
            e_f: 0.0,
            e_r: 0.0,
            tire: TireParameters::commonroad(),
        }
    }

    /// CommonRoad vehicle 2, the BMW 320i (`parameters_vehicle2.yaml`).
    pub fn bmw_320i() -> Self {
        VehicleParameters {
            l: 4.508,
            w: 1.61,
            steering: SteeringParameters {
                min: -1.066,
                max: 1.066,
                v_min: -0.4,
                v_max: 0.4,
                kappa_dot_max: 0.4,
                kappa_dot_dot_max: 20.0,
            },
            longitudinal: LongitudinalParameters {
                v_min: -13.9,
                v_max: 50.8,
                v_switch: 7.319,
                a_max: 11.5,
                j_max: 10000.0,
                j_dot_max: 10000.0,
            },
            m: 1093.2952334674046,
            m_s: 965.7108098804363,
            m_uf: 63.7921826056784,
            m_ur: 63.7921826056784,
            a: 1.1561957064,
            b: 1.4227170936,
            i_phi_s: 207.26524557936952,
            i_y_s: 1565.8178787125541,
            i_z: 1791.5995300122856,
            i_xz_s: 0.0,
            k_sf: 24453.137879749014,
            k_sdf: 1786.2441002440723,
            k_sr: 19635.504745231297,
            k_sdr: 1649.0833034887382,
            t_f: 1.38684,
            t_r: 1.36398,
            k_ras: 175186.65943700788,
            k_tsf: -6914.881688272133,
            k_tsr: -2643.6009520155308,
            k_rad: 10215.732056044453,
            k_zt: 158294.1398119115,
            h_cg: 0.5748689544000001,
            h_raf: 0.0,
            h_rar: 0.0,
            h_s: 0.61373004,
            i_uf: 30.673279563178017,
            i_ur: 29.670408143156248,
            i_y_w: 1.7,
            k_lt: 1.6430724599974725e-05,
            r_w: 0.344,
            t_sb: 0.66,
            t_se: 0.0,
            d_f: -0.39370078740157477,
            d_r: -0.905511811023622,
            e_f: 0.0,
            e_r: 0.0,
            tire: TireParameters::commonroad(),
        }
    }

    /// CommonRoad vehicle 3, the VW Vanagon (`parameters_vehicle3.yaml`).
    pub fn vw_vanagon() -> Self {
        VehicleParameters {
            l: 4.569,
            w: 1.844,
            steering: SteeringParameters {
                min: -1.023,
                max: 1.023,
                v_min: -0.4,
                v_max: 0.4,
                kappa_dot_max: 0.4,
                kappa_dot_dot_max: 20.0,
            },
            longitudinal: LongitudinalParameters {
                v_min: -11.2,
                v_max: 41.7,
                v_switch: 7.824,
                a_max: 11.5,
                j_max: 10000.0,
                j_dot_max: 10000.0,
            },
            m: 1478.8979637767998,
            m_s: 1316.6086552490374,
            m_uf: 81.14428941630796,
            m_ur: 81.14428941630796,
            a: 1.1507916024,
            b: 1.3211363976000001,
            i_phi_s: 479.88430581318335,
            i_y_s: 2204.322715845899,
            i_z: 2473.1176915564442,
            i_xz_s: 0.0,
            k_sf: 33577.44305875984,
            k_sdf: 2405.564099800005,
            k_sr: 39125.020607598424,
            k_sdr: 2769.727219182409,
            t_f: 1.574292,
            t_r: 1.5438120000000002,
            k_ras: 175186.65943700788,
            k_tsf: -33948.217142834066,
            k_tsr: -7731.374238208578,
            k_rad: 10215.732056044453,
            k_zt: 212641.56722464017,
            h_cg: 0.7478167416,
            h_raf: 0.0,
            h_rar: 0.0,
            h_s: 0.804490644,
            i_uf: 50.276902138127426,
            i_ur: 48.34891545742069,
            i_y_w: 1.7,
            k_lt: 1.2231329122034703e-05,
            r_w: 0.344,
            t_sb: 0.64,
            t_se: 0.0,
            d_f: -0.32808398950131235,
            d_r: -0.32808398950131235,
            e_f: 0.0,
            e_r: 0.0,
            tire: TireParameters::commonroad(),
        }
    }
}

impl TireParameters {
    /// CommonRoad's tire set (`parameters_tire.yaml`), the same for all three cars.
    pub fn commonroad() -> Self {
        TireParameters {
            p_cx1: 1.6411,
            p_dx1: 1.1739,
            p_dx3: 0.0,
            p_ex1: 0.46403,
            p_kx1: 22.303,
            p_hx1: 0.0012297,
            p_vx1: -8.8098e-06,
            r_bx1: 13.276,
            r_bx2: -13.778,
            r_cx1: 1.2568,
            r_ex1: 0.65225,
            r_hx1: 0.0050722,
            p_cy1: 1.3507,
            p_dy1: 1.0489,
            p_dy3: -2.8821,
            p_ey1: -0.0074722,
            p_ky1: -21.92,
            p_hy1: 0.0026747,
            p_hy3: 0.031415,
            p_vy1: 0.037318,
            p_vy3: -0.32931,
            r_by1: 7.1433,
            r_by2: 9.1916,
            r_by3: -0.027856,
            r_cy1: 1.0719,
            r_ey1: -0.27572,
            r_hy1: 5.7448e-06,
            r_vy1: -0.027825,
            r_vy3: -0.27568,
            r_vy4: 12.12,
            r_vy5: 1.9,
            r_vy6: -10.704,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::typed::ParameterSet;

    #[test]
    fn every_field_is_one_config_parameter() {
        let vars = VehicleParameters::variables();
        let mut names: Vec<_> = vars.iter().map(|v| v.name.as_str()).collect();
        let count = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), count, "two fields share a config name");
        // 38 body fields, 6 steering, 6 longitudinal, 32 tire coefficients.
        assert_eq!(count, 38 + 6 + 6 + 32);
    }

    #[test]
    fn presets_read_back_from_their_parameters() {
        for id in 1..=3 {
            let v = VehicleParameters::commonroad(id).unwrap();
            let mut p = cosim::Parameters::new();
            let vars = VehicleParameters::variables();
            // The variables are in declaration order, so the flattened values pair with them.
            for (var, value) in vars.iter().zip(flatten(&v)) {
                p.set(&var.name, cosim::Value::Real(value));
            }
            assert_eq!(VehicleParameters::from_parameters(&p), Ok(v));
        }
        assert_eq!(VehicleParameters::commonroad(4), None);
    }

    #[test]
    fn masses_add_up() {
        for id in 1..=3 {
            let v = VehicleParameters::commonroad(id).unwrap();
            // m_uf and m_ur are an axle's; CommonRoad's data round them to 1e-3 kg.
            let sum = v.m_s + v.m_uf + v.m_ur;
            assert!(
                (sum - v.m).abs() < 1e-6 * v.m,
                "vehicle {id}: {sum} vs {}",
                v.m
            );
        }
    }

    fn flatten(v: &VehicleParameters) -> Vec<f64> {
        let s = &v.steering;
        let l = &v.longitudinal;
        let t = &v.tire;
        let mut out = vec![v.l, v.w];
        out.extend([
            s.min,
            s.max,
            s.v_min,
            s.v_max,
            s.kappa_dot_max,
            s.kappa_dot_dot_max,
        ]);
        out.extend([l.v_min, l.v_max, l.v_switch, l.a_max, l.j_max, l.j_dot_max]);
        out.extend([
            v.m, v.m_s, v.m_uf, v.m_ur, v.a, v.b, v.i_phi_s, v.i_y_s, v.i_z, v.i_xz_s, v.k_sf,
            v.k_sdf, v.k_sr, v.k_sdr, v.t_f, v.t_r, v.k_ras, v.k_tsf, v.k_tsr, v.k_rad, v.k_zt,
            v.h_cg, v.h_raf, v.h_rar, v.h_s, v.i_uf, v.i_ur, v.i_y_w, v.k_lt, v.r_w, v.t_sb,
            v.t_se, v.d_f, v.d_r, v.e_f, v.e_r,
        ]);
        out.extend([
            t.p_cx1, t.p_dx1, t.p_dx3, t.p_ex1, t.p_kx1, t.p_hx1, t.p_vx1, t.r_bx1, t.r_bx2,
            t.r_cx1, t.r_ex1, t.r_hx1, t.p_cy1, t.p_dy1, t.p_dy3, t.p_ey1, t.p_ky1, t.p_hy1,
            t.p_hy3, t.p_vy1, t.p_vy3, t.r_by1, t.r_by2, t.r_by3, t.r_cy1, t.r_ey1, t.r_hy1,
            t.r_vy1, t.r_vy3, t.r_vy4, t.r_vy5, t.r_vy6,
        ]);
        out
    }
}
