//! The view's well-known-schema channels: `/tf` (foxglove.FrameTransforms), the robot
//! and the skeleton as scenes (foxglove.SceneUpdate) and one foxglove.PoseInFrame
//! channel per pose topic. Messages are encoded only for channels a client subscribes.

use std::collections::BTreeMap;
use std::sync::Arc;

use ambit_schemas::JointState;
use foxglove::messages::{FrameTransforms, PoseInFrame, SceneUpdate};
use foxglove::{Channel, Context, PartialMetadata};

use crate::robot::RobotFrames;
use crate::scene::timestamp;

/// The frame transforms channel.
pub const TF_CHANNEL: &str = "/tf";
/// The robot's stick figure and CoM.
pub const ROBOT_SCENE_CHANNEL: &str = "/scene/robot";
/// The Kinect's skeleton.
pub const SKELETON_CHANNEL: &str = "/scene/skeleton";
/// Prefix of the pose channels: `/pose/<topic>`.
pub const POSE_PREFIX: &str = "/pose/";

/// The channels and the robot's kinematics the feeds draw into.
pub struct Outputs {
    tf: Channel<FrameTransforms>,
    robot_scene: Channel<SceneUpdate>,
    skeleton: Channel<SceneUpdate>,
    poses: BTreeMap<String, Channel<PoseInFrame>>,
    robot: Option<RobotFrames>,
    /// Messages logged to the well-known channels (while a client listened).
    pub logged: u64,
    newest: u64,
}

fn at(stamp: Option<foxglove::messages::Timestamp>) -> PartialMetadata {
    PartialMetadata {
        log_time: stamp.map(|t| u64::from(t.sec()) * 1_000_000_000 + u64::from(t.nsec())),
    }
}

impl Outputs {
    /// The channels on `ctx`; `pose_topics` get a pose channel each; `robot` draws
    /// joint states (None: they are shown as JSON only).
    pub fn new(ctx: &Arc<Context>, pose_topics: &[String], robot: Option<RobotFrames>) -> Self {
        Self {
            tf: ctx.channel_builder(TF_CHANNEL).build(),
            robot_scene: ctx.channel_builder(ROBOT_SCENE_CHANNEL).build(),
            skeleton: ctx.channel_builder(SKELETON_CHANNEL).build(),
            poses: pose_topics
                .iter()
                .map(|t| {
                    (
                        t.clone(),
                        ctx.channel_builder(format!("{POSE_PREFIX}{t}")).build(),
                    )
                })
                .collect(),
            robot,
            logged: 0,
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

    /// Logs frame transforms, at the first one's stamp.
    pub fn transforms(&mut self, t: &FrameTransforms) {
        if self.tf.has_sinks() {
            let stamp = t.transforms.first().and_then(|f| f.timestamp);
            self.tf.log_with_meta(t, at(stamp));
            self.logged += 1;
        }
    }

    /// Logs a pose of `topic`.
    pub fn pose(&mut self, topic: &str, p: &PoseInFrame) {
        if let Some(c) = self.poses.get(topic).filter(|c| c.has_sinks()) {
            c.log_with_meta(p, at(p.timestamp));
            self.logged += 1;
        }
    }

    /// Logs the skeleton's scene.
    pub fn skeleton(&mut self, s: &SceneUpdate) {
        if self.skeleton.has_sinks() {
            let stamp = s.entities.first().and_then(|e| e.timestamp);
            self.skeleton.log_with_meta(s, at(stamp));
            self.logged += 1;
        }
    }

    /// Runs the kinematics on a joint state and logs the links' transforms and the
    /// stick figure. A joint state the model refuses (non-finite) is logged as a warning.
    pub fn robot(&mut self, js: &JointState, topic: &str) {
        let Some(r) = self.robot.as_mut() else {
            return;
        };
        if !self.tf.has_sinks() && !self.robot_scene.has_sinks() {
            return;
        }
        if let Err(e) = r.update(js) {
            tracing::warn!("view: `{topic}`: joint state not drawn: {e}");
            return;
        }
        let stamp = Some(timestamp(js.header.stamp_ns));
        if self.tf.has_sinks() {
            self.tf.log_with_meta(&r.transforms(), at(stamp));
            self.logged += 1;
        }
        if self.robot_scene.has_sinks() {
            self.robot_scene.log_with_meta(&r.stick_figure(), at(stamp));
            self.logged += 1;
        }
    }
}
