//! The perception kinds on the bus (thin bindings of the pure modules):
//!
//! - `perception.kinect_sim` ([`KinectSimActor`]): publishes `skeleton` (Skeleton, Kinect
//!   frame) and `robot_observed` (Pose, Kinect frame: the robot as the camera sees it);
//!   reads `robot_truth` (Pose, map frame: the simulated robot's true pose) and
//!   `human_truth` (HumanState, map: where a task puts demonstrator 0) when some actor
//!   publishes them; frame rate, latency and dropouts are configurable.
//! - `perception.replay` ([`ReplayActor`]): publishes `skeleton` from a JSON-lines file
//!   of Kinect frames (each with `stamp_ns` or `timestamp`) at their recorded timing.
//! - `perception.context_ingress` ([`ContextIngressActor`]): the WebSocket intermediary;
//!   publishes `skeleton` and `context` (ContextEvent); forwards `human` (HumanState)
//!   and `robot` (Pose) as JSON to WebSocket subscribers of those topics. Its report
//!   has `results.ingress`. Each message it publishes is confirmed to the ingress, and
//!   the tick's confirmations are committed after its publishes, which is when an
//!   acknowledged producer hears that its frames are on the bus.
//!
//! Perception produces its own values (`BodyFrame`, `RobotObservation`,
//! `ContextDocument`); [`super::convert`] turns them into these messages.

use super::convert::{context_event_from_document, pose_from_observation, skeleton_from_bodies};
use ambit_geom::Pose2;
use ambit_geom::delay_line::DelayLine;
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::ingress::{Ingested, IngressConfig, IngressServer, IngressStats};
use ambit_perception::kinect_json::parse_kinect_frame;
use ambit_perception::kinect_sim::{KinectSim, KinectSimConfig};
use ambit_perception::robot_observation::RobotObservation;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{ContextEvent, Frame, HumanState, Pose, Skeleton, TaskEpisode};
use rand::Rng;
use serde::Deserialize;

/// A captured frame waiting out the latency: the skeleton and the robot as seen.
type Captured = (Skeleton, Option<Pose>);

/// `perception.kinect_sim`: the simulated Kinect v2 at its rate (normally 30 Hz).
///
/// Optional inputs: `robot_truth` (Pose, map) adds the robot (occluder, observation);
/// `human_truth` (HumanState, map) places demonstrator 0 where a task says, beckoning
/// and facing its `heading`; `episode` (TaskEpisode) START empties the latency line (the
/// frames in flight show the previous episode's scene). With `frame_rate_hz`, frames
/// are captured on that clock whatever the tick rate; with `latency_s` they are
/// published that much later; during a dropout (`dropout_start_prob`) a frame tracks
/// nobody and the robot is not observed.
pub struct KinectSimActor {
    sim: KinectSim,
    skeleton: Pub<Skeleton>,
    robot_observed: Pub<Pose>,
    robot_truth: Sub<Pose>,
    human_truth: Sub<HumanState>,
    episode: Sub<TaskEpisode>,
    frame: Box<BodyFrame>,
    observed: RobotObservation,
    skeleton_out: Box<Skeleton>,
    line: Box<DelayLine<Captured, 16>>,
    frame_rate_hz: Option<f64>,
    dropout: [f64; 2],
    dropped: bool,
    next_frame_s: f64,
    last_capture_s: Option<f64>,
    frames: u64,
    dropped_frames: u64,
    robot_seen: u64,
    humans_placed: u64,
}

impl Actor for KinectSimActor {
    const KIND: &'static str = "perception.kinect_sim";
    type Config = KinectSimConfig;

    fn new(config: KinectSimConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let sim = KinectSim::new(&config).map_err(|e| ActorError::Config(e.to_string()))?;
        let mut skeleton = ports.publish("skeleton")?;
        skeleton.set_frame(Frame::Kinect);
        let mut robot_observed = ports.publish("robot_observed")?;
        robot_observed.set_frame(Frame::Kinect);
        Ok(Self {
            sim,
            skeleton,
            robot_observed,
            robot_truth: ports.subscribe("robot_truth")?,
            human_truth: ports.subscribe("human_truth")?,
            episode: ports.subscribe("episode")?,
            frame: Box::default(),
            observed: RobotObservation::default(),
            skeleton_out: Box::default(),
            line: Box::new(DelayLine::new(config.latency_s)),
            frame_rate_hz: config.frame_rate_hz,
            dropout: [config.dropout_start_prob, config.dropout_end_prob],
            dropped: false,
            next_frame_s: 0.0,
            last_capture_s: None,
            frames: 0,
            dropped_frames: 0,
            robot_seen: 0,
            humans_placed: 0,
        })
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let now_s = ctx.now_ns() as f64 * 1e-9;
        let mut restart = false;
        self.episode.drain(|e| restart |= e.is_start())?;
        if restart {
            self.line.clear();
            self.dropped = false;
        }
        self.robot_truth.latest()?;
        let robot = self.robot_truth.last().map(|p| Pose2 {
            x: p.position.x,
            y: p.position.y,
            theta: p.orientation.yaw(),
        });
        if let Some(h) = self.human_truth.latest()?
            && h.position.x.is_finite()
            && h.position.y.is_finite()
            && h.heading.is_finite()
            && self
                .sim
                .place_human(0, [h.position.x, h.position.y], h.heading)
        {
            self.humans_placed += 1;
        }
        let dt = match self.frame_rate_hz {
            None => Some(ctx.period_s()),
            Some(rate) if now_s + 1e-9 >= self.next_frame_s => {
                self.next_frame_s += 1.0 / rate;
                Some(self.last_capture_s.map_or(0.0, |t| now_s - t))
            }
            Some(_) => None,
        };
        if let Some(dt) = dt {
            self.capture(now_s, dt, robot, ctx);
        }
        let (skeleton, observed) = (&mut self.skeleton, &mut self.robot_observed);
        let (mut result, mut seen) = (Ok(()), 0);
        self.line.drain_ready(now_s, |(frame, pose)| {
            if result.is_ok() {
                result = skeleton.publish(&frame);
            }
            if let Some(p) = pose
                && result.is_ok()
            {
                result = observed.publish(&p);
                seen += 1;
            }
        });
        self.robot_seen += seen;
        result
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "kinect_sim": {
            "frames": self.frames, "robot_observations": self.robot_seen,
            "dropped_frames": self.dropped_frames, "humans_placed": self.humans_placed,
        } }))
    }
}

