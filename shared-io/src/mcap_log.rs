//! `--mcap FILE`: a run as an MCAP file that Foxglove and other robotics viewers open.
//!
//! Three channels, JSON messages with a JSON Schema each (MCAP's well-known `jsonschema`
//! encoding), stamped with the sample time t_k (log and publish time, ns):
//!
//! * `/trajectory`: `k`, then exactly trajectory.csv's columns up to the inputs — `t`, the plant
//!   state, the desired outputs (`<y>_d`), the errors (`e_<y>`) and the inputs;
//! * `/controller`: `k`, `t`, `r_norm` and the controller's state values (trajectory.csv's
//!   remaining columns);
//! * `/latency` (realtime runs of `serve`/`launch`): `k`, `t`, `rtt_ns`, `compute_ns`,
//!   `lateness_ns` (latency.csv's row; `null` for a missed deadline's unknown rtt and compute).
//!
//! Numbers are written in Rust's shortest round-trip form, as in trajectory.csv, so a reader
//! gets the same bits. A non-finite value (runs stop before recording one) would be `null`.
//! A metadata record `run` names the scenario, plant, controller and transport.
//!
//! **Readable after a kill.** The messages are unchunked records, and the file ends, at every
//! moment, with a footer and the closing magic: a writer killed at any instant (kill -9) leaves
//! a file that the standard readers (`mcap` for Python, the `mcap` crate, Foxglove) read up to
//! the last flushed message. Messages are collected in memory and flushed every
//! [`FLUSH_BYTES`]; a flush appends them behind the current footer in three writes, each of
//! which leaves a valid file if it is the last one the process makes:
//!
//! 1. a new footer (and magic) at the end of where the new messages will go (the file now ends
//!    with it; the old footer still ends the records a reader sees);
//! 2. the messages, into the gap between the two footers;
//! 3. the old footer (and magic) overwritten by a private record of the same length (opcode
//!    0x80, which readers skip), so that the new messages are read too.
//!
//! Write 3 is 37 bytes inside one page of the file (a filler record moves a footer that would
//! straddle a 4 KiB boundary), so a SIGKILL cannot tear it: Linux stops a write at a fatal
//! signal only between pages. What a kill loses is the messages not yet flushed, at most
//! [`FLUSH_BYTES`]; the page cache is not synced, so a power loss can lose more. At the end
//! the data end, a summary (schemas, channels, statistics, metadata index) and the final
//! footer are appended the same way.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

/// Why the MCAP log could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write the MCAP log {}: {message}", path.display())]
pub struct McapError {
    pub path: PathBuf,
    pub message: String,
}

/// Column names of the two sample channels (trajectory.csv's header, split).
#[derive(Debug, Clone)]
pub struct McapColumns {
    /// `t`, state names, `<y>_d`, `e_<y>`, input names.
    pub trajectory: Vec<String>,
    /// Controller state names (after `r_norm`).
    pub controller: Vec<String>,
}

/// Messages are flushed to the file once this many bytes of them are pending: a kill loses at
/// most this much (about 18 samples of the two-link arm; trajectory.csv's buffer is 64 KiB).
pub const FLUSH_BYTES: usize = 8 * 1024;

/// MCAP's magic, at the start and at the end of a file.
const MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', b'0', b'\r', b'\n'];
/// Record opcodes (MCAP specification).
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const DATA_END: u8 = 0x0F;
    /// A private record (0x80–0xFF): every reader skips it. Used as filler.
    pub const FILLER: u8 = 0x80;
}
/// A footer record (opcode, length, two offsets and a CRC) and the closing magic.
const TAIL_BYTES: usize = 1 + 8 + 8 + 8 + 4 + MAGIC.len();
/// A record's opcode and length.
const RECORD_HEADER: usize = 9;
/// The granularity at which a fatal signal can cut a write short.
const PAGE: u64 = 4096;

/// The channels of a log: `/trajectory`, `/controller` and, for realtime runs, `/latency`.
const MAX_CHANNELS: usize = 3;

