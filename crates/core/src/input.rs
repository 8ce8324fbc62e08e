//! Reading an input file with a bound on its size, so that a device such as `/dev/zero`
//! named as a stage file, or a stage table taken by reference from one, ends in an error
//! instead of filling memory. Pipes and process substitutions (`<(…)`) still work: the
//! bound is on the bytes read, not on the kind of file.

use std::io::Read;
use std::path::Path;

/// Largest stage, friction-law or sweep file read [bytes]: 16 MiB, a thousand times the
/// largest preset.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Largest trajectory table read [bytes]: 1 GiB (about 30 million rows of `t,x`).
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// The bytes of `path`, at most `limit` of them; a longer file is an
/// [`std::io::ErrorKind::FileTooLarge`] error that states the limit.
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "longer than {limit} bytes ({} MiB), the limit for an input file",
                limit >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// [`read_limited`] as UTF-8 text; invalid UTF-8 is an
/// [`std::io::ErrorKind::InvalidData`] error.
pub fn read_text_limited(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read_limited(path, limit)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_at_the_limit_is_read_and_one_byte_more_is_refused() {
        let dir = std::env::temp_dir().join(format!("resodrive-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.toml");
        std::fs::write(&path, vec![b'#'; 100]).unwrap();
        assert_eq!(read_limited(&path, 100).unwrap().len(), 100);
        let e = read_limited(&path, 99).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert!(e.to_string().contains("99 bytes"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_endless_device_ends_in_an_error() {
        let e = read_limited(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
    }
}
