//! Reads a recording: checks chunk CRCs, schemas, timestamps, joint names and values, and
//! collects `/joint_states` (and `/desired`, `/object`, session metadata when present).
//!
//! Every problem is an error naming the file, the topic and the time or message number; nothing
//! is skipped silently. A truncated (unfinished) recording is reported as such, with how many
//! messages were read before the cut.

use std::collections::BTreeMap;
use std::path::Path;

use super::messages::{JointState, ObjectInfo};
use super::{topics, DatasetError};

/// The joint data of a recording.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// Joint names, in the order of every row.
    pub joint_names: Vec<String>,
    /// Message times of `/joint_states` (ns), strictly increasing.
    pub time_ns: Vec<u64>,
    /// Potentiometer readings per message (V).
    pub position: Vec<Vec<f64>>,
    /// Measured pressure differences per message (V); empty rows if the bag has no efforts.
    pub effort: Vec<Vec<f64>>,
    /// Velocities per message; empty rows when the robot has no velocity sensors (ours).
    pub velocity: Vec<Vec<f64>>,
    /// `/desired` readings, if recorded, with their times.
    pub desired: Vec<(u64, Vec<f64>)>,
    /// `/object` messages with their times.
    pub objects: Vec<(u64, ObjectInfo)>,
    /// Session metadata (MCAP Metadata records, `name/key` → value).
    pub metadata: BTreeMap<String, String>,
    /// Messages per topic.
    pub counts: BTreeMap<String, u64>,
    /// Schema name per topic.
    pub schemas: BTreeMap<String, String>,
    /// First and last log time (ns) per topic.
    pub time_spans: BTreeMap<String, (u64, u64)>,
    /// `/joint_states` messages skipped under [`ReadOptions::skip_bad_samples`], per reason.
    pub skipped: BTreeMap<String, u64>,
}

/// How strict the reader is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Skip (and count in [`Recording::skipped`]) a `/joint_states` message that cannot be
    /// used: undecodable, non-finite values, joint names or sizes unlike the first message's,
    /// or a timestamp that does not follow the previous one. A glitch of one sample in a long
    /// robot log then costs the windows around it (windows never span the gap) instead of
    /// the whole file. Damage to the file itself (truncation, chunk CRC, schemas, a missing
    /// topic) stays an error. Off by default: a simulated recording has no bad samples, so
    /// one there is a bug to see.
    pub skip_bad_samples: bool,
}

/// A short reason for a skipped message (the error without where it was).
fn skip_reason(e: &DatasetError) -> String {
    match e {
        DatasetError::Invalid { what, .. } if what.starts_with("joint names") => {
            "joint names differ from the first message's".into()
        }
        DatasetError::Invalid { what, .. } if what.starts_with("value") => {
            "a non-finite value".into()
        }
        DatasetError::Invalid { .. } => "sizes differ from the joint names".into(),
        DatasetError::NonFinite { .. } => "a non-finite value".into(),
        _ => "undecodable message".into(),
    }
}

fn check_joint_state(
    path: &Path,
    topic: &str,
    index: usize,
    msg: &JointState,
    names: &[String],
) -> Result<(), DatasetError> {
    let here = || {
        format!(
            "{} {topic} message {index} (t = {} ns)",
            path.display(),
            msg.stamp_ns
        )
    };
    if msg.name != names {
        return Err(DatasetError::Invalid {
            at: here(),
            what: format!(
                "joint names {:?} differ from the first message's {:?}",
                msg.name, names
            ),
        });
    }
    if msg.position.len() != names.len()
        || !(msg.effort.is_empty() || msg.effort.len() == names.len())
        || !(msg.velocity.is_empty() || msg.velocity.len() == names.len())
    {
        return Err(DatasetError::Invalid {
            at: here(),
            what: format!(
                "{} names but {} positions, {} velocities and {} efforts",
                names.len(),
                msg.position.len(),
                msg.velocity.len(),
                msg.effort.len()
            ),
        });
    }
    if let Some((i, v)) = msg
        .position
        .iter()
        .chain(&msg.velocity)
        .chain(&msg.effort)
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(DatasetError::Invalid {
            at: here(),
            what: format!("value {i} is {v}"),
        });
    }
    Ok(())
}

