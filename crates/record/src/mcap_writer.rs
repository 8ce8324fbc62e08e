//! The MCAP writer of [`crate::McapSink`]: chunked, zstd-compressed, indexed, and flat in
//! memory however long the recording.
//!
//! It writes the records the `mcap` crate's `Writer` (0.26) writes for the same calls, in the
//! same order and with the same bytes (the tests compare the two): magic, Header, the
//! Metadata record, chunks (Schema, Channel and Message records, zstd) each followed by its
//! Message Index records, Data End, then the summary (Schema, Channel, Statistics, Chunk
//! Index and Metadata Index groups, one Summary Offset per group), Footer, magic.
//!
//! What differs is what stays in memory. That writer keeps every chunk's index until the
//! summary is written, about 300 bytes a chunk, so a long run grows by the chunk rate (tens
//! a simulated second). This one appends each Chunk Index record to an unnamed temporary file
//! as the chunk closes and copies that file into the summary at the end; what it holds is
//! one chunk (its records before compression, at most a zstd block of them, the compressed
//! chunk and the chunk's message index) and the schemas, channels and per-channel counts.
//!
//! A closed chunk is written whole (header, then data): nothing of the open chunk is on disk
//! until it closes, so a killed run's file ends at the last closed chunk (or part way through
//! the one being written), which `recover_mcap` reads.

use mcap::records::op;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use zstd::stream::raw::{CParameter, Encoder, Operation};
use zstd::stream::zio;

/// Uncompressed bytes gathered before they go to zstd: one zstd block (zstd compresses in
/// blocks of this size whatever the size of the writes, so the bytes do not depend on it; it
/// only saves a compressor call for each small record).
const STAGE_BYTES: usize = 128 * 1024;

/// The chunk compression named in Chunk and Chunk Index records.
const COMPRESSION: &str = "zstd";

/// Bytes of a Message record before its data: channel id, sequence, log and publish time.
const MESSAGE_HEADER_BYTES: usize = 2 + 4 + 8 + 8;

/// How the chunks are cut and compressed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChunkOptions {
    /// zstd level (negative: zstd's fast levels).
    pub zstd_level: i32,
    /// zstd worker threads (0: compress in the calling thread).
    pub zstd_threads: u32,
    /// A chunk closes before a message once it holds more than this many uncompressed bytes.
    pub chunk_size_bytes: u64,
}

