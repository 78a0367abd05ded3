//! Fixed-step integration of a plant's state over one communication step.

use nalgebra::SVector;

/// One classic fourth-order Runge–Kutta step of `dx/dt = f(x)` over `h` (inputs held).
pub fn rk4_step<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (h / 2.0)));
    let k3 = f(&(x + k2 * (h / 2.0)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// `substeps` RK4 steps of `h / substeps` each.
pub fn rk4<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    substeps: usize,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let dt = h / substeps as f64;
    (0..substeps).fold(*x, |x, _| rk4_step(&x, dt, &f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn exponential_decay_is_fourth_order() {
        let exact = (-1.0f64).exp();
        let error = |n: usize| {
            let x = rk4(&Vector1::new(1.0), 1.0, n, |x| -x);
            (x[0] - exact).abs()
        };
        let ratio = error(10) / error(20);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }
}
