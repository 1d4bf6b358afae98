//! Recordings as MCAP with JSON-schema channels, so Foxglove opens them as they are.
//!
//! A Tactus recording is an ordinary MCAP file: every channel carries JSON messages
//! (`message_encoding = "json"`) described by a JSON Schema (`schema encoding = "jsonschema"`),
//! which is what Foxglove needs to plot any field by its message path. On top of MCAP a Tactus
//! file has one metadata record named `tactus` that says which kind of recording it is
//! (`format`) and which layout of that kind (`schema_version`), so a reader refuses a file of
//! another kind or a newer layout with a clear message instead of misreading it.
//!
//! This module knows nothing about what is recorded: the producers (the tactile controller's
//! runner, for instance) define their message types and schemas and use [`McapWriter`] and
//! [`McapReader`] to move them to and from disk. Files are written uncompressed (the `mcap`
//! crate's zstd and lz4 features compile C code), in chunks with a summary and indexes.
//!
//! # A recording that is killed
//! Messages collect in memory in the current chunk, and each chunk is written to the file
//! (unbuffered) as soon as it holds [`CHUNK_BYTES`]. A process killed mid-run (SIGKILL, a
//! crash) therefore leaves a file without a summary whose finished chunks are all on disk: it
//! loses at most the last, unfinished chunk ([`CHUNK_BYTES`] of messages) and nothing before.
//! [`McapReader`] reads such a file up to its last complete record and says so
//! ([`McapReader::is_complete`]). A power cut can lose more: chunks are not fsynced.
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::IoError;

const FORMAT_NAME: &str = "MCAP";
/// Name of the metadata record that identifies a Tactus recording.
pub const METADATA_NAME: &str = "tactus";
const SCHEMA_ENCODING: &str = "jsonschema";
const MESSAGE_ENCODING: &str = "json";
/// Size at which a chunk is written to disk: what a killed recording loses at most. 32 KiB is
/// about ten cycles of the tactile controller's records (some 3 kB each with their events),
/// half a second at 20 Hz; smaller chunks would add index records for little gain.
pub const CHUNK_BYTES: u64 = 32 * 1024;

/// A channel added to a [`McapWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelId(u16);

/// Writes a Tactus recording: JSON messages on JSON-schema channels.
///
/// Messages are serialised into one reused buffer, so a long recording does not allocate per
/// message once the buffer has grown to the largest message.
pub struct McapWriter {
    path: PathBuf,
    inner: Option<::mcap::Writer<File>>,
    buf: Vec<u8>,
    sequence: Vec<u32>,
}

fn mcap_err(path: &Path, e: ::mcap::McapError) -> IoError {
    match e {
        ::mcap::McapError::Io(source) => IoError::io(path, source),
        other => IoError::Format {
            path: path.into(),
            format: FORMAT_NAME,
            reason: other.to_string(),
        },
    }
}

/// Converts a time in seconds to MCAP's nanoseconds; negative or non-finite times are refused.
fn to_nanos(path: &Path, time_s: f64) -> Result<u64, IoError> {
    if !time_s.is_finite() || time_s < 0.0 || time_s > (u64::MAX as f64) * 1e-9 {
        return Err(IoError::Content {
            path: path.into(),
            what: format!("message time {time_s} s is not a finite, non-negative time"),
        });
    }
    Ok((time_s * 1e9).round() as u64)
}

