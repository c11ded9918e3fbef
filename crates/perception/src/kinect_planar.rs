//! The external Kinect v2 at planar fidelity: the same sensor as
//! [`kinect_sim`](super::kinect_sim), described by the same types where the two overlap
//! (where it stands, [`CameraExtrinsics`]; its range and field of view, [`KinectLimits`];
//! and the same-named frame rate, latency and dropout settings), seen on the ground plane. It
//! locates the robot (x, y, heading) and the human (x, y) with Gaussian noise, on its
//! 30 Hz frame clock, through its latency and its dropouts; no skeleton, no occlusion,
//! no vertical field of view (a task keeps its `limits.near` deep enough for that).

use super::kinect_camera::{CameraExtrinsics, KinectLimits};
use super::kinect_sim::KinectSimError;
use ambit_geom::delay_line::DelayLine;
use ambit_geom::noise::normal;
use ambit_geom::{Pose2, wrap_angle};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The planar Kinect's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanarKinectConfig {
    /// Where the camera stands (default: 0.9 m above the map origin, looking along map
    /// +x, level). The planar model uses its ground projection, see
    /// [`PlanarKinectConfig::ground_pose`].
    pub camera: CameraExtrinsics,
    /// Range and field of view: `near` is the nearest tracked depth (distance along the
    /// optical axis, what a depth camera measures), m (0.5); `far` the farthest tracked
    /// distance, m (4.5); `fov_h` the horizontal field of view, rad (70 deg). `fov_v`,
    /// `joint_sigma` and `inferred_factor` are the 3-D model's. The come-to-me
    /// manifests set `near = 1.0`: from 0.9 m high with its 60 deg vertical FOV,
    /// `perception.kinect_sim` sees NAO's torso (0.33 m high) from 0.99 m depth and a
    /// standing human's spine from 0.95 m; nearer, it loses them.
    pub limits: KinectLimits,
    /// SD of each coordinate of the robot's observed position, m.
    pub robot_sigma: f64,
    /// SD of the robot's observed heading, rad.
    pub robot_yaw_sigma: f64,
    /// SD of each coordinate of the human's observed position, m.
    pub human_sigma: f64,
    /// Frame rate, Hz (30).
    pub frame_rate_hz: f64,
    /// Capture-to-delivery latency, s (0.05); at most 15 frame intervals.
    pub latency_s: f64,
    /// Per-frame probability that tracking drops out.
    pub dropout_start_prob: f64,
    /// Per-frame probability that a dropout ends (mean length 1/p frames).
    pub dropout_end_prob: f64,
}

impl Default for PlanarKinectConfig {
    fn default() -> Self {
        Self {
            camera: CameraExtrinsics {
                position: [0.0, 0.0, 0.9],
                yaw: 0.0,
                pitch: 0.0,
            },
            limits: KinectLimits::default(),
            robot_sigma: 0.03,
            robot_yaw_sigma: 0.05,
            human_sigma: 0.03,
            frame_rate_hz: 30.0,
            latency_s: 0.05,
            dropout_start_prob: 0.01,
            dropout_end_prob: 0.1,
        }
    }
}

fn check(
    field: &str,
    value: f64,
    min: f64,
    max: f64,
    hint: &'static str,
) -> Result<(), KinectSimError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(KinectSimError::OutOfRange {
            field: field.into(),
            value,
            hint,
        })
    }
}

impl PlanarKinectConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), KinectSimError> {
        let l = &self.limits;
        let (lo, hi) = (f64::MIN, f64::MAX);
        for (i, p) in self.camera.position.iter().enumerate() {
            check(&format!("camera.position[{i}]"), *p, lo, hi, "finite, m")?;
        }
        check("camera.yaw", self.camera.yaw, lo, hi, "finite, rad")?;
        check(
            "limits.fov_h",
            l.fov_h,
            0.01,
            std::f64::consts::PI,
            "0.01 to pi rad",
        )?;
        check("limits.near", l.near, 0.0, l.far, "0 to limits.far, m")?;
        check("limits.far", l.far, 0.1, 50.0, "0.1 to 50 m")?;
        check("robot_sigma", self.robot_sigma, 0.0, 1.0, "0 to 1 m")?;
        check(
            "robot_yaw_sigma",
            self.robot_yaw_sigma,
            0.0,
            1.0,
            "0 to 1 rad",
        )?;
        check("human_sigma", self.human_sigma, 0.0, 1.0, "0 to 1 m")?;
        // The delay line holds 16 frames.
        let max_latency = 15.0 / self.frame_rate_hz.max(1.0);
        check(
            "latency_s",
            self.latency_s,
            0.0,
            max_latency,
            "0 to 15 frame intervals, s",
        )?;
        check(
            "frame_rate_hz",
            self.frame_rate_hz,
            1.0,
            1000.0,
            "1 to 1000 Hz",
        )?;
        check(
            "dropout_start_prob",
            self.dropout_start_prob,
            0.0,
            1.0,
            "0 to 1",
        )?;
        check(
            "dropout_end_prob",
            self.dropout_end_prob,
            0.001,
            1.0,
            "0.001 to 1",
        )
    }

    /// The camera's pose on the ground plane: its position's x, y (m) and its yaw (rad).
    pub fn ground_pose(&self) -> Pose2 {
        let [x, y, _] = self.camera.position;
        Pose2 {
            x,
            y,
            theta: self.camera.yaw,
        }
    }

    /// Whether a map point is inside the camera's tracking volume (depth, range and
    /// FOV, boundary included).
    pub fn in_view(&self, point: [f64; 2]) -> bool {
        self.in_view_with_margin(point, 0.0, 0.0)
    }

    /// [`PlanarKinectConfig::in_view`] shrunk by `margin_m` (m) at the near and far
    /// limits and `margin_rad` (rad) at each side: depth `d cos b >= near + margin_m`,
    /// range `d <= far - margin_m`, `|b| <= fov_h/2 - margin_rad`.
    pub fn in_view_with_margin(&self, point: [f64; 2], margin_m: f64, margin_rad: f64) -> bool {
        let (d, b) = self.ground_pose().range_bearing(point);
        d * b.cos() >= self.limits.near + margin_m
            && d <= self.limits.far - margin_m
            && b.abs() <= 0.5 * self.limits.fov_h - margin_rad
    }
}

