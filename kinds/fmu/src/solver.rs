//! The integrators the bench runs a Model Exchange FMU with: forward Euler and classic
//! Runge–Kutta 4 with a fixed step, and Dormand–Prince 5(4) with an adaptive step
//! (error per step ≤ `atol + rtol·|x|`, RMS norm, Hairer's controller), each with a
//! continuous extension over its last step, which the event location interpolates.
//!
//! Pure Rust on slices; the model is whatever implements [`Rhs`]. Every method ends a
//! step with the derivative at its end (Euler and RK4 evaluate it, Dormand–Prince has it
//! as its seventh stage), so the next step starts without an extra evaluation and the
//! model was last evaluated at the step's end.

/// The model: `dx = f(t, x)`.
pub trait Rhs {
    type Error;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
}

/// An integration method and its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Forward Euler, `substeps` equal steps per communication step.
    Euler { substeps: u32 },
    /// Classic fourth-order Runge–Kutta, `substeps` equal steps per communication step.
    Rk4 { substeps: u32 },
    /// Dormand–Prince 5(4), adaptive.
    Dopri5 { rtol: f64, atol: f64 },
}

impl Method {
    /// The fixed steps per communication step, `None` for an adaptive method.
    pub fn substeps(&self) -> Option<u32> {
        match *self {
            Method::Euler { substeps } | Method::Rk4 { substeps } => Some(substeps),
            Method::Dopri5 { .. } => None,
        }
    }
}

/// Why a step failed.
#[derive(Debug, thiserror::Error)]
pub enum SolverError<E: std::error::Error + 'static> {
    /// The model's evaluation failed.
    #[error(transparent)]
    Model(E),
    /// The adaptive step fell below what time can resolve.
    #[error(
        "dopri5: the step size fell to {h:e} s at t = {t} s (rtol = {rtol:e}, atol = {atol:e}): \
         the solution is too stiff or not smooth there (a missed event?)"
    )]
    StepTooSmall {
        t: f64,
        h: f64,
        rtol: f64,
        atol: f64,
    },
}

/// The most rejections of one adaptive step before it is given up: the step shrinks at
/// least fivefold each time, so 60 is below any resolvable step.
const MAX_REJECTIONS: u32 = 60;

// Dormand–Prince 5(4): nodes, stages, the error weights (5th − 4th order) and the
// continuous extension's weights (Hairer, Nørsett & Wanner, DOPRI5's `contd5`).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// How the last step is interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dense {
    /// Cubic Hermite through both ends and their derivatives (Euler, RK4).
    Hermite,
    /// Dormand–Prince's own fourth-order extension.
    Dopri,
}

/// An integrator for `n` states, its work space, and the interpolant of its last step.
#[derive(Debug, Clone)]
pub struct Integrator {
    method: Method,
    /// Stages k1..k7 (k1 is the derivative at the step's start).
    k: [Vec<f64>; 7],
    stage: Vec<f64>,
    /// The last step: [t0, t1], x0, f0, x1, f1 (Hermite) or Dopri's five rows.
    t0: f64,
    t1: f64,
    rows: [Vec<f64>; 5],
    dense: Dense,
    /// The adaptive step to try next (kept across communication steps).
    next_h: Option<f64>,
    /// Counters since the start, for the summary of a run.
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

impl Integrator {
    pub fn new(method: Method, n: usize) -> Integrator {
        Integrator {
            method,
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
            t0: 0.0,
            t1: 0.0,
            rows: std::array::from_fn(|_| vec![0.0; n]),
            dense: Dense::Hermite,
            next_h: None,
            accepted: 0,
            rejected: 0,
            evaluations: 0,
        }
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// One step from `t` with states `x` and their derivatives `f` (at `t`), to `t_end`
    /// for a fixed method, to at most `t_end` for the adaptive one. On return `x` and `f`
    /// hold the values at the returned time, and the model was last evaluated there.
    pub fn step<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &mut [f64],
        f: &mut [f64],
        t_end: f64,
    ) -> Result<f64, SolverError<R::Error>>
    where
        R::Error: std::error::Error + 'static,
    {
        if x.is_empty() {
            // Nothing to integrate: to the end at once (the model sees the time).
            self.eval(rhs, t_end, x, 0)?;
            self.t0 = t;
            self.t1 = t_end;
            self.accepted += 1;
            return Ok(t_end);
        }
        let t1 = match self.method {
            Method::Euler { .. } => self.euler(rhs, t, x, f, t_end)?,
            Method::Rk4 { .. } => self.rk4(rhs, t, x, f, t_end)?,
            Method::Dopri5 { rtol, atol } => self.dopri5(rhs, t, x, f, t_end, rtol, atol)?,
        };
        self.accepted += 1;
        Ok(t1)
    }

