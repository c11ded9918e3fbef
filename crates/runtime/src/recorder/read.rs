//! Reading a recording back: every message, and a summary of its channels.

use std::path::Path;

/// One channel of a recording, as `ambit mcap info` shows it.
#[derive(Debug, Clone, serde::Serialize, PartialEq)]
pub struct ChannelInfo {
    /// Topic.
    pub topic: String,
    /// Schema (Ambit type) name.
    pub schema: String,
    /// Message encoding.
    pub encoding: String,
    /// Messages read.
    pub messages: u64,
}

/// What a recording holds, read message by message (so a file cut short by a crash is
/// read up to its last complete chunk and reported as truncated).
#[derive(Debug, Clone, serde::Serialize, PartialEq)]
pub struct RecordingInfo {
    /// Messages read.
    pub messages: u64,
    /// First log time, ns.
    pub start_ns: u64,
    /// Last log time, ns.
    pub end_ns: u64,
    /// Channels by topic.
    pub channels: Vec<ChannelInfo>,
    /// Whether the file ends with a summary (a clean stop).
    pub has_summary: bool,
    /// Why reading stopped early, if it did.
    pub truncated: Option<String>,
}

/// Reads every message of an MCAP file and summarises it; `visit` sees each message
/// (topic, log time, JSON bytes).
pub fn read_recording(
    path: &Path,
    mut visit: impl FnMut(&str, u64, &[u8]),
) -> Result<RecordingInfo, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let has_summary = matches!(mcap::Summary::read(&bytes), Ok(Some(_)));
    let mut info = RecordingInfo {
        messages: 0,
        start_ns: u64::MAX,
        end_ns: 0,
        channels: Vec::new(),
        has_summary,
        truncated: None,
    };
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| format!("{} is not an MCAP file: {e}", path.display()))?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                info.truncated = Some(e.to_string());
                break;
            }
        };
        info.messages += 1;
        info.start_ns = info.start_ns.min(m.log_time);
        info.end_ns = info.end_ns.max(m.log_time);
        match info
            .channels
            .iter_mut()
            .find(|c| c.topic == m.channel.topic)
        {
            Some(c) => c.messages += 1,
            None => info.channels.push(ChannelInfo {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                encoding: m.channel.message_encoding.clone(),
                messages: 1,
            }),
        }
        visit(&m.channel.topic, m.log_time, &m.data);
    }
    if info.messages == 0 {
        info.start_ns = 0;
    }
    info.channels.sort_by(|a, b| a.topic.cmp(&b.topic));
    Ok(info)
}
