//! What the come-to-me learner is made of, shared by the headless trainer
//! ([`super::learn`]) and the bus learner (`learning.fql`): the FIS
//! (`manifests/fis/come-to-me.fis.toml`), the identical [`FuzzyPartition`] FQL keeps for its
//! q table, the candidate walk commands `[vx m/s, vtheta rad/s]` and
//! [`ComeToMeLearner`]: the real [`FuzzyEngine`] feeding [`Fql`] one observation at a
//! time. The demonstrations that initialise q are [`super::demonstrations`].

use rand::Rng;

use super::gait::{VelocityLimits, WalkVelocity};
use super::observation::Observation;
use ambit_fuzzy::{FuzzyEngine, FuzzyError};
use ambit_learn::fql::{Fql, FqlConfig, FqlError, Transition};
use ambit_learn::partition::{Firing, FuzzyPartition, InputTerms, PartitionError};

/// The come-to-me FIS in its TOML form (the file the bus's `fuzzy.engine` loads, as FLL
/// in `manifests/fis/come-to-me.fll`).
pub const COME_TO_ME_FIS: &str = include_str!("../../../manifests/fis/come-to-me.fis.toml");

/// Distance term peaks, m: close, near, mid, far.
pub const DISTANCE_PEAKS: [f64; 4] = [0.25, 0.35, 1.0, 2.5];
/// Bearing term peaks, rad: behind right, right, slight right, ahead, and mirrored.
pub const BEARING_PEAKS: [f64; 7] = [
    -std::f64::consts::PI,
    -1.2,
    -0.6,
    0.0,
    0.6,
    1.2,
    std::f64::consts::PI,
];

