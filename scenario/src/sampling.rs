//! Sampled designs of `[sweep.sample]`: Latin hypercube and Monte Carlo, drawn with a
//! small PRNG written here (SplitMix64) so that a seed gives the same values on every
//! machine and with every version of every crate.
//!
//! The stream, in order (documented in docs/STUDIES.md, so a study can be redrawn by
//! hand):
//!
//! * Monte Carlo: for each sample, for each key in the config's order, one uniform
//!   `u` in (0, 1);
//! * Latin hypercube: for each key in order, a permutation of the `count` strata
//!   (Fisher–Yates from the last place down, `j = ⌊r·(i+1)/2⁶⁴⌋` for the 64-bit draw `r`),
//!   then for each sample one uniform jitter; sample `i` gets
//!   `u = (stratum(i) + jitter) / count`.
//!
//! A `u` becomes a value by the distribution's inverse CDF: `uniform = [a, b]` →
//! `a + u·(b − a)`; `normal` → `mean + sd·Φ⁻¹(u)` (Acklam's rational approximation,
//! relative error below 1.2·10⁻⁹), truncated to `[min, max]` by mapping `u` into
//! `[Φ(min), Φ(max)]` first; `list` → item `⌊u·n⌋`. Real values are rounded to 10
//! significant digits, which makes the last-bit differences a platform's `ln` may have
//! vanish and keeps the overrides readable.

/// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit state, one add and a mix per draw.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in the open interval (0, 1): 53 bits, offset by half a step so
    /// that neither end is drawn (the normal's inverse CDF is infinite there).
    pub fn next_open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..n` (`n ≥ 1`), by the multiply-shift of the 64-bit draw.
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// How one key's values are distributed.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    Uniform {
        low: f64,
        high: f64,
    },
    Normal {
        mean: f64,
        sd: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
    /// Items as TOML text (what `--set` takes).
    List(Vec<String>),
}

/// A drawn value: a real, or an item of a list (its TOML text).
#[derive(Debug, Clone, PartialEq)]
pub enum Drawn {
    Real(f64),
    Item(String),
}

impl Drawn {
    /// As `--set` takes it.
    pub fn toml_text(&self) -> String {
        match self {
            Drawn::Real(x) => format!("{x:?}"),
            Drawn::Item(text) => text.clone(),
        }
    }
}

impl Distribution {
    /// The value at `u` in (0, 1).
    pub fn at(&self, u: f64) -> Drawn {
        match self {
            Distribution::Uniform { low, high } => Drawn::Real(round10(low + u * (high - low))),
            Distribution::Normal { mean, sd, min, max } => {
                let lo = min.map_or(0.0, |m| normal_cdf((m - mean) / sd));
                let hi = max.map_or(1.0, |m| normal_cdf((m - mean) / sd));
                let p = (lo + u * (hi - lo)).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
                let mut x = mean + sd * normal_quantile(p);
                // Φ is approximate: the bounds hold whatever its error.
                if let Some(m) = min {
                    x = x.max(*m);
                }
                if let Some(m) = max {
                    x = x.min(*m);
                }
                Drawn::Real(round10(x))
            }
            Distribution::List(items) => {
                let i = ((u * items.len() as f64) as usize).min(items.len() - 1);
                Drawn::Item(items[i].clone())
            }
        }
    }
}

/// The design method of `[sweep.sample]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    LatinHypercube,
    MonteCarlo,
}

