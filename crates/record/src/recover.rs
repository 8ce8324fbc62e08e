//! Recovering a killed run's MCAP: the file as it was when the process died (SIGKILL, power
//! loss) holds the header, the metadata and every chunk flushed so far, maybe part of the
//! chunk being written when it died (the sink writes a chunk whole when it closes; a file of
//! the `mcap` crate's writer has the chunk it was filling, its length still a placeholder),
//! and no summary or footer.
//! [`recover_mcap`] copies every complete chunk's schemas, channels and messages into a new,
//! valid file (with summary and index), and stops at the first record that is cut off or
//! does not decode.

use crate::{RecordError, RecordResult};
use mcap::records::{MessageHeader, Record};
use mcap::{Compression, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::io::{ErrorKind, Read, Seek, Write};

/// What [`recover_mcap`] kept and dropped.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecoverReport {
    /// Complete chunks copied.
    pub chunks: u64,
    /// Messages copied (those of complete chunks and outside chunks).
    pub messages: u64,
    /// Metadata records copied.
    pub metadata: u64,
    /// Bytes of the input after the last record kept (the cut-off chunk).
    pub dropped_bytes: u64,
    /// Whether the input ended properly (data end or footer seen): nothing was lost.
    pub complete: bool,
    /// Why reading stopped early, if it did (`"a CHUNK cut off: 18446744073709551615 bytes
    /// announced, 1234 left"`).
    pub stopped_because: Option<String>,
}

/// A channel record as kept: id, schema id, topic, message encoding, metadata.
type ChannelRecord = (u16, u16, String, String, BTreeMap<String, String>);

/// Records of a chunk (or of the top level) held until the chunk is known to be whole.
#[derive(Default)]
struct Pending {
    schemas: Vec<(u16, String, String, Vec<u8>)>,
    channels: Vec<ChannelRecord>,
    messages: Vec<(MessageHeader, Vec<u8>)>,
}

/// Reads the MCAP `input` from its start (a truncated file is fine) and writes a valid MCAP of
/// every complete chunk to `output` (zstd chunks, summary, index), with the `library` named
/// in the header. Err only when the input is not an MCAP at all (wrong magic) or on an I/O
/// error; a cut-off or corrupt tail ends the copy and is reported.
pub fn recover_mcap<R: Read, W: Write + Seek>(
    mut input: R,
    output: W,
    library: &str,
) -> RecordResult<(W, RecoverReport)> {
    let mut magic = [0u8; 8];
    input.read_exact(&mut magic).map_err(|e| {
        if e.kind() == ErrorKind::UnexpectedEof {
            RecordError::config("not an MCAP file: shorter than its magic bytes")
        } else {
            RecordError::Io(e)
        }
    })?;
    if magic[..] != mcap::MAGIC[..] {
        return Err(RecordError::config(
            "not an MCAP file: it does not start with the MCAP magic bytes",
        ));
    }
    let options = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .profile("")
        .library(library);
    let mut writer = Writer::with_options(output, options)?;
    let mut report = RecoverReport::default();
    let mut known_schemas = std::collections::BTreeSet::new();
    let mut known_channels = std::collections::BTreeSet::new();
    let mut body = Vec::new();
    loop {
        let mut head = [0u8; 9];
        match read_full(&mut input, &mut head)? {
            0 => break,
            9 => {}
            n => {
                report.dropped_bytes += n as u64;
                report.stopped_because = Some(format!("a record header cut off after {n} bytes"));
                break;
            }
        }
        let opcode = head[0];
        let length = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        // Read at most what the record announces (the cut-off chunk announces u64::MAX).
        body.clear();
        let got = (&mut input).take(length).read_to_end(&mut body)? as u64;
        if got < length {
            report.dropped_bytes += 9 + got;
            report.stopped_because = Some(format!(
                "a record (opcode 0x{opcode:02x}) cut off: {length} bytes announced, {got} left"
            ));
            break;
        }
        let record = match mcap::read::parse_record(opcode, &body) {
            Ok(record) => record,
            Err(e) => {
                report.dropped_bytes += 9 + length;
                report.stopped_because = Some(format!("an undecodable record: {e}"));
                break;
            }
        };
        let mut pending = Pending::default();
        let outcome = match record {
            Record::Chunk { header, data } => {
                let result = mcap::read::ChunkReader::new(header, &data).and_then(|records| {
                    for r in records {
                        collect(r?, &mut pending);
                    }
                    Ok(())
                });
                result.map(|()| true)
            }
            Record::Metadata(m) => {
                writer.write_metadata(&m)?;
                report.metadata += 1;
                Ok(false)
            }
            Record::DataEnd(_) | Record::Footer(_) => {
                report.complete = true;
                break;
            }
            other => {
                collect(other, &mut pending);
                Ok(false)
            }
        };
        match outcome {
            Ok(chunk) => report.chunks += u64::from(chunk),
            Err(e) => {
                report.dropped_bytes += 9 + length;
                report.stopped_because = Some(format!("a chunk that does not decode: {e}"));
                break;
            }
        }
        for (id, name, encoding, data) in pending.schemas {
            if known_schemas.insert(id) {
                writer.add_schema_with_id(id, &name, &encoding, &data)?;
            }
        }
        for (id, schema, topic, encoding, metadata) in pending.channels {
            if known_channels.insert(id) {
                writer.add_channel_with_id(id, schema, &topic, &encoding, &metadata)?;
            }
        }
        for (header, data) in pending.messages {
            if known_channels.contains(&header.channel_id) {
                writer.write_to_known_channel(&header, &data)?;
                report.messages += 1;
            }
        }
    }
    // Whatever follows the stopping point is lost.
    if !report.complete {
        let mut rest = std::io::sink();
        report.dropped_bytes += std::io::copy(&mut input, &mut rest)?;
    }
    writer.finish()?;
    let mut output = writer.into_inner();
    output.flush()?;
    Ok((output, report))
}

