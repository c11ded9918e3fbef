//! The view's well-known-schema channels: `/tf` (foxglove.FrameTransforms), the robot,
//! the skeleton, the balance, the paths and the fields of view as scenes
//! (foxglove.SceneUpdate) and one foxglove.PoseInFrame channel per pose topic.
//!
//! Nothing is converted or encoded for a channel no client subscribes to. The heavy
//! drawings (the links through the kinematics, the scenes, the frames of the poses)
//! are kept as the newest sample and drawn by [`Outputs::flush`] at most at the
//! display rate of [`Rates`]; a recording's conversion draws every sample.

use std::collections::BTreeMap;
use std::sync::Arc;

use ambit_come_to_me::head_camera::HeadCameraConfig;
use ambit_perception::kinect_camera::{CameraExtrinsics, KinectLimits};
use ambit_schemas::{BalanceTarget, JointState, Odometry, Pose, Skeleton};
use foxglove::messages::{FrameTransform, FrameTransforms, PoseInFrame, SceneUpdate};
use foxglove::{Channel, Context, PartialMetadata};

use crate::ViewPlan;
use crate::balance::{Zmp, balance_scene, map_from_odom};
use crate::paths::{Paths, Who};
use crate::robot::RobotFrames;
use crate::scene;

/// The frame transforms channel.
pub const TF_CHANNEL: &str = "/tf";
/// The robot's stick figure and CoM.
pub const ROBOT_SCENE_CHANNEL: &str = "/scene/robot";
/// The Kinect's skeleton.
pub const SKELETON_CHANNEL: &str = "/scene/skeleton";
/// The support polygon, the CoM and the ZMP.
pub const BALANCE_CHANNEL: &str = "/scene/balance";
/// The episode's paths.
pub const PATHS_CHANNEL: &str = "/scene/paths";
/// The sensors' fields of view.
pub const FOV_CHANNEL: &str = "/scene/fov";
/// Prefix of the pose channels: `/pose/<topic>`.
pub const POSE_PREFIX: &str = "/pose/";

/// How often the heavy drawings are made, ns (of wall time live, of log time in a
/// recording's conversion).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rates {
    /// Link transforms, pose frames and scenes: at most one per this period.
    pub scene_ns: u64,
    /// The paths (a growing line): at most one per this period.
    pub paths_ns: u64,
}

impl Rates {
    /// The live view: scenes at 20 Hz, paths at 2 Hz.
    pub const LIVE: Rates = Rates {
        scene_ns: 50_000_000,
        paths_ns: 500_000_000,
    };
    /// A recording: every sample drawn, the paths once a second of the recording.
    pub const EVERY_SAMPLE: Rates = Rates {
        scene_ns: 0,
        paths_ns: 1_000_000_000,
    };
}

/// A channel with its messages counted.
struct Counted<T: foxglove::Encode> {
    ch: Channel<T>,
    n: u64,
}

impl<T: foxglove::Encode> Counted<T> {
    fn new(ctx: &Arc<Context>, topic: &str) -> Self {
        Self {
            ch: ctx.channel_builder(topic).build(),
            n: 0,
        }
    }
    fn on(&self) -> bool {
        self.ch.has_sinks()
    }
    fn log(&mut self, m: &T, stamp_ns: u64) {
        self.ch.log_with_meta(
            m,
            PartialMetadata {
                log_time: Some(stamp_ns),
            },
        );
        self.n += 1;
    }
}

/// Whether a drawing with `period_ns` is due at `now_ns` (always with period 0: a
/// recording's samples need not come in log-time order); if so, the next is set.
fn due(next: &mut u64, now_ns: u64, period_ns: u64) -> bool {
    if period_ns > 0 && now_ns < *next {
        return false;
    }
    *next = now_ns.saturating_add(period_ns);
    true
}

fn ns(t: Option<foxglove::messages::Timestamp>) -> u64 {
    t.map_or(0, |t| {
        u64::from(t.sec()) * 1_000_000_000 + u64::from(t.nsec())
    })
}