impl KinectSimActor {
    /// Captures one frame at `now_s` (the demonstrators advanced by `dt` s) into the
    /// latency line.
    fn capture(&mut self, now_s: f64, dt: f64, robot: Option<Pose2>, ctx: &mut Context) {
        self.last_capture_s = Some(now_s);
        self.sim.frame(dt, robot, ctx.rng(), &mut self.frame);
        self.frames += 1;
        let seen = robot.is_some_and(|r| self.sim.observe_robot(r, ctx.rng(), &mut self.observed));
        let [start, end] = self.dropout;
        if start > 0.0 {
            // Drawn only when dropouts are on, so the noise stream is unchanged without.
            let u = ctx.rng().random::<f64>();
            self.dropped = if self.dropped { u >= end } else { u < start };
        }
        if self.dropped {
            self.dropped_frames += 1;
            self.frame.clear_bodies();
        }
        let pose = (seen && !self.dropped).then(|| {
            let mut p = Pose::default();
            pose_from_observation(&self.observed, &mut p);
            p
        });
        skeleton_from_bodies(&self.frame, &mut self.skeleton_out);
        self.line.push(now_s, (*self.skeleton_out, pose));
    }
}

/// Config of `perception.replay`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayConfig {
    /// JSON-lines file of Kinect frames (one frame per line, each with a time stamp),
    /// relative to the manifest's directory.
    pub file: String,
    /// Start again from the first frame after the last.
    #[serde(default)]
    pub repeat: bool,
}

/// `perception.replay`: recorded Kinect frames at their recorded timing.
pub struct ReplayActor {
    config: ReplayConfig,
    frames: Vec<(u64, Skeleton)>,
    next: usize,
    start_ns: Option<u64>,
    offset_ns: u64,
    skeleton: Pub<Skeleton>,
    published: u64,
}

impl ReplayActor {
    /// Reads and checks every frame of `file` (`file:line:column` on error).
    pub fn load(file: &str) -> Result<Vec<(u64, Skeleton)>, ActorError> {
        let text =
            std::fs::read_to_string(file).map_err(|e| ActorError::Input(format!("{file}: {e}")))?;
        let mut frames = Vec::new();
        for (i, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let mut bodies = BodyFrame::default();
            let info = parse_kinect_frame(line, &mut bodies)
                .map_err(|e| ActorError::Input(format!("{file}:{}:{e}", i + 1)))?;
            let mut s = Skeleton::default();
            skeleton_from_bodies(&bodies, &mut s);
            let stamp = info.stamp_ns.ok_or_else(|| {
                ActorError::Input(format!("{file}:{}: no stamp_ns or timestamp: a replay needs each frame's recorded time", i + 1))
            })?;
            if let Some((prev, _)) = frames.last()
                && stamp < *prev
            {
                return Err(ActorError::Input(format!(
                    "{file}:{}: stamp {stamp} ns goes back in time (previous {prev})",
                    i + 1
                )));
            }
            frames.push((stamp, s));
        }
        if frames.is_empty() {
            return Err(ActorError::Input(format!("{file}: no frames")));
        }
        Ok(frames)
    }
}

impl Actor for ReplayActor {
    const KIND: &'static str = "perception.replay";
    type Config = ReplayConfig;

    fn new(mut config: ReplayConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let mut skeleton = ports.publish("skeleton")?;
        skeleton.set_frame(Frame::Kinect);
        config.file = ports.resolve(&config.file).display().to_string();
        Ok(Self {
            config,
            frames: Vec::new(),
            next: 0,
            start_ns: None,
            offset_ns: 0,
            skeleton,
            published: 0,
        })
    }

