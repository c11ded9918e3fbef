//! A simulated Kinect v2: demonstrators posed by [`HumanMotion`], seen through a
//! [`KinectLimits`]-bounded camera at [`CameraExtrinsics`], with occlusion, tracking
//! states and Gaussian noise, written into a [`Skeleton`]; and the robot's pose as the
//! same camera sees it.

use super::body_model::{PosedBody, pose_body};
use super::human_motion::{Activity, HumanMotion, ScriptStep};
use super::kinect_camera::{CameraExtrinsics, Capsule, KinectLimits, Visibility, gaussian};
use ambit_geom::Pose2;
use ambit_schemas::{
    Body, Frame, JOINT_COUNT, JointType as J, MAX_BODIES, Pose, Quat, Quatf, Skeleton,
    TrackingState, Vec3, Vec3f,
};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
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
    camera_from_map: Isometry3<f64>,
    camera_origin: Point3<f64>,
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
            camera_origin: Point3::from(map_from_camera.translation.vector),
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
    pub fn camera_from_map(&self) -> &Isometry3<f64> {
        &self.camera_from_map
    }

    /// Advances the demonstrators by `dt` s and writes the frame the Kinect sees into
    /// `out` (header seq/stamp left to the caller). `robot` adds NAO as an occluder.
    /// Allocates nothing.
    pub fn frame<R: Rng + ?Sized>(
        &mut self,
        dt: f64,
        robot: Option<Pose2>,
        rng: &mut R,
        out: &mut Skeleton,
    ) {
        for (h, posed) in self.humans.iter_mut().zip(self.posed.iter_mut()) {
            let pose = h.step(dt);
            *posed = pose_body(&h.proportions, &pose);
        }
        self.occluders.clear();
        for (i, b) in self.posed.iter().enumerate() {
            let s = 0.5 + 0.5 * self.humans[i].proportions.height / 1.75;
            let p = |j: J| Point3::from(b.positions[j as usize]);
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
                a: Point3::new(r.x, r.y, 0.05),
                b: Point3::new(r.x, r.y, 0.50),
                radius: 0.12,
            };
            self.occluders.push((usize::MAX, capsule));
        }

        *out = Skeleton {
            header: out.header,
            ..Skeleton::default()
        };
        out.header.frame = Frame::Kinect as u32;
        out.body_count = self.humans.len() as u32;
        for (i, b) in self.posed.iter().enumerate() {
            self.see_body(i, b, rng, &mut out.bodies[i]);
        }
    }

    fn see_body<R: Rng + ?Sized>(&self, i: usize, b: &PosedBody, rng: &mut R, out: &mut Body) {
        let in_view = |j: J| {
            self.limits
                .classify(&(self.camera_from_map * Point3::from(b.positions[j as usize])).coords)
                == Visibility::InView
        };
        if !(in_view(J::SpineBase) && in_view(J::SpineShoulder)) {
            return; // not tracked: id 0, every joint NotTracked at the origin
        }
        out.tracking_id = FIRST_TRACKING_ID + i as u64;
        out.tracked = 1;
        let rot = self.camera_from_map.rotation;
        for j in 0..JOINT_COUNT {
            let world = Point3::from(b.positions[j]);
            let cam = self.camera_from_map * world;
            let joint = &mut out.joints[j];
            if self.limits.classify(&cam.coords) != Visibility::InView {
                continue; // NotTracked, zero position
            }
            let occluded = self.occluded(i, &world);
            let (state, sigma) = if occluded {
                (
                    TrackingState::Inferred,
                    self.limits.joint_sigma * self.limits.inferred_factor,
                )
            } else {
                (TrackingState::Tracked, self.limits.joint_sigma)
            };
            let noisy =
                cam.coords + Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * sigma;
            joint.position = Vec3f::new(noisy.x as f32, noisy.y as f32, noisy.z as f32);
            joint.tracking = state as u32;
            if let Some(q) = b.orientations[j] {
                let q = rot * q;
                joint.orientation = Quatf::new(q.i as f32, q.j as f32, q.k as f32, q.w as f32);
            }
        }
    }

    /// Whether something stands between the camera and a joint of body `owner`.
    fn occluded(&self, owner: usize, joint: &Point3<f64>) -> bool {
        let ray = joint - self.camera_origin;
        let len = ray.norm();
        if len < 0.1 {
            return false;
        }
        // Stop short of the joint so that the surface around it does not count.
        let end = self.camera_origin + ray * ((len - 0.05) / len);
        self.occluders.iter().any(|(who, c)| {
            // A joint on or inside one of its own body's capsules is that capsule's
            // surface, not behind it.
            let own_part = *who == owner
                && super::kinect_camera::segment_distance(joint, joint, &c.a, &c.b)
                    < c.radius + 0.02;
            !own_part && c.blocks(&self.camera_origin, &end)
        })
    }

    /// The robot's torso pose as the camera sees it, with noise, in the Kinect frame,
    /// into `out` (covariance filled, header seq/stamp left to the caller). `false`
    /// (and `out` untouched) when the robot is out of range or view.
    pub fn observe_robot<R: Rng + ?Sized>(
        &self,
        robot: Pose2,
        rng: &mut R,
        out: &mut Pose,
    ) -> bool {
        let torso = Point3::new(robot.x, robot.y, ROBOT_TORSO_HEIGHT);
        let cam = self.camera_from_map * torso;
        if self.limits.classify(&cam.coords) != Visibility::InView {
            return false;
        }
        let p = cam.coords
            + Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * self.robot_sigma;
        let yaw = robot.theta + gaussian(rng) * self.robot_yaw_sigma;
        let q = self.camera_from_map.rotation
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        out.header.frame = Frame::Kinect as u32;
        out.position = Vec3::new(p.x, p.y, p.z);
        out.orientation = Quat::new(q.i, q.j, q.k, q.w);
        out.covariance = [0.0; 36];
        let s2 = self.robot_sigma * self.robot_sigma;
        for i in 0..3 {
            out.covariance[i * 6 + i] = s2;
        }
        // Yaw noise is about map +z, which in the Kinect frame is this axis.
        let a = self.camera_from_map.rotation * Vector3::z();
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
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn sim(humans: &str) -> KinectSim {
        let c: KinectSimConfig = serde_json::from_str(&format!(
            r#"{{"camera":{{"position":[0,0,0.8]}},"limits":{{"joint_sigma":0.0}},"humans":{humans}}}"#
        ))
        .unwrap();
        KinectSim::new(&c).unwrap()
    }

    fn state(s: &Skeleton, b: usize, j: J) -> TrackingState {
        s.bodies[b].joints[j as usize].tracking_state().unwrap()
    }

    #[test]
    fn a_person_facing_the_camera_is_tracked_in_the_kinect_frame() {
        // 2.5 m in front of a level camera at 0.8 m, facing it (heading pi).
        let mut k = sim(r#"[{"position":[2.5,0.3],"heading":3.14159265358979}]"#);
        let mut s = Skeleton::default();
        k.frame(1.0 / 30.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
        assert_eq!(s.body_count, 1);
        assert!(s.bodies[0].is_tracked());
        let base = s.bodies[0].joints[J::SpineBase as usize];
        // Kinect frame: z = depth 2.5, x = left 0.3, y = 0.9625 - 0.8 up.
        assert!(
            (base.position.z - 2.5).abs() < 1e-5 && (base.position.x - 0.3).abs() < 1e-5,
            "{base:?}"
        );
        assert!((base.position.y - (0.550 * 1.75 - 0.8) as f32).abs() < 1e-5);
        assert_eq!(state(&s, 0, J::SpineBase), TrackingState::Tracked);
        // Head (1.64 m) is 0.84 m above the camera at 2.5 m: atan(0.84/2.5) = 18.6 deg, in view.
        assert_eq!(state(&s, 0, J::Head), TrackingState::Tracked);
        // Feet at 0.03 m: 0.77 m below over 2.5 m = 17 deg: in view too.
        assert_eq!(state(&s, 0, J::FootLeft), TrackingState::Tracked);
        assert_eq!(ambit_schemas::Validate::validate(&s), Ok(()));
    }

    #[test]
    fn out_of_range_and_out_of_view_are_not_tracked() {
        let mut k = sim(
            r#"[{"position":[5.0,0.0]},{"position":[1.0,1.5]},{"position":[1.2,0.0],"heading":3.14159}]"#,
        );
        let mut s = Skeleton::default();
        k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
        assert_eq!(s.body_count, 3);
        assert!(!s.bodies[0].is_tracked(), "5 m is beyond 4.5 m");
        assert!(
            !s.bodies[1].is_tracked(),
            "atan(1.5/1.0) = 56 deg is outside +-35 deg"
        );
        // At 1.2 m the SpineShoulder (0.67 m above the camera) is at 29 deg, seen, but
        // the head (0.84 m above) is at atan(0.84/1.2) = 35 deg > 30 deg: NotTracked,
        // and the feet (0.77 m below, nearer) too.
        assert!(s.bodies[2].is_tracked());
        assert_eq!(state(&s, 2, J::Head), TrackingState::NotTracked);
        assert_eq!(state(&s, 2, J::FootRight), TrackingState::NotTracked);
        assert_eq!(
            s.bodies[2].joints[J::Head as usize].position,
            Vec3f::default()
        );
    }

    #[test]
    fn a_person_behind_another_is_inferred() {
        // A child (1.1 m) 2 m away in front of an adult (1.95 m) 3.5 m away, camera at
        // 0.8 m: the line of sight to the adult's SpineMid (1.27 m) crosses x = 2 m at
        // 1.07 m, through the child's head; to the adult's head (1.83 m) at 1.39 m,
        // above the child.
        let mut k =
            sim(r#"[{"position":[2.0,0.0],"height":1.1},{"position":[3.5,0.0],"height":1.95}]"#);
        let mut s = Skeleton::default();
        k.frame(0.0, None, &mut ChaCha8Rng::seed_from_u64(1), &mut s);
        assert_eq!(state(&s, 0, J::SpineMid), TrackingState::Tracked);
        assert_eq!(state(&s, 1, J::SpineMid), TrackingState::Inferred);
        assert_eq!(state(&s, 1, J::Head), TrackingState::Tracked);
    }

    #[test]
    fn the_robot_hides_legs_and_is_observed() {
        let mut k = sim(r#"[{"position":[3.0,0.0]}]"#);
        let mut s = Skeleton::default();
        let robot = Pose2 {
            x: 1.5,
            y: 0.0,
            theta: 0.5,
        };
        k.frame(0.0, Some(robot), &mut ChaCha8Rng::seed_from_u64(1), &mut s);
        // The line of sight to the ankles (0.07 m) crosses x = 1.5 m at 0.43 m high,
        // inside NAO's capsule (0.05-0.50 m, radius 0.12 m); the knees' passes above.
        assert_eq!(state(&s, 0, J::AnkleLeft), TrackingState::Inferred);
        assert_eq!(state(&s, 0, J::KneeLeft), TrackingState::Tracked);
        assert_eq!(state(&s, 0, J::Head), TrackingState::Tracked);

        let mut p = Pose::default();
        assert!(k.observe_robot(robot, &mut ChaCha8Rng::seed_from_u64(2), &mut p));
        // Noise free would be Kinect (0, 0.33 - 0.8, 1.5); sigma 1 cm.
        assert!(
            (p.position.z - 1.5).abs() < 0.05 && (p.position.y + 0.47).abs() < 0.05,
            "{p:?}"
        );
        assert_eq!(ambit_schemas::Validate::validate(&p), Ok(()));
        assert!(!k.observe_robot(
            Pose2 {
                x: 0.2,
                y: 0.0,
                theta: 0.0
            },
            &mut ChaCha8Rng::seed_from_u64(2),
            &mut p
        ));
    }

    #[test]
    fn noise_has_the_configured_sigma() {
        let c: KinectSimConfig =
            serde_json::from_str(r#"{"camera":{"position":[0,0,0.8]},"humans":[{"position":[2.0,0.0],"heading":3.14159}]}"#).unwrap();
        let mut k = KinectSim::new(&c).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut s = Skeleton::default();
        let (mut sum, mut sum2, n) = (0.0, 0.0, 2000);
        for _ in 0..n {
            k.frame(0.0, None, &mut rng, &mut s);
            let z = f64::from(s.bodies[0].joints[J::SpineMid as usize].position.z) - 2.0;
            sum += z;
            sum2 += z * z;
        }
        let sd = (sum2 / n as f64 - (sum / n as f64).powi(2)).sqrt();
        assert!((sd - 0.01).abs() < 0.001, "sd {sd}");
    }

    #[test]
    fn refuses_bad_configs() {
        let c: KinectSimConfig = serde_json::from_str(r#"{"camera":{"position":[0,0,1]},"humans":[{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]},{"position":[1,0]}]}"#).unwrap();
        assert_eq!(
            KinectSim::new(&c).err(),
            Some(KinectSimError::TooManyHumans(7))
        );
        let c: KinectSimConfig = serde_json::from_str(
            r#"{"camera":{"position":[0,0,1]},"humans":[{"position":[1,0],"height":0.2}]}"#,
        )
        .unwrap();
        assert!(
            KinectSim::new(&c)
                .err()
                .unwrap()
                .to_string()
                .starts_with("humans[0].height")
        );
    }
}
