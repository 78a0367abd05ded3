//! Lookup tables: piecewise-linear curves, clamped outside their breakpoints.

use cosim::{ComponentError, Table};

/// `y(x)`, linear between breakpoints, held at the end values outside them.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    xs: Vec<f64>,
    ys: Vec<f64>,
}

impl Curve {
    /// From rows `[x, y]` with strictly increasing, finite `x`.
    pub fn from_rows(name: &str, rows: &Table) -> Result<Self, ComponentError> {
        if rows.is_empty() {
            return Err(ComponentError::new(format!("table '{name}' has no rows")));
        }
        let mut xs = Vec::with_capacity(rows.len());
        let mut ys = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            let &[x, y] = row.as_slice() else {
                return Err(ComponentError::new(format!(
                    "table '{name}' row {} has {} columns, 2 expected",
                    i + 1,
                    row.len()
                )));
            };
            if !x.is_finite() || !y.is_finite() {
                return Err(ComponentError::new(format!(
                    "table '{name}' row {} is not finite",
                    i + 1
                )));
            }
            if xs.last().is_some_and(|&last| x <= last) {
                return Err(ComponentError::new(format!(
                    "table '{name}' row {}: the first column must increase strictly",
                    i + 1
                )));
            }
            xs.push(x);
            ys.push(y);
        }
        Ok(Curve { xs, ys })
    }

    pub fn eval(&self, x: f64) -> f64 {
        let n = self.xs.len();
        if x <= self.xs[0] {
            return self.ys[0];
        }
        if x >= self.xs[n - 1] {
            return self.ys[n - 1];
        }
        // First breakpoint strictly above x; x lies in [xs[i-1], xs[i]).
        let i = self.xs.partition_point(|&b| b <= x);
        let (x0, x1, y0, y1) = (self.xs[i - 1], self.xs[i], self.ys[i - 1], self.ys[i]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    pub fn breakpoints(&self) -> &[f64] {
        &self.xs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_clamps() {
        let c =
            Curve::from_rows("t", &vec![vec![0.0, 0.0], vec![1.0, 10.0], vec![3.0, 0.0]]).unwrap();
        assert_eq!(c.eval(-1.0), 0.0);
        assert_eq!(c.eval(0.5), 5.0);
        assert_eq!(c.eval(1.0), 10.0);
        assert_eq!(c.eval(2.0), 5.0);
        assert_eq!(c.eval(9.0), 0.0);
    }

    #[test]
    fn malformed_tables_are_refused() {
        assert!(Curve::from_rows("t", &vec![]).is_err());
        assert!(Curve::from_rows("t", &vec![vec![0.0, 1.0], vec![0.0, 2.0]]).is_err());
        assert!(Curve::from_rows("t", &vec![vec![0.0, 1.0, 2.0]]).is_err());
        assert!(Curve::from_rows("t", &vec![vec![0.0, f64::NAN]]).is_err());
    }
}
