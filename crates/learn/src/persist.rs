//! Learner checkpoints: a versioned, checksummed file written atomically.
//!
//! Layout: one ASCII header line `AMBIT-FQL <version> crc32=<8 hex> bytes=<n>\n`, then
//! `n` bytes of JSON (an [`FqlCheckpoint`]). f64 values round-trip exactly through
//! serde_json. Writing goes to a temporary file in the same directory, is fsynced, then
//! renamed over the target (and the directory fsynced), so a crash leaves either the
//! old file or the new one, never a torn one. Traces are not saved: checkpoints are
//! taken between episodes, where traces are zero.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::fql::{Fql, FqlConfig, FqlError};
use super::partition::FuzzyPartition;

/// File magic.
pub const CHECKPOINT_MAGIC: &str = "AMBIT-FQL";
/// The format version this build writes and reads.
pub const CHECKPOINT_VERSION: u32 = 1;

/// Why a checkpoint could not be written or read.
#[derive(Debug, Error)]
pub enum PersistError {
    /// File system failure.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a checkpoint, a different version, truncated, corrupt or unparsable.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do.
        reason: String,
    },
    /// A valid checkpoint for a different problem.
    #[error("{path}: checkpoint does not match this learner: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// Which part differs.
        reason: String,
    },
    /// The stored learner is inconsistent.
    #[error("{path}: {source}")]
    Learner {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: FqlError,
    },
}

fn one() -> usize {
    1
}

/// Everything needed to resume an FQL run between episodes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FqlCheckpoint {
    /// Environment name the learner was trained on.
    pub env: String,
    /// Run seed (episode seeds derive from it and the episode index).
    pub seed: u64,
    /// Hyper-parameters.
    pub config: FqlConfig,
    /// The fuzzy partition (the FIS).
    pub partition: FuzzyPartition,
    /// Candidate actions per rule.
    pub n_actions: usize,
    /// Dimensions of one action (absent in scalar checkpoints: 1).
    #[serde(default = "one")]
    pub action_dims: usize,
    /// Candidate action values `[rule][j][dim]`.
    pub actions: Vec<f64>,
    /// q `[rule][j]`.
    pub q: Vec<f64>,
    /// Directed-exploration counts `[rule][j]`.
    pub visits: Vec<f64>,
    /// Exploration state: current epsilon.
    pub epsilon: f64,
    /// Episodes completed.
    pub episodes: u64,
}

impl Fql {
    /// Snapshot for a checkpoint.
    pub fn checkpoint(&self, env: &str, seed: u64) -> FqlCheckpoint {
        FqlCheckpoint {
            env: env.to_string(),
            seed,
            config: self.config.clone(),
            partition: self.partition.clone(),
            n_actions: self.m,
            action_dims: self.dims,
            actions: self.actions.clone(),
            q: self.q.clone(),
            visits: self.visits.clone(),
            epsilon: self.epsilon,
            episodes: self.episodes,
        }
    }

    /// Rebuild a learner from a snapshot (traces zero, ready for `begin`).
    pub fn from_checkpoint(c: &FqlCheckpoint) -> Result<Self, FqlError> {
        let mut fql = Fql::with_rule_vector_actions(
            c.partition.clone(),
            c.n_actions,
            c.action_dims,
            c.actions.clone(),
            c.config.clone(),
        )?;
        let n = fql.q.len();
        if c.q.len() != n || c.visits.len() != n {
            return Err(FqlError::Config(format!(
                "q/visits have {}/{} entries, expected {n}",
                c.q.len(),
                c.visits.len()
            )));
        }
        if c.q.iter().chain(&c.visits).any(|v| !v.is_finite()) || !(0.0..=1.0).contains(&c.epsilon)
        {
            return Err(FqlError::Config(
                "q, visits and epsilon must be finite (epsilon in [0, 1])".into(),
            ));
        }
        fql.q.copy_from_slice(&c.q);
        fql.visits.copy_from_slice(&c.visits);
        fql.epsilon = c.epsilon;
        fql.episodes = c.episodes;
        Ok(fql)
    }
}

/// CRC-32 (IEEE 802.3, reflected, as zlib's `crc32`).
pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0xEDB8_8320 & (!(crc & 1)).wrapping_add(1));
        }
    }
    !crc
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PersistError + '_ {
    move |source| PersistError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Write a checkpoint atomically (temp file, fsync, rename, fsync the directory).
