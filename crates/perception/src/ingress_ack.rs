//! The acknowledged form of the ingress protocol (`ambit.ack/1`, docs/context-protocol.md):
//! producer identities that survive reconnects, their sequence numbers, what of each is
//! on the bus, and the record of that which survives a crash of the ingress.
//!
//! A producer says `{"hello": "ambit.ack/1", "producer": "<id>"}` first; then each
//! message is `{"seq": n, "msg": <frame or document>}` with n growing by producer. Per
//! identity the ingress keeps four marks, each the highest sequence number that:
//! - `handled`: the connection's thread has dealt with (queued, refused or dropped as a
//!   duplicate; written by that thread only);
//! - `queued`: it put on the queue to the bus side (that thread only);
//! - `confirmed`: the bus side has published (the bus side only);
//! - `published`: is published *and* recorded in the state file (the bus side, after the
//!   record's write): what acknowledgements and a restarted ingress go by.
//!
//! The cumulative acknowledgement is `published` while queued frames wait, else
//! `handled`: every frame up to it is on the bus or was refused (frames of one producer
//! are handled, queued and published in order). A frame at or below `handled` is a
//! duplicate (a resend after a lost acknowledgement) and is dropped, never published
//! twice. With a `state_file`, `published` is written to it before it is acknowledged,
//! so an ingress restarted after a SIGKILL starts each identity at what is really on the
//! bus and drops the producer's resends of it.

use std::fs::File;
use std::os::unix::fs::FileExt as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The protocol's name in `hello` and `welcome`.
pub const PROTOCOL: &str = "ambit.ack/1";

/// Producer identities one ingress keeps (the least recently attached idle one is
/// forgotten for a new one when all are taken).
pub const MAX_PRODUCERS: usize = 64;

/// Longest producer identity, bytes.
pub const MAX_ID: usize = 63;

/// One identity's record in the state file: length (1 byte), id (63), `published` (8, LE).
const RECORD: usize = 1 + MAX_ID + 8;

/// Size of a state file, bytes.
pub const STATE_FILE_BYTES: usize = RECORD * MAX_PRODUCERS;

/// Which producer and which of its frames a queued message is: handed back by the bus
/// side with [`super::ingress::IngressServer::confirm`] once published.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Receipt {
    slot: u16,
    seq: u64,
}

impl Receipt {
    /// The receipt of a frame from an unacknowledged (old-form) producer: nothing to confirm.
    pub const NONE: Receipt = Receipt {
        slot: u16::MAX,
        seq: 0,
    };

    pub(super) fn new(slot: usize, seq: u64) -> Self {
        Self {
            slot: slot as u16,
            seq,
        }
    }

    /// The producer's sequence number (0 for an unacknowledged producer).
    pub fn seq(&self) -> u64 {
        self.seq
    }
}

/// Why a `hello` was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AttachError {
    /// The identity is empty, too long or has characters outside `[A-Za-z0-9._:-]`.
    #[error("producer {0:?}: give 1-63 characters of A-Z a-z 0-9 . _ : -")]
    BadId(String),
    /// Another live connection uses this identity.
    #[error("producer {0:?} is connected already: close that connection first, or retry")]
    Busy(String),
    /// Every identity is in use by a connection or has frames in flight.
    #[error("all {MAX_PRODUCERS} producer identities are busy: retry later")]
    Full,
}

/// Why the state file cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("state_file {path}: {reason}")]
pub struct StateFileError {
    path: String,
    reason: String,
}

/// The marks of one identity (module docs).
#[derive(Default)]
pub(super) struct Slot {
    pub(super) handled: AtomicU64,
    pub(super) queued: AtomicU64,
    confirmed: AtomicU64,
    published: AtomicU64,
    attached: AtomicBool,
    /// When it was last attached (an attach counter), for forgetting the oldest.
    last_attach: AtomicU64,
}

