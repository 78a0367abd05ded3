//! Lookup tables: piecewise-linear curves and bilinear maps, clamped outside their
//! breakpoints, and the reader of the grid CSV files that hold maps.

use std::path::Path;

use cosim::data_file::{self, excerpt};
use cosim::typed::{params, Param};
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

    /// A table parameter (rows `[x, y]`) read as a curve.
    pub fn parameter(
        name: &'static str,
        column_units: &'static [&'static str],
        description: &'static str,
    ) -> Param<Curve> {
        params::table(name, column_units, description)
            .then(move |rows| Curve::from_rows(name, &rows))
    }

    pub fn eval(&self, x: f64) -> f64 {
        let n = self.xs.len();
        if x.is_nan() {
            return f64::NAN;
        }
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

/// `z(x, y)` on a rectangular grid: bilinear inside, held at the edge values outside,
/// exact at the breakpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Map2 {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Row-major: `zs[i * ys.len() + j] = z(xs[i], ys[j])`.
    zs: Vec<f64>,
}

/// Checks that breakpoints are finite and strictly increasing.
fn check_breakpoints(name: &str, axis: &str, bps: &[f64]) -> Result<(), ComponentError> {
    if bps.is_empty() {
        return Err(ComponentError::new(format!(
            "map '{name}' has no {axis} breakpoints"
        )));
    }
    if let Some(x) = bps.iter().find(|x| !x.is_finite()) {
        return Err(ComponentError::new(format!(
            "map '{name}': {axis} breakpoint {x} is not finite"
        )));
    }
    for (i, pair) in bps.windows(2).enumerate() {
        if pair[1] <= pair[0] {
            return Err(ComponentError::new(format!(
                "map '{name}': {axis} breakpoint {} ({}) does not increase strictly",
                i + 2,
                pair[1]
            )));
        }
    }
    Ok(())
}

/// The cell holding `x` and the weight of its upper end: `(i0, i1, t)` with
/// `x = (1 − t)·bps[i0] + t·bps[i1]`, clamped to the end breakpoints (`t = 0` there).
fn locate(bps: &[f64], x: f64) -> (usize, usize, f64) {
    let n = bps.len();
    if x <= bps[0] {
        return (0, 0, 0.0);
    }
    if x >= bps[n - 1] {
        return (n - 1, n - 1, 0.0);
    }
    // bps[0] < x < bps[n-1], so 1 ≤ i ≤ n−1 and x lies in [bps[i-1], bps[i]).
    let i = bps.partition_point(|&b| b <= x);
    (i - 1, i, (x - bps[i - 1]) / (bps[i] - bps[i - 1]))
}

impl Map2 {
    /// From breakpoints `xs` (rows), `ys` (columns), both finite and strictly increasing,
    /// and `rows[i][j] = z(xs[i], ys[j])`, all finite.
    pub fn new(
        name: &str,
        xs: Vec<f64>,
        ys: Vec<f64>,
        rows: &[Vec<f64>],
    ) -> Result<Self, ComponentError> {
        check_breakpoints(name, "row", &xs)?;
        check_breakpoints(name, "column", &ys)?;
        if rows.len() != xs.len() {
            return Err(ComponentError::new(format!(
                "map '{name}' has {} rows for {} row breakpoints",
                rows.len(),
                xs.len()
            )));
        }
        let mut zs = Vec::with_capacity(xs.len() * ys.len());
        for (i, row) in rows.iter().enumerate() {
            if row.len() != ys.len() {
                return Err(ComponentError::new(format!(
                    "map '{name}' row {} has {} values, {} expected",
                    i + 1,
                    row.len(),
                    ys.len()
                )));
            }
            if row.iter().any(|z| !z.is_finite()) {
                return Err(ComponentError::new(format!(
                    "map '{name}' row {} is not finite",
                    i + 1
                )));
            }
            zs.extend_from_slice(row);
        }
        Ok(Map2 { xs, ys, zs })
    }

