//! `--shard I/N`: the slice of a campaign's cases, or of a sweep's variants, one job of N
//! runs (the same rule for both, so that a CI matrix cuts either the same way).
//! `--shard auto` takes I and N from the scheduler that started the job: a Slurm job
//! array, a Kubernetes Indexed Job, GitLab CI's `parallel`.

use serde::{Deserialize, Serialize};

/// A `--shard` that cannot be read, or a scheduler's slice that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    #[error("--shard '{0}' is not I/N with 1 <= I <= N (e.g. 2/4), auto, or auto/N")]
    Malformed(String),
    #[error("--shard auto: no scheduler's slice in the environment (SLURM_ARRAY_TASK_ID of a Slurm job array, JOB_COMPLETION_INDEX of a Kubernetes Indexed Job, CI_NODE_INDEX and CI_NODE_TOTAL of GitLab CI's parallel); give the slice as --shard I/N")]
    NoScheduler,
    #[error("--shard auto: {variable}='{value}' is not a whole number")]
    NotANumber {
        variable: &'static str,
        value: String,
    },
    #[error("--shard auto: {scheduler} needs {needed}")]
    Missing {
        scheduler: &'static str,
        needed: &'static str,
    },
    #[error("--shard auto: {scheduler}: {detail}")]
    Inconsistent {
        scheduler: &'static str,
        detail: String,
    },
}

/// `I/N`: the `index`-th (from 1) of `count` slices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// A shard and where it came from, for the terminal ("Slurm array task 7 of 0-9").
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResolvedShard {
    pub shard: Shard,
    pub source: String,
}

impl Shard {
    /// Reads `I/N` with `1 ≤ I ≤ N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let wrong = || ShardError::Malformed(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(wrong)?;
        let index: usize = i.trim().parse().map_err(|_| wrong())?;
        let count: usize = n.trim().parse().map_err(|_| wrong())?;
        Shard::new(index, count).ok_or_else(wrong)
    }

    fn new(index: usize, count: usize) -> Option<Shard> {
        (index >= 1 && count >= 1 && index <= count).then_some(Shard { index, count })
    }

    /// Reads a `--shard` value: `I/N`, or `auto` (or `auto/N`, for a scheduler that does
    /// not tell the count) from the variables `env` gives.
    pub fn resolve(
        text: &str,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<ResolvedShard, ShardError> {
        let text = text.trim();
        let Some(rest) = text.strip_prefix("auto") else {
            return Shard::parse(text).map(|shard| ResolvedShard {
                shard,
                source: "--shard".into(),
            });
        };
        let given_count = match rest {
            "" => None,
            _ => Some(
                rest.strip_prefix('/')
                    .and_then(|n| n.trim().parse::<usize>().ok())
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| ShardError::Malformed(text.to_string()))?,
            ),
        };
        let resolved = if env("SLURM_ARRAY_TASK_ID").is_some() {
            slurm(&env)?
        } else if env("JOB_COMPLETION_INDEX").is_some() {
            kubernetes(&env, given_count)?
        } else if env("CI_NODE_INDEX").is_some() {
            gitlab(&env)?
        } else {
            return Err(ShardError::NoScheduler);
        };
        match given_count {
            Some(n) if n != resolved.shard.count => Err(ShardError::Inconsistent {
                scheduler: "the count given",
                detail: format!(
                    "--shard auto/{n}, but {} makes {} slices",
                    resolved.source, resolved.shard.count
                ),
            }),
            _ => Ok(resolved),
        }
    }

    /// Whether the case at `position` of the sorted cases is this shard's.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

/// A whole number from the environment, if the variable is set.
fn number(
    env: &impl Fn(&str) -> Option<String>,
    variable: &'static str,
) -> Result<Option<i64>, ShardError> {
    env(variable)
        .map(|value| {
            value
                .trim()
                .parse::<i64>()
                .map_err(|_| ShardError::NotANumber { variable, value })
        })
        .transpose()
}

