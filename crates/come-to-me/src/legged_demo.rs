//! Demonstrations walked on the legged body: the expert drives the LIPM walk
//! ([`WalkEngine`]), [`LeggedWorld`] slips and referees it, and the headless sensors
//! (the head camera's memory, the simulated Kinect through [`ContextFusion`]) give the
//! expert the observation the learner will later have. This is the body the bus learner
//! lives in: a command reaches the feet about one step later and the walk goes on
//! 0.1 m after a stop, so the kinematic body's expert (yaw gain 3 /s) hunts here and
//! teaches moves that fail (tests/task_expert_legged.rs).

use rand_chacha::ChaCha8Rng;

use super::episode::{ComeToMeTask, EpisodeSpec, TaskConfig};
use super::expert::{ExpertConfig, ExpertPolicy};
use super::kinect::SimKinect;
use super::learn_setup::{
    DemoConfig, Demonstration, LearnError, demonstration_episodes, demonstration_task,
    observation_input,
};
use super::legged_world::{LegOdometry, LeggedWorld};
use super::observation::{Condition, ContextFusion, Observation, OwnCameraTracker};
use super::outcome::EpisodeOutcome;
use super::world::{STREAM_KINECT, WorldConfig, stream};
use crate::gait::WalkVelocity;
use ambit_geom::Pose2;
use ambit_walk::support::wrap_angle;
use ambit_walk::{VelocityCommand, WalkConfig, WalkEngine};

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

/// [`LeggedWorld`] with the walk engine under it and both conditions' sensors on it.
pub struct LeggedDemoWorld {
    world: LeggedWorld,
    engine: WalkEngine,
    step_frequency: f64,
    last_leg: Option<Pose2>,
    own: OwnCameraTracker,
    kinect: SimKinect,
    fusion: ContextFusion,
    rng_kinect: ChaCha8Rng,
    obs_own: Observation,
    obs_context: Observation,
}

impl LeggedDemoWorld {
    /// A world at the start of `spec`.
    pub fn new(
        task: ComeToMeTask,
        config: WorldConfig,
        cfg: &LeggedDemoConfig,
        spec: &EpisodeSpec,
    ) -> Result<Self, LearnError> {
        if !(0.0..=1.0).contains(&cfg.step_frequency) {
            return Err(LearnError::Config(format!(
                "legged demonstrations: step_frequency = {} must be within [0, 1]",
                cfg.step_frequency
            )));
        }
        let engine = WalkEngine::new(&cfg.walk)
            .map_err(|e| LearnError::Config(format!("legged demonstrations: {e}")))?;
        let mut w = Self {
            world: LeggedWorld::new(task, config, Condition::Context, spec)?,
            engine,
            step_frequency: cfg.step_frequency,
            last_leg: None,
            own: OwnCameraTracker::default(),
            kinect: SimKinect::new(config.kinect),
            fusion: ContextFusion::new(config.context_robot_gain, config.context_human_gain),
            rng_kinect: stream(spec.seed, STREAM_KINECT),
            obs_own: Observation::never_seen(0.0),
            obs_context: Observation::never_seen(0.0),
        };
        w.reset(spec);
        Ok(w)
    }

    /// Starts `spec`; the walk stands still where it is (as walk.lipm restarts), the
    /// sensors forget.
    pub fn reset(&mut self, spec: &EpisodeSpec) {
        self.world.reset(spec);
        self.engine.reset(self.engine.body_pose());
        self.last_leg = None;
        self.own.reset();
        self.fusion.reset();
        self.kinect = SimKinect::new(*self.kinect.config());
        self.rng_kinect = stream(spec.seed, STREAM_KINECT);
        self.sense();
    }

    /// One 20 ms step under `cmd`; the outcome on the episode's last step.
    pub fn step(&mut self, cmd: WalkVelocity) -> Result<Option<EpisodeOutcome>, LearnError> {
        let mut c = VelocityCommand::new(cmd.vx, cmd.vy, cmd.vtheta);
        c.frequency = self.step_frequency;
        let s = self
            .engine
            .tick(&c)
            .map_err(|e| LearnError::Config(format!("legged demonstrations: {e}")))?;
        let falling = s.falling;
        let leg = self.leg_odometry();
        self.last_leg = Some(leg.pose);
        let outcome = self.world.step(Some(leg), falling).outcome;
        self.sense();
        Ok(outcome)
    }

    /// What the learner would read in `condition`.
    pub fn observation(&self, condition: Condition) -> Observation {
        match condition {
            Condition::Context => Observation::own_else_context(self.obs_own, self.obs_context),
            Condition::NoContext => self.obs_own,
        }
    }

    /// The legged world (true pose, human, referee).
    pub fn world(&self) -> &LeggedWorld {
        &self.world
    }

    /// The walk's odometry sample as walk.lipm publishes it: its pose, and the CoM
    /// velocity in the body frame (the referee's "stopped" test reads it).
    fn leg_odometry(&self) -> LegOdometry {
        let p = self.engine.body_pose();
        let pose = Pose2::new(p.x, p.y, p.theta);
        let v = self.engine.state().com_velocity;
        let (s, c) = pose.theta.sin_cos();
        let dt = self.world.config().dt_s;
        let yaw_rate = self
            .last_leg
            .map_or(0.0, |l| wrap_angle(pose.theta - l.theta) / dt);
        LegOdometry {
            pose,
            velocity: WalkVelocity::new(c * v[0] + s * v[1], -s * v[0] + c * v[1], yaw_rate),
        }
    }

    fn sense(&mut self) {
        let w = &self.world;
        let (t, odo) = (w.time_s(), w.odometry());
        self.obs_own = self.own.update(t, w.sighting(), odo);
        let fusion = &mut self.fusion;
        let fresh = w.config().context_fresh_s;
        self.kinect.tick(
            t,
            w.robot_pose(),
            w.human_position(),
            odo,
            &mut self.rng_kinect,
            |f| fusion.ingest(&f, fresh),
        );
        self.obs_context = self.fusion.observe(t, odo, fresh);
    }
}

/// Demonstration pairs as [`expert_demonstrations`](super::learn_setup::expert_demonstrations)
/// makes them (`cfg.episodes` on the own camera, as many on the context, from the
/// demonstration task of `seed`), walked on the legged body by `legged.expert`.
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
    let mut w = LeggedDemoWorld::new(demo_task.clone(), *world, legged, &first)?;
    let mut pairs = Vec::new();
    for (condition, index) in demonstration_episodes(cfg) {
        w.reset(&demo_task.episode(index)?);
        expert.reset();
        loop {
            let obs = w.observation(condition);
            let a = expert.act(&obs);
            pairs.push((observation_input(&obs), [a.vx, a.vtheta]));
            if w.step(a)?.is_some() {
                break;
            }
        }
    }
    Ok(pairs)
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
        let mut w = LeggedDemoWorld::new(task.clone(), world, &cfg, &first).unwrap();
        [Condition::NoContext, Condition::Context].map(|condition| {
            let mut ok = 0;
            for e in 0..20 {
                w.reset(&task.episode(e).unwrap());
                policy.reset();
                let o = loop {
                    let a = policy.act(&w.observation(condition));
                    if let Some(o) = w.step(a).unwrap() {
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
        let e = LeggedDemoWorld::new(task.clone(), world, &cfg, &task.episode(0).unwrap())
            .err()
            .unwrap();
        assert!(e.to_string().contains("step_frequency = 1.5"), "{e}");
    }
}