impl McapWriter {
    /// Creates `path` (truncating it) as a recording of kind `format`, layout `schema_version`.
    pub fn create(path: &Path, format: &str, schema_version: u32) -> Result<Self, IoError> {
        let file = File::create(path).map_err(|e| IoError::io(path, e))?;
        let options = ::mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .library(concat!("tactus/", env!("CARGO_PKG_VERSION")));
        // No buffer between the chunks and the file: a finished chunk is in the file at once,
        // so a killed recording keeps it (see the module doc).
        let mut inner = options.create(file).map_err(|e| mcap_err(path, e))?;
        let mut metadata = BTreeMap::new();
        metadata.insert("format".to_string(), format.to_string());
        metadata.insert("schema_version".to_string(), schema_version.to_string());
        metadata.insert(
            "tactus_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        inner
            .write_metadata(&::mcap::records::Metadata {
                name: METADATA_NAME.to_string(),
                metadata,
            })
            .map_err(|e| mcap_err(path, e))?;
        Ok(Self {
            path: path.into(),
            inner: Some(inner),
            buf: Vec::with_capacity(4096),
            sequence: Vec::new(),
        })
    }

    fn writer(&mut self) -> Result<&mut ::mcap::Writer<File>, IoError> {
        let path = &self.path;
        self.inner.as_mut().ok_or_else(|| IoError::Content {
            path: path.clone(),
            what: "the recording was already finished".into(),
        })
    }

    /// Adds a channel on `topic` whose messages are JSON described by `json_schema` (a JSON
    /// Schema document, given as text). The schema must itself be valid JSON.
    pub fn add_json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &str,
    ) -> Result<ChannelId, IoError> {
        if let Err(e) = serde_json::from_str::<serde_json::Value>(json_schema) {
            return Err(IoError::Content {
                path: self.path.clone(),
                what: format!("the schema {schema_name} of {topic} is not JSON: {e}"),
            });
        }
        let path = self.path.clone();
        let w = self.writer()?;
        let schema = w
            .add_schema(schema_name, SCHEMA_ENCODING, json_schema.as_bytes())
            .map_err(|e| mcap_err(&path, e))?;
        let id = w
            .add_channel(schema, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| mcap_err(&path, e))?;
        let idx = usize::from(id);
        if self.sequence.len() <= idx {
            self.sequence.resize(idx + 1, 0);
        }
        Ok(ChannelId(id))
    }

    /// Writes `message` as JSON on `channel`, stamped `time_s` seconds (log and publish time).
    pub fn write<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        time_s: f64,
        message: &T,
    ) -> Result<(), IoError> {
        let nanos = to_nanos(&self.path, time_s)?;
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message).map_err(|e| IoError::Content {
            path: self.path.clone(),
            what: format!("cannot serialise a message: {e}"),
        })?;
        let idx = usize::from(channel.0);
        let sequence = match self.sequence.get_mut(idx) {
            Some(s) => {
                *s = s.wrapping_add(1);
                *s
            }
            None => {
                return Err(IoError::Content {
                    path: self.path.clone(),
                    what: format!("channel {} was not added to this recording", channel.0),
                });
            }
        };
        let header = ::mcap::records::MessageHeader {
            channel_id: channel.0,
            sequence,
            log_time: nanos,
            publish_time: nanos,
        };
        let path = self.path.clone();
        let Some(w) = self.inner.as_mut() else {
            return Err(IoError::Content {
                path,
                what: "the recording was already finished".into(),
            });
        };
        w.write_to_known_channel(&header, &self.buf)
            .map_err(|e| mcap_err(&path, e))
    }

    /// Writes the summary and footer and closes the file. A recording that is dropped without
    /// `finish` is finished on drop, but errors are then lost.
    pub fn finish(mut self) -> Result<(), IoError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<(), IoError> {
        if let Some(mut w) = self.inner.take() {
            w.finish().map_err(|e| mcap_err(&self.path, e))?;
            let mut out = w.into_inner();
            std::io::Write::flush(&mut out).map_err(|e| IoError::io(&self.path, e))?;
        }
        Ok(())
    }
}

impl Drop for McapWriter {
    fn drop(&mut self) {
        // Best effort: a recording interrupted by an error upstream still gets its summary.
        let _ = self.finish_inner();
    }
}

/// One channel of a recording, as the reader sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    pub topic: String,
    pub schema_name: Option<String>,
    pub schema_encoding: Option<String>,
    pub message_encoding: String,
    pub messages: usize,
}

/// Reads a Tactus recording written by [`McapWriter`] (or any MCAP file with JSON channels and
/// the `tactus` metadata record).
pub struct McapReader {
    path: PathBuf,
    data: Vec<u8>,
    format: String,
    schema_version: u32,
    /// Whether the file has its summary and footer (its writer finished).
    complete: bool,
}

