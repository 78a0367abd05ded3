//! Equilibria of a planar vector field: Newton's method from several starts, the Jacobian
//! at each root, its eigenvalues and the type of the equilibrium.

use serde::Serialize;

/// A planar vector field `ẋ = f(x)`; `None` where it cannot be evaluated.
pub type Field<'a> = dyn Fn([f64; 2]) -> Option<[f64; 2]> + Sync + 'a;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EquilibriumType {
    StableNode,
    UnstableNode,
    StableFocus,
    UnstableFocus,
    Saddle,
    Center,
    Degenerate,
}

impl EquilibriumType {
    /// The type as the sheets name it: `stable node`, `saddle`.
    pub fn label(self) -> &'static str {
        match self {
            EquilibriumType::StableNode => "stable node",
            EquilibriumType::UnstableNode => "unstable node",
            EquilibriumType::StableFocus => "stable focus",
            EquilibriumType::UnstableFocus => "unstable focus",
            EquilibriumType::Saddle => "saddle",
            EquilibriumType::Center => "center",
            EquilibriumType::Degenerate => "degenerate",
        }
    }

    pub fn is_stable(self) -> bool {
        matches!(
            self,
            EquilibriumType::StableNode | EquilibriumType::StableFocus
        )
    }
}

/// Eigenvalues of a 2×2 matrix: real parts and imaginary parts (conjugate pair if complex).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eigenvalues {
    pub re: [f64; 2],
    pub im: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Equilibrium {
    pub state: [f64; 2],
    /// `|f(x)|` at the root (∞-norm).
    pub residual: f64,
    pub jacobian: [[f64; 2]; 2],
    pub eigenvalues: Eigenvalues,
    #[serde(rename = "type")]
    pub kind: EquilibriumType,
}

/// Residual below which Newton stops.
pub const ROOT_TOLERANCE: f64 = 1e-13;
const MAX_ITERATIONS: usize = 100;
/// Roots closer than this (∞-norm) are the same equilibrium.
const SAME_ROOT: f64 = 1e-6;

/// Central-difference Jacobian; the step is relative to the state's scale.
pub fn jacobian(f: &Field, x: [f64; 2]) -> Option<[[f64; 2]; 2]> {
    let mut j = [[0.0; 2]; 2];
    for col in 0..2 {
        let step = 1e-6 * x[col].abs().max(1.0);
        let (mut plus, mut minus) = (x, x);
        plus[col] += step;
        minus[col] -= step;
        let (fp, fm) = (f(plus)?, f(minus)?);
        for row in 0..2 {
            j[row][col] = (fp[row] - fm[row]) / (2.0 * step);
        }
    }
    Some(j)
}

pub fn eigenvalues(j: [[f64; 2]; 2]) -> Eigenvalues {
    let trace = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let disc = trace * trace / 4.0 - det;
    if disc >= 0.0 {
        let r = disc.sqrt();
        Eigenvalues {
            re: [trace / 2.0 - r, trace / 2.0 + r],
            im: [0.0, 0.0],
        }
    } else {
        let i = (-disc).sqrt();
        Eigenvalues {
            re: [trace / 2.0, trace / 2.0],
            im: [-i, i],
        }
    }
}

pub fn classify(e: Eigenvalues) -> EquilibriumType {
    let scale = e.re[0]
        .abs()
        .max(e.re[1].abs())
        .max(e.im[1].abs())
        .max(1e-300);
    let zero = |x: f64| x.abs() <= 1e-12 * scale;
    if e.im[1] != 0.0 {
        match e.re[0] {
            re if zero(re) => EquilibriumType::Center,
            re if re < 0.0 => EquilibriumType::StableFocus,
            _ => EquilibriumType::UnstableFocus,
        }
    } else if zero(e.re[0]) || zero(e.re[1]) {
        EquilibriumType::Degenerate
    } else if e.re[0] < 0.0 && e.re[1] < 0.0 {
        EquilibriumType::StableNode
    } else if e.re[0] > 0.0 && e.re[1] > 0.0 {
        EquilibriumType::UnstableNode
    } else {
        EquilibriumType::Saddle
    }
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].abs().max(v[1].abs())
}