/// Why the come-to-me learner could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// The world or task configuration.
    #[error(transparent)]
    Task(#[from] super::error::TaskError),
    /// The learner's configuration.
    #[error("come-to-me learner: {0}")]
    Fql(#[from] FqlError),
    /// The FIS.
    #[error("come-to-me FIS: {0}")]
    Fis(#[from] FuzzyError),
    /// The FIS and the learner's partition disagree.
    #[error("come-to-me FIS: {0}")]
    Partition(#[from] PartitionError),
    /// A setting outside its range.
    #[error("come-to-me learner: {0}")]
    Config(String),
}

/// The learner's partition: visibility (0..3, crisp), distance, bearing; first input
/// slowest, exactly the rule order of the FIS file.
pub fn come_to_me_partition() -> FuzzyPartition {
    FuzzyPartition::new(vec![
        InputTerms::new("visibility", vec![0.0, 1.0, 2.0, 3.0]),
        InputTerms::new("distance", DISTANCE_PEAKS.to_vec()),
        InputTerms::new("bearing", BEARING_PEAKS.to_vec()),
    ])
    .expect("the come-to-me partition's peaks are increasing constants")
}

/// The learner's crisp input for an observation: `[visibility index, distance m,
/// bearing rad]`.
pub fn observation_input(o: &Observation) -> [f64; 3] {
    [o.visibility.index() as f64, o.distance, o.bearing]
}

/// The eight candidate walk commands `[vx m/s, vtheta rad/s]` at these limits: stop,
/// forward, forward turning left/right at half the yaw limit, turn left/right in place
/// at the yaw limit and at a quarter of it. Row-major `[j][dim]`.
///
/// The slow turns let a learner face the human within the 20 deg tolerance through the
/// LIPM walk's ~1 s command delay, where a full-rate turn overshoots by 0.4 rad (bus, 10
/// seeds: every run of both conditions meets the criterion, 147.5 / 236.5 episodes,
/// against 9 / 7 runs and medians 167 / 352 with only the first six).
pub fn come_to_me_actions(limits: &VelocityLimits) -> Vec<f64> {
    let (v, w) = (limits.vx_max, limits.vtheta_max);
    vec![
        0.0,
        0.0,
        v,
        0.0,
        v,
        0.5 * w,
        v,
        -0.5 * w,
        0.0,
        w,
        0.0,
        -w,
        0.0,
        0.25 * w,
        0.0,
        -0.25 * w,
    ]
}

/// The FIS + FQL pair: the engine turns an observation into rule strengths, FQL learns
/// on them and proposes `[vx, vtheta]`.
pub struct ComeToMeLearner {
    engine: FuzzyEngine,
    /// Engine input indices of visibility, distance, bearing.
    inputs: [usize; 3],
    fql: Fql,
    firing: Firing,
}

impl ComeToMeLearner {
    /// The learner over the FIS text `fis` (normally [`COME_TO_ME_FIS`]), candidate
    /// actions `actions` (`[j][vx, vtheta]`) and settings `config`. The FIS must have
    /// the partition's rule count.
    pub fn new(fis: &str, actions: &[f64], config: FqlConfig) -> Result<Self, LearnError> {
        let engine = FuzzyEngine::from_toml(fis)?;
        let find = |n: &str| {
            engine
                .input_index(n)
                .ok_or_else(|| LearnError::Config(format!("the FIS has no input '{n}'")))
        };
        let inputs = [find("visibility")?, find("distance")?, find("bearing")?];
        let partition = come_to_me_partition();
        let n = partition.n_rules();
        let fis_rules = engine.def().blocks.first().map_or(0, |b| b.rules.len());
        if fis_rules != n {
            return Err(LearnError::Config(format!(
                "the FIS's first rule block has {fis_rules} rules, the learner's partition {n}"
            )));
        }
        let fql = Fql::with_vector_actions(partition, 2, actions, config)?;
        Ok(Self {
            engine,
            inputs,
            fql,
            firing: Firing::with_capacity(n, n),
        })
    }

    /// The FQL learner.
    pub fn fql(&self) -> &Fql {
        &self.fql
    }

    /// The FQL learner, mutable (priors, checkpoints).
    pub fn fql_mut(&mut self) -> &mut Fql {
        &mut self.fql
    }

    /// Runs the FIS on `o` and loads its rule strengths into the firing.
    fn fire(&mut self, o: &Observation) -> Result<(), LearnError> {
        let x = observation_input(o);
        for (i, v) in self.inputs.iter().zip(x) {
            self.engine.set_input(*i, v);
        }
        self.engine.process();
        let (deg, fired) = (self.engine.rule_degrees(0), self.engine.rules_fired(0));
        self.firing.set_strengths(
            deg.iter()
                .zip(fired)
                .enumerate()
                .filter(|(_, (_, f))| **f)
                .map(|(i, (d, _))| (i, d.clamp(0.0, 1.0))),
        )?;
        Ok(())
    }

    fn command(&self) -> WalkVelocity {
        let a = self.fql.action_vector();
        WalkVelocity::new(a[0], 0.0, a[1])
    }

    /// Starts an episode at `o`; returns the first command.
    pub fn begin(
        &mut self,
        o: &Observation,
        rng: &mut impl Rng,
    ) -> Result<WalkVelocity, LearnError> {
        self.fire(o)?;
        self.fql.begin_firing(&self.firing, rng)?;
        Ok(self.command())
    }

    /// Learns from `(reward, o)`; returns the next command, or `None` when `done`
    /// (terminal: `V = 0`, as the bus learner treats the reward port's done flag).
    pub fn step(
        &mut self,
        reward: f64,
        o: &Observation,
        done: bool,
        rng: &mut impl Rng,
    ) -> Result<Option<WalkVelocity>, LearnError> {
        self.fire(o)?;
        let end = if done {
            Transition::Terminated
        } else {
            Transition::Continue
        };
        let s = self.fql.step_firing(reward, &self.firing, end, rng)?;
        if s.action.is_none() {
            self.fql.end_episode();
            return Ok(None);
        }
        Ok(Some(self.command()))
    }

    /// The largest |q| of the table.
    pub fn max_abs_q(&self) -> f64 {
        self.fql.q().iter().fold(0.0, |m, q| m.max(q.abs()))
    }
}
