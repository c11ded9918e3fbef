//! A simulated Kinect v2: demonstrators posed by [`HumanMotion`], seen through a
//! [`KinectLimits`]-bounded camera at [`CameraExtrinsics`], with occlusion, tracking
//! states and Gaussian noise, written into a [`BodyFrame`]; and the robot's pose as the
//! same camera sees it ([`RobotObservation`]).

use super::body_frame::{BodyFrame, MAX_BODIES, TrackedBody};
use super::body_model::{PosedBody, pose_body};
use super::human_motion::{Activity, HumanMotion, ScriptStep};
use super::joint_type::{JOINT_COUNT, JointType as J, TrackingState};
use super::kinect_camera::{CameraExtrinsics, Capsule, KinectLimits, Visibility, gaussian};
use super::robot_observation::RobotObservation;
use ambit_geom::glam::{DQuat, DVec3, Quat, Vec3};
use ambit_geom::{Frame3, Pose2};
use rand::Rng;
use serde::Deserialize;

/// Height of NAO's torso centre above the floor, m (what the Kinect locates).
pub const ROBOT_TORSO_HEIGHT: f64 = 0.33;
/// First Kinect tracking id handed out (Kinect ids are large 64-bit numbers).
pub const FIRST_TRACKING_ID: u64 = 72_057_594_037_927_936;

/// One simulated demonstrator.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanConfig {
    /// Stature, m.
    #[serde(default = "default_height")]
    pub height: f64,
    /// Start position on the map floor, m.
    pub position: [f64; 2],
    /// Start heading, rad.
    #[serde(default)]
    pub heading: f64,
    /// What they do, in order (empty: stand).
    #[serde(default)]
    pub script: Vec<ScriptStep>,
}

fn default_height() -> f64 {
    1.75
}

/// The simulated sensor's configuration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinectSimConfig {
    /// Camera pose in the map.
    pub camera: CameraExtrinsics,
    /// Range, field of view and joint noise.
    #[serde(default)]
    pub limits: KinectLimits,
    /// Up to 6 demonstrators.
    pub humans: Vec<HumanConfig>,
    /// Noise of the robot's observed position, per axis, m.
    #[serde(default = "default_robot_sigma")]
    pub robot_sigma: f64,
    /// Noise of the robot's observed yaw, rad.
    #[serde(default = "default_robot_yaw_sigma")]
    pub robot_yaw_sigma: f64,
    /// Frame rate, Hz (Kinect v2: 30); absent: one frame per tick of the actor.
    #[serde(default)]
    pub frame_rate_hz: Option<f64>,
    /// Capture-to-delivery latency, s (Kinect v2 about 0.05; 0: none). At most 15
    /// frame intervals.
    #[serde(default)]
    pub latency_s: f64,
    /// Per-frame probability that tracking drops out (0: never).
    #[serde(default)]
    pub dropout_start_prob: f64,
    /// Per-frame probability that a dropout ends (mean length 1/p frames).
    #[serde(default = "default_dropout_end")]
    pub dropout_end_prob: f64,
}

fn default_dropout_end() -> f64 {
    1.0
}

fn default_robot_sigma() -> f64 {
    0.01
}
fn default_robot_yaw_sigma() -> f64 {
    0.02
}

/// Why a [`KinectSimConfig`] was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinectSimError {
    /// More humans than the Kinect tracks.
    #[error("humans: {0} configured, a Kinect v2 tracks at most 6")]
    TooManyHumans(usize),
    /// A number out of its range.
    #[error("{field}: {value} is out of range ({hint})")]
    OutOfRange {
        /// Config field.
        field: String,
        /// Value found.
        value: f64,
        /// What is allowed.
        hint: &'static str,
    },
}

/// The simulated Kinect v2.
pub struct KinectSim {
    limits: KinectLimits,
    camera_from_map: Frame3,
    camera_origin: DVec3,
    humans: Vec<HumanMotion>,
    posed: Vec<PosedBody>,
    occluders: Vec<(usize, Capsule)>,
    robot_sigma: f64,
    robot_yaw_sigma: f64,
}

