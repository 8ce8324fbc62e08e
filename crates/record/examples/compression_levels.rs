//! Rewrites the messages of an MCAP file (e.g. one `resodrive run --mcap` wrote) with each
//! chunk compression and prints a Markdown table: compression, write speed [MB/s of message
//! bytes per CPU second], CPU and wall time per servo cycle [µs] (the file synced after
//! the clock stops), file size. The writer options are the sink's
//! ([`resodrive_record::McapConfig`]'s defaults but the compression), so the table is what
//! choosing the compression costs the recording thread.
//!
//! `cargo run --release -p resodrive-record --example compression_levels -- FILE.mcap [REPEATS [ONLY]]`

use mcap::{Compression, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::time::Instant;

/// CPU time of the calling thread [s] (the first field of `/proc/thread-self/schedstat`,
/// nanoseconds on the CPU), so that other jobs on a shared host do not count.
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: compression_levels FILE.mcap [REPEATS]")?;
    let repeats: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(5);
    // Optional: only the compressions whose name starts with this ("zstd 1", "lz4").
    let only = args.next();
    let bytes = std::fs::read(&path)?;
    let out = format!("{path}.rewritten");
    let messages: Vec<mcap::Message> =
        mcap::MessageStream::new(&bytes)?.collect::<Result<_, _>>()?;
    let payload: usize = messages.iter().map(|m| m.data.len()).sum();
    let cycles = messages
        .iter()
        .filter(|m| m.channel.topic.ends_with("/servo"))
        .map(|m| m.log_time)
        .collect::<std::collections::BTreeSet<_>>()
        .len()
        .max(1);
    println!(
        "{path}: {} messages, {:.2} MB of message bytes, {cycles} servo cycles; median of {repeats} writes",
        messages.len(),
        payload as f64 / 1e6
    );
    println!();
    println!(
        "| compression | MB/s (CPU) | CPU µs per servo cycle | wall µs per servo cycle | file [MB] | bytes per servo cycle |"
    );
    println!("|---|---|---|---|---|---|");
    let mut cases: Vec<(String, Option<Compression>, i32)> = vec![("none".into(), None, 0)];
    cases.push(("lz4".into(), Some(Compression::Lz4), 0));
    for level in [-7, -5, -3, -1, 1, 2, 3, 5, 9] {
        cases.push((format!("zstd {level}"), Some(Compression::Zstd), level));
    }
    for (name, compression, level) in cases {
        if only.as_ref().is_some_and(|o| !name.starts_with(o.as_str())) {
            continue;
        }
        let mut times = Vec::with_capacity(repeats);
        let mut size = 0;
        for _ in 0..repeats {
            let (start, cpu_start) = (Instant::now(), thread_cpu_s());
            let options = WriteOptions::new()
                .compression(compression)
                // mcap hands the level to zstd as `level as i32`: negative levels pass through.
                .compression_level(level as u32)
                .compression_threads(0)
                .chunk_size(Some(WriteOptions::DEFAULT_CHUNK_SIZE))
                .profile("");
            // A file beside the input through a 1 MiB buffer, as `resodrive run` writes.
            let file = std::fs::File::create(&out)?;
            let mut w = Writer::with_options(BufWriter::with_capacity(1 << 20, file), options)?;
            let mut channels = BTreeMap::new();
            for m in &messages {
                let id = match channels.get(&m.channel.id) {
                    Some(&id) => id,
                    None => {
                        let schema = match &m.channel.schema {
                            Some(s) => w.add_schema(&s.name, &s.encoding, &s.data)?,
                            None => 0,
                        };
                        let id = w.add_channel(
                            schema,
                            &m.channel.topic,
                            &m.channel.message_encoding,
                            &m.channel.metadata,
                        )?;
                        channels.insert(m.channel.id, id);
                        id
                    }
                };
                let header = mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: m.sequence,
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                };
                w.write_to_known_channel(&header, &m.data)?;
            }
            w.finish()?;
            let file = w.into_inner().into_inner()?;
            times.push((thread_cpu_s() - cpu_start, start.elapsed().as_secs_f64()));
            file.sync_data()?;
            size = std::fs::metadata(&out)?.len();
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let t = median(times.iter().map(|t| t.0).collect());
        let wall = median(times.iter().map(|t| t.1).collect());
        println!(
            "| {name} | {:.0} | {:.2} | {:.2} | {:.2} | {:.0} |",
            payload as f64 / t / 1e6,
            t / cycles as f64 * 1e6,
            wall / cycles as f64 * 1e6,
            size as f64 / 1e6,
            size as f64 / cycles as f64
        );
    }
    std::fs::remove_file(&out)?;
    Ok(())
}