/// A schema as written: id, name, encoding, data.
struct SchemaRecord {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// A channel as written.
struct ChannelRecord {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
    metadata: BTreeMap<String, String>,
}

/// The chunk being filled.
struct OpenChunk {
    /// Offset of the chunk record in the file [bytes].
    start: u64,
    /// Uncompressed bytes of the chunk so far (staged included).
    size: u64,
    /// CRC of the uncompressed bytes handed to zstd so far.
    crc: crc32fast::Hasher,
    /// Earliest and latest message log time [ns].
    bounds: Option<(u64, u64)>,
    /// zstd, writing the compressed chunk to memory.
    compressor: zio::Writer<Vec<u8>, Encoder<'static>>,
}

/// Writes an MCAP file on `W`; see the module documentation.
pub(crate) struct ChunkedWriter<W: Write> {
    out: W,
    /// Bytes written to `out` [bytes]: the offset of the next record.
    position: u64,
    /// CRC of the data section so far (from the magic on).
    data_crc: crc32fast::Hasher,
    options: ChunkOptions,
    chunk: Option<OpenChunk>,
    /// Uncompressed records of the open chunk not yet handed to zstd.
    staged: Vec<u8>,
    /// zstd between chunks (reinitialised for the next one) and the compressed buffer.
    idle: Option<(Encoder<'static>, Vec<u8>)>,
    /// Message index of the open chunk: per channel id, (log time [ns], offset in the
    /// uncompressed chunk [bytes]); emptied, not freed, when the chunk closes.
    message_index: Vec<Vec<(u64, u64)>>,
    /// Scratch buffer for one record.
    record: Vec<u8>,
    schemas: Vec<SchemaRecord>,
    channels: Vec<ChannelRecord>,
    /// Messages per channel id (channels with at least one).
    message_counts: BTreeMap<u16, u64>,
    /// Earliest and latest message log time of the file [ns].
    bounds: Option<(u64, u64)>,
    chunk_count: u32,
    /// Chunk Index records of the closed chunks, in order, for the summary.
    chunk_indexes: BufWriter<File>,
    /// Metadata Index records' fields: offset, length [bytes], name.
    metadata_indexes: Vec<(u64, u64, String)>,
    /// Set by the first failed write (or by `finish`): the writer writes nothing after.
    stopped: Option<&'static str>,
}

/// The summary section as it is written: where it starts and the next record goes [bytes],
/// its CRC so far, and its groups (opcode, start, length [bytes]).
struct Summary {
    start: u64,
    position: u64,
    crc: crc32fast::Hasher,
    groups: Vec<(u8, u64, u64)>,
}

impl Summary {
    /// Writes the records in `buf` (if any) to `out` as the group of `opcode`; empties `buf`.
    fn group<W: Write>(&mut self, out: &mut W, buf: &mut Vec<u8>, opcode: u8) -> io::Result<()> {
        if !buf.is_empty() {
            out.write_all(buf)?;
            self.crc.update(buf);
            self.groups.push((opcode, self.position, buf.len() as u64));
            self.position += buf.len() as u64;
            buf.clear();
        }
        Ok(())
    }
}

/// Appends `value` little-endian.
trait Le {
    fn put(self, out: &mut Vec<u8>);
}

macro_rules! le {
    ($($t:ty),*) => {$(
        impl Le for $t {
            #[inline]
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    )*};
}
le!(u8, u16, u32, u64);

/// Appends `values` little-endian, one after the other.
fn put_u64s(out: &mut Vec<u8>, values: &[u64]) {
    for &v in values {
        v.put(out);
    }
}

/// Appends an MCAP string: u32 byte length, UTF-8 bytes.
fn put_str(out: &mut Vec<u8>, s: &str) {
    (s.len() as u32).put(out);
    out.extend_from_slice(s.as_bytes());
}

/// Appends an MCAP string map: u32 byte length of the entries, then key, value strings.
fn put_map(out: &mut Vec<u8>, map: &BTreeMap<String, String>) {
    let bytes: usize = map.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
    (bytes as u32).put(out);
    for (k, v) in map {
        put_str(out, k);
        put_str(out, v);
    }
}

/// Starts a record of `opcode` in `out` with a length to be set by [`end_record`]; returns
/// where the record starts.
fn begin_record(out: &mut Vec<u8>, opcode: u8) -> usize {
    let start = out.len();
    out.push(opcode);
    0u64.put(out);
    start
}

/// Sets the length of the record begun at `start` to what follows its length field.
fn end_record(out: &mut [u8], start: usize) {
    let length = (out.len() - start - 9) as u64;
    out[start + 1..start + 9].copy_from_slice(&length.to_le_bytes());
}

fn stopped_error(why: &str) -> io::Error {
    io::Error::other(format!("the MCAP writer stopped: {why}"))
}

impl<W: Write> ChunkedWriter<W> {
    /// Writes the magic and the Header record (`profile`, `library`) on `out`; offsets in the
    /// file count from here. Creates the temporary file of the chunk indexes.
    pub fn new(out: W, profile: &str, library: &str, options: ChunkOptions) -> io::Result<Self> {
        let mut w = Self {
            out,
            position: 0,
            data_crc: crc32fast::Hasher::new(),
            options,
            chunk: None,
            staged: Vec::with_capacity(STAGE_BYTES + 4096),
            idle: None,
            message_index: Vec::new(),
            record: Vec::with_capacity(256),
            schemas: Vec::new(),
            channels: Vec::new(),
            message_counts: BTreeMap::new(),
            bounds: None,
            chunk_count: 0,
            chunk_indexes: BufWriter::new(tempfile::tempfile().map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!(
                        "creating the MCAP chunk index's temporary file in {}: {e}",
                        std::env::temp_dir().display()
                    ),
                )
            })?),
            metadata_indexes: Vec::new(),
            stopped: None,
        };
        let mut record = std::mem::take(&mut w.record);
        record.extend_from_slice(mcap::MAGIC);
        let start = begin_record(&mut record, op::HEADER);
        put_str(&mut record, profile);
        put_str(&mut record, library);
        end_record(&mut record, start);
        w.write_data(&record)?;
        w.record = record;
        Ok(w)
    }

