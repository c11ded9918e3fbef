//! The expert's demonstrations that initialise q, the same in both conditions: the
//! hand-written expert walks episodes of a demonstration task (not the training
//! episodes) on the own camera's observation and on the context's, in a world of
//! either body: the kinematic one ([`expert_demonstrations`]) or the LIPM walk
//! ([`legged_expert_demonstrations`]: a command reaches the feet about one step later
//! and the walk goes on 0.1 m after a stop, so the kinematic body's expert, yaw gain
//! 3 /s, hunts there and teaches moves that fail).

use super::body::Body;
use super::episode::{ComeToMeTask, EpisodeSpec, TaskConfig};
use super::expert::{ExpertConfig, ExpertPolicy};
use super::gait::WalkVelocity;
use super::learn_setup::{LearnError, observation_input};
use super::legged_body::LeggedBody;
use super::observation::Condition;
use super::runner::EpisodeRun;
use super::world::{ComeToMeWorld, WorldConfig};
use ambit_learn::fql::Fql;
use ambit_walk::{WalkConfig, WalkError};
use serde::{Deserialize, Serialize};

/// How the expert walks on the legged body.
#[derive(Debug, Clone, Copy)]
pub struct LeggedDemoConfig {
    /// The expert's settings (for this body: a low yaw gain, an early stop).
    pub expert: ExpertConfig,
    /// The walk engine's settings (those of the bus's `walk.lipm`).
    pub walk: WalkConfig,
    /// Normalised step frequency of every command, in [0, 1] (walk.lipm's
    /// `step_frequency`).
    pub step_frequency: f64,
}

/// How q is initialised from demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemoConfig {
    /// Expert episodes per observation source (each is run once on the robot's own
    /// camera and once on the external camera's context; both sets are applied).
    pub episodes: u64,
    /// q raised by at most this much per rule (the share of the demonstrated weight).
    pub bonus: f64,
    /// The demonstration episodes' task seed is the run seed plus this (so they are not
    /// the training episodes).
    pub seed_offset: u64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        Self {
            episodes: 10,
            bonus: 1.0,
            seed_offset: 1_000_003,
        }
    }
}

/// One demonstrated decision: the FIS input `[visibility, distance m, bearing rad]` and
/// the expert's command `[vx m/s, vtheta rad/s]`.
pub type Demonstration = ([f64; 3], [f64; 2]);

/// Demonstration pairs `(input [vis, d, b], action [vx, vtheta])`: the expert walks
/// `cfg.episodes` episodes on the no-context observation and as many on the context
/// observation (different episodes of the demonstration task). The set is a function of
/// the run seed alone, so both conditions get the very same demonstrations.
pub fn expert_demonstrations(
    task: &TaskConfig,
    world: &WorldConfig,
    seed: u64,
    cfg: &DemoConfig,
) -> Result<Vec<Demonstration>, LearnError> {
    let demo_task = demonstration_task(task, world, seed, cfg)?;
    let mut w = ComeToMeWorld::new(*world, &demo_task.episode(0)?)?;
    let mut expert = ExpertPolicy::new(
        ExpertConfig::default(),
        w.limits(),
        w.accel_limits(),
        world.dt_s,
    );
    walk_demonstrations(&mut w, &demo_task, &mut expert, cfg, |e| match e {})
}

/// Demonstration pairs as [`expert_demonstrations`] makes them (`cfg.episodes` on the
/// own camera, as many on the context, from the demonstration task of `seed`), walked
/// on the legged body by `legged.expert`.
pub fn legged_expert_demonstrations(
    task: &TaskConfig,
    world: &WorldConfig,
    seed: u64,
    cfg: &DemoConfig,
    legged: &LeggedDemoConfig,
) -> Result<Vec<Demonstration>, LearnError> {
    let demo_task = demonstration_task(task, world, seed, cfg)?;
    let first = demo_task.episode(0)?;
    let limits = world.gait.velocity_limits();
    let accel = world.body.accel_limits(limits);
    let mut expert = ExpertPolicy::new(legged.expert, limits, accel, world.dt_s);
    let mut w = legged_world(*world, legged, &first)?;
    walk_demonstrations(&mut w, &demo_task, &mut expert, cfg, legged_error)
}

/// The LIPM walk's world at the start of `spec` (the demonstrator's body).
pub fn legged_world(
    world: WorldConfig,
    legged: &LeggedDemoConfig,
    spec: &EpisodeSpec,
) -> Result<ComeToMeWorld<LeggedBody>, LearnError> {
    let body = LeggedBody::new(&legged.walk, legged.step_frequency, world.body.slip)
        .map_err(legged_error)?;
    Ok(ComeToMeWorld::with_body(world, spec, body)?)
}

fn legged_error(e: WalkError) -> LearnError {
    LearnError::Config(format!("legged demonstrations: {e}"))
}

/// The expert walks the demonstration episodes of `cfg` (see
/// [`demonstration_episodes`]) in `world`, whatever its body; every decision is a pair.
fn walk_demonstrations<B: Body<Command = WalkVelocity>>(
    world: &mut ComeToMeWorld<B>,
    demo_task: &ComeToMeTask,
    expert: &mut ExpertPolicy,
    cfg: &DemoConfig,
    error: impl Fn(B::Error) -> LearnError,
) -> Result<Vec<Demonstration>, LearnError> {
    let mut pairs = Vec::new();
    for (condition, index) in demonstration_episodes(cfg) {
        world.reset(&demo_task.episode(index)?);
        expert.reset();
        let mut run = EpisodeRun::begin(world, demo_task, condition);
        let mut obs = run.observation();
        loop {
            let a = expert.act(&obs);
            pairs.push((observation_input(&obs), [a.vx, a.vtheta]));
            let t = run.try_step(a).map_err(&error)?;
            obs = t.observation;
            if t.outcome.is_some() {
                break;
            }
        }
    }
    Ok(pairs)
}