impl Slot {
    fn reset(&self, seq: u64) {
        for m in [
            &self.handled,
            &self.queued,
            &self.confirmed,
            &self.published,
        ] {
            m.store(seq, Ordering::Relaxed);
        }
    }

    /// The cumulative acknowledgement (module docs); called by the attached thread.
    pub(super) fn ack(&self) -> u64 {
        let published = self.published.load(Ordering::Acquire);
        if published >= self.queued.load(Ordering::Relaxed) {
            self.handled.load(Ordering::Relaxed)
        } else {
            published
        }
    }

    /// Lets the identity attach again (its connection ended).
    pub(super) fn detach(&self) {
        self.attached.store(false, Ordering::Release);
    }
}

/// The identities, their marks and the state file.
pub(super) struct Producers {
    pub(super) slots: Box<[Slot]>,
    /// The identity of each slot ("" free); locked only to attach.
    ids: Mutex<Vec<String>>,
    attaches: AtomicU64,
    /// Slots confirmed since the last [`Producers::commit`] (bit i: slot i).
    dirty: AtomicU64,
    state: Option<File>,
}

fn valid_id(id: &str) -> bool {
    !id.is_empty()
        && id.len() <= MAX_ID
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"._:-".contains(&b))
}

impl Producers {
    /// The table, restored from `state` when given (created if missing).
    pub(super) fn open(state: Option<&Path>) -> Result<Self, StateFileError> {
        let slots: Box<[Slot]> = (0..MAX_PRODUCERS).map(|_| Slot::default()).collect();
        let mut ids = vec![String::new(); MAX_PRODUCERS];
        let file = match state {
            None => None,
            Some(path) => {
                let err = |reason: String| StateFileError {
                    path: path.display().to_string(),
                    reason,
                };
                let f = std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(path)
                    .map_err(|e| err(format!("{e} (give a writable path)")))?;
                let mut bytes = vec![0u8; STATE_FILE_BYTES];
                let len = f.metadata().map_err(|e| err(e.to_string()))?.len();
                if len == 0 {
                    f.write_all_at(&bytes, 0).map_err(|e| err(e.to_string()))?;
                } else if len != STATE_FILE_BYTES as u64 {
                    return Err(err(format!(
                        "{len} bytes, not the {STATE_FILE_BYTES} of an ingress state file \
                         (another file? delete it to start afresh)"
                    )));
                }
                f.read_exact_at(&mut bytes, 0)
                    .map_err(|e| err(e.to_string()))?;
                for (i, r) in bytes.chunks_exact(RECORD).enumerate() {
                    let n = r[0] as usize;
                    if n == 0 {
                        continue;
                    }
                    let id = std::str::from_utf8(r.get(1..1 + n).unwrap_or(&[]))
                        .ok()
                        .filter(|id| n <= MAX_ID && valid_id(id))
                        .ok_or_else(|| err(format!("record {i} is corrupt (delete the file)")))?;
                    let seq = u64::from_le_bytes(r[1 + MAX_ID..].try_into().unwrap_or([0; 8]));
                    ids[i] = id.to_string();
                    slots[i].reset(seq);
                }
                Some(f)
            }
        };
        Ok(Self {
            slots,
            ids: Mutex::new(ids),
            attaches: AtomicU64::new(0),
            dirty: AtomicU64::new(0),
            state: file,
        })
    }

