//! The external Kinect v2 at a known map pose, watching both robot and human: range
//! 0.5-4.5 m, 70 deg horizontal FOV, noise, about 50 ms latency, occasional dropouts.

use super::error::{TaskError, check_range};
use ambit_geom::delay_line::DelayLine;
use ambit_geom::noise::normal;
use ambit_geom::{Pose2, wrap_angle};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The external camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinectConfig {
    /// The camera's pose in the map frame (ground projection, looking along theta).
    pub pose: Pose2,
    /// Horizontal field of view, rad (Kinect v2 depth: 70 deg).
    pub hfov_rad: f64,
    /// Nearest tracked depth (distance along the optical axis, what a depth camera
    /// measures), m (0.5). The come-to-me manifests set 1.0: from 0.9 m high with a
    /// 60 deg vertical FOV, `perception.kinect_sim` sees NAO's torso (0.33 m high) from
    /// 0.99 m depth and a standing human's spine from 0.95 m; nearer, it loses them.
    pub min_depth_m: f64,
    /// Farthest tracked distance, m (4.5).
    pub max_range_m: f64,
    /// SD of each position coordinate (robot and human), m.
    pub position_sd_m: f64,
    /// SD of the robot's heading as the camera estimates it, rad.
    pub robot_heading_sd_rad: f64,
    /// Capture-to-delivery latency, s.
    pub latency_s: f64,
    /// Frame rate, Hz (30).
    pub frame_rate_hz: f64,
    /// Per-frame probability that tracking drops out.
    pub dropout_start_prob: f64,
    /// Per-frame probability that a dropout ends (mean length 1/p frames).
    pub dropout_end_prob: f64,
}

impl Default for KinectConfig {
    fn default() -> Self {
        Self {
            pose: Pose2::default(),
            hfov_rad: 70f64.to_radians(),
            min_depth_m: 0.5,
            max_range_m: 4.5,
            position_sd_m: 0.03,
            robot_heading_sd_rad: 0.05,
            latency_s: 0.05,
            frame_rate_hz: 30.0,
            dropout_start_prob: 0.01,
            dropout_end_prob: 0.1,
        }
    }
}

impl KinectConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range(
            "kinect.hfov_rad",
            self.hfov_rad,
            0.01,
            std::f64::consts::PI,
            "rad",
        )?;
        check_range(
            "kinect.min_depth_m",
            self.min_depth_m,
            0.0,
            self.max_range_m,
            "m",
        )?;
        check_range("kinect.max_range_m", self.max_range_m, 0.1, 50.0, "m")?;
        check_range("kinect.position_sd_m", self.position_sd_m, 0.0, 1.0, "m")?;
        check_range(
            "kinect.robot_heading_sd_rad",
            self.robot_heading_sd_rad,
            0.0,
            1.0,
            "rad",
        )?;
        // The delay line holds 16 frames.
        let max_latency = 15.0 / self.frame_rate_hz.max(1.0);
        check_range("kinect.latency_s", self.latency_s, 0.0, max_latency, "s")?;
        check_range(
            "kinect.frame_rate_hz",
            self.frame_rate_hz,
            1.0,
            1000.0,
            "Hz",
        )?;
        check_range(
            "kinect.dropout_start_prob",
            self.dropout_start_prob,
            0.0,
            1.0,
            "",
        )?;
        check_range(
            "kinect.dropout_end_prob",
            self.dropout_end_prob,
            0.001,
            1.0,
            "",
        )
    }

    /// Whether a map point is inside the camera's tracking volume (depth, range and
    /// FOV, boundary included).
    pub fn in_view(&self, point: [f64; 2]) -> bool {
        self.in_view_with_margin(point, 0.0, 0.0)
    }

    /// [`KinectConfig::in_view`] shrunk by `margin_m` (m) at the near and far limits and
    /// `margin_rad` (rad) at each side: depth `d cos b >= min_depth_m + margin_m`, range
    /// `d <= max_range_m - margin_m`, `|b| <= hfov/2 - margin_rad`.
    pub fn in_view_with_margin(&self, point: [f64; 2], margin_m: f64, margin_rad: f64) -> bool {
        let (d, b) = self.pose.range_bearing(point);
        d * b.cos() >= self.min_depth_m + margin_m
            && d <= self.max_range_m - margin_m
            && b.abs() <= 0.5 * self.hfov_rad - margin_rad
    }
}

/// One delivered Kinect frame, as fusion would receive it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KinectFrame {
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
pub struct SimKinect {
    config: KinectConfig,
    next_frame_s: f64,
    dropped: bool,
    line: DelayLine<KinectFrame, 16>,
    frames: u64,
    dropped_frames: u64,
}

impl SimKinect {
    /// A camera whose first frame is captured at t = 0.
    pub fn new(config: KinectConfig) -> Self {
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
    pub fn config(&self) -> &KinectConfig {
        &self.config
    }

    /// Captures a frame if one is due at `t_s` (the 30 Hz clock runs against the world's
    /// 50 Hz steps), then calls `deliver` on every frame whose latency has elapsed.
    pub fn tick(
        &mut self,
        t_s: f64,
        robot: Pose2,
        human: [f64; 2],
        odometry: Pose2,
        rng: &mut ChaCha8Rng,
        deliver: impl FnMut(KinectFrame),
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
    ) -> KinectFrame {
        let c = &self.config;
        // Fixed number of draws per frame (stream independent of the scene).
        let u = rng.random::<f64>();
        let n = [
            normal(rng, c.position_sd_m),
            normal(rng, c.position_sd_m),
            normal(rng, c.robot_heading_sd_rad),
            normal(rng, c.position_sd_m),
            normal(rng, c.position_sd_m),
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
        KinectFrame {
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