/// One delivered frame, as fusion would receive it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarKinectFrame {
    /// Capture time, s of episode time.
    pub t_capture: f64,
    /// The robot's map pose, if tracked.
    pub robot: Option<Pose2>,
    /// The human's map position, if tracked.
    pub human: Option<[f64; 2]>,
    /// The robot's odometry pose at capture time (fusion pairs each fix with the
    /// odometry sample of the same time stamp to compensate the latency).
    pub odometry_at_capture: Pose2,
}

/// The running camera: frame clock, dropout state and the latency delay line.
#[derive(Debug, Clone)]
pub struct PlanarKinect {
    config: PlanarKinectConfig,
    next_frame_s: f64,
    dropped: bool,
    line: DelayLine<PlanarKinectFrame, 16>,
    frames: u64,
    dropped_frames: u64,
}

impl PlanarKinect {
    /// A camera whose first frame is captured at t = 0.
    pub fn new(config: PlanarKinectConfig) -> Self {
        Self {
            config,
            next_frame_s: 0.0,
            dropped: false,
            line: DelayLine::new(config.latency_s),
            frames: 0,
            dropped_frames: 0,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PlanarKinectConfig {
        &self.config
    }

    /// Captures a frame if one is due at `t_s` (the frame clock runs against the caller's
    /// steps), then calls `deliver` on every frame whose latency has elapsed.
    pub fn tick(
        &mut self,
        t_s: f64,
        robot: Pose2,
        human: [f64; 2],
        odometry: Pose2,
        rng: &mut ChaCha8Rng,
        deliver: impl FnMut(PlanarKinectFrame),
    ) {
        if t_s + 1e-9 >= self.next_frame_s {
            self.next_frame_s += 1.0 / self.config.frame_rate_hz;
            let frame = self.capture(t_s, robot, human, odometry, rng);
            self.line.push(t_s, frame);
        }
        self.line.drain_ready(t_s, deliver);
    }

    fn capture(
        &mut self,
        t_s: f64,
        robot: Pose2,
        human: [f64; 2],
        odometry: Pose2,
        rng: &mut ChaCha8Rng,
    ) -> PlanarKinectFrame {
        let c = &self.config;
        // Fixed number of draws per frame (stream independent of the scene).
        let u = rng.random::<f64>();
        let n = [
            normal(rng, c.robot_sigma),
            normal(rng, c.robot_sigma),
            normal(rng, c.robot_yaw_sigma),
            normal(rng, c.human_sigma),
            normal(rng, c.human_sigma),
        ];
        self.dropped = if self.dropped {
            u >= c.dropout_end_prob
        } else {
            u < c.dropout_start_prob
        };
        self.frames += 1;
        if self.dropped {
            self.dropped_frames += 1;
        }
        let robot_fix = (!self.dropped && c.in_view(robot.position())).then(|| {
            Pose2::new(
                robot.x + n[0],
                robot.y + n[1],
                wrap_angle(robot.theta + n[2]),
            )
        });
        let human_fix =
            (!self.dropped && c.in_view(human)).then_some([human[0] + n[3], human[1] + n[4]]);
        PlanarKinectFrame {
            t_capture: t_s,
            robot: robot_fix,
            human: human_fix,
            odometry_at_capture: odometry,
        }
    }

    /// Frames captured so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
    /// Frames lost to dropouts so far.
    pub fn dropped_frames(&self) -> u64 {
        self.dropped_frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_hand_computed_and_bad_settings_refused() {
        let k = PlanarKinectConfig::default(); // at the origin facing +x, 70 deg, 0.5-4.5 m
        assert!(k.in_view([2.0, 0.0]) && k.in_view([4.49, 0.0]) && !k.in_view([4.51, 0.0]));
        // 34 deg in, 36 deg out; the near limit is a depth: 0.6 m at 30 deg is 0.52 deep.
        let at = |d: f64, deg: f64| [d * deg.to_radians().cos(), d * deg.to_radians().sin()];
        assert!(k.in_view(at(2.0, 34.0)) && !k.in_view(at(2.0, 36.0)));
        assert!(k.in_view(at(0.6, 30.0)) && !k.in_view(at(0.55, 30.0)));
        assert_eq!(k.validate(), Ok(()));
        let bad = PlanarKinectConfig {
            latency_s: 2.0,
            ..k
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .starts_with("latency_s")
        );
    }
}