    /// Fails if an earlier write failed or the file is finished.
    fn check(&self) -> io::Result<()> {
        match self.stopped {
            Some(why) => Err(stopped_error(why)),
            None => Ok(()),
        }
    }

    /// Writes `bytes` of the data section to the file.
    fn write_data(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.check()?;
        if let Err(e) = self.out.write_all(bytes) {
            self.stopped = Some("an earlier write failed");
            return Err(e);
        }
        self.data_crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Writes a Metadata record (outside any chunk: the open one closes first).
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.close_chunk()?;
        let offset = self.position;
        let mut record = std::mem::take(&mut self.record);
        record.clear();
        let start = begin_record(&mut record, op::METADATA);
        put_str(&mut record, name);
        put_map(&mut record, metadata);
        end_record(&mut record, start);
        let written = self.write_data(&record);
        let length = record.len() as u64;
        self.record = record;
        written?;
        self.metadata_indexes
            .push((offset, length, name.to_owned()));
        Ok(())
    }

    /// The id of the schema (`name`, `encoding`, `data`): an existing one of the same content,
    /// or the next free id (from 1), whose Schema record goes into the open chunk.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        if let Some(s) = self
            .schemas
            .iter()
            .find(|s| s.name == name && s.encoding == encoding && s.data == data)
        {
            return Ok(s.id);
        }
        let id = u16::try_from(self.schemas.len() + 1)
            .map_err(|_| io::Error::other("more than 65535 MCAP schemas"))?;
        self.record.clear();
        let start = begin_record(&mut self.record, op::SCHEMA);
        id.put(&mut self.record);
        put_str(&mut self.record, name);
        put_str(&mut self.record, encoding);
        (data.len() as u32).put(&mut self.record);
        self.record.extend_from_slice(data);
        end_record(&mut self.record, start);
        self.append_record_to_chunk()?;
        self.schemas.push(SchemaRecord {
            id,
            name: name.to_owned(),
            encoding: encoding.to_owned(),
            data: data.to_owned(),
        });
        Ok(id)
    }

    /// The id of the channel (`topic` of schema `schema_id`, `message_encoding`, `metadata`):
    /// an existing one of the same content, or the next free id (from 1), whose Channel record
    /// goes into the open chunk.
    pub fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        if let Some(c) = self.channels.iter().find(|c| {
            c.schema_id == schema_id
                && c.topic == topic
                && c.message_encoding == message_encoding
                && &c.metadata == metadata
        }) {
            return Ok(c.id);
        }
        if schema_id != 0 && usize::from(schema_id) > self.schemas.len() {
            return Err(io::Error::other(format!(
                "channel {topic}: no schema {schema_id}"
            )));
        }
        let id = u16::try_from(self.channels.len() + 1)
            .map_err(|_| io::Error::other("more than 65535 MCAP channels"))?;
        self.record.clear();
        let start = begin_record(&mut self.record, op::CHANNEL);
        id.put(&mut self.record);
        schema_id.put(&mut self.record);
        put_str(&mut self.record, topic);
        put_str(&mut self.record, message_encoding);
        put_map(&mut self.record, metadata);
        end_record(&mut self.record, start);
        self.append_record_to_chunk()?;
        self.channels.push(ChannelRecord {
            id,
            schema_id,
            topic: topic.to_owned(),
            message_encoding: message_encoding.to_owned(),
            metadata: metadata.clone(),
        });
        self.message_index.push(Vec::new());
        Ok(id)
    }

    /// Appends the record in `self.record` to the open chunk (opening one if needed).
    fn append_record_to_chunk(&mut self) -> io::Result<()> {
        self.open_chunk()?;
        self.staged.extend_from_slice(&self.record);
        self.after_append()
    }

    /// Writes a Message record on `channel` (an id from [`Self::add_channel`]) with `data`.
    /// The open chunk closes first if it already holds more than the chunk size.
    pub fn write_message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> io::Result<()> {
        self.write_message_with(channel, sequence, log_time, publish_time, |buf| {
            buf.extend_from_slice(data)
        })
    }

    /// [`Self::write_message`] with the data appended by `data` to the chunk's buffer (it
    /// must only append), which saves copying it there.
    pub fn write_message_with(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: impl FnOnce(&mut Vec<u8>),
    ) -> io::Result<()> {
        self.check()?;
        let index = usize::from(channel)
            .checked_sub(1)
            .filter(|&i| i < self.channels.len())
            .ok_or_else(|| io::Error::other(format!("message on unknown channel {channel}")))?;
        self.bounds = Some(match self.bounds {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        *self.message_counts.entry(channel).or_insert(0) += 1;
        if self
            .chunk
            .as_ref()
            .is_some_and(|c| c.size > self.options.chunk_size_bytes)
        {
            self.close_chunk()?;
        }
        self.open_chunk()?;
        let chunk = self.chunk.as_mut().expect("opened above");
        chunk.bounds = Some(match chunk.bounds {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        self.message_index[index].push((log_time, chunk.size));
        let start = begin_record(&mut self.staged, op::MESSAGE);
        channel.put(&mut self.staged);
        sequence.put(&mut self.staged);
        log_time.put(&mut self.staged);
        publish_time.put(&mut self.staged);
        debug_assert_eq!(self.staged.len() - start, 9 + MESSAGE_HEADER_BYTES);
        data(&mut self.staged);
        end_record(&mut self.staged, start);
        let record_len = (self.staged.len() - start) as u64;
        self.chunk.as_mut().expect("open").size += record_len;
        self.hand_staged_to_zstd_if_full()
    }

    /// Counts a record just staged (other than a message) in the chunk's size.
    fn after_append(&mut self) -> io::Result<()> {
        let len = self.record.len() as u64;
        self.chunk.as_mut().expect("open").size += len;
        self.hand_staged_to_zstd_if_full()
    }

    #[inline]
    fn hand_staged_to_zstd_if_full(&mut self) -> io::Result<()> {
        if self.staged.len() >= STAGE_BYTES {
            self.compress_staged()?;
        }
        Ok(())
    }

    /// Hands the staged bytes to zstd.
    fn compress_staged(&mut self) -> io::Result<()> {
        let chunk = self
            .chunk
            .as_mut()
            .expect("bytes are staged only in an open chunk");
        chunk.crc.update(&self.staged);
        if let Err(e) = chunk.compressor.write_all(&self.staged) {
            self.stopped = Some("compressing a chunk failed");
            return Err(e);
        }
        self.staged.clear();
        Ok(())
    }

    /// Opens a chunk if none is open.
    fn open_chunk(&mut self) -> io::Result<()> {
        self.check()?;
        if self.chunk.is_some() {
            return Ok(());
        }
        let (encoder, buffer) = match self.idle.take() {
            Some((mut encoder, mut buffer)) => {
                encoder.reinit()?;
                buffer.clear();
                (encoder, buffer)
            }
            None => {
                let mut encoder = Encoder::with_dictionary(self.options.zstd_level, &[])?;
                encoder.set_parameter(CParameter::NbWorkers(self.options.zstd_threads))?;
                (encoder, Vec::new())
            }
        };
        self.chunk = Some(OpenChunk {
            start: self.position,
            size: 0,
            crc: crc32fast::Hasher::new(),
            bounds: None,
            compressor: zio::Writer::new(buffer, encoder),
        });
        Ok(())
    }

    /// Closes the open chunk, if any: writes the Chunk record and its Message Index records,
    /// and appends its Chunk Index record to the temporary file.
    fn close_chunk(&mut self) -> io::Result<()> {
        self.check()?;
        if self.chunk.is_none() {
            return Ok(());
        }
        if !self.staged.is_empty() {
            self.compress_staged()?;
        }
        let mut chunk = self.chunk.take().expect("checked above");
        if let Err(e) = chunk.compressor.finish() {
            self.stopped = Some("compressing a chunk failed");
            return Err(e);
        }
        let (compressed, encoder) = chunk.compressor.into_inner();
        let (start_time, end_time) = chunk.bounds.unwrap_or((0, 0));
        let uncompressed_crc = chunk.crc.finalize();

        let mut record = std::mem::take(&mut self.record);
        record.clear();
        let start = begin_record(&mut record, op::CHUNK);
        put_u64s(&mut record, &[start_time, end_time, chunk.size]);
        uncompressed_crc.put(&mut record);
        put_str(&mut record, COMPRESSION);
        (compressed.len() as u64).put(&mut record);
        let header_len = record.len() - start - 9;
        let length = (header_len + compressed.len()) as u64;
        record[start + 1..start + 9].copy_from_slice(&length.to_le_bytes());
        let written = self
            .write_data(&record)
            .and_then(|()| self.write_data(&compressed));
        let chunk_length = 9 + length;

        // The Message Index records, by channel id, of the channels with messages here.
        let index_start = self.position;
        let mut offsets: Vec<(u16, u64)> = Vec::new();
        record.clear();
        for (i, entries) in self.message_index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let channel = (i + 1) as u16;
            offsets.push((channel, index_start + record.len() as u64));
            let start = begin_record(&mut record, op::MESSAGE_INDEX);
            channel.put(&mut record);
            ((entries.len() * 16) as u32).put(&mut record);
            for &(time, offset) in entries.iter() {
                time.put(&mut record);
                offset.put(&mut record);
            }
            end_record(&mut record, start);
            entries.clear();
        }
        let written = written.and_then(|()| self.write_data(&record));
        let message_index_length = record.len() as u64;

        record.clear();
        let start = begin_record(&mut record, op::CHUNK_INDEX);
        put_u64s(
            &mut record,
            &[start_time, end_time, chunk.start, chunk_length],
        );
        ((offsets.len() * 10) as u32).put(&mut record);
        for &(channel, offset) in &offsets {
            channel.put(&mut record);
            offset.put(&mut record);
        }
        message_index_length.put(&mut record);
        put_str(&mut record, COMPRESSION);
        (compressed.len() as u64).put(&mut record);
        chunk.size.put(&mut record);
        end_record(&mut record, start);
        let written = written.and_then(|()| {
            self.chunk_indexes.write_all(&record).inspect_err(|_| {
                self.stopped = Some("writing the chunk index to a temporary file failed");
            })
        });
        self.record = record;
        self.chunk_count += 1;
        self.idle = Some((encoder, compressed));
        written
    }

    /// Closes the open chunk and flushes the stream, so everything so far is in the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.close_chunk()?;
        self.out.flush()
    }

    /// Closes the open chunk and writes Data End, the summary, the Footer and the closing
    /// magic, then flushes. The writer writes nothing after (a second call is an error).
    pub fn finish(&mut self) -> io::Result<()> {
        self.close_chunk()?;
        self.idle = None;
        let data_crc = self.data_crc.clone().finalize();
        let mut record = std::mem::take(&mut self.record);
        record.clear();
        let start = begin_record(&mut record, op::DATA_END);
        data_crc.put(&mut record);
        end_record(&mut record, start);
        let written = self.write_data(&record);
        self.record = record;
        written?;
        let summary = self.write_summary();
        self.stopped = Some("the file is finished");
        summary
    }

    /// The summary section, Footer and magic (after Data End).
    fn write_summary(&mut self) -> io::Result<()> {
        let mut summary = Summary {
            start: self.position,
            position: self.position,
            crc: crc32fast::Hasher::new(),
            groups: Vec::new(),
        };
        let out = &mut self.out;
        let mut buf = Vec::new();

        for s in &self.schemas {
            let start = begin_record(&mut buf, op::SCHEMA);
            s.id.put(&mut buf);
            put_str(&mut buf, &s.name);
            put_str(&mut buf, &s.encoding);
            (s.data.len() as u32).put(&mut buf);
            buf.extend_from_slice(&s.data);
            end_record(&mut buf, start);
        }
        summary.group(out, &mut buf, op::SCHEMA)?;

        for c in &self.channels {
            let start = begin_record(&mut buf, op::CHANNEL);
            c.id.put(&mut buf);
            c.schema_id.put(&mut buf);
            put_str(&mut buf, &c.topic);
            put_str(&mut buf, &c.message_encoding);
            put_map(&mut buf, &c.metadata);
            end_record(&mut buf, start);
        }
        summary.group(out, &mut buf, op::CHANNEL)?;

        let (start_time, end_time) = self.bounds.unwrap_or((0, 0));
        let start = begin_record(&mut buf, op::STATISTICS);
        self.message_counts.values().sum::<u64>().put(&mut buf);
        (self.schemas.len() as u16).put(&mut buf);
        (self.channels.len() as u32).put(&mut buf);
        0u32.put(&mut buf); // attachments
        (self.metadata_indexes.len() as u32).put(&mut buf);
        self.chunk_count.put(&mut buf);
        start_time.put(&mut buf);
        end_time.put(&mut buf);
        ((self.message_counts.len() * 10) as u32).put(&mut buf);
        for (&channel, &count) in &self.message_counts {
            channel.put(&mut buf);
            count.put(&mut buf);
        }
        end_record(&mut buf, start);
        summary.group(out, &mut buf, op::STATISTICS)?;

        // The Chunk Index records, copied from the temporary file a block at a time.
        self.chunk_indexes.flush()?;
        let file = self.chunk_indexes.get_mut();
        let length = file.stream_position()?;
        file.seek(SeekFrom::Start(0))?;
        buf.resize(64 * 1024, 0);
        let mut copied = 0u64;
        while copied < length {
            let n = (length - copied).min(buf.len() as u64) as usize;
            file.read_exact(&mut buf[..n])?;
            out.write_all(&buf[..n])?;
            summary.crc.update(&buf[..n]);
            copied += n as u64;
        }
        buf.clear();
        if length > 0 {
            summary
                .groups
                .push((op::CHUNK_INDEX, summary.position, length));
            summary.position += length;
        }

        for (offset, length, name) in &self.metadata_indexes {
            let start = begin_record(&mut buf, op::METADATA_INDEX);
            offset.put(&mut buf);
            length.put(&mut buf);
            put_str(&mut buf, name);
            end_record(&mut buf, start);
        }
        summary.group(out, &mut buf, op::METADATA_INDEX)?;

        for &(opcode, start, length) in &summary.groups {
            let s = begin_record(&mut buf, op::SUMMARY_OFFSET);
            opcode.put(&mut buf);
            start.put(&mut buf);
            length.put(&mut buf);
            end_record(&mut buf, s);
        }
        // The Footer's CRC covers the summary and the Footer up to the CRC itself; its
        // length counts the CRC.
        buf.push(op::FOOTER);
        (8u64 + 8 + 4).put(&mut buf);
        summary.start.put(&mut buf);
        summary.position.put(&mut buf); // where the Summary Offset records start
        summary.crc.update(&buf);
        summary.crc.finalize().put(&mut buf);
        buf.extend_from_slice(mcap::MAGIC);
        out.write_all(&buf)?;
        out.flush()
    }

    /// The stream, as it is (call [`Self::finish`] first for a complete file).
    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcap::records::{MessageHeader, Metadata};
    use mcap::{Compression, WriteOptions, Writer};
    use std::io::Cursor;

    /// One call on a writer.
    enum Call {
        Schema(&'static str, Vec<u8>),
        Channel(u16, String),
        Message(u16, u64, Vec<u8>),
        Flush,
    }

    /// A run's worth of calls: a repeated schema, three channels, messages of growing
    /// sizes (some larger than a zstd block) with times out of order, and flushes.
    fn calls() -> Vec<Call> {
        let mut calls = vec![
            Call::Schema("servo", b"{\"type\":\"object\"}".to_vec()),
            Call::Schema("servo", b"{\"type\":\"object\"}".to_vec()),
            Call::Schema("tf", b"{}".to_vec()),
            Call::Channel(1, "/a".into()),
            Call::Channel(1, "/b".into()),
            Call::Channel(2, "/tf".into()),
            Call::Channel(1, "/a".into()),
        ];
        for k in 0..3000u64 {
            let len = (k * 37 % 500) as usize + if k % 997 == 0 { 200_000 } else { 0 };
            let data: Vec<u8> = (0..len)
                .map(|i| b"0123456789.,e-"[(i + k as usize) % 14])
                .collect();
            calls.push(Call::Message(
                1 + (k % 3) as u16,
                1_000_000 + k * 50_000 - (k % 5) * 7,
                data,
            ));
            if k % 700 == 699 {
                calls.push(Call::Flush);
            }
        }
        calls
    }

    fn metadata() -> BTreeMap<String, String> {
        BTreeMap::from([
            ("seed".to_owned(), "7".to_owned()),
            ("stage".to_owned(), "x = 1".to_owned()),
        ])
    }

    /// The calls of a writer that [`replay`] makes.
    trait Target {
        fn schema(&mut self, name: &str, data: &[u8]);
        fn channel(&mut self, schema: u16, topic: &str);
        fn message(&mut self, channel: u16, sequence: u32, t: u64, data: &[u8]);
        fn flush(&mut self);
    }

    /// [`Target::schema`] and [`Target::channel`]: the same calls on both writers.
    macro_rules! schema_and_channel {
        () => {
            fn schema(&mut self, name: &str, data: &[u8]) {
                self.add_schema(name, "jsonschema", data).expect("schema");
            }
            fn channel(&mut self, schema: u16, topic: &str) {
                self.add_channel(schema, topic, "json", &BTreeMap::new())
                    .expect("channel");
            }
        };
    }

    impl Target for Writer<Cursor<Vec<u8>>> {
        schema_and_channel!();
        fn message(&mut self, channel: u16, sequence: u32, t: u64, data: &[u8]) {
            let header = MessageHeader {
                channel_id: channel,
                sequence,
                log_time: t,
                publish_time: t,
            };
            self.write_to_known_channel(&header, data).expect("message");
        }
        fn flush(&mut self) {
            Writer::flush(self).expect("flush");
        }
    }

    impl Target for ChunkedWriter<Vec<u8>> {
        schema_and_channel!();
        fn message(&mut self, channel: u16, sequence: u32, t: u64, data: &[u8]) {
            self.write_message(channel, sequence, t, t, data)
                .expect("message");
        }
        fn flush(&mut self) {
            ChunkedWriter::flush(self).expect("flush");
        }
    }

    /// Makes the calls of [`calls`] on `w`, numbering the messages in order.
    fn replay(w: &mut impl Target) {
        let mut sequence = 0;
        for call in calls() {
            match call {
                Call::Schema(name, data) => w.schema(name, &data),
                Call::Channel(schema, topic) => w.channel(schema, &topic),
                Call::Message(channel, t, data) => {
                    w.message(channel, sequence, t, &data);
                    sequence += 1;
                }
                Call::Flush => w.flush(),
            }
        }
    }

    fn with_mcap_crate(level: i32, chunk_size: u64) -> Vec<u8> {
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(level as u32)
            .compression_threads(0)
            .chunk_size(Some(chunk_size))
            .profile("")
            .library("test");
        let mut w = Writer::with_options(Cursor::new(Vec::new()), options).expect("writer");
        w.write_metadata(&Metadata {
            name: "resodrive".into(),
            metadata: metadata(),
        })
        .expect("metadata");
        replay(&mut w);
        w.finish().expect("finish");
        w.into_inner().into_inner()
    }

    fn with_chunked_writer(level: i32, chunk_size: u64) -> Vec<u8> {
        let options = ChunkOptions {
            zstd_level: level,
            zstd_threads: 0,
            chunk_size_bytes: chunk_size,
        };
        let mut w = ChunkedWriter::new(Vec::new(), "", "test", options).expect("writer");
        w.write_metadata("resodrive", &metadata())
            .expect("metadata");
        replay(&mut w);
        w.finish().expect("finish");
        assert!(w.finish().is_err(), "a finished file takes nothing more");
        w.into_inner()
    }

    #[test]
    fn the_bytes_are_those_of_the_mcap_crate_writer() {
        for (level, chunk_size) in [(1, 1024 * 1024), (1, 4096), (-3, 100_000), (3, 1)] {
            let ours = with_chunked_writer(level, chunk_size);
            let theirs = with_mcap_crate(level, chunk_size);
            let first_difference = ours.iter().zip(&theirs).position(|(a, b)| a != b);
            assert!(
                ours == theirs,
                "level {level}, chunks of {chunk_size} B: {} against {} bytes, first difference at {first_difference:?}",
                ours.len(),
                theirs.len()
            );
            let summary = mcap::Summary::read(&ours)
                .expect("reads")
                .expect("has a summary");
            assert!(summary.chunk_indexes.len() > 1, "several chunks");
        }
    }
}
