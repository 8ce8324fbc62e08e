//! The Slurm example's shard logic, without Slurm: `examples/slurm/sweep-array.sbatch` run by
//! bash with the array variables set by hand (an array 1–3, so SLURM_ARRAY_TASK_MIN = 1
//! matters) writes shard K = ID − MIN of N into `$RESULTS/shard-K`, and
//! `examples/slurm/merge.sbatch` merges them to the bytes of an unsharded run.

use crate::common;
use crate::sweep_support::*;
use std::process::Command;

#[test]
fn the_job_array_script_shards_by_the_array_variables() {
    let dir = scratch("slurm");
    let root = common::workspace_root();
    let results = dir.join("results");
    let script = |name: &str, id: Option<usize>| {
        let mut cmd = Command::new("bash");
        cmd.arg(root.join("examples/slurm").join(name))
            .current_dir(&root)
            .env("RESODRIVE", common::binary())
            .env("SWEEP", tiny())
            .env("RESULTS", &results)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("SLURM_CPUS_PER_TASK");
        if let Some(id) = id {
            cmd.env("SLURM_ARRAY_TASK_ID", id.to_string())
                .env("SLURM_ARRAY_TASK_MIN", "1")
                .env("SLURM_ARRAY_TASK_MAX", "3")
                .env("SLURM_ARRAY_TASK_COUNT", "3")
                .env("SLURM_CPUS_PER_TASK", "1");
        }
        let out = cmd.output().expect("run bash");
        assert!(
            out.status.success(),
            "{name} (task {id:?}) failed: {}\n{}",
            common::stdout(&out),
            common::stderr(&out)
        );
    };
    for id in 1..=3 {
        script("sweep-array.sbatch", Some(id));
        let shard = id - 1;
        let manifest: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(results.join(format!("shard-{shard}/manifest.json")))
                .expect("manifest"),
        )
        .expect("JSON");
        assert_eq!(manifest["shard"]["index"], shard);
        assert_eq!(manifest["shard"]["count"], 3);
        let indices: Vec<u64> = rows(&results.join(format!("shard-{shard}/results.jsonl")))
            .iter()
            .map(|r| r["index"].as_u64().expect("index"))
            .collect();
        assert!(
            indices.iter().all(|i| *i as usize % 3 == shard),
            "shard {shard}: {indices:?}"
        );
        assert_eq!(indices.len(), 4, "12 cases over 3 shards");
    }
    script("merge.sbatch", None);
    run(&dir, &tiny(), "whole", &[], 0);
    merge(&dir, &["whole"], "merged-whole", 0);
    assert_same_merge(
        &results.join("merged"),
        &dir.join("merged-whole"),
        "Slurm shards",
    );
}
