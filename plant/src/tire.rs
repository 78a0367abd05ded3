//! The HW3 tire: the arctan lateral force law and the self-aligning moment table, both
//! per tire.

use std::f64::consts::PI;
use std::path::Path;

use cosim::ComponentError;

use crate::lookup::{read_grid_csv, Map2};

/// First header cell of an aligning-moment table: the rows are slip angles in degrees.
pub const SAT_ROW_HEADER: &str = "alpha_deg";
/// Prefix of the other header cells: each column is a vertical load in N (`fz_4000`).
pub const SAT_COLUMN_PREFIX: &str = "fz_";

/// Lateral force of one tire [N], `F_y = (2/π)·μ·F_z·atan(π/(2μF_z)·C·α)`: slope `C` at
/// `α = 0`, saturating at `±μ·F_z`. Without grip (`μ·F_z ≤ 0`) the force is 0, the limit
/// of the law (and no `0·∞`).
pub fn arctan_lateral_force(c: f64, mu: f64, f_z: f64, alpha: f64) -> f64 {
    let peak = mu * f_z;
    if peak <= 0.0 || peak.is_nan() {
        return 0.0;
    }
    2.0 / PI * mu * f_z * (PI / (2.0 * mu * f_z) * c * alpha).atan()
}

/// Self-aligning moment of one tire, `M_z(α, F_z)` [N·m] by slip angle [rad] and vertical
/// load [N]: bilinear inside the table, held at its edges outside.
#[derive(Debug, Clone, PartialEq)]
pub struct AligningMomentTable {
    map: Map2,
}

impl AligningMomentTable {
    /// Reads a table in the format of `configs/sat_table.csv`: `#` comment lines, the
    /// header `alpha_deg,fz_<N>,…`, then one row per slip angle in degrees with `M_z` in
    /// N·m per column. The slip angles are converted to rad here, once.
    pub fn from_csv_file(path: &Path) -> Result<Self, ComponentError> {
        let map = read_grid_csv(path, SAT_ROW_HEADER, SAT_COLUMN_PREFIX)?
            .scale_rows(&path.display().to_string(), 1f64.to_radians())?;
        Ok(AligningMomentTable { map })
    }

    /// From a map whose rows are slip angles in rad and columns loads in N.
    pub fn from_map(map: Map2) -> Self {
        AligningMomentTable { map }
    }

    /// `M_z` [N·m] of one tire at slip angle `alpha` [rad] and load `f_z` [N].
    pub fn eval(&self, alpha: f64, f_z: f64) -> f64 {
        self.map.eval(alpha, f_z)
    }

    pub fn map(&self) -> &Map2 {
        &self.map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// HW3 front tire: C_f = 73305 N/rad, static load of one front tire.
    const C: f64 = 73305.0;
    const FZ: f64 = 7500.0;
    const MU: f64 = 0.85;

    #[test]
    fn slope_at_zero_is_the_cornering_stiffness() {
        let h = 1e-7;
        let slope =
            (arctan_lateral_force(C, MU, FZ, h) - arctan_lateral_force(C, MU, FZ, -h)) / (2.0 * h);
        assert!((slope - C).abs() < 1e-9 * C, "slope {slope}");
        assert_eq!(arctan_lateral_force(C, MU, FZ, 0.0), 0.0);
    }

    #[test]
    fn force_is_odd_and_saturates_at_the_friction_limit() {
        for alpha in [0.01, 0.1, 0.5] {
            assert_eq!(
                arctan_lateral_force(C, MU, FZ, -alpha),
                -arctan_lateral_force(C, MU, FZ, alpha)
            );
        }
        let far = arctan_lateral_force(C, MU, FZ, 1e6);
        assert!(far < MU * FZ && (MU * FZ - far) < 1e-3, "{far}");
        // Hand value: α = 0.1 rad, x = π/(2·0.85·7500)·73305·0.1 = 1.80623, atan x = 1.06529.
        let x = PI / (2.0 * MU * FZ) * C * 0.1;
        let expected = 2.0 / PI * MU * FZ * x.atan();
        assert!((arctan_lateral_force(C, MU, FZ, 0.1) - expected).abs() < 1e-9);
        assert!((expected - 4322.91).abs() < 0.01, "{expected}");
    }

    #[test]
    fn no_grip_no_force() {
        assert_eq!(arctan_lateral_force(C, 0.0, FZ, 0.0), 0.0);
        assert_eq!(arctan_lateral_force(C, 0.0, FZ, 0.2), 0.0);
        assert_eq!(arctan_lateral_force(C, MU, 0.0, 0.2), 0.0);
    }

    fn shipped() -> AligningMomentTable {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sat_table.csv");
        AligningMomentTable::from_csv_file(&path).unwrap()
    }

    #[test]
    fn shipped_table_is_exact_at_breakpoints_and_clamped() {
        let t = shipped();
        let deg = 1f64.to_radians();
        assert_eq!(t.eval(4.0 * deg, 4000.0), -99.9);
        assert_eq!(t.eval(-3.0 * deg, 8000.0), 192.2);
        assert_eq!(t.eval(0.0, 6000.0), 0.0);
        // Halfway between 2 and 3 deg and between 2000 and 4000 N.
        let mid = 0.25 * (-39.5 - 79.1 - 48.0 - 96.1);
        assert!((t.eval(2.5 * deg, 3000.0) - mid).abs() < 1e-12);
        // Outside: held at the edges.
        assert_eq!(t.eval(40.0 * deg, 4000.0), -6.8);
        assert_eq!(t.eval(-1.5, 1000.0), 3.4);
        assert_eq!(t.eval(1.0 * deg, 20000.0), -91.4);
    }

    #[test]
    fn malformed_file_names_file_and_line() {
        let dir = std::env::temp_dir().join(format!("plant-tire-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad_sat.csv");
        std::fs::write(&path, "# M_z\nalpha_deg,fz_2000,fz_4000\n-1,1,2\n0,3\n").unwrap();
        let e = AligningMomentTable::from_csv_file(&path).unwrap_err();
        assert!(
            e.message.contains("bad_sat.csv:4:"),
            "message names file and line: {}",
            e.message
        );
        std::fs::remove_dir_all(&dir).unwrap();
        let e = AligningMomentTable::from_csv_file(&dir.join("missing.csv")).unwrap_err();
        assert!(e.message.contains("missing.csv"), "{}", e.message);
    }
}
