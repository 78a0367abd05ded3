//! Latency statistics that stream: a run of any length records each duration into a
//! fixed-size histogram (HdrHistogram, three significant digits), so memory stays flat
//! whether a run has a thousand steps or a hundred million.

use std::time::Duration;

use hdrhistogram::Histogram as Hdr;
use serde::{Deserialize, Serialize};

/// Percentiles of a set of durations, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Percentiles {
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub p9999_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
}

/// Counts per power-of-two bucket of microseconds: bucket `i` holds `[2^(i-1), 2^i)` µs
/// (bucket 0: below 1 µs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Histogram {
    /// `(upper bound [µs], count)` for every bucket up to the largest sample's.
    pub buckets: Vec<(f64, u64)>,
}

/// Largest duration recorded exactly [ns]; longer ones are recorded as this (an hour).
const LONGEST_NS: u64 = 3_600_000_000_000;

/// Records durations one by one in constant memory.
#[derive(Debug, Clone)]
pub struct LatencyRecorder {
    hdr: Hdr<u64>,
    /// Exact counts per power-of-two microsecond bucket.
    buckets: [u64; 64],
    max_ns: u64,
    min_ns: u64,
    sum_ns: u128,
}

impl Default for LatencyRecorder {
    fn default() -> Self {
        LatencyRecorder::new()
    }
}

impl LatencyRecorder {
    pub fn new() -> Self {
        LatencyRecorder {
            // 1 ns to an hour at three significant digits: about 25 kB, whatever the run.
            hdr: Hdr::new_with_bounds(1, LONGEST_NS, 3).expect("valid histogram bounds"),
            buckets: [0; 64],
            max_ns: 0,
            min_ns: u64::MAX,
            sum_ns: 0,
        }
    }

    pub fn record(&mut self, d: Duration) {
        self.record_ns(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    }

    pub fn record_ns(&mut self, ns: u64) {
        let clamped = ns.clamp(1, LONGEST_NS);
        // Saturating: the bounds above make a failure impossible.
        let _ = self.hdr.record(clamped);
        self.max_ns = self.max_ns.max(ns);
        self.min_ns = self.min_ns.min(ns);
        self.sum_ns += u128::from(ns);
        let us = ns / 1000;
        let bucket = if us == 0 {
            0
        } else {
            (u64::BITS - us.leading_zeros()) as usize
        };
        self.buckets[bucket.min(63)] += 1;
    }

    /// Adds every duration `other` recorded.
    pub fn merge(&mut self, other: &LatencyRecorder) {
        let _ = self.hdr.add(&other.hdr);
        for (mine, theirs) in self.buckets.iter_mut().zip(&other.buckets) {
            *mine += theirs;
        }
        self.max_ns = self.max_ns.max(other.max_ns);
        self.min_ns = self.min_ns.min(other.min_ns);
        self.sum_ns += other.sum_ns;
    }

    pub fn count(&self) -> u64 {
        self.hdr.len()
    }

    /// The value at quantile `q` (0 to 1) [µs], to three significant digits.
    pub fn quantile_us(&self, q: f64) -> f64 {
        self.hdr.value_at_quantile(q) as f64 / 1e3
    }

    /// The smallest duration recorded [µs] (0 before any).
    pub fn min_us(&self) -> f64 {
        if self.count() == 0 {
            0.0
        } else {
            self.min_ns as f64 / 1e3
        }
    }

    pub fn percentiles(&self) -> Percentiles {
        let n = self.count();
        if n == 0 {
            return Percentiles::default();
        }
        let at = |q: f64| self.hdr.value_at_quantile(q) as f64 / 1e3;
        Percentiles {
            count: n,
            p50_us: at(0.50),
            p90_us: at(0.90),
            p99_us: at(0.99),
            p999_us: at(0.999),
            p9999_us: at(0.9999),
            max_us: self.max_ns as f64 / 1e3,
            mean_us: self.sum_ns as f64 / n as f64 / 1e3,
        }
    }

    pub fn histogram(&self) -> Histogram {
        let last = self.buckets.iter().rposition(|&n| n > 0);
        Histogram {
            buckets: match last {
                None => Vec::new(),
                Some(last) => self.buckets[..=last]
                    .iter()
                    .enumerate()
                    .map(|(i, &n)| (2f64.powi(i as i32), n))
                    .collect(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recorder(us: &[f64]) -> LatencyRecorder {
        let mut r = LatencyRecorder::new();
        for x in us {
            r.record(Duration::from_secs_f64(x * 1e-6));
        }
        r
    }

    #[test]
    fn power_of_two_buckets() {
        let h = recorder(&[0.5, 1.0, 1.5, 3.0, 100.0]).histogram();
        assert_eq!(h.buckets[0], (1.0, 1));
        assert_eq!(h.buckets[1], (2.0, 2));
        assert_eq!(h.buckets[2], (4.0, 1));
        assert_eq!(h.buckets.last(), Some(&(128.0, 1)));
        assert_eq!(h.buckets.iter().map(|b| b.1).sum::<u64>(), 5);
    }

    #[test]
    fn percentiles_to_three_digits() {
        let us: Vec<f64> = (1..=100).map(f64::from).collect();
        let p = recorder(&us).percentiles();
        assert!((p.p50_us - 50.0).abs() < 0.05, "{p:?}");
        assert!((p.p99_us - 99.0).abs() < 0.1, "{p:?}");
        assert_eq!(p.max_us, 100.0);
        assert_eq!(p.count, 100);
        assert!((p.mean_us - 50.5).abs() < 1e-9);
    }
}