    fn start(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        self.frames = Self::load(&self.config.file)?;
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if self.frames.is_empty() {
            // `start` is skipped by dry runs; load lazily then.
            self.frames = Self::load(&self.config.file)?;
        }
        let start = *self.start_ns.get_or_insert(ctx.now_ns());
        let first = self.frames[0].0;
        let elapsed = ctx.now_ns().saturating_sub(start);
        loop {
            if self.next == self.frames.len() {
                if !self.config.repeat {
                    return Ok(());
                }
                // The next pass starts one mean frame interval after the last frame.
                let last = self.frames[self.frames.len() - 1].0;
                let gap = (last - first) / (self.frames.len() as u64 - 1).max(1);
                self.offset_ns += last - first + gap.max(1);
                self.next = 0;
            }
            let (stamp, frame) = &self.frames[self.next];
            if stamp - first + self.offset_ns > elapsed {
                return Ok(());
            }
            self.skeleton.publish(frame)?;
            self.published += 1;
            self.next += 1;
        }
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(
            serde_json::json!({ "replay": { "frames": self.frames.len(), "published": self.published } }),
        )
    }
}

/// `perception.context_ingress`: the WebSocket intermediary on the bus.
pub struct ContextIngressActor {
    config: IngressConfig,
    server: Option<IngressServer>,
    final_stats: Option<IngressStats>,
    skeleton: Pub<Skeleton>,
    context: Pub<ContextEvent>,
    human: Sub<HumanState>,
    robot: Sub<Pose>,
    skeleton_out: Box<Skeleton>,
    event_out: Box<ContextEvent>,
    /// The JSON of a forwarded sample, reused (no allocation per tick once grown).
    json: Vec<u8>,
}

impl Actor for ContextIngressActor {
    const KIND: &'static str = "perception.context_ingress";
    type Config = IngressConfig;

    fn new(mut config: IngressConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        if let Some(f) = &config.state_file {
            config.state_file = Some(ports.resolve(f).display().to_string());
        }
        config.listen.parse::<std::net::SocketAddr>().map_err(|_| {
            ActorError::Config(format!(
                "listen = {:?}: not an address, use e.g. \"127.0.0.1:9870\"",
                config.listen
            ))
        })?;
        if config.publish_per_tick == 0 {
            return Err(ActorError::Config(
                "publish_per_tick = 0 would never publish: give at least 1 (default 64, at most the topics' buffer)".into(),
            ));
        }
        Ok(Self {
            config,
            server: None,
            final_stats: None,
            skeleton: ports.publish("skeleton")?,
            context: ports.publish("context")?,
            human: ports.subscribe("human")?,
            robot: ports.subscribe("robot")?,
            skeleton_out: Box::default(),
            event_out: Box::default(),
            json: Vec::with_capacity(4096),
        })
    }

    fn start(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        self.server =
            Some(IngressServer::start(&self.config).map_err(|e| ActorError::Other(e.to_string()))?);
        Ok(())
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        let Some(server) = &self.server else {
            return Ok(());
        };
        let mut published = Ok(());
        for _ in 0..self.config.publish_per_tick {
            let Some((m, receipt)) = server.pop() else {
                break;
            };
            published = match m {
                Ingested::Bodies(b) => {
                    skeleton_from_bodies(&b, &mut self.skeleton_out);
                    self.skeleton.publish(&self.skeleton_out)
                }
                // The ingress refused documents over the capacity both share.
                Ingested::Context(d) => context_event_from_document(&d, &mut self.event_out)
                    .map_or(Ok(()), |()| self.context.publish(&self.event_out)),
            };
            if published.is_err() {
                break; // not confirmed: the producer resends it
            }
            server.confirm(receipt);
        }
        server.commit();
        published?;
        // JSON only for topics someone asked for over the socket.
        forward(server, &mut self.human, &mut self.json)?;
        forward(server, &mut self.robot, &mut self.json)
    }

    fn stop(&mut self, _ctx: &mut Context) {
        // Close the socket, keeping the final counts for the report.
        self.final_stats = self.server.take().map(|s| s.stats());
    }

    fn results(&self) -> Option<serde_json::Value> {
        let stats = self
            .server
            .as_ref()
            .map(|s| s.stats())
            .or_else(|| self.final_stats.clone());
        Some(serde_json::json!({ "ingress": stats }))
    }
}

/// Sends the newest sample of `sub` as JSON to the WebSocket subscribers of its topic
/// (serialising only when someone subscribed, into `json`, which keeps its buffer).
fn forward<T: ambit_schemas::Message>(
    server: &IngressServer,
    sub: &mut Sub<T>,
    json: &mut Vec<u8>,
) -> Result<(), ActorError> {
    let wanted = server.has_subscribers(sub.topic());
    let Some(m) = sub.latest()? else {
        return Ok(());
    };
    if !wanted {
        return Ok(());
    }
    json.clear();
    serde_json::to_writer(&mut *json, m)
        .map_err(|e| ActorError::Other(format!("{}: sample not serialisable: {e}", sub.topic())))?;
    // serde_json writes UTF-8 only.
    if let Ok(text) = std::str::from_utf8(json) {
        server.broadcast(sub.topic(), text);
    }
    Ok(())
}