pub fn save_checkpoint(path: &Path, c: &FqlCheckpoint) -> Result<(), PersistError> {
    let body = serde_json::to_vec(c).map_err(|e| PersistError::Format {
        path: path.to_path_buf(),
        reason: format!("cannot encode: {e}"),
    })?;
    let header = format!(
        "{CHECKPOINT_MAGIC} {CHECKPOINT_VERSION} crc32={:08x} bytes={}\n",
        crc32(&body),
        body.len()
    );
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| PersistError::Format {
        path: path.to_path_buf(),
        reason: "not a file path".into(),
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let mut f = File::create(&tmp).map_err(io(&tmp))?;
    f.write_all(header.as_bytes())
        .and_then(|_| f.write_all(&body))
        .map_err(io(&tmp))?;
    f.sync_all().map_err(io(&tmp))?;
    drop(f);
    fs::rename(&tmp, path).map_err(io(path))?;
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io(dir))?;
    Ok(())
}

/// Read and verify a checkpoint (magic, version, length, CRC-32, JSON schema).
pub fn load_checkpoint(path: &Path) -> Result<FqlCheckpoint, PersistError> {
    let bytes = fs::read(path).map_err(io(path))?;
    let fmt = |reason: String| PersistError::Format {
        path: path.to_path_buf(),
        reason,
    };
    let nl = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| fmt("no header line; not an Ambit FQL checkpoint".into()))?;
    let header = std::str::from_utf8(&bytes[..nl])
        .map_err(|_| fmt("header is not text; not an Ambit FQL checkpoint".into()))?;
    let fields: Vec<&str> = header.split(' ').collect();
    if fields.len() != 4 || fields[0] != CHECKPOINT_MAGIC {
        return Err(fmt(format!(
            "header '{header}' is not '{CHECKPOINT_MAGIC} <version> crc32=<hex> bytes=<n>'; not an Ambit FQL checkpoint"
        )));
    }
    let version: u32 = fields[1]
        .parse()
        .map_err(|_| fmt(format!("bad version '{}'", fields[1])))?;
    if version != CHECKPOINT_VERSION {
        return Err(fmt(format!(
            "format version {version}; this build reads version {CHECKPOINT_VERSION} (re-train or convert)"
        )));
    }
    let crc = fields[2]
        .strip_prefix("crc32=")
        .and_then(|h| u32::from_str_radix(h, 16).ok())
        .ok_or_else(|| fmt(format!("bad checksum field '{}'", fields[2])))?;
    let len: usize = fields[3]
        .strip_prefix("bytes=")
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| fmt(format!("bad length field '{}'", fields[3])))?;
    let body = &bytes[nl + 1..];
    if body.len() != len {
        return Err(fmt(format!(
            "body is {} bytes, header says {len}: truncated or appended to",
            body.len()
        )));
    }
    let got = crc32(body);
    if got != crc {
        return Err(fmt(format!(
            "checksum mismatch (stored {crc:08x}, computed {got:08x}): the file is corrupt"
        )));
    }
    serde_json::from_slice(body).map_err(|e| {
        fmt(format!(
            "{}:{}:{}: {e}",
            path.display(),
            e.line() + 1,
            e.column()
        ))
    })
}

/// Load a checkpoint and check it fits: same environment, partition and action count.
pub fn load_matching(
    path: &Path,
    env: &str,
    partition: &FuzzyPartition,
    n_actions: usize,
) -> Result<Fql, PersistError> {
    let c = load_checkpoint(path)?;
    let mismatch = |reason: String| PersistError::Mismatch {
        path: path.to_path_buf(),
        reason,
    };
    if c.env != env {
        return Err(mismatch(format!("trained on '{}', not '{env}'", c.env)));
    }
    if &c.partition != partition {
        return Err(mismatch(format!(
            "its partition has {} rules over {:?}, this one {} over {:?}",
            c.partition.n_rules(),
            names(&c.partition),
            partition.n_rules(),
            names(partition)
        )));
    }
    if c.n_actions != n_actions {
        return Err(mismatch(format!(
            "{} actions per rule, expected {n_actions}",
            c.n_actions
        )));
    }
    Fql::from_checkpoint(&c).map_err(|source| PersistError::Learner {
        path: path.to_path_buf(),
        source,
    })
}

fn names(p: &FuzzyPartition) -> Vec<(String, usize)> {
    p.inputs()
        .iter()
        .map(|i| (i.name.clone(), i.peaks.len()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::crc32;

    #[test]
    fn crc32_check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