/// The channels, the robot's kinematics and what the heavy drawings wait with.
pub struct Outputs {
    tf: Counted<FrameTransforms>,
    robot_scene: Counted<SceneUpdate>,
    skeleton: Counted<SceneUpdate>,
    balance: Counted<SceneUpdate>,
    paths_ch: Counted<SceneUpdate>,
    fov: Counted<SceneUpdate>,
    poses: BTreeMap<String, Counted<PoseInFrame>>,
    robot: Option<RobotFrames>,
    rates: Rates,
    kinect: Option<(CameraExtrinsics, KinectLimits)>,
    head: Option<(HeadCameraConfig, String)>,
    /// Pose frames waiting for the next `/tf` message (one per child frame).
    frames: Vec<FrameTransform>,
    joints: Option<JointState>,
    skel: Box<Skeleton>,
    skel_waiting: bool,
    target: Option<BalanceTarget>,
    zmp: Zmp,
    paths: Paths,
    truth: Option<Pose>,
    odom: Option<Odometry>,
    next_scene: u64,
    next_paths: u64,
    newest: u64,
}

impl Outputs {
    /// The channels of `plan` on `ctx`; `robot` draws joint states (None: they are
    /// shown as JSON only).
    pub fn new(
        ctx: &Arc<Context>,
        plan: &ViewPlan,
        robot: Option<RobotFrames>,
        rates: Rates,
    ) -> Self {
        Self {
            tf: Counted::new(ctx, TF_CHANNEL),
            robot_scene: Counted::new(ctx, ROBOT_SCENE_CHANNEL),
            skeleton: Counted::new(ctx, SKELETON_CHANNEL),
            balance: Counted::new(ctx, BALANCE_CHANNEL),
            paths_ch: Counted::new(ctx, PATHS_CHANNEL),
            fov: Counted::new(ctx, FOV_CHANNEL),
            poses: plan
                .pose_topics()
                .into_iter()
                .map(|t| {
                    let c = Counted::new(ctx, &format!("{POSE_PREFIX}{t}"));
                    (t, c)
                })
                .collect(),
            robot,
            rates,
            kinect: plan.kinect.map(|c| (c, plan.kinect_limits)),
            head: plan.head_camera.zip(plan.robot_base.clone()),
            frames: Vec::new(),
            joints: None,
            skel: Box::default(),
            skel_waiting: false,
            target: None,
            zmp: Zmp::default(),
            paths: Paths::default(),
            truth: None,
            odom: None,
            next_scene: 0,
            next_paths: 0,
            newest: 0,
        }
    }

    /// Notes a sample's stamp (ns on the run's clock).
    pub fn saw(&mut self, stamp_ns: u64) {
        self.newest = self.newest.max(stamp_ns);
    }

    /// The newest stamp seen, ns.
    pub fn newest_stamp(&self) -> u64 {
        self.newest
    }

    /// Messages logged to the well-known channels (while a client listened).
    pub fn logged(&self) -> u64 {
        self.counts().map(|(_, n)| n).sum()
    }

    /// Messages logged per well-known channel.
    pub fn counts(&self) -> impl Iterator<Item = (&str, u64)> {
        [
            (TF_CHANNEL, self.tf.n),
            (ROBOT_SCENE_CHANNEL, self.robot_scene.n),
            (SKELETON_CHANNEL, self.skeleton.n),
            (BALANCE_CHANNEL, self.balance.n),
            (PATHS_CHANNEL, self.paths_ch.n),
            (FOV_CHANNEL, self.fov.n),
        ]
        .into_iter()
        .chain(self.poses.values().map(|c| (c.ch.topic(), c.n)))
    }

    /// A pose of `topic` in the map: its pose channel now, its frame with the next
    /// `/tf` message.
    pub fn pose(&mut self, topic: &str, p: &PoseInFrame) {
        if let Some(c) = self.poses.get_mut(topic).filter(|c| c.on()) {
            c.log(p, ns(p.timestamp));
        }
    }

    /// A frame for the next `/tf` message (replacing a waiting one of the same child).
    pub fn frame(&mut self, t: FrameTransform) {
        if !self.tf.on() {
            return;
        }
        match self
            .frames
            .iter_mut()
            .find(|f| f.child_frame_id == t.child_frame_id)
        {
            Some(f) => *f = t,
            None => self.frames.push(t),
        }
    }

    /// The robot's true map pose: its path, and `map -> odom` with the odometry.
    pub fn robot_truth(&mut self, p: &Pose) {
        self.paths.push(Who::Robot, p.position.x, p.position.y);
        self.truth = Some(*p);
    }

