//! Any lines as `--set KEY=VALUE` overrides of the single-axis preset: the loader returns
//! a stage or an error, never panics, and an error names the preset or the `--set`.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

const PRESET: &str = include_str!("../../stages/piline-single-axis.toml");

fuzz_target!(|data: &[u8]| {
    common::link_plugins();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let sets: Vec<String> = text.lines().take(8).map(str::to_string).collect();
    if let Err(e) = resodrive_stage::parse_stage(PRESET, "piline-single-axis.toml", &sets) {
        common::check_refusal(&e.to_string(), "piline-single-axis.toml");
    }
});