    /// The adaptive method's step size is chosen again (after an event, whose jump the
    /// last step's size says nothing about, and at the start).
    pub fn restart(&mut self) {
        self.next_h = None;
    }

    /// The last step's `[t0, t1]`.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }

    /// The states at `t` within the last step, from its continuous extension.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        let theta = if h > 0.0 {
            ((t - self.t0) / h).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let s = 1.0 - theta;
        let [r0, r1, r2, r3, r4] = &self.rows;
        match self.dense {
            Dense::Hermite => {
                // r0 = x0, r1 = f0, r2 = x1, r3 = f1.
                let h00 = (1.0 + 2.0 * theta) * s * s;
                let h10 = theta * s * s;
                let h01 = theta * theta * (3.0 - 2.0 * theta);
                let h11 = -theta * theta * s;
                for (i, o) in out.iter_mut().enumerate() {
                    *o = h00 * r0[i] + h10 * h * r1[i] + h01 * r2[i] + h11 * h * r3[i];
                }
            }
            Dense::Dopri => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = r0[i] + theta * (r1[i] + s * (r2[i] + theta * (r3[i] + s * r4[i])));
                }
            }
        }
    }

    fn eval<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        which: usize,
    ) -> Result<(), SolverError<R::Error>>
    where
        R::Error: std::error::Error + 'static,
    {
        self.evaluations += 1;
        rhs.derivatives(t, x, &mut self.k[which])
            .map_err(SolverError::Model)
    }

    /// Keeps the ends of a step for Hermite interpolation.
    fn keep_hermite(&mut self, t0: f64, t1: f64, x0: &[f64], f0: &[f64], x1: &[f64], f1: &[f64]) {
        self.t0 = t0;
        self.t1 = t1;
        self.dense = Dense::Hermite;
        self.rows[0].copy_from_slice(x0);
        self.rows[1].copy_from_slice(f0);
        self.rows[2].copy_from_slice(x1);
        self.rows[3].copy_from_slice(f1);
    }

    fn euler<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &mut [f64],
        f: &mut [f64],
        t_end: f64,
    ) -> Result<f64, SolverError<R::Error>>
    where
        R::Error: std::error::Error + 'static,
    {
        let h = t_end - t;
        let x0 = x.to_vec();
        for (xi, fi) in x.iter_mut().zip(f.iter()) {
            *xi += h * fi;
        }
        self.eval(rhs, t_end, x, 0)?;
        let f0 = f.to_vec();
        f.copy_from_slice(&self.k[0]);
        self.keep_hermite(t, t_end, &x0, &f0, x, f);
        Ok(t_end)
    }

    fn rk4<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &mut [f64],
        f: &mut [f64],
        t_end: f64,
    ) -> Result<f64, SolverError<R::Error>>
    where
        R::Error: std::error::Error + 'static,
    {
        let h = t_end - t;
        let half = t + 0.5 * h;
        let mut stage = std::mem::take(&mut self.stage);
        let result = (|| {
            for (s, (xi, fi)) in stage.iter_mut().zip(x.iter().zip(f.iter())) {
                *s = xi + 0.5 * h * fi;
            }
            self.eval(rhs, half, &stage, 1)?;
            for (s, (xi, ki)) in stage.iter_mut().zip(x.iter().zip(&self.k[1])) {
                *s = xi + 0.5 * h * ki;
            }
            self.eval(rhs, half, &stage, 2)?;
            for (s, (xi, ki)) in stage.iter_mut().zip(x.iter().zip(&self.k[2])) {
                *s = xi + h * ki;
            }
            self.eval(rhs, t_end, &stage, 3)?;
            let x0 = x.to_vec();
            for i in 0..x.len() {
                x[i] += h / 6.0 * (f[i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
            }
            self.eval(rhs, t_end, x, 0)?;
            let f0 = f.to_vec();
            f.copy_from_slice(&self.k[0]);
            self.keep_hermite(t, t_end, &x0, &f0, x, f);
            Ok(t_end)
        })();
        self.stage = stage;
        result
    }

    #[allow(clippy::too_many_arguments)]
    fn dopri5<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &mut [f64],
        f: &mut [f64],
        t_end: f64,
        rtol: f64,
        atol: f64,
    ) -> Result<f64, SolverError<R::Error>>
    where
        R::Error: std::error::Error + 'static,
    {
        let span = t_end - t;
        let n = x.len();
        let mut h = self
            .next_h
            .unwrap_or_else(|| initial_step(x, f, span, rtol, atol));
        let mut stage = std::mem::take(&mut self.stage);
        let mut y1 = vec![0.0; n];
        let mut rejections = 0;
        let result = loop {
            // Take the rest of the span when it is within 10 % of a step.
            if h >= span || span - h < 0.1 * h {
                h = span;
            }
            let tiny = 16.0 * f64::EPSILON * t.abs().max(t_end.abs()).max(1.0);
            if h < tiny && h < span {
                break Err(SolverError::StepTooSmall { t, h, rtol, atol });
            }
            let t1 = if h == span { t_end } else { t + h };
            self.k[0].copy_from_slice(f);
            let attempt = (|| {
                let combine = |stage: &mut [f64], k: &[Vec<f64>; 7], a: &[(usize, f64)]| {
                    for i in 0..n {
                        let mut sum = 0.0;
                        for &(j, aj) in a {
                            sum += aj * k[j][i];
                        }
                        stage[i] = x[i] + h * sum;
                    }
                };
                combine(&mut stage, &self.k, &[(0, A21)]);
                self.eval(rhs, t + C2 * h, &stage, 1)?;
                combine(&mut stage, &self.k, &[(0, A31), (1, A32)]);
                self.eval(rhs, t + C3 * h, &stage, 2)?;
                combine(&mut stage, &self.k, &[(0, A41), (1, A42), (2, A43)]);
                self.eval(rhs, t + C4 * h, &stage, 3)?;
                combine(
                    &mut stage,
                    &self.k,
                    &[(0, A51), (1, A52), (2, A53), (3, A54)],
                );
                self.eval(rhs, t + C5 * h, &stage, 4)?;
                combine(
                    &mut stage,
                    &self.k,
                    &[(0, A61), (1, A62), (2, A63), (3, A64), (4, A65)],
                );
                self.eval(rhs, t1, &stage, 5)?;
                combine(
                    &mut y1,
                    &self.k,
                    &[(0, A71), (2, A73), (3, A74), (4, A75), (5, A76)],
                );
                self.eval(rhs, t1, &y1, 6)?;
                Ok::<(), SolverError<R::Error>>(())
            })();
            if let Err(e) = attempt {
                break Err(e);
            }
            let k = &self.k;
            let mut sum = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * k[0][i]
                        + E3 * k[2][i]
                        + E4 * k[3][i]
                        + E5 * k[4][i]
                        + E6 * k[5][i]
                        + E7 * k[6][i]);
                let scale = atol + rtol * x[i].abs().max(y1[i].abs());
                sum += (e / scale) * (e / scale);
            }
            let error = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
            let finite = error.is_finite() && y1.iter().all(|v| v.is_finite());
            if finite && error <= 1.0 {
                // Accepted: the continuous extension, then the step's end.
                self.t0 = t;
                self.t1 = t1;
                self.dense = Dense::Dopri;
                for i in 0..n {
                    let diff = y1[i] - x[i];
                    let bspl = h * k[0][i] - diff;
                    self.rows[0][i] = x[i];
                    self.rows[1][i] = diff;
                    self.rows[2][i] = bspl;
                    self.rows[3][i] = diff - h * k[6][i] - bspl;
                    self.rows[4][i] = h
                        * (D1 * k[0][i]
                            + D3 * k[2][i]
                            + D4 * k[3][i]
                            + D5 * k[4][i]
                            + D6 * k[5][i]
                            + D7 * k[6][i]);
                }
                x.copy_from_slice(&y1);
                f.copy_from_slice(&k[6]);
                let factor = if error == 0.0 {
                    5.0
                } else {
                    (0.9 * error.powf(-0.2)).clamp(0.2, 5.0)
                };
                // A step cut short by the span's end does not shrink the next one.
                let proposed = h * factor;
                self.next_h = Some(match self.next_h {
                    Some(previous) if h == span && h < previous => previous.max(proposed),
                    _ => proposed,
                });
                break Ok(t1);
            }
            self.rejected += 1;
            rejections += 1;
            if rejections > MAX_REJECTIONS {
                break Err(SolverError::StepTooSmall { t, h, rtol, atol });
            }
            h *= if finite {
                (0.9 * error.powf(-0.2)).clamp(0.2, 1.0)
            } else {
                0.2
            };
            self.next_h = Some(h);
        };
        self.stage = stage;
        result
    }
}