/// Newton's method with a backtracking line search from one start.
pub fn newton(f: &Field, start: [f64; 2]) -> Option<[f64; 2]> {
    let mut x = start;
    let mut fx = f(x)?;
    for _ in 0..MAX_ITERATIONS {
        if norm(fx) < ROOT_TOLERANCE {
            return Some(x);
        }
        let j = jacobian(f, x)?;
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let dx = [
            -(j[1][1] * fx[0] - j[0][1] * fx[1]) / det,
            -(-j[1][0] * fx[0] + j[0][0] * fx[1]) / det,
        ];
        let mut step = 1.0;
        loop {
            let candidate = [x[0] + step * dx[0], x[1] + step * dx[1]];
            if let Some(fc) = f(candidate) {
                if norm(fc) < norm(fx) || step < 1e-4 {
                    x = candidate;
                    fx = fc;
                    break;
                }
            }
            step /= 2.0;
            if step < 1e-4 {
                return None;
            }
        }
    }
    (norm(fx) < ROOT_TOLERANCE * 100.0).then_some(x)
}

/// Every distinct equilibrium Newton finds from `starts`, sorted by state.
pub fn find_all(f: &Field, starts: &[[f64; 2]]) -> Vec<Equilibrium> {
    let mut found: Vec<Equilibrium> = Vec::new();
    for &start in starts {
        let Some(x) = newton(f, start) else { continue };
        if found
            .iter()
            .any(|e| norm([e.state[0] - x[0], e.state[1] - x[1]]) < SAME_ROOT)
        {
            continue;
        }
        let (Some(fx), Some(j)) = (f(x), jacobian(f, x)) else {
            continue;
        };
        let eigenvalues = eigenvalues(j);
        found.push(Equilibrium {
            state: x,
            residual: norm(fx),
            jacobian: j,
            eigenvalues,
            kind: classify(eigenvalues),
        });
    }
    found.sort_by(|a, b| {
        a.state[0]
            .total_cmp(&b.state[0])
            .then(a.state[1].total_cmp(&b.state[1]))
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_systems_are_classified() {
        let cases = [
            ([[-1.0, 0.0], [0.0, -2.0]], EquilibriumType::StableNode),
            ([[1.0, 0.0], [0.0, 2.0]], EquilibriumType::UnstableNode),
            ([[-1.0, 0.0], [0.0, 2.0]], EquilibriumType::Saddle),
            ([[-0.1, 1.0], [-1.0, -0.1]], EquilibriumType::StableFocus),
            ([[0.1, 1.0], [-1.0, 0.1]], EquilibriumType::UnstableFocus),
            ([[0.0, 1.0], [-1.0, 0.0]], EquilibriumType::Center),
        ];
        for (a, expected) in cases {
            assert_eq!(classify(eigenvalues(a)), expected, "{a:?}");
        }
    }

    #[test]
    fn newton_finds_every_root_of_a_cubic_field() {
        // ẋ = y, ẏ = x − x³ − y: saddle at 0, stable foci at ±1.
        let f = |x: [f64; 2]| Some([x[1], x[0] - x[0].powi(3) - x[1]]);
        let starts: Vec<[f64; 2]> = [-1.5, -0.2, 0.1, 1.3].iter().map(|&b| [b, 0.3]).collect();
        let roots = find_all(&f, &starts);
        assert_eq!(roots.len(), 3, "{roots:?}");
        assert!((roots[0].state[0] + 1.0).abs() < 1e-12);
        assert_eq!(roots[1].kind, EquilibriumType::Saddle);
        assert_eq!(roots[2].kind, EquilibriumType::StableFocus);
        assert!(roots.iter().all(|r| r.residual < 1e-10));
    }
}