/// Opens a file for streaming, naming it in the error; also returns its record length limit
/// ([`record_limit`] of its size).
fn open_file(path: &Path) -> Result<(std::io::BufReader<std::fs::File>, usize), DatasetError> {
    let io = |e: std::io::Error| DatasetError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    Ok((
        std::io::BufReader::with_capacity(1 << 16, file),
        record_limit(len),
    ))
}

/// Longest record (and decompressed chunk) the reader accepts (bytes). The MCAP reader
/// allocates a record's declared length up front, so without a bound a corrupt length (easy in
/// an lz4 chunk, which has no checksum of its own) would abort the process for lack of memory.
const MAX_RECORD_BYTES: usize = 1 << 30;

/// Largest ratio of a chunk's decompressed to its file size the limit allows for.
const MAX_COMPRESSION_RATIO: u64 = 1024;

/// The record length limit of a file of `len` bytes: what its chunks can decompress to
/// (`len` × [`MAX_COMPRESSION_RATIO`]), at least 64 MiB, at most [`MAX_RECORD_BYTES`]. So a
/// small corrupt file declaring a huge record allocates at most 64 MiB, not 1 GiB.
fn record_limit(len: u64) -> usize {
    let limit = len
        .saturating_mul(MAX_COMPRESSION_RATIO)
        .clamp(1 << 26, MAX_RECORD_BYTES as u64);
    usize::try_from(limit).unwrap_or(MAX_RECORD_BYTES)
}

/// Calls `visit` with each message of an MCAP stream `source` (a file or bytes), in file order,
/// with chunk CRCs checked; `visit` gets the 1-based message number. Memory stays bounded by
/// one chunk. A cut file is reported as unfinished, with how many messages came before the cut.
fn for_each_message<E: From<DatasetError>>(
    path: &Path,
    (source, limit): (impl std::io::Read, usize),
    mut visit: impl FnMut(usize, &mcap::Message) -> Result<(), E>,
) -> Result<(), E> {
    let mcap_err = |read: usize, e: mcap::McapError| {
        DatasetError::Mcap {
        path: path.display().to_string(),
        message: match e {
            mcap::McapError::UnexpectedEof => format!(
                "the recording is unfinished or truncated: it ends in the middle of a record after {read} messages"
            ),
            other => format!("{other} (after {read} messages)"),
        },
    }
    };
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(limit);
    let stream = mcap::io::MessageReader::new_with_options(source, options);
    let mut read = 0usize;
    for message in stream {
        let message = message.map_err(|e| mcap_err(read, e))?;
        read += 1;
        visit(read, &message)?;
    }
    Ok(())
}

impl Recording {
    /// Reads and checks `path`, streaming it (memory bounded by one chunk plus the result).
    pub fn read(path: &Path) -> Result<Self, DatasetError> {
        Self::read_with(path, ReadOptions::default())
    }

    /// [`Recording::read`] with `options`; skipped samples are logged as one warning.
    pub fn read_with(path: &Path, options: ReadOptions) -> Result<Self, DatasetError> {
        let mut rec = Self::from_reader(path, open_file(path)?, options)?;
        rec.metadata = read_metadata(open_file(path)?);
        if !rec.skipped.is_empty() {
            tracing::warn!(
                "{}: skipped {} /joint_states messages: {:?}",
                path.display(),
                rec.skipped.values().sum::<u64>(),
                rec.skipped
            );
        }
        Ok(rec)
    }

    /// Reads a recording held in memory (`path` names it in errors).
    pub fn from_bytes(path: &Path, buf: &[u8]) -> Result<Self, DatasetError> {
        let limit = record_limit(buf.len() as u64);
        let mut rec = Self::from_reader(path, (buf, limit), ReadOptions::default())?;
        rec.metadata = read_metadata((buf, limit));
        Ok(rec)
    }

