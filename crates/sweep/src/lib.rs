//! Parameter sweeps of resodrive: `resodrive sweep plan|run|merge`.
//!
//! A sweep file (TOML) names a base stage, one experiment and the axes that vary over it
//! (any stage key, and the experiment's `drive`, `velocity_mm_s`, `seed`, …). The pieces:
//!
//! - [`file`]: the sweep file's schema and validation; errors name the file, line:column
//!   and key path and exit 2;
//! - [`plan`]: the expansion into cases in a stable, documented order, each with an id that
//!   is a hash of its parameters ([`plan::case_id`]);
//! - [`shard`]: which cases one process runs (`--shard K/N`, `--shard slurm`);
//! - [`run`]: one shard on J threads, a JSON line appended per case, resumable;
//! - [`merge`]: shards checked against the plan and combined into CSV, JSON lines, figures
//!   ([`figures`]) and `summary.md`.
//!
//! # Determinism
//!
//! Every case is a complete, independently seeded experiment ([`resodrive_sim::experiment`]),
//! so its metrics are the same bits whatever shard runs it and however many threads the
//! shard has. The merged `results.jsonl`, `results.csv` and `summary.md` hold no wall-clock
//! figure and list the cases in plan order, so they are byte-identical for any `--shard K/N`
//! split and any `--jobs J`; wall time per case is kept apart, in `wall_s.csv`.
#![warn(missing_docs)]

pub mod figures;
pub mod file;
pub mod merge;
pub mod params;
pub mod plan;
pub mod run;
pub mod shard;

pub use file::SweepFile;
pub use merge::{MergeOptions, MergeReport, merge};
pub use plan::{Case, Plan};
pub use run::{Progress, RunOptions, RunReport, run_shard};
pub use shard::Shard;

/// The version written into every manifest (the workspace's, which the binary shares).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// FNV-1a, 64 bit, of `bytes`: the case ids and the file fingerprints of the manifests. Not
/// cryptographic; fixed forever (no per-process random state), so ids are the same on every
/// machine and in every release.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

#[cfg(test)]
mod tests {
    use super::fnv1a64;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // Vectors of the FNV reference (Fowler, Noll, Vo; draft-eastlake-fnv).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
