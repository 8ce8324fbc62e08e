//! Sharding does not change the results: the tiny sweep run whole on two threads, and as
//! N = 1, 3 and 4 shards on one thread each, merges to the same bytes (results.jsonl,
//! results.csv, summary.md; wall time is only in wall_s.csv, which is not compared). Each
//! shard holds exactly its cases (index mod N = K).

use crate::sweep_support::*;

#[test]
fn the_union_of_n_shards_merges_to_the_unsharded_bytes() {
    let dir = scratch("shards");
    let sweep = tiny();
    run(&dir, &sweep, "whole", &["--jobs", "2"], 0);
    merge(&dir, &["whole"], "merged-whole", 0);
    let whole = rows(&dir.join("whole/results.jsonl"));
    assert_eq!(whole.len(), 12, "the tiny sweep has 12 cases");
    for n in [1usize, 3, 4] {
        let mut dirs = Vec::new();
        for k in 0..n {
            let out = format!("n{n}-k{k}");
            run(
                &dir,
                &sweep,
                &out,
                &["--shard", &format!("{k}/{n}"), "--jobs", "1"],
                0,
            );
            let shard_rows = rows(&dir.join(&out).join("results.jsonl"));
            let mut indices: Vec<u64> = shard_rows
                .iter()
                .map(|r| r["index"].as_u64().expect("index"))
                .collect();
            indices.sort_unstable();
            let expected: Vec<u64> = (0..12u64).filter(|i| *i as usize % n == k).collect();
            assert_eq!(indices, expected, "shard {k}/{n} ran other cases");
            dirs.push(out);
        }
        let merged = format!("merged-{n}");
        let refs: Vec<&str> = dirs.iter().map(String::as_str).collect();
        merge(&dir, &refs, &merged, 0);
        assert_same_merge(
            &dir.join("merged-whole"),
            &dir.join(&merged),
            &format!("N = {n}"),
        );
    }
    // The merged table has no wall-clock column; wall_s.csv has one per case.
    let csv = std::fs::read_to_string(dir.join("merged-whole/results.csv")).expect("csv");
    assert!(
        !csv.lines().next().unwrap_or("").contains("wall"),
        "wall time leaked into results.csv"
    );
    assert_eq!(csv.lines().count(), 13, "header + 12 rows");
    let wall = std::fs::read_to_string(dir.join("merged-whole/wall_s.csv")).expect("wall_s.csv");
    assert_eq!(wall.lines().count(), 13);
    // Figures: PNG and SVG for each metric against the varied μs.
    let png = dir.join("merged-whole/figures/max_abs_error_nm__x_friction_mu_static.png");
    let svg = png.with_extension("svg");
    assert!(
        std::fs::metadata(&png)
            .map(|m| m.len() > 1000)
            .unwrap_or(false),
        "{} missing",
        png.display()
    );
    assert!(
        std::fs::read_to_string(&svg)
            .map(|s| s.contains("<svg"))
            .unwrap_or(false)
    );
}