    /// Streams `path` in segments of `/joint_states` samples, for recordings too long to hold
    /// whole: `visit(segment, first)` gets a [`Recording`] of `segment_len + overlap`
    /// consecutive samples (fewer in the last segment) starting at sample `first` of the file,
    /// with the `/desired` messages from the segment's first sample on and every `/object`
    /// message read so far; consecutive segments share
    /// `overlap` samples, so a window of up to `overlap + 1` samples lies whole in the segment
    /// where it starts. The checks and errors are [`Recording::read_with`]'s; memory stays
    /// bounded by one chunk and one segment (plus the small topics). Returns the number of
    /// samples and the recording's last segment.
    pub fn stream_segments<E: From<DatasetError>>(
        path: &Path,
        options: ReadOptions,
        segment_len: usize,
        overlap: usize,
        mut visit: impl FnMut(&Recording, usize) -> Result<(), E>,
    ) -> Result<(usize, Recording), E> {
        let segment_len = segment_len.max(1);
        let mut first = 0usize;
        let mut rec = Self::scan::<E>(path, open_file(path)?, options, |rec: &mut Recording| {
            if rec.time_ns.len() >= segment_len + overlap {
                visit(rec, first)?;
                rec.time_ns.drain(..segment_len);
                rec.position.drain(..segment_len);
                rec.effort.drain(..segment_len);
                rec.velocity.drain(..segment_len);
                // `/desired` follows the samples; `/object` messages are few and kept.
                if let Some(&start) = rec.time_ns.first() {
                    rec.desired.retain(|(t, _)| *t >= start);
                }
                first += segment_len;
            }
            Ok(())
        })?;
        rec.metadata = read_metadata(open_file(path)?);
        if first == 0 || rec.time_ns.len() > overlap {
            visit(&rec, first)?;
        }
        Ok((first + rec.time_ns.len(), rec))
    }

    /// The messages of a stream, checked (metadata not included).
    fn from_reader(
        path: &Path,
        source: (impl std::io::Read, usize),
        options: ReadOptions,
    ) -> Result<Self, DatasetError> {
        Self::scan(path, source, options, |_| Ok(()))
    }

    /// [`Recording::from_reader`] calling `on_sample` after every `/joint_states` sample kept.
    fn scan<E: From<DatasetError>>(
        path: &Path,
        source: (impl std::io::Read, usize),
        options: ReadOptions,
        mut on_sample: impl FnMut(&mut Recording) -> Result<(), E>,
    ) -> Result<Self, E> {
        let mut rec = Recording::default();
        let mut kept = 0usize;
        let mut last_time: BTreeMap<String, u64> = BTreeMap::new();
        for_each_message::<E>(path, source, |read, message| {
            let topic = message.channel.topic.clone();
            let schema = message
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            *rec.counts.entry(topic.clone()).or_default() += 1;
            rec.schemas
                .entry(topic.clone())
                .or_insert_with(|| schema.clone());
            if let Some(&prev) = last_time.get(&topic) {
                if message.log_time <= prev {
                    if options.skip_bad_samples && topic == topics::JOINT_STATES {
                        *rec.skipped
                            .entry("timestamp does not follow the previous one".into())
                            .or_default() += 1;
                        return Ok(());
                    }
                    return Err(DatasetError::Invalid {
                        at: format!("{} {topic} message {read}", path.display()),
                        what: format!(
                            "timestamp {} ns does not follow {prev} ns (timestamps must increase)",
                            message.log_time
                        ),
                    }
                    .into());
                }
            }
            last_time.insert(topic.clone(), message.log_time);
            rec.time_spans
                .entry(topic.clone())
                .and_modify(|span| span.1 = message.log_time)
                .or_insert((message.log_time, message.log_time));
            let expect = |want: &str| -> Result<(), DatasetError> {
                let encoding = &message.channel.message_encoding;
                if schema != want || encoding != "cdr" {
                    return Err(DatasetError::Schema {
                        path: path.display().to_string(),
                        topic: topic.clone(),
                        expected: format!("{want} in cdr"),
                        found: format!("{schema} in {encoding}"),
                    });
                }
                Ok(())
            };
            match topic.as_str() {
                topics::JOINT_STATES => {
                    expect("sensor_msgs/msg/JointState")?;
                    let checked = JointState::decode(&message.data)
                        .map_err(|e| e.at(path, &topic, read))
                        .and_then(|msg| {
                            let names = if rec.joint_names.is_empty() {
                                &msg.name
                            } else {
                                &rec.joint_names
                            };
                            check_joint_state(path, &topic, read, &msg, names)?;
                            Ok(msg)
                        });
                    let msg = match checked {
                        Ok(msg) => msg,
                        Err(e) if options.skip_bad_samples => {
                            *rec.skipped.entry(skip_reason(&e)).or_default() += 1;
                            return Ok(());
                        }
                        Err(e) => return Err(e.into()),
                    };
                    if rec.joint_names.is_empty() {
                        rec.joint_names = msg.name.clone();
                    }
                    rec.time_ns.push(message.log_time);
                    rec.position.push(msg.position);
                    rec.velocity.push(msg.velocity);
                    rec.effort.push(msg.effort);
                    kept += 1;
                    on_sample(&mut rec)?;
                }
                topics::DESIRED => {
                    expect("sensor_msgs/msg/JointState")?;
                    let msg =
                        JointState::decode(&message.data).map_err(|e| e.at(path, &topic, read))?;
                    rec.desired.push((message.log_time, msg.position));
                }
                topics::OBJECT => {
                    expect("perceive_msgs/msg/ObjectInfo")?;
                    let msg =
                        ObjectInfo::decode(&message.data).map_err(|e| e.at(path, &topic, read))?;
                    rec.objects.push((message.log_time, msg));
                }
                _ => {}
            }
            Ok(())
        })?;
        if kept == 0 {
            return Err(DatasetError::MissingTopic {
                path: path.display().to_string(),
                topic: topics::JOINT_STATES.to_string(),
            }
            .into());
        }
        Ok(rec)
    }

