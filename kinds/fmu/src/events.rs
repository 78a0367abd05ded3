//! State events: an event indicator that changes its domain over a step (FMI: `z > 0`
//! against `z ≤ 0`), located by the Illinois variant of regula falsi on the indicators
//! evaluated along the step's continuous extension.
//!
//! The crossing is bracketed to [`tolerance`] and the event placed at the bracket's right
//! end, where the indicator has crossed (so that the FMU, in Event Mode there, sees it).

/// The width the bracket of a state event is narrowed to: 1e-10 s, relative beyond
/// `|t| = 1 s` (1e-10·|t|), which stays above the spacing of doubles there.
pub fn tolerance(t: f64) -> f64 {
    1e-10 * t.abs().max(1.0)
}

/// The most indicator evaluations to locate one event; Illinois converges in far fewer,
/// and bisection alone would need 64 to go from any step to a double's resolution.
pub const MAX_ITERATIONS: u32 = 200;

/// Whether any indicator changed its domain from `before` to `after`.
pub fn crossed(before: &[f64], after: &[f64]) -> bool {
    before
        .iter()
        .zip(after)
        .any(|(&a, &b)| (a > 0.0) != (b > 0.0))
}

/// Where a crossing is: `t` (the bracket's right end) and the indicators there.
#[derive(Debug, Clone, PartialEq)]
pub struct Located {
    pub t: f64,
    pub indicators: Vec<f64>,
    /// Evaluations it took.
    pub iterations: u32,
}

/// Locates the first crossing in `[t_a, t_b]`, where the indicators go from `z_a` to
/// `z_b` with at least one crossing; `evaluate(t, z)` gives the indicators at `t`.
pub fn locate<E>(
    t_a: f64,
    z_a: &[f64],
    t_b: f64,
    z_b: &[f64],
    mut evaluate: impl FnMut(f64, &mut [f64]) -> Result<(), E>,
) -> Result<Located, E> {
    let tolerance = tolerance(t_b);
    let (mut left, mut right) = (t_a, t_b);
    let (mut z_left, mut z_right) = (z_a.to_vec(), z_b.to_vec());
    // The values the secant is drawn through: the indicators, halved at an end that
    // stays twice in a row (Illinois); their signs are the indicators'.
    let (mut s_left, mut s_right) = (z_left.clone(), z_right.clone());
    let mut z = vec![0.0; z_a.len()];
    let mut kept: Option<bool> = None; // Some(true): the left end stayed last time.
                                       // How many times in a row the same end stayed: at three (an indicator flat at 0,
                                       // where halving does not move the secant), bisection.
    let mut same_end = 0;
    let mut iterations = 0;
    while right - left > tolerance && iterations < MAX_ITERATIONS {
        let width = right - left;
        // The earliest secant root among the crossing indicators.
        let mut trial = right;
        for i in 0..z.len() {
            if (z_left[i] > 0.0) != (z_right[i] > 0.0) {
                let denominator = s_left[i] - s_right[i];
                if denominator != 0.0 {
                    trial = trial.min(left + width * s_left[i] / denominator);
                }
            }
        }
        // Inside the bracket by at least a tenth of the tolerance, else bisection.
        let margin = 0.1 * tolerance;
        if same_end >= 3 {
            trial = left + 0.5 * width;
            same_end = 0;
        } else if !(trial.is_finite() && trial > left + margin && trial < right - margin) {
            trial = if trial.is_finite() && trial <= left + margin {
                left + margin.min(0.5 * width)
            } else if trial.is_finite() && trial >= right - margin {
                right - margin.min(0.5 * width)
            } else {
                left + 0.5 * width
            };
        }
        evaluate(trial, &mut z)?;
        iterations += 1;
        if crossed(&z_left, &z) {
            right = trial;
            z_right.copy_from_slice(&z);
            s_right.copy_from_slice(&z);
            if kept == Some(true) {
                s_left.iter_mut().for_each(|s| *s *= 0.5);
                same_end += 1;
            } else {
                same_end = 1;
            }
            kept = Some(true);
        } else {
            left = trial;
            z_left.copy_from_slice(&z);
            s_left.copy_from_slice(&z);
            if kept == Some(false) {
                s_right.iter_mut().for_each(|s| *s *= 0.5);
                same_end += 1;
            } else {
                same_end = 1;
            }
            kept = Some(false);
        }
    }
    Ok(Located {
        t: right,
        indicators: z_right,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn find(
        t_a: f64,
        t_b: f64,
        f: impl Fn(f64) -> Vec<f64>,
    ) -> Result<Located, std::convert::Infallible> {
        locate(t_a, &f(t_a), t_b, &f(t_b), |t, z| {
            z.copy_from_slice(&f(t));
            Ok(())
        })
    }

    #[test]
    fn a_falling_ball_is_found_where_it_lands_to_the_tolerance() {
        // h(t) = 1 − g t²/2 lands at sqrt(2/g).
        let g = 9.81;
        let exact = (2.0f64 / g).sqrt();
        let located = find(0.4, 0.5, |t| vec![1.0 - 0.5 * g * t * t]).unwrap();
        assert!(located.t >= exact, "the right end: {} < {exact}", located.t);
        assert!(located.t - exact <= tolerance(0.5), "{}", located.t - exact);
        assert!(located.indicators[0] <= 0.0);
        assert!(located.iterations < 20, "{}", located.iterations);
    }

    #[test]
    fn the_earliest_of_several_crossings_is_found() {
        let located = find(0.0, 1.0, |t| vec![t - 0.7, 0.3 - t, 1.0]).unwrap();
        assert!((located.t - 0.3).abs() <= tolerance(1.0), "{}", located.t);
    }

    #[test]
    fn a_flat_or_a_jumping_indicator_is_bisected_within_the_bound() {
        // A step function: the secant gives nothing useful, bisection gets there.
        let located = find(0.0, 1.0, |t| vec![if t < 0.123456 { 1.0 } else { -1.0 }]).unwrap();
        assert!((located.t - 0.123456).abs() <= tolerance(1.0));
        assert!(located.iterations <= MAX_ITERATIONS);
        // An indicator that is exactly 0 past the crossing (z ≤ 0 is one domain).
        let located = find(0.0, 2.0, |t| vec![(1.0 - t).max(0.0)]).unwrap();
        assert!((located.t - 1.0).abs() <= tolerance(2.0), "{}", located.t);
    }

    #[test]
    fn domains_are_z_above_zero_and_z_at_or_below() {
        assert!(crossed(&[1.0], &[0.0]));
        assert!(crossed(&[0.0], &[1e-300]));
        assert!(!crossed(&[0.0], &[-1.0]));
        assert!(!crossed(&[], &[]));
    }
}