/// The task the demonstrations are drawn from: `task` with the seed `seed +
/// cfg.seed_offset` (so they are not the training episodes).
pub fn demonstration_task(
    task: &TaskConfig,
    world: &WorldConfig,
    seed: u64,
    cfg: &DemoConfig,
) -> Result<ComeToMeTask, LearnError> {
    Ok(ComeToMeTask::new(
        TaskConfig {
            seed: seed.wrapping_add(cfg.seed_offset),
            ..*task
        },
        world,
    )?)
}

/// Which demonstration episode is walked on which observation: the first
/// `cfg.episodes` of the demonstration task on the own camera, the next as many on the
/// context.
pub fn demonstration_episodes(cfg: &DemoConfig) -> impl Iterator<Item = (Condition, u64)> {
    let n = cfg.episodes;
    (0..n)
        .map(|e| (Condition::NoContext, e))
        .chain((0..n).map(move |e| (Condition::Context, n + e)))
}

/// Applies demonstrations to a learner (normalised per rule, see
/// [`Fql::apply_vector_demonstrations`]).
pub fn apply_demonstrations(
    fql: &mut Fql,
    pairs: &[Demonstration],
    bonus: f64,
) -> Result<usize, LearnError> {
    Ok(fql.apply_vector_demonstrations(pairs.iter().map(|(x, a)| (&x[..], &a[..])), bonus)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcome::Termination;
    use ambit_walk::TimingConfig;

    /// The come-to-me manifests' demonstrator: the walk committed one step ahead.
    fn manifest_config() -> LeggedDemoConfig {
        LeggedDemoConfig {
            expert: ExpertConfig {
                yaw_gain: 1.0,
                stop_distance_m: 0.25,
                ..ExpertConfig::default()
            },
            walk: WalkConfig {
                timing: TimingConfig {
                    commit_horizon: Some(0.42),
                    ..TimingConfig::default()
                },
                ..WalkConfig::default()
            },
            step_frequency: 1.0,
        }
    }

    /// In-time successes of `expert` over the first 20 episodes of seed 1, per condition.
    fn in_time(expert: ExpertConfig) -> [u32; 2] {
        let world = WorldConfig::default();
        let task = ComeToMeTask::new(TaskConfig::default(), &world).unwrap();
        let first = task.episode(0).unwrap();
        let cfg = LeggedDemoConfig {
            expert,
            ..manifest_config()
        };
        let limits = world.gait.velocity_limits();
        let accel = world.body.accel_limits(limits);
        let mut policy = ExpertPolicy::new(expert, limits, accel, world.dt_s);
        let mut w = legged_world(world, &cfg, &first).unwrap();
        [Condition::NoContext, Condition::Context].map(|condition| {
            let mut ok = 0;
            for e in 0..20 {
                w.reset(&task.episode(e).unwrap());
                policy.reset();
                let mut run = EpisodeRun::begin(&mut w, &task, condition);
                let o = loop {
                    let a = policy.act(&run.observation());
                    if let Some(o) = run.try_step(a).unwrap().outcome {
                        break o;
                    }
                };
                assert_ne!(o.termination, Termination::Fell, "{o:?}");
                ok += u32::from(o.success());
            }
            ok
        })
    }

    #[test]
    fn the_demonstrator_succeeds_on_the_legged_body_where_the_kinematic_one_hunts() {
        // Measured: 15 / 20 (own camera) and 20 / 20 (context) at yaw gain 1 /s; the
        // kinematic body's expert (3 /s) overshoots through the walk's delay: 0 and 0.
        let [own, context] = in_time(manifest_config().expert);
        assert!(own >= 13 && context >= 18, "own {own}, context {context}");
        let [own3, context3] = in_time(ExpertConfig::default());
        assert!(own3 + context3 <= 4, "{own3} + {context3}");
    }

    #[test]
    fn demonstrations_are_reproducible_and_cover_both_observations() {
        let (task, world) = (TaskConfig::default(), WorldConfig::default());
        let demo = DemoConfig {
            episodes: 2,
            ..DemoConfig::default()
        };
        let a = legged_expert_demonstrations(&task, &world, 7, &demo, &manifest_config()).unwrap();
        let b = legged_expert_demonstrations(&task, &world, 7, &demo, &manifest_config()).unwrap();
        assert_eq!(a, b);
        // Some pairs see the human, some only remember it (own camera, lost or never seen).
        assert!(a.iter().any(|(x, _)| x[0] == 0.0));
        assert!(a.iter().any(|(x, _)| x[0] != 0.0));
        assert!(
            a.iter()
                .all(|(x, u)| x.iter().chain(u).all(|v| v.is_finite()))
        );
    }

    #[test]
    fn a_bad_step_frequency_is_refused() {
        let world = WorldConfig::default();
        let task = ComeToMeTask::new(TaskConfig::default(), &world).unwrap();
        let cfg = LeggedDemoConfig {
            step_frequency: 1.5,
            ..manifest_config()
        };
        let e = legged_world(world, &cfg, &task.episode(0).unwrap())
            .err()
            .unwrap();
        assert!(e.to_string().contains("`step_frequency` = 1.5"), "{e}");
    }
}