/// The open MCAP file of one run.
pub struct McapLog {
    path: PathBuf,
    file: File,
    /// Where the current footer starts (everything before it is on file).
    tail_at: u64,
    /// Records not yet on file (reused: no allocation per sample once grown).
    pending: Vec<u8>,
    trajectory: u16,
    controller: u16,
    latency: Option<u16>,
    columns: McapColumns,
    /// The message being written (reused).
    buf: Vec<u8>,
    sequence: u32,
    /// Schema and channel records, repeated in the summary.
    definitions: Vec<u8>,
    schemas: u16,
    /// The `run` metadata record's offset and length, for the metadata index.
    metadata_at: (u64, u64),
    counts: [u64; MAX_CHANNELS],
    first_time: Option<u64>,
    last_time: u64,
    finished: bool,
}

impl McapLog {
    /// Creates `path` with the channels for `columns`; `latency` adds the `/latency` channel.
    /// `run` (scenario, plant, controller, transport, …) becomes the `run` metadata record.
    pub fn create(
        path: &Path,
        columns: McapColumns,
        latency: bool,
        run: &[(&str, String)],
    ) -> Result<Self, McapError> {
        let file = File::create(path).map_err(|e| McapError {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let mut log = McapLog {
            path: path.to_owned(),
            file,
            tail_at: 0,
            pending: Vec::with_capacity(2 * FLUSH_BYTES + PAGE as usize),
            trajectory: 0,
            controller: 1,
            latency: latency.then_some(2),
            columns,
            buf: Vec::with_capacity(1024),
            sequence: 0,
            definitions: Vec::new(),
            schemas: 0,
            metadata_at: (0, 0),
            counts: [0; MAX_CHANNELS],
            first_time: None,
            last_time: 0,
            finished: false,
        };
        // The magic and the header, then an empty file's footer: readable from the start.
        let mut head = MAGIC.to_vec();
        record(&mut head, op::HEADER, |b| {
            string(b, "");
            string(b, concat!("nncontrol ", env!("CARGO_PKG_VERSION")));
        });
        log.tail_at = head.len() as u64;
        head.extend_from_slice(&tail(0));
        log.file.write_all_at(&head, 0).map_err(|e| log.error(&e))?;

        let with_k = |names: &[String]| -> Vec<String> {
            std::iter::once("k".to_owned())
                .chain(names.iter().cloned())
                .collect()
        };
        let traj_names = with_k(&log.columns.trajectory);
        let ctrl_names: Vec<String> = ["k", "t", "r_norm"]
            .iter()
            .map(|s| (*s).to_owned())
            .chain(log.columns.controller.iter().cloned())
            .collect();
        let mut channels = vec![
            ("/trajectory", "nncontrol.Trajectory", traj_names, false),
            (
                "/controller",
                "nncontrol.ControllerState",
                ctrl_names,
                false,
            ),
        ];
        if latency {
            let names = ["k", "t", "rtt_ns", "compute_ns", "lateness_ns"];
            channels.push((
                "/latency",
                "nncontrol.Latency",
                names.iter().map(|s| (*s).to_owned()).collect(),
                true,
            ));
        }
        for (id, (topic, schema, names, nullable)) in channels.iter().enumerate() {
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let text = json_schema(schema, &names, *nullable);
            // schema ids start at 1 (0 means "no schema"); channel ids at 0
            let schema_id = id as u16 + 1;
            record(&mut log.definitions, op::SCHEMA, |b| {
                b.extend_from_slice(&schema_id.to_le_bytes());
                string(b, schema);
                string(b, "jsonschema");
                bytes(b, text.as_bytes());
            });
            record(&mut log.definitions, op::CHANNEL, |b| {
                b.extend_from_slice(&(id as u16).to_le_bytes());
                b.extend_from_slice(&schema_id.to_le_bytes());
                string(b, topic);
                string(b, "json");
                map(b, &[]);
            });
            log.schemas += 1;
        }
        let definitions = std::mem::take(&mut log.definitions);
        log.pending.extend_from_slice(&definitions);
        log.definitions = definitions;
        let start = log.pending.len();
        record(&mut log.pending, op::METADATA, |b| {
            string(b, "run");
            map(b, run);
        });
        log.metadata_at = (
            log.tail_at + (TAIL_BYTES + start) as u64,
            (log.pending.len() - start) as u64,
        );
        log.flush()?;
        Ok(log)
    }

    fn error(&self, e: &dyn std::fmt::Display) -> McapError {
        McapError {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// Writes sample `k` at `t`: `trajectory` holds the values after `t` of `/trajectory`
    /// (state, desired outputs, errors, inputs), `controller` the controller state values.
    pub fn write_sample(
        &mut self,
        k: u64,
        t: f64,
        trajectory: impl Iterator<Item = f64>,
        r_norm: f64,
        controller: &[f64],
    ) -> Result<(), McapError> {
        self.buf.clear();
        object(
            &mut self.buf,
            std::iter::once(("k", Value::Int(k)))
                .chain(std::iter::once(("t", Value::Num(t))))
                .chain(
                    self.columns.trajectory[1..]
                        .iter()
                        .map(String::as_str)
                        .zip(trajectory.map(Value::Num)),
                ),
        );
        let channel = self.trajectory;
        self.emit(channel, t)?;
        self.buf.clear();
        object(
            &mut self.buf,
            [
                ("k", Value::Int(k)),
                ("t", Value::Num(t)),
                ("r_norm", Value::Num(r_norm)),
            ]
            .into_iter()
            .chain(
                self.columns
                    .controller
                    .iter()
                    .map(String::as_str)
                    .zip(controller.iter().map(|&v| Value::Num(v))),
            ),
        );
        let channel = self.controller;
        self.emit(channel, t)
    }

    /// Writes latency.csv's row of step `k` (at t_k) to `/latency`, if the log has that channel.
    pub fn write_latency(
        &mut self,
        k: u64,
        t: f64,
        rtt_ns: Option<u64>,
        compute_ns: Option<u64>,
        lateness_ns: u64,
    ) -> Result<(), McapError> {
        let Some(channel) = self.latency else {
            return Ok(());
        };
        let opt = |v: Option<u64>| v.map_or(Value::Null, Value::Int);
        self.buf.clear();
        object(
            &mut self.buf,
            [
                ("k", Value::Int(k)),
                ("t", Value::Num(t)),
                ("rtt_ns", opt(rtt_ns)),
                ("compute_ns", opt(compute_ns)),
                ("lateness_ns", Value::Int(lateness_ns)),
            ]
            .into_iter(),
        );
        self.emit(channel, t)
    }

    fn emit(&mut self, channel_id: u16, t: f64) -> Result<(), McapError> {
        let time = if t.is_finite() && t > 0.0 {
            (t * 1e9).round() as u64
        } else {
            0
        };
        self.sequence = self.sequence.wrapping_add(1);
        let sequence = self.sequence;
        let payload = &self.buf;
        record(&mut self.pending, op::MESSAGE, |b| {
            b.extend_from_slice(&channel_id.to_le_bytes());
            b.extend_from_slice(&sequence.to_le_bytes());
            b.extend_from_slice(&time.to_le_bytes());
            b.extend_from_slice(&time.to_le_bytes());
            b.extend_from_slice(payload);
        });
        self.counts[usize::from(channel_id).min(MAX_CHANNELS - 1)] += 1;
        self.first_time.get_or_insert(time);
        self.last_time = self.last_time.max(time);
        if self.pending.len() >= FLUSH_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    /// Puts the pending records on file behind the current footer (see the module docs).
    pub fn flush(&mut self) -> Result<(), McapError> {
        self.append(0)
    }

    /// Appends the pending records and a footer whose summary starts at `summary_start` (0:
    /// none) in the three writes of the module docs.
    fn append(&mut self, summary_start: u64) -> Result<(), McapError> {
        if self.pending.is_empty() && summary_start == 0 {
            return Ok(());
        }
        let old_tail = self.tail_at;
        let data_at = old_tail + TAIL_BYTES as u64;
        // A filler so that the new footer does not straddle a page (write 3 of the next
        // append must be one page's).
        let end = data_at + self.pending.len() as u64;
        let room = PAGE - end % PAGE;
        if room < TAIL_BYTES as u64 {
            let mut fill = room;
            if fill < RECORD_HEADER as u64 {
                fill += PAGE;
            }
            filler(&mut self.pending, fill as usize);
        }
        let new_tail = data_at + self.pending.len() as u64;
        // 1: the new footer, past the gap
        self.file
            .write_all_at(&tail(summary_start), new_tail)
            .map_err(|e| self.error(&e))?;
        // 2: the records into the gap
        self.file
            .write_all_at(&self.pending, data_at)
            .map_err(|e| self.error(&e))?;
        // 3: the old footer becomes a record every reader skips
        let mut skip = [0u8; TAIL_BYTES];
        skip[0] = op::FILLER;
        skip[1..RECORD_HEADER]
            .copy_from_slice(&((TAIL_BYTES - RECORD_HEADER) as u64).to_le_bytes());
        self.file
            .write_all_at(&skip, old_tail)
            .map_err(|e| self.error(&e))?;
        self.tail_at = new_tail;
        self.pending.clear();
        Ok(())
    }

    /// Writes the data end, the summary and the final footer.
    pub fn finish(&mut self) -> Result<(), McapError> {
        if self.finished {
            return Ok(());
        }
        record(&mut self.pending, op::DATA_END, |b| {
            b.extend_from_slice(&0u32.to_le_bytes())
        });
        // the summary starts right after the data: the position of the pending records on file
        // is behind the current footer
        let data_at = self.tail_at + TAIL_BYTES as u64;
        let summary_start = data_at + self.pending.len() as u64;
        let definitions = std::mem::take(&mut self.definitions);
        self.pending.extend_from_slice(&definitions);
        let n_channels = if self.latency.is_some() { 3 } else { 2 };
        let counts = self.counts;
        let (first, last) = (self.first_time.unwrap_or(0), self.last_time);
        let schemas = self.schemas;
        record(&mut self.pending, op::STATISTICS, |b| {
            b.extend_from_slice(&counts.iter().sum::<u64>().to_le_bytes());
            b.extend_from_slice(&schemas.to_le_bytes());
            b.extend_from_slice(&(n_channels as u32).to_le_bytes());
            b.extend_from_slice(&0u32.to_le_bytes()); // attachments
            b.extend_from_slice(&1u32.to_le_bytes()); // metadata
            b.extend_from_slice(&0u32.to_le_bytes()); // chunks
            b.extend_from_slice(&first.to_le_bytes());
            b.extend_from_slice(&last.to_le_bytes());
            let mut entries = Vec::new();
            for (id, n) in counts.iter().enumerate().take(n_channels) {
                entries.extend_from_slice(&(id as u16).to_le_bytes());
                entries.extend_from_slice(&n.to_le_bytes());
            }
            bytes(b, &entries);
        });
        let (meta_offset, meta_length) = self.metadata_at;
        record(&mut self.pending, op::METADATA_INDEX, |b| {
            b.extend_from_slice(&meta_offset.to_le_bytes());
            b.extend_from_slice(&meta_length.to_le_bytes());
            string(b, "run");
        });
        self.append(summary_start)?;
        self.file.flush().map_err(|e| self.error(&e))?;
        self.finished = true;
        Ok(())
    }
}

/// Appends a record: opcode, length (u64), then what `body` writes.
fn record(buf: &mut Vec<u8>, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
    buf.push(opcode);
    let at = buf.len();
    buf.extend_from_slice(&[0; 8]);
    body(buf);
    let length = (buf.len() - at - 8) as u64;
    buf[at..at + 8].copy_from_slice(&length.to_le_bytes());
}

/// A private record of `total` bytes (at least [`RECORD_HEADER`]) that readers skip.
fn filler(buf: &mut Vec<u8>, total: usize) {
    buf.push(op::FILLER);
    buf.extend_from_slice(&((total - RECORD_HEADER) as u64).to_le_bytes());
    buf.resize(buf.len() + total - RECORD_HEADER, 0);
}

/// A footer without summary offsets or CRC (0: not given), and the closing magic.
fn tail(summary_start: u64) -> [u8; TAIL_BYTES] {
    let mut t = [0u8; TAIL_BYTES];
    t[0] = op::FOOTER;
    t[1..9].copy_from_slice(&20u64.to_le_bytes());
    t[9..17].copy_from_slice(&summary_start.to_le_bytes());
    // summary offset start and summary CRC stay 0 (none)
    t[TAIL_BYTES - MAGIC.len()..].copy_from_slice(&MAGIC);
    t
}

/// MCAP's string: u32 byte length, UTF-8.
fn string(buf: &mut Vec<u8>, s: &str) {
    bytes(buf, s.as_bytes());
}

/// MCAP's bytes (and map body): u32 byte length, then the bytes.
fn bytes(buf: &mut Vec<u8>, b: &[u8]) {
    buf.extend_from_slice(&(b.len() as u32).to_le_bytes());
    buf.extend_from_slice(b);
}

/// MCAP's map of strings: u32 byte length, then key and value strings.
fn map(buf: &mut Vec<u8>, entries: &[(&str, String)]) {
    let sorted: BTreeMap<&str, &str> = entries.iter().map(|(k, v)| (*k, v.as_str())).collect();
    let mut body = Vec::new();
    for (k, v) in sorted {
        string(&mut body, k);
        string(&mut body, v);
    }
    bytes(buf, &body);
}

/// A JSON value of a message.
enum Value {
    Int(u64),
    Num(f64),
    Null,
}

/// Writes `{"name":value,…}`; numbers in Rust's shortest round-trip form, non-finite as null.
fn object<'a>(buf: &mut Vec<u8>, fields: impl Iterator<Item = (&'a str, Value)>) {
    buf.push(b'{');
    for (i, (name, value)) in fields.enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        // serde_json escapes the name (state names such as `x[1]` need none, but any name is
        // valid JSON); writing into a Vec cannot fail.
        let _ = serde_json::to_writer(&mut *buf, name);
        buf.push(b':');
        let _ = match value {
            Value::Int(v) => write!(buf, "{v}"),
            Value::Num(v) if v.is_finite() => write!(buf, "{v:?}"),
            Value::Num(_) | Value::Null => write!(buf, "null"),
        };
    }
    buf.push(b'}');
}

/// The JSON Schema of a message of numeric fields `names` (`k` an integer); `nullable`: the
/// fields after `t` may be null.
fn json_schema(title: &str, names: &[&str], nullable: bool) -> String {
    let props: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .map(|&n| {
            let ty = match n {
                "k" => serde_json::json!("integer"),
                "t" => serde_json::json!("number"),
                _ if nullable => serde_json::json!(["number", "null"]),
                _ => serde_json::json!("number"),
            };
            (n.to_owned(), serde_json::json!({ "type": ty }))
        })
        .collect();
    serde_json::json!({
        "title": title,
        "type": "object",
        "properties": props,
        "required": names,
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_json_with_exact_numbers() {
        let mut buf = Vec::new();
        object(
            &mut buf,
            [
                ("k", Value::Int(3)),
                ("t", Value::Num(0.1 + 0.2)),
                ("x[1]", Value::Num(f64::NAN)),
                ("q\"", Value::Num(-1e-300)),
            ]
            .into_iter(),
        );
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["k"], 3);
        assert_eq!(v["t"].as_f64().unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(v["x[1]"].is_null());
        assert_eq!(v["q\""].as_f64(), Some(-1e-300));
    }

    fn columns() -> McapColumns {
        McapColumns {
            trajectory: vec!["t".into(), "q1".into()],
            controller: vec!["w".into()],
        }
    }

    #[test]
    fn the_file_ends_with_a_footer_inside_one_page_after_every_flush() {
        let dir = std::env::temp_dir().join(format!("mcap-tail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.mcap");
        let mut log = McapLog::create(&path, columns(), false, &[]).unwrap();
        let mut flushes = 0;
        for k in 0..3000u64 {
            let before = log.tail_at;
            log.write_sample(k, k as f64 * 1e-3, [0.5].into_iter(), 1.0, &[2.0])
                .unwrap();
            if log.tail_at != before {
                flushes += 1;
                let file = std::fs::read(&path).unwrap();
                assert_eq!(file.len() as u64, log.tail_at + TAIL_BYTES as u64);
                assert_eq!(file[log.tail_at as usize], op::FOOTER);
                assert_eq!(&file[file.len() - 8..], &MAGIC);
                let start = log.tail_at % PAGE;
                assert!(
                    start + TAIL_BYTES as u64 <= PAGE,
                    "footer at {}",
                    log.tail_at
                );
            }
        }
        assert!(flushes > 10, "{flushes} flushes");
        log.finish().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}
