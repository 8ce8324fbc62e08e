//! Any bytes as a stage file: the loader returns a stage or an error, never panics. Where
//! it refuses the input, the message names the file, and once the text is valid TOML or
//! JSON, a line:column.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    resodrive::link_plugins();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = resodrive::stage::parse_stage(text, "fuzz.toml", &[]) {
        let message = e.to_string();
        assert!(message.starts_with("fuzz.toml"), "{message}");
    }
});