impl KinectSim {
    /// A sensor from its configuration.
    pub fn new(c: &KinectSimConfig) -> Result<Self, KinectSimError> {
        if c.humans.len() > MAX_BODIES {
            return Err(KinectSimError::TooManyHumans(c.humans.len()));
        }
        for (i, h) in c.humans.iter().enumerate() {
            if !(1.0..=2.3).contains(&h.height) {
                return Err(KinectSimError::OutOfRange {
                    field: format!("humans[{i}].height"),
                    value: h.height,
                    hint: "1.0 to 2.3 m",
                });
            }
        }
        let l = &c.limits;
        if !(l.near > 0.0
            && l.far > l.near
            && l.joint_sigma >= 0.0
            && l.fov_h > 0.0
            && l.fov_v > 0.0)
        {
            return Err(KinectSimError::OutOfRange {
                field: "limits".into(),
                value: l.near,
                hint: "0 < near < far, fov > 0, joint_sigma >= 0",
            });
        }
        if let Some(r) = c.frame_rate_hz
            && !(r.is_finite() && (1.0..=1000.0).contains(&r))
        {
            return Err(KinectSimError::OutOfRange {
                field: "frame_rate_hz".into(),
                value: r,
                hint: "1 to 1000 Hz",
            });
        }
        let max_latency = 15.0 / c.frame_rate_hz.unwrap_or(50.0);
        for (field, value, ok, hint) in [
            (
                "latency_s",
                c.latency_s,
                (0.0..=max_latency).contains(&c.latency_s),
                "0 to 15 frame intervals, s",
            ),
            (
                "dropout_start_prob",
                c.dropout_start_prob,
                (0.0..=1.0).contains(&c.dropout_start_prob),
                "0 to 1",
            ),
            (
                "dropout_end_prob",
                c.dropout_end_prob,
                c.dropout_end_prob > 0.0 && c.dropout_end_prob <= 1.0,
                "above 0, at most 1",
            ),
        ] {
            if !ok {
                return Err(KinectSimError::OutOfRange {
                    field: field.into(),
                    value,
                    hint,
                });
            }
        }
        let map_from_camera = c.camera.map_from_camera();
        let humans = c
            .humans
            .iter()
            .map(|h| {
                HumanMotion::new(h.height, h.position, h.heading).with_script(h.script.clone())
            })
            .collect::<Vec<_>>();
        let posed = humans
            .iter()
            .map(|h| pose_body(&h.proportions, &Default::default()))
            .collect();
        Ok(Self {
            limits: c.limits,
            camera_from_map: map_from_camera.inverse(),
            camera_origin: map_from_camera.translation,
            occluders: Vec::with_capacity(humans.len() * 10 + 1),
            humans,
            posed,
            robot_sigma: c.robot_sigma,
            robot_yaw_sigma: c.robot_yaw_sigma,
        })
    }

    /// The demonstrators (their true state, for tests and ground truth).
    pub fn humans(&self) -> &[HumanMotion] {
        &self.humans
    }

    /// Puts demonstrator `i` at `position` (map, m) facing `heading` (rad), beckoning
    /// (a task's ground truth of the human); `false` if there is no demonstrator `i`.
    pub fn place_human(&mut self, i: usize, position: [f64; 2], heading: f64) -> bool {
        let Some(h) = self.humans.get_mut(i) else {
            return false;
        };
        h.place(position, heading);
        if !matches!(h.activity(), Activity::Beckon { .. }) {
            h.set_activity(Activity::Beckon { rate_hz: 1.5 });
        }
        true
    }

    /// The true joint positions of the last frame, map frame.
    pub fn ground_truth(&self) -> &[PosedBody] {
        &self.posed
    }

    /// The rigid transform from map to Kinect frame.
    pub fn camera_from_map(&self) -> &Frame3 {
        &self.camera_from_map
    }

    /// Advances the demonstrators by `dt` s and writes the frame the Kinect sees into
    /// `out` (its `stamp_ns` left to the caller). `robot` adds NAO as an occluder.
    /// Allocates nothing.
    pub fn frame<R: Rng + ?Sized>(
        &mut self,
        dt: f64,
        robot: Option<Pose2>,
        rng: &mut R,
        out: &mut BodyFrame,
    ) {
        for (h, posed) in self.humans.iter_mut().zip(self.posed.iter_mut()) {
            let pose = h.step(dt);
            *posed = pose_body(&h.proportions, &pose);
        }
        self.occluders.clear();
        for (i, b) in self.posed.iter().enumerate() {
            let s = 0.5 + 0.5 * self.humans[i].proportions.height / 1.75;
            let p = |j: J| b.positions[j as usize];
            for (a, c, r) in [
                (J::SpineBase, J::SpineShoulder, 0.12),
                (J::Neck, J::Head, 0.09),
                (J::ShoulderLeft, J::ElbowLeft, 0.045),
                (J::ShoulderRight, J::ElbowRight, 0.045),
                (J::ElbowLeft, J::WristLeft, 0.035),
                (J::ElbowRight, J::WristRight, 0.035),
                (J::HipLeft, J::KneeLeft, 0.07),
                (J::HipRight, J::KneeRight, 0.07),
                (J::KneeLeft, J::AnkleLeft, 0.05),
                (J::KneeRight, J::AnkleRight, 0.05),
            ] {
                self.occluders.push((
                    i,
                    Capsule {
                        a: p(a),
                        b: p(c),
                        radius: r * s,
                    },
                ));
            }
        }
        if let Some(r) = robot {
            let capsule = Capsule {
                a: DVec3::new(r.x, r.y, 0.05),
                b: DVec3::new(r.x, r.y, 0.50),
                radius: 0.12,
            };
            self.occluders.push((usize::MAX, capsule));
        }

        *out = BodyFrame {
            stamp_ns: out.stamp_ns,
            ..BodyFrame::default()
        };
        out.body_count = self.humans.len();
        for (i, b) in self.posed.iter().enumerate() {
            self.see_body(i, b, rng, &mut out.bodies[i]);
        }
    }