    /// The same map with its row breakpoints multiplied by `factor` > 0 (a unit change).
    pub fn scale_rows(self, name: &str, factor: f64) -> Result<Self, ComponentError> {
        let xs: Vec<f64> = self.xs.iter().map(|x| x * factor).collect();
        check_breakpoints(name, "row", &xs)?;
        Ok(Map2 { xs, ..self })
    }

    fn z(&self, i: usize, j: usize) -> f64 {
        self.zs[i * self.ys.len() + j]
    }

    /// Bilinear interpolation; NaN if either argument is NaN.
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        if x.is_nan() || y.is_nan() {
            return f64::NAN;
        }
        let (i0, i1, t) = locate(&self.xs, x);
        let (j0, j1, u) = locate(&self.ys, y);
        // Weights of the form (1 − t)·a + t·b keep the breakpoint values exact.
        let lower = (1.0 - u) * self.z(i0, j0) + u * self.z(i0, j1);
        let upper = (1.0 - u) * self.z(i1, j0) + u * self.z(i1, j1);
        (1.0 - t) * lower + t * upper
    }

    pub fn row_breakpoints(&self) -> &[f64] {
        &self.xs
    }

    pub fn column_breakpoints(&self) -> &[f64] {
        &self.ys
    }
}

/// The largest data file a model reads [bytes]: a measured map of a few thousand points is
/// far below, a file that would take seconds to read is far above.
pub const MAX_DATA_FILE_BYTES: u64 = 16 << 20;

/// Reads a grid CSV file (see [`parse_grid_csv`]); errors name the file and line. Only a
/// regular text file of at most [`MAX_DATA_FILE_BYTES`] is read (never a FIFO or a
/// device).
pub fn read_grid_csv(
    path: &Path,
    row_header: &str,
    column_prefix: &str,
) -> Result<Map2, ComponentError> {
    let text = data_file::read_text(path, MAX_DATA_FILE_BYTES)
        .map_err(|e| ComponentError::new(e.to_string()))?;
    parse_grid_csv(
        &path.display().to_string(),
        &text,
        row_header,
        column_prefix,
    )
}

