//! Any bytes as a stage file: the loader returns a stage or an error, never panics, and an
//! error names the file it is about.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    common::link_plugins();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = resodrive_stage::parse_stage(text, "fuzz.toml", &[]) {
        common::check_refusal(&e.to_string(), "fuzz.toml");
    }
});
