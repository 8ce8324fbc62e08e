//! Which cases one process runs: shard K of N takes the cases whose plan index i has
//! i mod N = K.
//!
//! `--shard K/N` gives it directly (0 ≤ K < N). `--shard slurm` reads a Slurm job array's
//! variables: K = `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` (0 if unset) and
//! N = `SLURM_ARRAY_TASK_COUNT`, so `#SBATCH --array=0-15` (or `1-16`) makes 16 shards; the
//! array must be contiguous (no `:step`, no list). A Kubernetes indexed Job gives each pod
//! `JOB_COMPLETION_INDEX`; pass `--shard "$JOB_COMPLETION_INDEX/$N"` with N the Job's
//! `completions` (HTCondor: `--shard "$(Process)/N"` in the submit file's arguments).

use resodrive_core::Error;
use serde::{Deserialize, Serialize};

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl Shard {
    /// Parses `K/N` or `slurm` (from `env`, a variable lookup: `std::env::var` in the CLI).
    pub fn parse(text: &str, env: &dyn Fn(&str) -> Option<String>) -> Result<Self, Error> {
        let bad = |m: String| Error::Input(format!("--shard {text}: {m}"));
        if text == "slurm" {
            let var = |name: &str| -> Result<Option<usize>, Error> {
                match env(name) {
                    None => Ok(None),
                    Some(v) => v
                        .trim()
                        .parse()
                        .map(Some)
                        .map_err(|_| bad(format!("{name}={v} is not a non-negative integer"))),
                }
            };
            let id = var("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| {
                bad("SLURM_ARRAY_TASK_ID is not set (not inside a Slurm job array?)".into())
            })?;
            let count = var("SLURM_ARRAY_TASK_COUNT")?
                .ok_or_else(|| bad("SLURM_ARRAY_TASK_COUNT is not set".into()))?;
            let min = var("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id.checked_sub(min).ok_or_else(|| {
                bad(format!(
                    "SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"
                ))
            })?;
            return Self::new(index, count).map_err(bad);
        }
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N (e.g. 0/4) or `slurm`".into()))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad(format!("K = `{k}` is not a non-negative integer")))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad(format!("N = `{n}` is not a positive integer")))?;
        Self::new(k, n).map_err(bad)
    }

    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self, String> {
        if count == 0 {
            return Err("N must be ≥ 1".into());
        }
        if index >= count {
            return Err(format!(
                "K = {index} must be < N = {count} (shards are 0-based)"
            ));
        }
        Ok(Self { index, count })
    }

    /// Whether the case at plan index `i` is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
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

    fn vars(list: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let list: Vec<(String, String)> = list
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name| list.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
    }

    #[test]
    fn k_over_n_parses_and_checks_its_range() {
        let none = vars(&[]);
        assert_eq!(
            Shard::parse("2/4", &none).expect("valid"),
            Shard { index: 2, count: 4 }
        );
        assert!(Shard::parse("4/4", &none).is_err());
        assert!(Shard::parse("0/0", &none).is_err());
        assert!(Shard::parse("1", &none).is_err());
        assert!(Shard::parse("slurm", &none).is_err());
    }

    #[test]
    fn slurm_arrays_starting_at_one_are_shifted_to_zero() {
        let env = vars(&[
            ("SLURM_ARRAY_TASK_ID", "16"),
            ("SLURM_ARRAY_TASK_COUNT", "16"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(
            Shard::parse("slurm", &env).expect("valid"),
            Shard {
                index: 15,
                count: 16
            }
        );
        let env = vars(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "16"),
        ]);
        assert_eq!(
            Shard::parse("slurm", &env).expect("valid"),
            Shard {
                index: 3,
                count: 16
            }
        );
    }

    #[test]
    fn every_case_belongs_to_exactly_one_shard() {
        for n in 1..6 {
            for i in 0..40 {
                let owners = (0..n)
                    .filter(|&k| Shard { index: k, count: n }.owns(i))
                    .count();
                assert_eq!(owners, 1, "case {i} with N = {n}");
            }
        }
    }
}