/// Parses a map written as CSV: lines starting with `#` and blank lines are skipped; the
/// first other line is the header `<row_header>,<column_prefix><y1>,<column_prefix><y2>,…`
/// giving the column breakpoints; every further line is `x,z(x,y1),z(x,y2),…`. Both sets
/// of breakpoints must increase strictly. `source` names the text in errors, which quote
/// at most a few printable characters of a cell (a file that is not such a CSV file, a
/// password file say, is not shown at all).
pub fn parse_grid_csv(
    source: &str,
    text: &str,
    row_header: &str,
    column_prefix: &str,
) -> Result<Map2, ComponentError> {
    let fail = |line: usize, message: String| {
        Err(ComponentError::new(format!("{source}:{line}: {message}")))
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return fail(
            1,
            "no header line (the file has only comments or is empty)".into(),
        );
    };
    if !data_file::is_header_of_names(header) {
        return fail(
            header_line,
            format!("is not a CSV file: its first line is not a header of names ('{row_header},{column_prefix}<number>,…')"),
        );
    }
    let mut cells = header.split(',').map(str::trim);
    if cells.next() != Some(row_header) {
        return fail(
            header_line,
            format!("the header must start with '{row_header}'"),
        );
    }
    let mut ys = Vec::new();
    for cell in cells {
        let y = cell
            .strip_prefix(column_prefix)
            .and_then(|number| number.parse::<f64>().ok())
            .filter(|y| y.is_finite());
        let Some(y) = y else {
            return fail(
                header_line,
                format!(
                    "header cell {} is not '{column_prefix}<number>'",
                    excerpt(cell)
                ),
            );
        };
        if ys.last().is_some_and(|&last| y <= last) {
            return fail(
                header_line,
                format!(
                    "header cell {}: the columns must increase strictly",
                    excerpt(cell)
                ),
            );
        }
        ys.push(y);
    }
    if ys.is_empty() {
        return fail(header_line, "the header names no columns".into());
    }
    let mut xs = Vec::new();
    let mut rows = Vec::new();
    for (line, text) in lines {
        let mut values = Vec::with_capacity(ys.len() + 1);
        for cell in text.split(',').map(str::trim) {
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => return fail(line, format!("{} is not a finite number", excerpt(cell))),
            }
        }
        if values.len() != ys.len() + 1 {
            return fail(
                line,
                format!(
                    "{} cells, {} expected (like the header)",
                    values.len(),
                    ys.len() + 1
                ),
            );
        }
        let x = values[0];
        if xs.last().is_some_and(|&last| x <= last) {
            return fail(
                line,
                format!("{row_header} = {x}: the rows must increase strictly"),
            );
        }
        xs.push(x);
        rows.push(values.split_off(1));
    }
    if xs.is_empty() {
        return fail(header_line, "the table has no rows".into());
    }
    Map2::new(source, xs, ys, &rows)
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

    #[test]
    fn curve_of_nan_is_nan() {
        let c = Curve::from_rows("t", &vec![vec![0.0, 0.0], vec![1.0, 10.0]]).unwrap();
        assert!(c.eval(f64::NAN).is_nan());
    }

    fn grid() -> Map2 {
        // z = x + 10·y on a non-uniform grid.
        let xs = vec![-1.0, 0.0, 2.0];
        let ys = vec![0.0, 1.0, 4.0];
        let rows: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| ys.iter().map(|y| x + 10.0 * y).collect())
            .collect();
        Map2::new("t", xs, ys, &rows).unwrap()
    }

    #[test]
    fn map_is_exact_at_breakpoints() {
        let m = grid();
        for &x in m.row_breakpoints() {
            for &y in m.column_breakpoints() {
                assert_eq!(m.eval(x, y), x + 10.0 * y, "({x}, {y})");
            }
        }
    }

    #[test]
    fn map_is_bilinear_inside() {
        let m = grid();
        // A plane is reproduced exactly by bilinear interpolation.
        for (x, y) in [(-0.5, 0.5), (1.0, 2.5), (0.3, 3.9), (1.999, 0.001)] {
            assert!((m.eval(x, y) - (x + 10.0 * y)).abs() < 1e-12, "({x}, {y})");
        }
        // A saddle z = x·y on the unit cell: bilinear gives x·y exactly.
        let m = Map2::new(
            "t",
            vec![0.0, 1.0],
            vec![0.0, 1.0],
            &[vec![0.0, 0.0], vec![0.0, 1.0]],
        )
        .unwrap();
        assert!((m.eval(0.25, 0.5) - 0.125).abs() < 1e-15);
    }

    #[test]
    fn map_is_clamped_outside() {
        let m = grid();
        assert_eq!(m.eval(-5.0, 0.5), m.eval(-1.0, 0.5));
        assert_eq!(m.eval(7.0, 0.5), m.eval(2.0, 0.5));
        assert_eq!(m.eval(1.0, -3.0), m.eval(1.0, 0.0));
        assert_eq!(m.eval(1.0, 99.0), m.eval(1.0, 4.0));
        assert_eq!(m.eval(-9.0, 99.0), -1.0 + 40.0);
        assert!(m.eval(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn map_of_one_column_is_a_curve() {
        let m = Map2::new("t", vec![0.0, 1.0], vec![5.0], &[vec![0.0], vec![2.0]]).unwrap();
        assert_eq!(m.eval(0.5, 100.0), 1.0);
    }

    #[test]
    fn malformed_maps_are_refused() {
        let ok = || vec![vec![0.0, 1.0], vec![2.0, 3.0]];
        assert!(Map2::new("t", vec![0.0, 0.0], vec![0.0, 1.0], &ok()).is_err());
        assert!(Map2::new("t", vec![0.0, 1.0], vec![1.0, 0.0], &ok()).is_err());
        assert!(Map2::new("t", vec![0.0, 1.0], vec![], &ok()).is_err());
        assert!(Map2::new("t", vec![0.0, f64::INFINITY], vec![0.0, 1.0], &ok()).is_err());
        assert!(Map2::new("t", vec![0.0, 1.0], vec![0.0, 1.0], &[vec![0.0, 1.0]]).is_err());
        assert!(Map2::new("t", vec![0.0, 1.0], vec![0.0, 1.0], &[vec![0.0], vec![1.0]]).is_err());
        let nan = vec![vec![0.0, f64::NAN], vec![2.0, 3.0]];
        assert!(Map2::new("t", vec![0.0, 1.0], vec![0.0, 1.0], &nan).is_err());
    }

    const CSV: &str = "# comment\n\nx,y_10,y_20\n0,1,2\n  # another comment\n1,3,4\n";

    #[test]
    fn grid_csv_is_read() {
        let m = parse_grid_csv("m.csv", CSV, "x", "y_").unwrap();
        assert_eq!(m.row_breakpoints(), &[0.0, 1.0]);
        assert_eq!(m.column_breakpoints(), &[10.0, 20.0]);
        assert_eq!(m.eval(1.0, 10.0), 3.0);
        assert_eq!(m.eval(0.5, 15.0), 2.5);
    }

    fn refusal(text: &str) -> String {
        match parse_grid_csv("m.csv", text, "x", "y_") {
            Ok(_) => panic!("accepted: {text:?}"),
            Err(e) => e.message,
        }
    }

    #[test]
    fn malformed_grid_csv_is_refused_with_file_and_line() {
        let cases = [
            ("", "m.csv:1:"),
            ("# only a comment\n", "m.csv:1:"),
            ("alpha,y_10\n0,1\n", "m.csv:1:"),
            ("x,y_10,z_20\n0,1,2\n", "m.csv:1:"),
            ("x,y_10,y_ten\n0,1,2\n", "m.csv:1:"),
            ("x,y_20,y_10\n0,1,2\n", "m.csv:1:"),
            ("x\n0\n", "m.csv:1:"),
            ("x,y_10\n", "m.csv:1:"),
            ("# c\nx,y_10,y_20\n0,1,2\n1,3\n", "m.csv:4:"),
            ("x,y_10,y_20\n0,1,2\n1,3,4,5\n", "m.csv:3:"),
            ("x,y_10,y_20\n0,1,two\n", "m.csv:2:"),
            ("x,y_10,y_20\n0,1,nan\n", "m.csv:2:"),
            ("x,y_10,y_20\n0,1,\n", "m.csv:2:"),
            ("x,y_10,y_20\n1,1,2\n0,3,4\n", "m.csv:3:"),
            ("x,y_10,y_20\n1,1,2\n1,3,4\n", "m.csv:3:"),
        ];
        for (text, expected) in cases {
            let message = refusal(text);
            assert!(message.starts_with(expected), "{text:?}: {message}");
        }
    }

    #[test]
    fn contents_that_are_not_a_grid_are_not_echoed() {
        let shadow = "root:$6$Zy8xSALT$c2VjcmV0aGFzaA:19000:0:99999:7:::\n";
        let message = refusal(shadow);
        assert!(
            message.starts_with("m.csv:1: is not a CSV file") && !message.contains("root"),
            "{message}"
        );
        let message = refusal("x,y_10\n0,c2VjcmV0aGFzaGMyVmpjbVYw\n");
        assert_eq!(message, "m.csv:2: <24 characters> is not a finite number");
        let message = refusal("x,y_c2VjcmV0aGFzaGMyVmpjbVYw\n0,1\n");
        assert_eq!(
            message,
            "m.csv:1: header cell <26 characters> is not 'y_<number>'"
        );
    }

    #[test]
    fn missing_file_is_an_error() {
        let e = read_grid_csv(Path::new("/nonexistent/map.csv"), "x", "y_").unwrap_err();
        assert!(e.message.contains("/nonexistent/map.csv"), "{}", e.message);
    }
}
