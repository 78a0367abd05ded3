//! `--shard I/N`: the slice of a campaign's cases, or of a sweep's variants, one job of N
//! runs (the same rule for both, so that a CI matrix cuts either the same way).

use serde::{Deserialize, Serialize};

/// A `--shard` that is not `I/N` with `1 ≤ I ≤ N`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--shard '{0}' is not I/N with 1 <= I <= N (e.g. 2/4)")]
pub struct ShardError(pub String);

/// `I/N`: the `index`-th (from 1) of `count` slices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Reads `I/N` with `1 ≤ I ≤ N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let wrong = || ShardError(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(wrong)?;
        let index: usize = i.trim().parse().map_err(|_| wrong())?;
        let count: usize = n.trim().parse().map_err(|_| wrong())?;
        if index == 0 || count == 0 || index > count {
            return Err(wrong());
        }
        Ok(Shard { index, count })
    }

    /// Whether the case at `position` of the sorted cases is this shard's.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cut_the_sorted_cases_round_robin() {
        let shards: Vec<Shard> = (1..=3)
            .map(|i| Shard::parse(&format!("{i}/3")).unwrap())
            .collect();
        for position in 0..10 {
            let taking: Vec<usize> = shards
                .iter()
                .filter(|s| s.takes(position))
                .map(|s| s.index)
                .collect();
            assert_eq!(taking, vec![position % 3 + 1]);
        }
        for bad in ["0/3", "4/3", "1/0", "x/2", "2", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
