//! Periodic learner checkpoints written off the tick thread.
//!
//! Every `every` completed episodes the tick copies the learner's state into one of two
//! preallocated snapshots (no allocation) and hands it to a writer thread, which saves
//! it with [`save_checkpoint`] (atomic: temp file, fsync, rename) and hands the buffer
//! back. The tick never waits: if both snapshots are still being written, this boundary
//! is skipped and the next one is taken (counted in [`Checkpointer::skipped`]). A
//! SIGKILL therefore loses at most the episodes since the last saved boundary, i.e. at
//! most `every` when writing a checkpoint takes less than an episode.
//!
//! Snapshots are taken between episodes only (after `end_episode`), where the traces
//! are zero, so the file holds everything needed to resume.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use super::fql::Fql;
use super::persist::{FqlCheckpoint, PersistError, save_checkpoint};

/// Snapshots in flight at most (one being written, one being filled).
const BUFFERS: usize = 2;

/// Saves a learner every `every` episodes on a writer thread.
pub struct Checkpointer {
    path: PathBuf,
    env: String,
    every: u64,
    /// Episode count of the last boundary handed to the writer.
    last_episode: u64,
    jobs: Option<SyncSender<FqlCheckpoint>>,
    free: Receiver<FqlCheckpoint>,
    spare: Vec<FqlCheckpoint>,
    writer: Option<JoinHandle<()>>,
    skipped: u64,
    handed: u64,
}

impl Checkpointer {
    /// Starts the writer thread for `path` (checkpoint environment name `env`); the
    /// learner's current episode count is the starting point. `every` >= 1.
    pub fn start(path: &Path, env: &str, every: u64, fql: &Fql) -> Result<Self, PersistError> {
        let (jobs, todo) = sync_channel::<FqlCheckpoint>(BUFFERS);
        let (done, free) = sync_channel::<FqlCheckpoint>(BUFFERS);
        let target = path.to_path_buf();
        let writer = std::thread::Builder::new()
            .name("fql-checkpoint".into())
            .spawn(move || {
                for c in todo {
                    match save_checkpoint(&target, &c) {
                        Ok(()) => tracing::debug!(episodes = c.episodes, "FQL checkpoint saved"),
                        Err(e) => tracing::error!(error = %e, "FQL checkpoint not saved"),
                    }
                    if done.send(c).is_err() {
                        break;
                    }
                }
            })
            .map_err(|source| PersistError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            env: env.to_string(),
            every: every.max(1),
            last_episode: fql.episodes(),
            jobs: Some(jobs),
            free,
            spare: (0..BUFFERS).map(|_| fql.checkpoint(env, 0)).collect(),
            writer: Some(writer),
            skipped: 0,
            handed: 0,
        })
    }

    /// Call after the learner closed an episode: hands a snapshot to the writer when
    /// `every` episodes have passed since the last one. Never blocks, never allocates.
    pub fn episode_ended(&mut self, fql: &Fql) {
        if fql.episodes() < self.last_episode + self.every {
            return;
        }
        while let Ok(c) = self.free.try_recv() {
            self.spare.push(c); // capacity BUFFERS: reserved at start, never grows
        }
        let Some(mut c) = self.spare.pop() else {
            self.skipped += 1;
            return;
        };
        fill(fql, &mut c);
        let Some(jobs) = &self.jobs else { return };
        match jobs.try_send(c) {
            Ok(()) => {
                self.last_episode = fql.episodes();
                self.handed += 1;
            }
            Err(TrySendError::Full(c)) | Err(TrySendError::Disconnected(c)) => {
                self.spare.push(c);
                self.skipped += 1;
            }
        }
    }

    /// Boundaries skipped because the writer was still busy.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Snapshots handed to the writer.
    pub fn handed(&self) -> u64 {
        self.handed
    }

    /// Waits for pending writes, then saves the final state (blocking; at stop only).
    pub fn finish(mut self, fql: &Fql) -> Result<(), PersistError> {
        self.jobs = None; // the writer's loop ends once the queue is empty
        if let Some(w) = self.writer.take()
            && w.join().is_err()
        {
            tracing::error!("FQL checkpoint writer panicked");
        }
        save_checkpoint(&self.path, &fql.checkpoint(&self.env, 0))
    }
}

impl Drop for Checkpointer {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// Copies the learned state into a snapshot of the same learner, in place.
fn fill(fql: &Fql, c: &mut FqlCheckpoint) {
    c.q.copy_from_slice(&fql.q);
    c.visits.copy_from_slice(&fql.visits);
    c.epsilon = fql.epsilon;
    c.episodes = fql.episodes;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::load_checkpoint;
    use crate::{FqlConfig, FuzzyPartition, InputTerms};

    fn learner() -> Fql {
        let p = FuzzyPartition::new(vec![InputTerms::new("x", vec![0.0, 1.0])]).unwrap();
        Fql::new(p, &[-1.0, 1.0], FqlConfig::default()).unwrap()
    }

    #[test]
    fn saves_every_n_episodes_and_the_final_state() {
        let dir = std::env::temp_dir().join(format!("ambit-cp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("l.ckpt");
        let mut fql = learner();
        let mut cp = Checkpointer::start(&path, "bus", 3, &fql).unwrap();
        for e in 1..=7u64 {
            fql.q_mut()[0] = e as f64;
            fql.end_episode();
            cp.episode_ended(&fql);
            if e == 3 || e == 6 {
                // Wait for the writer so that the next boundary finds a free buffer.
                let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
                while load_checkpoint(&path).ok().map(|c| c.episodes) != Some(e)
                    && std::time::Instant::now() < deadline
                {
                    std::thread::sleep(std::time::Duration::from_millis(2));
                }
                let c = load_checkpoint(&path).unwrap();
                assert_eq!((c.episodes, c.q[0]), (e, e as f64));
            }
        }
        assert_eq!(cp.handed(), 2, "boundaries at 3 and 6 only");
        cp.finish(&fql).unwrap();
        let c = load_checkpoint(&path).unwrap();
        assert_eq!((c.episodes, c.q[0]), (7, 7.0));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