impl McapReader {
    /// Opens `path`, checking that it is a recording of kind `format` whose layout is at most
    /// `supported_version`.
    pub fn open(path: &Path, format: &str, supported_version: u32) -> Result<Self, IoError> {
        let data = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
        let metadata = find_metadata(path, &data)?;
        let found_format = metadata.get("format").cloned().unwrap_or_default();
        if found_format != format {
            return Err(IoError::Format {
                path: path.into(),
                format: FORMAT_NAME,
                reason: format!("it is a {found_format:?} recording, not a {format:?} recording"),
            });
        }
        let version_text = metadata.get("schema_version").cloned().unwrap_or_default();
        let schema_version = version_text.parse::<u32>().map_err(|_| IoError::Format {
            path: path.into(),
            format: FORMAT_NAME,
            reason: format!("schema_version {version_text:?} is not a number"),
        })?;
        if schema_version == 0 || schema_version > supported_version {
            return Err(IoError::Version {
                path: path.into(),
                format: FORMAT_NAME,
                found: schema_version.to_string(),
                supported: format!("{format} 1 to {supported_version}"),
            });
        }
        let complete = matches!(::mcap::Summary::read(&data), Ok(Some(_)));
        Ok(Self {
            path: path.into(),
            data,
            format: found_format,
            schema_version,
            complete,
        })
    }

    /// Whether the recording was finished. An unfinished one (its writer was killed) is read up
    /// to its last complete record: every chunk written before the kill.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The recording's kind.
    pub fn format(&self) -> &str {
        &self.format
    }

    /// The layout version the file was written with.
    pub fn schema_version(&self) -> u32 {
        self.schema_version
    }

    /// The messages in file order. A finished file is read and checked to its end; an
    /// unfinished one ends at its last complete record, where the writer was killed (a record
    /// cut off there is what was lost, not an error), and has no data end record to stop at.
    fn stream(
        &self,
    ) -> Result<impl Iterator<Item = Result<::mcap::Message<'static>, IoError>> + '_, IoError> {
        let stream = if self.complete {
            ::mcap::MessageStream::new(&self.data)
        } else {
            let options = ::mcap::read::Options::IgnoreEndMagic.into();
            ::mcap::MessageStream::new_with_options(&self.data, options)
        }
        .map_err(|e| mcap_err(&self.path, e))?;
        let complete = self.complete;
        Ok(stream
            .take_while(move |m| {
                complete
                    || !matches!(
                        m,
                        Err(::mcap::McapError::UnexpectedEof | ::mcap::McapError::UnexpectedEoc)
                    )
            })
            .map(|m| m.map_err(|e| mcap_err(&self.path, e))))
    }

    /// Every channel that carries at least one message, in order of first appearance.
    pub fn topics(&self) -> Result<Vec<TopicInfo>, IoError> {
        let mut out: Vec<TopicInfo> = Vec::new();
        for msg in self.stream()? {
            let msg = msg?;
            let ch = &msg.channel;
            match out.iter_mut().find(|t| t.topic == ch.topic) {
                Some(t) => t.messages += 1,
                None => out.push(TopicInfo {
                    topic: ch.topic.clone(),
                    schema_name: ch.schema.as_ref().map(|s| s.name.clone()),
                    schema_encoding: ch.schema.as_ref().map(|s| s.encoding.clone()),
                    message_encoding: ch.message_encoding.clone(),
                    messages: 1,
                }),
            }
        }
        Ok(out)
    }

    /// The JSON Schema text of `topic`'s channel, if the topic exists and has one.
    pub fn schema(&self, topic: &str) -> Result<Option<String>, IoError> {
        for msg in self.stream()? {
            let msg = msg?;
            if msg.channel.topic == topic {
                return Ok(msg
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| String::from_utf8_lossy(&s.data).into_owned()));
            }
        }
        Ok(None)
    }

    /// Every message on `topic`, in file order, with its log time in seconds, decoded from JSON
    /// into `T`. A message that does not decode is an error naming its topic and sequence.
    pub fn read<T: DeserializeOwned>(&self, topic: &str) -> Result<Vec<(f64, T)>, IoError> {
        let mut out = Vec::new();
        for msg in self.stream()? {
            let msg = msg?;
            if msg.channel.topic != topic {
                continue;
            }
            if msg.channel.message_encoding != MESSAGE_ENCODING {
                return Err(IoError::Content {
                    path: self.path.clone(),
                    what: format!(
                        "{topic} is encoded as {:?}, not JSON",
                        msg.channel.message_encoding
                    ),
                });
            }
            let value: T = serde_json::from_slice(&msg.data).map_err(|e| IoError::Content {
                path: self.path.clone(),
                what: format!("message {} on {topic} does not decode: {e}", msg.sequence),
            })?;
            out.push((msg.log_time as f64 * 1e-9, value));
        }
        Ok(out)
    }
}