    fn see_body<R: Rng + ?Sized>(
        &self,
        i: usize,
        b: &PosedBody,
        rng: &mut R,
        out: &mut TrackedBody,
    ) {
        let in_view = |j: J| {
            self.limits.classify(
                self.camera_from_map
                    .transform_point(b.positions[j as usize]),
            ) == Visibility::InView
        };
        if !(in_view(J::SpineBase) && in_view(J::SpineShoulder)) {
            return; // not tracked: id 0, every joint NotTracked at the origin
        }
        out.tracking_id = FIRST_TRACKING_ID + i as u64;
        out.tracked = true;
        let rot = self.camera_from_map.rotation;
        for j in 0..JOINT_COUNT {
            let world = b.positions[j];
            let cam = self.camera_from_map.transform_point(world);
            let joint = &mut out.joints[j];
            if self.limits.classify(cam) != Visibility::InView {
                continue; // NotTracked, zero position
            }
            let occluded = self.occluded(i, world);
            let (state, sigma) = if occluded {
                (
                    TrackingState::Inferred,
                    self.limits.joint_sigma * self.limits.inferred_factor,
                )
            } else {
                (TrackingState::Tracked, self.limits.joint_sigma)
            };
            let noisy = cam + DVec3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * sigma;
            joint.position = Vec3::new(noisy.x as f32, noisy.y as f32, noisy.z as f32);
            joint.tracking = state;
            if let Some(q) = b.orientations[j] {
                let q = rot * q;
                joint.orientation = Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32);
            }
        }
    }

    /// Whether something stands between the camera and a joint of body `owner`.
    fn occluded(&self, owner: usize, joint: DVec3) -> bool {
        let ray = joint - self.camera_origin;
        let len = ray.length();
        if len < 0.1 {
            return false;
        }
        // Stop short of the joint so that the surface around it does not count.
        let end = self.camera_origin + ray * ((len - 0.05) / len);
        self.occluders.iter().any(|(who, c)| {
            // A joint on or inside one of its own body's capsules is that capsule's
            // surface, not behind it.
            let own_part = *who == owner
                && super::kinect_camera::segment_distance(joint, joint, c.a, c.b) < c.radius + 0.02;
            !own_part && c.blocks(self.camera_origin, end)
        })
    }

    /// The robot's torso pose as the camera sees it, with noise, in the Kinect frame,
    /// into `out` (covariance filled). `false` (and `out` untouched) when the robot is
    /// out of range or view.
    pub fn observe_robot<R: Rng + ?Sized>(
        &self,
        robot: Pose2,
        rng: &mut R,
        out: &mut RobotObservation,
    ) -> bool {
        let torso = DVec3::new(robot.x, robot.y, ROBOT_TORSO_HEIGHT);
        let cam = self.camera_from_map.transform_point(torso);
        if self.limits.classify(cam) != Visibility::InView {
            return false;
        }
        let p = cam + DVec3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * self.robot_sigma;
        let yaw = robot.theta + gaussian(rng) * self.robot_yaw_sigma;
        out.position = p;
        out.orientation = self.camera_from_map.rotation * DQuat::from_rotation_z(yaw);
        out.covariance = [0.0; 36];
        let s2 = self.robot_sigma * self.robot_sigma;
        for i in 0..3 {
            out.covariance[i * 6 + i] = s2;
        }
        // Yaw noise is about map +z, which in the Kinect frame is this axis.
        let a = self.camera_from_map.transform_vector(DVec3::Z);
        let y2 = self.robot_yaw_sigma * self.robot_yaw_sigma;
        for r in 0..3 {
            for c in 0..3 {
                let tiny = if r == c { 1e-8 } else { 0.0 };
                out.covariance[(3 + r) * 6 + 3 + c] = y2 * a[r] * a[c] + tiny;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests;