    /// Duration from the first to the last `/joint_states` message (s).
    pub fn duration_secs(&self) -> f64 {
        match (self.time_ns.first(), self.time_ns.last()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => 0.0,
        }
    }
}

/// Session metadata (top-level Metadata records, `name/key` → value) of a stream already
/// checked by the message pass; chunks are skipped, not decompressed.
fn read_metadata((mut source, limit): (impl std::io::Read, usize)) -> BTreeMap<String, String> {
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_record_length_limit(limit);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut out = BTreeMap::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                let n = match source.read(reader.insert(need)) {
                    Ok(n) => n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Err(_) => break,
                };
                reader.notify_read(n);
            }
            Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                if opcode == mcap::records::op::METADATA {
                    if let Ok(mcap::records::Record::Metadata(m)) = mcap::parse_record(opcode, data)
                    {
                        for (k, v) in m.metadata {
                            out.insert(format!("{}/{k}", m.name), v);
                        }
                    }
                }
            }
            Err(_) => break,
        }
    }
    out
}

/// One message of any MCAP file, as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMessage {
    /// Channel topic.
    pub topic: String,
    /// Sequence number.
    pub sequence: u32,
    /// Log time (ns).
    pub log_time: u64,
    /// Publish time (ns).
    pub publish_time: u64,
    /// Payload.
    pub data: Vec<u8>,
}

/// Every message of an MCAP file in file order, with chunk CRCs checked (the generic reader
/// under [`Recording::read`]).
pub fn read_messages(path: &Path) -> Result<Vec<RawMessage>, DatasetError> {
    let mut out = Vec::new();
    visit_messages(path, |m| {
        out.push(m);
        Ok(())
    })?;
    Ok(out)
}

/// Streams every message of an MCAP file in file order to `visit`, with chunk CRCs checked;
/// an error from `visit` stops the stream and is returned as it is.
pub fn visit_messages<E: From<DatasetError>>(
    path: &Path,
    mut visit: impl FnMut(RawMessage) -> Result<(), E>,
) -> Result<(), E> {
    for_each_message(path, open_file(path)?, |_, m: &mcap::Message| {
        visit(RawMessage {
            topic: m.channel.topic.clone(),
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data.to_vec(),
        })
    })
}

/// The `/object` messages of a recording with their log times, streamed (nothing else is
/// decoded): the rod as presented and, where the camera measured it, as measured.
pub fn read_objects(path: &Path) -> Result<Vec<(u64, ObjectInfo)>, DatasetError> {
    let mut objects = Vec::new();
    visit_messages(path, |m| {
        if m.topic == topics::OBJECT {
            let o = ObjectInfo::decode(&m.data)
                .map_err(|e| e.at(path, &m.topic, m.sequence as usize))?;
            objects.push((m.log_time, o));
        }
        Ok::<(), DatasetError>(())
    })?;
    Ok(objects)
}