impl Method {
    pub const NAMES: [&'static str; 2] = ["latin_hypercube", "monte_carlo"];

    pub fn parse(name: &str) -> Option<Method> {
        match name {
            "latin_hypercube" => Some(Method::LatinHypercube),
            "monte_carlo" => Some(Method::MonteCarlo),
            _ => None,
        }
    }
}

/// The `u` of every sample (outer) and key (inner), in (0, 1).
pub fn unit_design(method: Method, count: usize, keys: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    let mut u = vec![vec![0.0; keys]; count];
    match method {
        Method::MonteCarlo => {
            for row in &mut u {
                for x in row.iter_mut() {
                    *x = rng.next_open01();
                }
            }
        }
        Method::LatinHypercube => {
            for k in 0..keys {
                let mut strata: Vec<usize> = (0..count).collect();
                for i in (1..count).rev() {
                    let j = rng.below(i + 1);
                    strata.swap(i, j);
                }
                for (i, row) in u.iter_mut().enumerate() {
                    let jitter = rng.next_open01();
                    row[k] = (strata[i] as f64 + jitter) / count as f64;
                }
            }
        }
    }
    u
}

/// Every sample's values, key by key in the order of `keys`.
pub fn draw(method: Method, count: usize, seed: u64, keys: &[Distribution]) -> Vec<Vec<Drawn>> {
    unit_design(method, count, keys.len(), seed)
        .into_iter()
        .map(|row| row.iter().zip(keys).map(|(u, d)| d.at(*u)).collect())
        .collect()
}

/// `x` to 10 significant digits (Rust's formatting rounds correctly, so this is exact
/// everywhere).
fn round10(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    format!("{x:.9e}").parse().unwrap_or(x)
}

/// Φ⁻¹(p) for p in (0, 1): P. J. Acklam's rational approximation (relative error
/// < 1.15·10⁻⁹).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Φ(z), by the complementary error function of Numerical Recipes' `erfcc` (relative
/// error < 1.2·10⁻⁷): enough to place a truncated normal's bounds.
pub fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x);
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if z >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_stream() {
        // The first outputs of the reference implementation for seed 1234567.
        let mut rng = SplitMix64::new(1_234_567);
        let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
        assert_eq!(
            first,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423
            ]
        );
    }

    #[test]
    fn the_normal_quantile_and_cdf_agree_with_tables() {
        assert_eq!(normal_quantile(0.5), 0.0);
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((normal_quantile(0.001) + 3.090_232_306).abs() < 1e-8);
        assert!((normal_quantile(0.9) - 1.281_551_566).abs() < 1e-8);
        assert!((normal_cdf(1.959_963_985) - 0.975).abs() < 1e-7);
        assert!((normal_cdf(-1.0) - 0.158_655_254).abs() < 1e-7);
        for p in [1e-6, 0.01, 0.2, 0.6, 0.99] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 2e-7 * p.max(1e-2));
        }
    }

    #[test]
    fn a_seed_gives_the_same_design_and_another_seed_another() {
        let keys = [
            Distribution::Uniform {
                low: 1.0,
                high: 3.0,
            },
            Distribution::Normal {
                mean: 0.8,
                sd: 0.1,
                min: None,
                max: None,
            },
            Distribution::List(vec!["\"s1\"".into(), "\"s2\"".into()]),
        ];
        for method in [Method::LatinHypercube, Method::MonteCarlo] {
            let a = draw(method, 20, 7, &keys);
            assert_eq!(a, draw(method, 20, 7, &keys));
            assert_ne!(a, draw(method, 20, 8, &keys));
        }
    }

    #[test]
    fn every_latin_hypercube_stratum_holds_one_sample_per_key() {
        for (count, keys, seed) in [(1, 1, 0), (7, 3, 1), (50, 4, 99)] {
            let u = unit_design(Method::LatinHypercube, count, keys, seed);
            for k in 0..keys {
                let mut strata: Vec<usize> = u
                    .iter()
                    .map(|row| (row[k] * count as f64) as usize)
                    .collect();
                strata.sort_unstable();
                assert_eq!(strata, (0..count).collect::<Vec<_>>(), "key {k}");
            }
        }
    }

    #[test]
    fn a_monte_carlo_normal_has_its_mean_and_sd() {
        let normal = [Distribution::Normal {
            mean: 0.8,
            sd: 0.1,
            min: None,
            max: None,
        }];
        let n = 20_000;
        let x: Vec<f64> = draw(Method::MonteCarlo, n, 42, &normal)
            .into_iter()
            .map(|row| match row[0] {
                Drawn::Real(x) => x,
                Drawn::Item(_) => unreachable!("a normal draws reals"),
            })
            .collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // 5 standard errors of the mean, and of the sd.
        assert!((mean - 0.8).abs() < 5.0 * 0.1 / (n as f64).sqrt(), "{mean}");
        assert!(
            (sd - 0.1).abs() < 5.0 * 0.1 / (2.0 * n as f64).sqrt(),
            "{sd}"
        );
    }

    #[test]
    fn a_truncated_normal_stays_within_its_bounds_and_uniforms_within_theirs() {
        let keys = [
            Distribution::Normal {
                mean: 0.8,
                sd: 0.3,
                min: Some(0.6),
                max: Some(1.0),
            },
            Distribution::Uniform {
                low: -2.0,
                high: -1.0,
            },
        ];
        for row in draw(Method::MonteCarlo, 2000, 3, &keys) {
            let [Drawn::Real(a), Drawn::Real(b)] = row[..] else {
                panic!("reals expected");
            };
            assert!((0.6..=1.0).contains(&a), "{a}");
            assert!((-2.0..=-1.0).contains(&b), "{b}");
        }
    }

    #[test]
    fn list_items_are_drawn_evenly_by_a_latin_hypercube() {
        let list = [Distribution::List(vec!["1".into(), "2".into()])];
        let rows = draw(Method::LatinHypercube, 10, 5, &list);
        let ones = rows
            .iter()
            .filter(|r| r[0] == Drawn::Item("1".into()))
            .count();
        assert_eq!(ones, 5);
    }
}
