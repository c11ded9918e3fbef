//! Writing a recording: the MCAP [`Sink`] (Ambit's schemas and channels) and the writer thread.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde_json::{Value, json};

use super::RecordingHub;

/// The MCAP writer with Ambit's schema and channel bookkeeping.
pub struct Sink {
    writer: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
    channels: BTreeMap<String, u16>,
    messages: u64,
}

impl Sink {
    /// Creates `path` (chunked, uncompressed: the writer thread must keep up cheaply).
    pub fn create(path: &Path) -> Result<Self, String> {
        let file =
            File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let writer = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(256 * 1024))
            .profile("ambit")
            .library(concat!("ambit ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| format!("cannot start MCAP file {}: {e}", path.display()))?;
        Ok(Self {
            writer,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            messages: 0,
        })
    }

    pub(super) fn channel(
        &mut self,
        topic: &str,
        type_name: &str,
        example: &Value,
    ) -> Result<u16, String> {
        if let Some(c) = self.channels.get(topic) {
            return Ok(*c);
        }
        let schema = match self.schemas.get(type_name) {
            Some(s) => *s,
            None => {
                let mut s = json_schema(example);
                s["title"] = json!(type_name);
                s["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
                let id = self
                    .writer
                    .add_schema(type_name, "jsonschema", s.to_string().as_bytes())
                    .map_err(|e| e.to_string())?;
                self.schemas.insert(type_name.to_string(), id);
                id
            }
        };
        let c = self
            .writer
            .add_channel(schema, topic, "json", &BTreeMap::new())
            .map_err(|e| e.to_string())?;
        self.channels.insert(topic.to_string(), c);
        Ok(c)
    }

    pub(super) fn write(
        &mut self,
        channel: u16,
        seq: u64,
        stamp_ns: u64,
        data: &[u8],
    ) -> Result<(), String> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: seq as u32,
            log_time: stamp_ns,
            publish_time: stamp_ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| e.to_string())?;
        self.messages += 1;
        Ok(())
    }

    /// Copies every message of another Ambit MCAP file (a child process's part).
    pub fn append_file(&mut self, path: &Path) -> Result<u64, String> {
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).map_err(|e| e.to_string())? {
            let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
            let type_name = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            let schema = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.data.to_vec())
                .unwrap_or_default();
            let c = match self.channels.get(&m.channel.topic) {
                Some(c) => *c,
                None => {
                    let id = match self.schemas.get(&type_name) {
                        Some(s) => *s,
                        None => {
                            let id = self
                                .writer
                                .add_schema(&type_name, "jsonschema", &schema)
                                .map_err(|e| e.to_string())?;
                            self.schemas.insert(type_name.clone(), id);
                            id
                        }
                    };
                    let c = self
                        .writer
                        .add_channel(id, &m.channel.topic, "json", &BTreeMap::new())
                        .map_err(|e| e.to_string())?;
                    self.channels.insert(m.channel.topic.clone(), c);
                    c
                }
            };
            self.write(c, m.sequence as u64, m.log_time, &m.data)?;
            n += 1;
        }
        Ok(n)
    }

    /// Writes the summary and closes the file; returns the message count.
    pub fn finish(mut self) -> Result<u64, String> {
        self.writer.finish().map_err(|e| e.to_string())?;
        Ok(self.messages)
    }
}

/// A JSON Schema inferred from an example value (the type's all-zero message).
pub fn json_schema(v: &Value) -> Value {
    match v {
        Value::Null => json!({}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::Number(n) if n.is_f64() => json!({"type": "number"}),
        Value::Number(_) => json!({"type": "integer"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Array(a) => {
            json!({"type": "array", "items": a.first().map(json_schema).unwrap_or(json!({}))})
        }
        Value::Object(o) => {
            let props: serde_json::Map<String, Value> =
                o.iter().map(|(k, v)| (k.clone(), json_schema(v))).collect();
            json!({"type": "object", "properties": props})
        }
    }
}

/// The writer thread of a process's recording.
pub struct RecordingWriter {
    stop: Arc<AtomicBool>,
    handle: std::thread::JoinHandle<Result<Sink, String>>,
    hub: Arc<RecordingHub>,
    path: PathBuf,
}

impl RecordingWriter {
    /// Starts writing `hub`'s taps to `path`.
    pub fn start(hub: Arc<RecordingHub>, path: &Path) -> Result<Self, String> {
        let mut sink = Sink::create(path)?;
        let stop = Arc::new(AtomicBool::new(false));
        let (s, h) = (stop.clone(), hub.clone());
        let handle = std::thread::Builder::new()
            .name("ambit-recorder".into())
            .spawn(move || {
                loop {
                    let done = s.load(Ordering::Acquire);
                    let mut n = 0;
                    if let Ok(mut drains) = h.drains.lock() {
                        for d in drains.iter_mut() {
                            n += d.drain(&mut sink)?;
                        }
                    }
                    if done {
                        return Ok(sink);
                    }
                    if n == 0 {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                }
            })
            .map_err(|e| format!("cannot start the recorder thread: {e}"))?;
        Ok(Self {
            stop,
            handle,
            hub,
            path: path.to_path_buf(),
        })
    }

    /// Drains what is left and returns the open sink (to append child parts, then finish).
    pub fn stop(self) -> Result<(Sink, u64), String> {
        self.stop.store(true, Ordering::Release);
        let sink = self
            .handle
            .join()
            .map_err(|_| "the recorder thread panicked".to_string())?;
        let sink = sink.map_err(|e| format!("recording {}: {e}", self.path.display()))?;
        Ok((sink, self.hub.dropped()))
    }
}
