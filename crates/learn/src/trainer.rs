//! Episode loops shared by the learners, the solve criterion, and per-episode seeding.
//!
//! Every episode `k` of a run with seed `s` draws its environment reset seed and its
//! agent RNG from `episode_seed(s, k, stream)`, so a run is bit-reproducible and a
//! learner restored from a checkpoint at episode `k` continues exactly as if it had
//! never stopped.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use super::env::{EnvError, Environment};
use super::fql::{Fql, FqlAction, FqlError, Transition};

/// One row of a learning curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeStats {
    /// Episode index, from 0.
    pub episode: u64,
    /// Undiscounted return.
    pub ret: f64,
    /// Steps taken.
    pub length: usize,
    /// Epsilon used during the episode.
    pub epsilon: f64,
    /// Mean |TD error| over the episode's steps.
    pub mean_abs_delta: f64,
}

/// A failed training run.
#[derive(Debug, Error, PartialEq)]
pub enum TrainError {
    /// The learner refused.
    #[error(transparent)]
    Fql(#[from] FqlError),
    /// The environment refused.
    #[error(transparent)]
    Env(#[from] EnvError),
}

/// Deterministic seed for episode `episode` of a run seeded `seed` (SplitMix64 mixing);
/// `stream` 0 = environment reset, 1 = agent RNG.
pub fn episode_seed(seed: u64, episode: u64, stream: u64) -> u64 {
    let mut z = seed
        .wrapping_add(episode.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A ChaCha8 RNG from a seed (the project's one RNG).
pub fn seeded_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The agent RNG of one episode.
pub fn episode_rng(seed: u64, episode: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(episode_seed(seed, episode, 1))
}

/// Turn FQL's proposal into an environment action.
pub trait FromFqlAction: Sized {
    /// Pick the vote (discrete) or the continuous value.
    fn from_fql(action: FqlAction) -> Self;
}

impl FromFqlAction for usize {
    fn from_fql(action: FqlAction) -> Self {
        action.index
    }
}

impl FromFqlAction for f64 {
    fn from_fql(action: FqlAction) -> Self {
        action.value
    }
}

/// Run the learner's next episode (index `fql.episodes()`) of a run seeded `seed`.
pub fn run_fql_episode<E>(fql: &mut Fql, env: &mut E, seed: u64) -> Result<EpisodeStats, TrainError>
where
    E: Environment,
    E::Observation: AsRef<[f64]>,
    E::Action: FromFqlAction,
{
    let episode = fql.episodes();
    let mut rng = episode_rng(seed, episode);
    let epsilon = fql.epsilon();
    let x = env.reset(Some(episode_seed(seed, episode, 0)));
    let mut action = fql.begin(x.as_ref(), &mut rng)?;
    let (mut ret, mut len, mut sum_delta) = (0.0, 0usize, 0.0);
    loop {
        let step = env.step(E::Action::from_fql(action))?;
        let end = if step.terminated {
            Transition::Terminated
        } else if step.truncated {
            Transition::Truncated
        } else {
            Transition::Continue
        };
        let out = fql.step(step.reward, step.observation.as_ref(), end, &mut rng)?;
        ret += step.reward;
        len += 1;
        sum_delta += out.delta.abs();
        match out.action {
            Some(a) => action = a,
            None => break,
        }
    }
    fql.end_episode();
    Ok(EpisodeStats {
        episode,
        ret,
        length: len,
        epsilon,
        mean_abs_delta: sum_delta / len.max(1) as f64,
    })
}

/// The 1-based episode that closes the first `window`-episode stretch whose mean return
/// is at least `threshold` (so `window` is the least possible), if any.
pub fn episodes_to_solve(returns: &[f64], window: usize, threshold: f64) -> Option<usize> {
    if window == 0 || returns.len() < window {
        return None;
    }
    let mut sum: f64 = returns[..window].iter().sum();
    if sum / window as f64 >= threshold {
        return Some(window);
    }
    for end in window..returns.len() {
        sum += returns[end] - returns[end - window];
        if sum / window as f64 >= threshold {
            return Some(end + 1);
        }
    }
    None
}

/// True when every `window`-episode stretch ending in `(solved_at, solved_at + after]`
/// (1-based episode numbers) has a mean return of at least `threshold`; false if the
/// returns do not reach that far.
pub fn stays_solved(
    returns: &[f64],
    solved_at: usize,
    after: usize,
    window: usize,
    threshold: f64,
) -> bool {
    let last = solved_at + after;
    if window == 0 || solved_at < window || returns.len() < last {
        return false;
    }
    (solved_at + 1..=last).all(|end| {
        let mean = returns[end - window..end].iter().sum::<f64>() / window as f64;
        mean >= threshold
    })
}