/// A Slurm job array (`sbatch --array=MIN-MAX[:STEP]`): task ids from MIN to MAX in
/// steps of STEP, each one slice. (An array given as a list, `--array=1,4,9`, has no
/// place per id that every task can compute, and is refused.)
fn slurm(env: &impl Fn(&str) -> Option<String>) -> Result<ResolvedShard, ShardError> {
    const SLURM: &str = "a Slurm job array";
    let missing = |needed| ShardError::Missing {
        scheduler: SLURM,
        needed,
    };
    let inconsistent = |detail: String| ShardError::Inconsistent {
        scheduler: SLURM,
        detail,
    };
    let id = number(env, "SLURM_ARRAY_TASK_ID")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_ID"))?;
    let min =
        number(env, "SLURM_ARRAY_TASK_MIN")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_MIN"))?;
    let max =
        number(env, "SLURM_ARRAY_TASK_MAX")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_MAX"))?;
    let step = number(env, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    let count = number(env, "SLURM_ARRAY_TASK_COUNT")?;
    if step < 1 || min > max || id < min || id > max || (id - min) % step != 0 {
        return Err(inconsistent(format!(
            "task {id} is not one of {min}-{max}:{step}"
        )));
    }
    let slices = (max - min) / step + 1;
    if let Some(count) = count.filter(|&c| c != slices) {
        return Err(inconsistent(format!(
            "SLURM_ARRAY_TASK_COUNT={count}, but {min}-{max}:{step} has {slices} tasks (an array given as a list of ids cannot be cut; use --array=MIN-MAX[:STEP])"
        )));
    }
    let shard = Shard::new(((id - min) / step + 1) as usize, slices as usize)
        .ok_or_else(|| inconsistent(format!("task {id} of {min}-{max}:{step}")))?;
    Ok(ResolvedShard {
        shard,
        source: format!("Slurm array task {id} of {min}-{max}"),
    })
}

/// A Kubernetes Indexed Job: `JOB_COMPLETION_INDEX` from 0; the count (the Job's
/// `completions`) is not in the pod's environment, so it is given: `--shard auto/N`, or
/// a variable `SHARD_COUNT` the manifest sets.
fn kubernetes(
    env: &impl Fn(&str) -> Option<String>,
    given_count: Option<usize>,
) -> Result<ResolvedShard, ShardError> {
    const KUBERNETES: &str = "a Kubernetes Indexed Job";
    let index = number(env, "JOB_COMPLETION_INDEX")?.unwrap_or(0);
    let count = match given_count {
        Some(n) => n as i64,
        None => number(env, "SHARD_COUNT")?.ok_or(ShardError::Missing {
            scheduler: KUBERNETES,
            needed: "the count of its completions: --shard auto/N, or SHARD_COUNT=N in the pod's environment",
        })?,
    };
    let shard = usize::try_from(index + 1)
        .ok()
        .zip(usize::try_from(count).ok())
        .and_then(|(i, n)| Shard::new(i, n))
        .ok_or_else(|| ShardError::Inconsistent {
            scheduler: KUBERNETES,
            detail: format!("JOB_COMPLETION_INDEX={index} is not below the count {count}"),
        })?;
    Ok(ResolvedShard {
        shard,
        source: format!("Kubernetes completion index {index} of {count}"),
    })
}

/// GitLab CI's `parallel: N`: `CI_NODE_INDEX` from 1 and `CI_NODE_TOTAL`.
fn gitlab(env: &impl Fn(&str) -> Option<String>) -> Result<ResolvedShard, ShardError> {
    const GITLAB: &str = "GitLab CI's parallel";
    let index = number(env, "CI_NODE_INDEX")?.unwrap_or(0);
    let total = number(env, "CI_NODE_TOTAL")?.ok_or(ShardError::Missing {
        scheduler: GITLAB,
        needed: "CI_NODE_TOTAL",
    })?;
    let shard = usize::try_from(index)
        .ok()
        .zip(usize::try_from(total).ok())
        .and_then(|(i, n)| Shard::new(i, n))
        .ok_or_else(|| ShardError::Inconsistent {
            scheduler: GITLAB,
            detail: format!("CI_NODE_INDEX={index} is not within 1-{total}"),
        })?;
    Ok(ResolvedShard {
        shard,
        source: format!("GitLab CI node {index} of {total}"),
    })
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

    fn resolve(text: &str, vars: &[(&str, &str)]) -> Result<ResolvedShard, ShardError> {
        Shard::resolve(text, |name| {
            vars.iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.to_string())
        })
    }

    fn shard(text: &str, vars: &[(&str, &str)]) -> (usize, usize) {
        let s = resolve(text, vars).unwrap().shard;
        (s.index, s.count)
    }

    #[test]
    fn a_slurm_array_gives_every_task_one_slice_whatever_its_first_id() {
        fn task(id: &str) -> [(&str, &str); 4] {
            [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]
        }
        let slices: Vec<_> = ["0", "1", "2", "3"]
            .iter()
            .map(|id| shard("auto", &task(id)))
            .collect();
        assert_eq!(slices, [(1, 4), (2, 4), (3, 4), (4, 4)]);
        // --array=10-18:4 is tasks 10, 14, 18.
        fn stepped(id: &str) -> [(&str, &str); 5] {
            [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "10"),
                ("SLURM_ARRAY_TASK_MAX", "18"),
                ("SLURM_ARRAY_TASK_STEP", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ]
        }
        assert_eq!(shard("auto", &stepped("14")), (2, 3));
        assert_eq!(shard("auto/3", &stepped("18")), (3, 3));
        // A list of ids (--array=1,4,9: count 3, min 1, max 9) cannot be cut.
        let listed = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = resolve("auto", &listed).unwrap_err().to_string();
        assert!(e.contains("--array=MIN-MAX"), "{e}");
        let e = resolve("auto/5", &task("1")).unwrap_err().to_string();
        assert!(e.contains("auto/5") && e.contains("4 slices"), "{e}");
        let e = resolve("auto", &[("SLURM_ARRAY_TASK_ID", "x")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID='x'"), "{e}");
    }

    #[test]
    fn a_kubernetes_index_counts_from_zero_and_needs_the_count() {
        assert_eq!(shard("auto/4", &[("JOB_COMPLETION_INDEX", "0")]), (1, 4));
        assert_eq!(
            shard(
                "auto",
                &[("JOB_COMPLETION_INDEX", "3"), ("SHARD_COUNT", "4")]
            ),
            (4, 4)
        );
        let e = resolve("auto", &[("JOB_COMPLETION_INDEX", "0")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("auto/N") && e.contains("SHARD_COUNT"), "{e}");
        assert!(resolve("auto/4", &[("JOB_COMPLETION_INDEX", "4")]).is_err());
    }

    #[test]
    fn gitlab_parallel_and_the_plain_form() {
        assert_eq!(
            shard("auto", &[("CI_NODE_INDEX", "2"), ("CI_NODE_TOTAL", "5")]),
            (2, 5)
        );
        assert_eq!(shard("2/5", &[("CI_NODE_INDEX", "1")]), (2, 5));
        assert_eq!(resolve("auto", &[]), Err(ShardError::NoScheduler));
        for bad in ["auto/0", "auto/x", "autox", "auto/"] {
            assert!(
                matches!(
                    resolve(bad, &[("CI_NODE_INDEX", "1"), ("CI_NODE_TOTAL", "1")]),
                    Err(ShardError::Malformed(_))
                ),
                "{bad}"
            );
        }
    }
}