/// The `tactus` metadata record: from the summary's index when the file has one, else by a
/// linear scan (a file whose writer died before the summary).
fn find_metadata(path: &Path, data: &[u8]) -> Result<BTreeMap<String, String>, IoError> {
    let not_tactus = || IoError::Format {
        path: path.into(),
        format: FORMAT_NAME,
        reason: format!(
            "it has no {METADATA_NAME:?} metadata record, so it is not a Tactus recording"
        ),
    };
    if let Ok(Some(summary)) = ::mcap::Summary::read(data) {
        if let Some(index) = summary
            .metadata_indexes
            .iter()
            .find(|i| i.name == METADATA_NAME)
        {
            let m = ::mcap::read::metadata(data, index).map_err(|e| mcap_err(path, e))?;
            return Ok(m.metadata);
        }
        return Err(not_tactus());
    }
    let reader = ::mcap::read::LinearReader::new_with_options(
        data,
        ::mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(|e| mcap_err(path, e))?;
    for record in reader {
        match record {
            Ok(::mcap::records::Record::Metadata(m)) if m.name == METADATA_NAME => {
                return Ok(m.metadata);
            }
            Ok(_) => {}
            Err(e) => return Err(mcap_err(path, e)),
        }
    }
    Err(not_tactus())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Sample {
        time: f64,
        values: Vec<f64>,
        label: String,
    }

    const SCHEMA: &str = r#"{"type":"object","properties":{"time":{"type":"number"},"values":{"type":"array","items":{"type":"number"}},"label":{"type":"string"}},"required":["time","values","label"]}"#;

    fn tmp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("tactus-io-mcap-{}-{name}.mcap", std::process::id()))
    }

    #[test]
    fn round_trip_keeps_messages_times_and_schemas() {
        let path = tmp("roundtrip");
        let mut w = McapWriter::create(&path, "test-run", 2).unwrap();
        let a = w.add_json_channel("/a", "Sample", SCHEMA).unwrap();
        let b = w.add_json_channel("/b", "Sample", SCHEMA).unwrap();
        let samples: Vec<Sample> = (0..50)
            .map(|i| Sample {
                time: i as f64 * 0.05,
                values: vec![i as f64, -(i as f64) / 3.0],
                label: format!("s{i}"),
            })
            .collect();
        for s in &samples {
            w.write(a, s.time, s).unwrap();
        }
        w.write(b, 1.0, &samples[3]).unwrap();
        w.finish().unwrap();

        let r = McapReader::open(&path, "test-run", 2).unwrap();
        assert_eq!(r.schema_version(), 2);
        let back: Vec<(f64, Sample)> = r.read("/a").unwrap();
        assert_eq!(back.len(), samples.len());
        for ((t, s), orig) in back.iter().zip(&samples) {
            assert!((t - orig.time).abs() < 1e-9);
            assert_eq!(s, orig);
        }
        let topics = r.topics().unwrap();
        assert_eq!(topics.len(), 2);
        assert_eq!(topics[0].messages, 50);
        assert_eq!(topics[1].messages, 1);
        assert_eq!(topics[0].schema_encoding.as_deref(), Some("jsonschema"));
        assert_eq!(topics[0].message_encoding, "json");
        assert_eq!(r.schema("/a").unwrap().as_deref(), Some(SCHEMA));
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn wrong_kind_newer_layout_and_garbage_are_refused() {
        let path = tmp("kinds");
        let mut w = McapWriter::create(&path, "test-run", 3).unwrap();
        let a = w.add_json_channel("/a", "Sample", SCHEMA).unwrap();
        w.write(a, 0.0, &1.0).unwrap();
        w.finish().unwrap();
        assert!(matches!(
            McapReader::open(&path, "other-run", 3),
            Err(IoError::Format { .. })
        ));
        assert!(matches!(
            McapReader::open(&path, "test-run", 2),
            Err(IoError::Version { .. })
        ));
        let bad = tmp("garbage");
        std::fs::write(&bad, b"not an mcap file at all").unwrap();
        let err = McapReader::open(&bad, "test-run", 3).err().unwrap();
        assert!(err.to_string().contains("MCAP"), "{err}");
        std::fs::remove_file(&path).ok();
        std::fs::remove_file(&bad).ok();
    }

    #[test]
    fn bad_times_schemas_and_messages_are_errors() {
        let path = tmp("bad");
        let mut w = McapWriter::create(&path, "test-run", 1).unwrap();
        assert!(w.add_json_channel("/a", "S", "{not json").is_err());
        let a = w.add_json_channel("/a", "Sample", SCHEMA).unwrap();
        assert!(w.write(a, -1.0, &1.0).is_err());
        assert!(w.write(a, f64::NAN, &1.0).is_err());
        w.write(a, 0.5, &"a string, not a Sample").unwrap();
        w.finish().unwrap();
        let r = McapReader::open(&path, "test-run", 1).unwrap();
        let err = r.read::<Sample>("/a").err().unwrap();
        assert!(err.to_string().contains("/a"), "{err}");
        std::fs::remove_file(&path).ok();
    }

    /// A writer that never finishes (its process killed: no drop, no summary) leaves every
    /// chunk it wrote before in the file, and the reader reads them, losing at most the last
    /// chunk. With a buffered writer or one chunk a file this would read nothing.
    #[test]
    fn a_killed_recording_keeps_every_finished_chunk() {
        let path = tmp("killed");
        let mut w = McapWriter::create(&path, "test-run", 1).unwrap();
        let a = w.add_json_channel("/a", "Sample", SCHEMA).unwrap();
        let sample = |i: usize| Sample {
            time: i as f64,
            values: vec![i as f64; 8],
            label: format!("sample {i}"),
        };
        let n = 2000;
        for i in 0..n {
            w.write(a, i as f64, &sample(i)).unwrap();
        }
        let per_message = serde_json::to_vec(&sample(n)).unwrap().len() as u64 + 30;
        std::mem::forget(w);
        let r = McapReader::open(&path, "test-run", 1).unwrap();
        assert!(!r.is_complete());
        let back: Vec<(f64, Sample)> = r.read("/a").unwrap();
        let lost = (n - back.len()) as u64;
        assert!(
            lost * per_message <= CHUNK_BYTES + per_message,
            "lost {lost} of {n} messages"
        );
        for (i, (t, s)) in back.iter().enumerate() {
            assert!((t - i as f64).abs() < 1e-9);
            assert_eq!(s, &sample(i));
        }
        // Cut in the middle of a chunk too: the chunks before it still read.
        let data = std::fs::read(&path).unwrap();
        std::fs::write(&path, &data[..data.len() - 100]).unwrap();
        let cut = McapReader::open(&path, "test-run", 1).unwrap();
        let fewer = cut.read::<Sample>("/a").unwrap().len();
        assert!(fewer > 0 && fewer <= back.len(), "{fewer}");
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn unfinished_file_is_still_identified() {
        let path = tmp("unfinished");
        let mut w = McapWriter::create(&path, "test-run", 1).unwrap();
        let a = w.add_json_channel("/a", "Sample", SCHEMA).unwrap();
        w.write(a, 0.0, &2.0).unwrap();
        w.finish().unwrap();
        // Cut the summary and footer off: the metadata is found by scanning.
        let data = std::fs::read(&path).unwrap();
        let cut = tmp("unfinished-cut");
        std::fs::write(&cut, &data[..data.len() / 2]).unwrap();
        let meta = find_metadata(&cut, &std::fs::read(&cut).unwrap()).unwrap();
        assert_eq!(meta.get("format").map(String::as_str), Some("test-run"));
        std::fs::remove_file(&path).ok();
        std::fs::remove_file(&cut).ok();
    }
}