/// A first step for the adaptive method (Hairer's heuristic, without its extra
/// evaluation): a hundredth of the states' scale over their rate, within the span.
fn initial_step(x: &[f64], f: &[f64], span: f64, rtol: f64, atol: f64) -> f64 {
    let n = x.len().max(1) as f64;
    let norm = |v: &[f64]| {
        let sum: f64 = v
            .iter()
            .zip(x)
            .map(|(vi, xi)| {
                let s = vi / (atol + rtol * xi.abs());
                s * s
            })
            .sum();
        (sum / n).sqrt()
    };
    let (d0, d1) = (norm(x), norm(f));
    let h = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h.min(span).max(span * 1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// dx/dt = A x for a small matrix, with a count of evaluations.
    struct Linear {
        a: Vec<Vec<f64>>,
    }

    #[derive(Debug)]
    struct Never;
    impl std::fmt::Display for Never {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("never")
        }
    }
    impl std::error::Error for Never {}

    impl Rhs for Linear {
        type Error = Never;
        fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Never> {
            for (i, d) in dx.iter_mut().enumerate() {
                *d = self.a[i].iter().zip(x).map(|(a, x)| a * x).sum();
            }
            Ok(())
        }
    }

    fn decay() -> Linear {
        Linear {
            a: vec![vec![-1.0]],
        }
    }

    /// Integrates x' = −x from 1 over [0, 1] in `steps` steps of `method`.
    fn decay_error(method: Method, steps: u32) -> f64 {
        let mut rhs = decay();
        let mut integrator = Integrator::new(method, 1);
        let (mut x, mut f) = (vec![1.0], vec![-1.0]);
        let mut t = 0.0;
        for k in 1..=steps {
            let t_end = f64::from(k) / f64::from(steps);
            while t < t_end {
                t = integrator.step(&mut rhs, t, &mut x, &mut f, t_end).unwrap();
            }
        }
        (x[0] - (-1.0f64).exp()).abs()
    }

    #[test]
    fn euler_and_rk4_converge_at_their_orders() {
        let euler = decay_error(Method::Euler { substeps: 1 }, 100)
            / decay_error(Method::Euler { substeps: 1 }, 200);
        assert!((euler - 2.0).abs() < 0.05, "Euler: error ratio {euler}");
        let rk4 = decay_error(Method::Rk4 { substeps: 1 }, 10)
            / decay_error(Method::Rk4 { substeps: 1 }, 20);
        assert!((rk4 - 16.0).abs() < 1.0, "RK4: error ratio {rk4}");
        assert!(decay_error(Method::Rk4 { substeps: 1 }, 10) < 5e-7);
    }

    #[test]
    fn dopri5_meets_its_tolerance_on_an_oscillator() {
        // x'' = −x: x = cos t, v = −sin t over ten periods.
        let mut rhs = Linear {
            a: vec![vec![0.0, 1.0], vec![-1.0, 0.0]],
        };
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let mut integrator = Integrator::new(
                Method::Dopri5 {
                    rtol,
                    atol: rtol * 1e-3,
                },
                2,
            );
            let (mut x, mut f) = (vec![1.0, 0.0], vec![0.0, -1.0]);
            let mut t = 0.0;
            let t_end = 20.0 * std::f64::consts::PI;
            while t < t_end {
                t = integrator.step(&mut rhs, t, &mut x, &mut f, t_end).unwrap();
            }
            assert_eq!(t, t_end);
            let error = (x[0] - 1.0).abs().max(x[1].abs());
            // A global error of a few hundred local tolerances over 10 periods.
            assert!(error < 1000.0 * rtol, "rtol {rtol}: error {error}");
            assert!(integrator.accepted < 20_000, "{}", integrator.accepted);
        }
    }

    #[test]
    fn the_continuous_extensions_are_of_their_order() {
        // x' = x from 1: the midpoint of one step of 0.1 against e^0.05.
        let mut rhs = Linear { a: vec![vec![1.0]] };
        let exact = 0.05f64.exp();
        for (method, bound) in [
            (Method::Rk4 { substeps: 1 }, 1e-6),
            (
                Method::Dopri5 {
                    rtol: 1e-3,
                    atol: 1e-3,
                },
                1e-7,
            ),
        ] {
            let mut integrator = Integrator::new(method, 1);
            let (mut x, mut f) = (vec![1.0], vec![1.0]);
            // Force one step of exactly 0.1 for the adaptive one too.
            integrator.next_h = Some(0.1);
            let t = integrator.step(&mut rhs, 0.0, &mut x, &mut f, 0.1).unwrap();
            assert_eq!(t, 0.1, "{method:?}");
            let mut mid = [0.0];
            integrator.interpolate(0.05, &mut mid);
            let error = (mid[0] - exact).abs();
            assert!(error < bound, "{method:?}: {error}");
            // Both ends are the step's own values.
            integrator.interpolate(0.0, &mut mid);
            assert_eq!(mid[0], 1.0);
            integrator.interpolate(0.1, &mut mid);
            assert!((mid[0] - x[0]).abs() < 1e-15, "{method:?}");
        }
    }

    #[test]
    fn hermite_interpolation_is_exact_for_a_falling_ball() {
        // h' = v, v' = −g: quadratic in t, which RK4 and the cubic Hermite reproduce.
        let mut rhs = FallingBall;
        let mut integrator = Integrator::new(Method::Rk4 { substeps: 1 }, 2);
        let (mut x, mut f) = (vec![1.0, 0.0], vec![0.0, -9.81]);
        integrator.step(&mut rhs, 0.0, &mut x, &mut f, 0.5).unwrap();
        let mut at = [0.0; 2];
        integrator.interpolate(0.3, &mut at);
        assert!((at[0] - (1.0 - 0.5 * 9.81 * 0.09)).abs() < 1e-14, "{at:?}");
        assert!((at[1] + 9.81 * 0.3).abs() < 1e-14, "{at:?}");
    }

    struct FallingBall;
    impl Rhs for FallingBall {
        type Error = Never;
        fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Never> {
            dx[0] = x[1];
            dx[1] = -9.81;
            Ok(())
        }
    }

    #[test]
    fn a_model_without_states_steps_to_the_end() {
        let mut rhs = Linear { a: vec![] };
        let mut integrator = Integrator::new(
            Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-9,
            },
            0,
        );
        let (mut x, mut f) = (vec![], vec![]);
        let mut t = 0.0;
        let mut steps = 0;
        while t < 1.0 {
            t = integrator.step(&mut rhs, t, &mut x, &mut f, 1.0).unwrap();
            steps += 1;
        }
        assert_eq!(steps, 1);
    }

    #[test]
    fn a_model_that_blows_up_is_an_error_not_a_hang() {
        // NaN derivatives: every attempt is rejected until the step is too small.
        struct Nan;
        impl Rhs for Nan {
            type Error = Never;
            fn derivatives(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), Never> {
                dx[0] = f64::NAN;
                Ok(())
            }
        }
        let mut integrator = Integrator::new(
            Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-9,
            },
            1,
        );
        let (mut x, mut f) = (vec![1.0], vec![0.0]);
        match integrator.step(&mut Nan, 0.0, &mut x, &mut f, 1.0) {
            Err(SolverError::StepTooSmall { .. }) => {}
            other => panic!("{other:?}"),
        }
    }
}