    /// Attaches a connection to identity `id` (its slot index), taking a free slot or
    /// the least recently attached idle one for a new identity.
    pub(super) fn attach(&self, id: &str) -> Result<usize, AttachError> {
        if !valid_id(id) {
            return Err(AttachError::BadId(id.chars().take(80).collect()));
        }
        let mut ids = self.ids.lock().unwrap_or_else(|p| p.into_inner());
        let stamp = self.attaches.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(i) = ids.iter().position(|k| k == id) {
            let s = &self.slots[i];
            if s.attached.swap(true, Ordering::AcqRel) {
                return Err(AttachError::Busy(id.into()));
            }
            s.last_attach.store(stamp, Ordering::Relaxed);
            return Ok(i);
        }
        // A new identity: a free slot, else the oldest idle one with nothing in flight.
        let idle = |i: &usize| {
            let s = &self.slots[*i];
            !s.attached.load(Ordering::Acquire)
                && s.published.load(Ordering::Acquire) >= s.queued.load(Ordering::Acquire)
        };
        let i = (0..MAX_PRODUCERS)
            .find(|&i| ids[i].is_empty())
            .or_else(|| {
                (0..MAX_PRODUCERS)
                    .filter(idle)
                    .min_by_key(|&i| self.slots[i].last_attach.load(Ordering::Relaxed))
            })
            .ok_or(AttachError::Full)?;
        let s = &self.slots[i];
        s.reset(0);
        s.attached.store(true, Ordering::Release);
        s.last_attach.store(stamp, Ordering::Relaxed);
        ids[i] = id.to_string();
        if let Some(f) = &self.state {
            let mut r = [0u8; RECORD];
            r[0] = id.len() as u8;
            r[1..1 + id.len()].copy_from_slice(id.as_bytes());
            if let Err(e) = f.write_all_at(&r, (i * RECORD) as u64) {
                tracing::warn!("ingress: cannot record producer {id:?}: {e}");
            }
        }
        Ok(i)
    }

    /// The bus side published the frame of `r` (acknowledged after the next commit).
    pub(super) fn confirm(&self, r: Receipt) {
        let i = r.slot as usize;
        if let Some(s) = self.slots.get(i) {
            s.confirmed.store(r.seq, Ordering::Relaxed);
            self.dirty.fetch_or(1 << i, Ordering::Relaxed);
        }
    }

    /// Records what the bus side confirmed since the last commit (one positioned write
    /// of 8 bytes per producer into the state file, no allocation), then lets it be
    /// acknowledged.
    pub(super) fn commit(&self) {
        let mut dirty = self.dirty.swap(0, Ordering::Relaxed);
        while dirty != 0 {
            let i = dirty.trailing_zeros() as usize;
            dirty &= dirty - 1;
            let s = &self.slots[i];
            let seq = s.confirmed.load(Ordering::Relaxed);
            if let Some(f) = &self.state
                && let Err(e) = f.write_all_at(&seq.to_le_bytes(), (i * RECORD + 1 + MAX_ID) as u64)
            {
                // Not acknowledged then: the producer resends, the restarted ingress may
                // publish a duplicate (said in the log, never silent).
                tracing::warn!("ingress: cannot record producer slot {i} at {seq}: {e}");
                continue;
            }
            s.published.store(seq, Ordering::Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_survive_a_restart_through_the_state_file() {
        let dir = std::env::temp_dir().join(format!("ambit-ack-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state");
        let _ = std::fs::remove_file(&path);
        let p = Producers::open(Some(&path)).unwrap();
        let i = p.attach("kinect-1").unwrap();
        assert_eq!(
            p.attach("kinect-1"),
            Err(AttachError::Busy("kinect-1".into()))
        );
        let s = &p.slots[i];
        s.handled.store(7, Ordering::Relaxed);
        s.queued.store(7, Ordering::Relaxed);
        p.confirm(Receipt::new(i, 5));
        assert_eq!(s.ack(), 0, "confirmed but not yet recorded");
        p.commit();
        assert_eq!(s.ack(), 5, "frames 6 and 7 are still queued");
        drop(p); // a crash: nothing more is written
        let p = Producers::open(Some(&path)).unwrap();
        let j = p.attach("kinect-1").unwrap();
        assert_eq!(j, i);
        assert_eq!(p.slots[j].ack(), 5);
        assert_eq!(p.slots[j].handled.load(Ordering::Relaxed), 5);
        assert!(matches!(p.attach("bad id"), Err(AttachError::BadId(_))));
        std::fs::write(&path, b"short").unwrap();
        let e = Producers::open(Some(&path)).err().unwrap().to_string();
        assert!(e.contains("5 bytes") && e.contains("delete it"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