/// Keeps the schemas, channels and messages of a record (the rest is rebuilt by the writer).
fn collect(record: Record<'_>, pending: &mut Pending) {
    match record {
        Record::Schema { header, data } => {
            pending
                .schemas
                .push((header.id, header.name, header.encoding, data.into_owned()));
        }
        Record::Channel(c) => {
            pending
                .channels
                .push((c.id, c.schema_id, c.topic, c.message_encoding, c.metadata))
        }
        Record::Message { header, data } => pending.messages.push((header, data.into_owned())),
        _ => {}
    }
}

/// Reads until `buf` is full or the input ends; the bytes read.
fn read_full(input: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match input.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KinematicChain, McapConfig, McapSink, RunInfo};
    use resodrive_core::{AxisFrame, TraceSink};
    use std::io::Cursor;

    /// A file of `cycles` servo cycles flushed every 500, as a killed run leaves it when
    /// cut at `cut` bytes (`None`: closed properly).
    fn mcap(cycles: u64) -> Vec<u8> {
        let chain = KinematicChain::stacked(&[("x", [1.0, 0.0, 0.0], [0.0; 3])], [0.0; 3]);
        let config = McapConfig {
            flush_every_cycles: 500,
            ..McapConfig::default()
        };
        let mut sink = McapSink::new(
            Cursor::new(Vec::new()),
            &RunInfo::default(),
            &chain,
            &config,
        )
        .expect("sink");
        for k in 0..cycles {
            let frame = AxisFrame {
                position_m: k as f64 * 1e-9,
                ..Default::default()
            };
            sink.servo(k, k as f64 / 20e3, &[frame]);
        }
        sink.finish(&serde_json::json!({}))
            .expect("closes")
            .into_inner()
    }

    fn servo_messages(bytes: &[u8]) -> Vec<u64> {
        mcap::MessageStream::new(bytes)
            .expect("readable")
            .map(|m| m.expect("message"))
            .filter(|m| m.channel.topic == "/resodrive/x/servo")
            .map(|m| m.sequence as u64)
            .collect()
    }

    #[test]
    fn a_cut_file_recovers_every_complete_chunk_in_order() {
        let whole = mcap(5000);
        let total = servo_messages(&whole).len();
        assert_eq!(total, 5000);
        let mut last_kept = 0;
        // Cut anywhere: in the header, in a chunk, between chunks, in the summary.
        for cut in [
            20,
            200,
            whole.len() / 7,
            whole.len() / 3,
            whole.len() / 2,
            whole.len() - 30,
        ] {
            let (out, report) =
                recover_mcap(&whole[..cut], Cursor::new(Vec::new()), "test").expect("recovers");
            let bytes = out.into_inner();
            mcap::Summary::read(&bytes)
                .expect("summary")
                .expect("has a summary");
            let kept = servo_messages(&bytes);
            // No gaps: the messages of the chunks before the cut, from the first one.
            assert!(
                kept.iter().enumerate().all(|(i, &s)| s == i as u64),
                "cut {cut}"
            );
            assert!(kept.len() >= last_kept && kept.len() <= total, "cut {cut}");
            assert!(kept.len() as u64 <= report.messages);
            last_kept = kept.len();
        }
        assert!(
            last_kept >= 4500,
            "a cut in the summary keeps every chunk: {last_kept}"
        );
        let (_, report) = recover_mcap(&whole[..], Cursor::new(Vec::new()), "test").expect("whole");
        assert!(report.complete && report.stopped_because.is_none());
        assert!(recover_mcap(&b"not an mcap"[..], Cursor::new(Vec::new()), "t").is_err());
    }
}