    /// The human's true position: their path.
    pub fn human_truth(&mut self, x: f64, y: f64) {
        self.paths.push(Who::Human, x, y);
    }

    /// The robot's leg odometry (for `map -> odom`).
    pub fn odometry(&mut self, o: &Odometry) {
        self.odom = Some(*o);
    }

    /// An episode starts: the paths and the ZMP's history start again.
    pub fn episode_start(&mut self) {
        self.paths.restart();
        self.zmp.restart();
    }

    /// A joint state to draw through the kinematics.
    pub fn joints(&mut self, js: &JointState) {
        if self.robot.is_some() && (self.tf.on() || self.robot_scene.on()) {
            self.joints = Some(*js);
        }
    }

    /// A skeleton to draw.
    pub fn skeleton(&mut self, s: &Skeleton) {
        if self.skeleton.on() {
            *self.skel = *s;
            self.skel_waiting = true;
        }
    }

    /// Every balance target, in order (the ZMP's history), the newest to draw.
    pub fn balance_target(&mut self, t: &BalanceTarget) {
        let c = t.com;
        self.zmp
            .push(t.header.seq, t.header.stamp_ns, [c.x, c.y, c.z]);
        if self.balance.on() {
            self.target = Some(*t);
        }
    }

    /// The fixed things, for clients that joined since the last time: the Kinect's
    /// place and the fields of view, at `stamp_ns`.
    pub fn statics(&mut self, stamp_ns: u64) {
        if let Some((cam, _)) = &self.kinect {
            let t = scene::kinect_transform(cam, stamp_ns);
            if self.tf.on() {
                self.tf.log(
                    &FrameTransforms {
                        transforms: vec![t],
                    },
                    stamp_ns,
                );
            }
        }
        if self.fov.on() && (self.kinect.is_some() || self.head.is_some()) {
            let u = crate::fov::fov_scene(
                self.kinect.as_ref().map(|(_, l)| l),
                self.head.as_ref().map(|(c, f)| (c, f.as_str())),
                stamp_ns,
            );
            self.fov.log(&u, stamp_ns);
        }
    }

    /// Draws what waits, if the display period has passed at `now_ns`.
    pub fn flush(&mut self, now_ns: u64) {
        if self.paths.changed && due(&mut self.next_paths, now_ns, self.rates.paths_ns) {
            if self.paths_ch.on() {
                let u = self.paths.scene(self.newest);
                self.paths_ch.log(&u, self.newest);
            } else {
                self.paths.changed = false;
            }
        }
        if !due(&mut self.next_scene, now_ns, self.rates.scene_ns) {
            return;
        }
        if let (Some(t), Some(o)) = (self.truth.take(), self.odom.as_ref()) {
            let f = map_from_odom(&t, o);
            self.frame(f);
        }
        let mut links = None;
        if let (Some(js), Some(r)) = (self.joints.take(), self.robot.as_mut()) {
            match r.update(&js) {
                Ok(()) => {
                    if self.robot_scene.on() {
                        self.robot_scene.log(r.stick_figure(), js.header.stamp_ns);
                    }
                    links = Some(js.header.stamp_ns);
                }
                Err(e) => tracing::warn!("view: joint state not drawn: {e}"),
            }
        }
        if self.tf.on() {
            match (links, self.robot.as_mut()) {
                // The links first: the message's time is the joint state's.
                (Some(stamp), Some(r)) => {
                    let m = r.transforms_mut();
                    let n = m.transforms.len();
                    m.transforms.append(&mut self.frames);
                    self.tf.log(m, stamp);
                    m.transforms.truncate(n);
                }
                _ if !self.frames.is_empty() => {
                    let m = FrameTransforms {
                        transforms: std::mem::take(&mut self.frames),
                    };
                    self.tf.log(&m, ns(m.transforms[0].timestamp));
                    self.frames = m.transforms;
                }
                _ => {}
            }
        }
        self.frames.clear();
        if self.skel_waiting {
            self.skel_waiting = false;
            let u = scene::skeleton_scene(&self.skel);
            self.skeleton.log(&u, self.skel.header.stamp_ns);
        }
        if let Some(t) = self.target.take() {
            let u = balance_scene(&t, self.zmp.zmp);
            self.balance.log(&u, t.header.stamp_ns);
        }
    }
}
