//! `PoseFusion`: an extended Kalman filter of the robot's ground pose `(x, y, yaw)` in
//! the map, predicted by dead reckoning from odometry and corrected by the external
//! Kinect's view of the robot (the paper's common viewpoint: context widens what the
//! robot knows about where it is).
//!
//! Motion model: an odometry increment `(dx, dy, dyaw)` in the previous robot frame,
//! `x' = x + R(yaw) [dx dy]`, `yaw' = yaw + dyaw`, with noise that grows with the
//! distance walked and the angle turned (wheel-less NAO odometry drifts with both).
//! Measurement model: the camera observes `(x, y, yaw)` directly once its Kinect-frame
//! pose is moved into the map with the camera extrinsics, so `H = I`. Observations whose
//! normalised innovation squared exceeds the gate (chi-square, 3 dof) are rejected and
//! counted; after `reinit_after` consecutive rejections the filter restarts from the
//! observation (the robot was carried, or the start pose was wrong).

use ambit_geom::{Frame3, Pose2, quat_yaw, wrap_angle};
use ambit_perception::kinect_camera::CameraExtrinsics;
use ambit_perception::robot_observation::RobotObservation;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::Deserialize;

/// 99.9 % quantile of chi-square with 3 degrees of freedom.
pub const CHI2_3DOF_999: f64 = 16.266;

/// Landmarks the filter can map (EKF-SLAM, see [`super::landmarks`]).
pub const MAX_LANDMARKS: usize = 8;
/// State size: robot `(x, y, yaw)` then `(x, y)` per landmark slot.
pub const STATE: usize = 3 + 2 * MAX_LANDMARKS;
/// The full state vector.
pub type StateVector = SVector<f64, STATE>;
/// The full state covariance.
pub type StateMatrix = SMatrix<f64, STATE, STATE>;

/// Odometry noise model: standard deviations per step.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OdometryNoise {
    /// Translation sigma per metre walked, m/m.
    pub trans_per_m: f64,
    /// Yaw sigma per radian turned, rad/rad.
    pub rot_per_rad: f64,
    /// Yaw sigma per metre walked, rad/m.
    pub rot_per_m: f64,
    /// Translation sigma per step regardless of motion, m.
    pub trans_floor: f64,
    /// Yaw sigma per step regardless of motion, rad.
    pub rot_floor: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        Self {
            trans_per_m: 0.05,
            rot_per_rad: 0.05,
            rot_per_m: 0.05,
            trans_floor: 1e-4,
            rot_floor: 1e-4,
        }
    }
}

/// Configuration of [`PoseFusion`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFusionConfig {
    /// Start pose in the map `[x m, y m, yaw rad]`.
    #[serde(default)]
    pub initial: [f64; 3],
    /// Start standard deviations `[m, m, rad]`.
    #[serde(default = "default_initial_sigma")]
    pub initial_sigma: [f64; 3],
    /// Odometry noise.
    #[serde(default)]
    pub odometry: OdometryNoise,
    /// The external camera's pose in the map.
    pub camera: CameraExtrinsics,
    /// Used when an observation carries no usable covariance: `[m, rad]`.
    #[serde(default = "default_camera_sigma")]
    pub camera_sigma: [f64; 2],
    /// Mahalanobis gate on the normalised innovation squared.
    #[serde(default = "default_gate")]
    pub gate: f64,
    /// Consecutive rejections after which the filter restarts from the observation.
    #[serde(default = "default_reinit")]
    pub reinit_after: u32,
}

fn default_initial_sigma() -> [f64; 3] {
    [0.5, 0.5, 0.5]
}
fn default_camera_sigma() -> [f64; 2] {
    [0.01, 0.02]
}
fn default_gate() -> f64 {
    CHI2_3DOF_999
}
fn default_reinit() -> u32 {
    30
}

/// What became of an observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Fused; the normalised innovation squared.
    Accepted {
        /// Normalised innovation squared.
        nis: f64,
    },
    /// Outside the gate, not fused.
    Rejected {
        /// Normalised innovation squared.
        nis: f64,
    },
    /// The filter restarted from this observation after too many rejections.
    Reinitialised,
}

/// Why an input was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// An input holds a NaN or an infinity.
    #[error("{what}: {field} is not finite (send finite numbers)")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Which of its fields.
        field: &'static str,
    },
    /// A landmark observation was refused.
    #[error("{0}")]
    BadLandmark(String),
    /// The innovation covariance could not be inverted.
    #[error("innovation covariance is singular: check the observation's covariance")]
    Singular,
}

/// Counters of the filter's life.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FusionStats {
    /// Odometry predictions.
    pub predictions: u64,
    /// Observations fused.
    pub accepted: u64,
    /// Observations gated out.
    pub rejected: u64,
    /// Restarts from an observation.
    pub reinitialised: u64,
    /// Landmarks added to the map.
    pub landmarks_mapped: u64,
    /// Landmark observations fused.
    pub landmark_updates: u64,
    /// Landmark observations gated out.
    pub landmark_rejected: u64,
}

impl std::ops::AddAssign for FusionStats {
    /// Sums the counters of two filter lives (e.g. the episodes of a run).
    fn add_assign(&mut self, o: Self) {
        self.predictions += o.predictions;
        self.accepted += o.accepted;
        self.rejected += o.rejected;
        self.reinitialised += o.reinitialised;
        self.landmarks_mapped += o.landmarks_mapped;
        self.landmark_updates += o.landmark_updates;
        self.landmark_rejected += o.landmark_rejected;
    }
}

/// The robot-pose EKF. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct PoseFusion {
    /// Robot `(x, y, yaw)` then landmark positions; slots past `landmarks` are unused.
    pub(super) x: StateVector,
    /// Covariance of `x` (unused slots: zero).
    pub(super) p: StateMatrix,
    /// Ids of the mapped landmarks, by slot.
    pub(super) landmark_ids: [u32; MAX_LANDMARKS],
    /// Slots in use.
    pub(super) landmarks: usize,
    pub(super) noise: OdometryNoise,
    map_from_camera: Frame3,
    camera_sigma: [f64; 2],
    gate: f64,
    reinit_after: u32,
    consecutive_rejections: u32,
    last_odom: Option<Vector3<f64>>,
    pub(super) stats: FusionStats,
}

impl PoseFusion {
    /// A filter at `c.initial` with covariance `diag(c.initial_sigma^2)`.
    pub fn new(c: &PoseFusionConfig) -> Self {
        let s = c.initial_sigma;
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<3>(0)
            .copy_from(&Vector3::from(c.initial));
        let mut p = StateMatrix::zeros();
        let p0 = Matrix3::from_diagonal(&Vector3::new(s[0] * s[0], s[1] * s[1], s[2] * s[2]));
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&p0);
        Self {
            x,
            p,
            landmark_ids: [0; MAX_LANDMARKS],
            landmarks: 0,
            noise: c.odometry,
            map_from_camera: c.camera.map_from_camera(),
            camera_sigma: c.camera_sigma,
            gate: c.gate,
            reinit_after: c.reinit_after,
            consecutive_rejections: 0,
            last_odom: None,
            stats: FusionStats::default(),
        }
    }

    /// The robot's state `(x m, y m, yaw rad)`.
    pub fn state(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }

    /// The robot's state covariance.
    pub fn covariance(&self) -> Matrix3<f64> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// Counters.
    pub fn stats(&self) -> FusionStats {
        self.stats
    }

    /// The camera's pose in the map.
    pub fn map_from_camera(&self) -> &Frame3 {
        &self.map_from_camera
    }

    /// Dead reckoning: the increment between this odometry reading (the robot's ground
    /// pose in the odometry frame: m, m, rad) and the previous one (the first reading
    /// only sets the reference).
    pub fn predict_odometry(&mut self, odom: Pose2) -> Result<(), FusionError> {
        for (field, v) in [("x", odom.x), ("y", odom.y), ("theta", odom.theta)] {
            if !v.is_finite() {
                return Err(FusionError::NonFinite {
                    what: "odometry",
                    field,
                });
            }
        }
        let now = Vector3::new(odom.x, odom.y, odom.theta);
        if let Some(prev) = self.last_odom {
            let (s, c) = prev.z.sin_cos();
            let (gx, gy) = (now.x - prev.x, now.y - prev.y);
            // Into the previous robot frame.
            self.predict(
                c * gx + s * gy,
                -s * gx + c * gy,
                wrap_angle(now.z - prev.z),
            );
        }
        self.last_odom = Some(now);
        Ok(())
    }

    /// Dead reckoning by an increment `(dx, dy)` m in the robot frame and `dyaw` rad.
    pub fn predict(&mut self, dx: f64, dy: f64, dyaw: f64) {
        let (s, c) = self.x[2].sin_cos();
        let f = Matrix3::new(
            1.0,
            0.0,
            -s * dx - c * dy,
            0.0,
            1.0,
            c * dx - s * dy,
            0.0,
            0.0,
            1.0,
        );
        let g = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let n = &self.noise;
        let d = dx.hypot(dy);
        let st = n.trans_per_m * d + n.trans_floor;
        let sr = n.rot_per_rad * dyaw.abs() + n.rot_per_m * d + n.rot_floor;
        let q_local = Matrix3::from_diagonal(&Vector3::new(st * st, st * st, sr * sr));
        self.x[0] += c * dx - s * dy;
        self.x[1] += s * dx + c * dy;
        self.x[2] = wrap_angle(self.x[2] + dyaw);
        // Only the robot rows move: P_rr = F P_rr F^T + G Q G^T, P_rl = F P_rl.
        let prr = f * self.p.fixed_view::<3, 3>(0, 0) * f.transpose() + g * q_local * g.transpose();
        self.p.fixed_view_mut::<3, 3>(0, 0).copy_from(&prr);
        for j in (3..3 + 2 * self.landmarks).step_by(2) {
            let prl = f * self.p.fixed_view::<3, 2>(0, j);
            self.p.fixed_view_mut::<3, 2>(0, j).copy_from(&prl);
            self.p
                .fixed_view_mut::<2, 3>(j, 0)
                .copy_from(&prl.transpose());
        }
        self.stats.predictions += 1;
    }

    /// The external camera's observation of the robot (Kinect frame, with covariance),
    /// moved into the map and fused.
    pub fn update_camera(&mut self, obs: &RobotObservation) -> Result<UpdateOutcome, FusionError> {
        let finite = [
            ("position", obs.position.is_finite()),
            ("orientation", obs.orientation.is_finite()),
            ("covariance", obs.covariance.iter().all(|c| c.is_finite())),
        ];
        if let Some((field, _)) = finite.into_iter().find(|(_, ok)| !ok) {
            return Err(FusionError::NonFinite {
                what: "camera observation",
                field,
            });
        }
        let (z, r) = self.camera_to_map(obs);
        self.update_map_pose(z, r)
    }

    /// A Kinect-frame observation as a map-frame `(x, y, yaw)` and its covariance.
    pub fn camera_to_map(&self, obs: &RobotObservation) -> (Vector3<f64>, Matrix3<f64>) {
        let t = &self.map_from_camera;
        let p = t.transform_point(obs.position);
        let yaw = quat_yaw(t.rotation * obs.orientation);
        let m = t.rotation_matrix();
        let rot = Matrix3::from_fn(|i, j| m.col(j)[i]);
        let block = |r0: usize| Matrix3::from_fn(|i, j| obs.cov(r0 + i, r0 + j));
        let pos = rot * block(0) * rot.transpose();
        let ang = rot * block(3) * rot.transpose();
        let mut r = Matrix3::zeros();
        r.fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&pos.fixed_view::<2, 2>(0, 0));
        r[(2, 2)] = ang[(2, 2)];
        if !(r[(0, 0)] > 0.0 && r[(1, 1)] > 0.0 && r[(2, 2)] > 0.0) {
            let [sp, sy] = self.camera_sigma;
            r = Matrix3::from_diagonal(&Vector3::new(sp * sp, sp * sp, sy * sy));
        }
        (Vector3::new(p.x, p.y, yaw), r)
    }

    /// Fuses a direct map-frame observation `z = (x, y, yaw)` with covariance `r`.
    pub fn update_map_pose(
        &mut self,
        z: Vector3<f64>,
        r: Matrix3<f64>,
    ) -> Result<UpdateOutcome, FusionError> {
        let mut nu = z - self.state();
        nu.z = wrap_angle(nu.z);
        let s = self.covariance() + r;
        let s_inv = s.try_inverse().ok_or(FusionError::Singular)?;
        let nis = (nu.transpose() * s_inv * nu)[(0, 0)];
        if nis > self.gate {
            self.consecutive_rejections += 1;
            if self.consecutive_rejections >= self.reinit_after {
                // The map built so far no longer relates to this pose: forget it too.
                self.x = StateVector::zeros();
                self.x.fixed_rows_mut::<3>(0).copy_from(&z);
                self.p = StateMatrix::zeros();
                self.p.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
                self.landmarks = 0;
                self.consecutive_rejections = 0;
                self.stats.reinitialised += 1;
                return Ok(UpdateOutcome::Reinitialised);
            }
            self.stats.rejected += 1;
            return Ok(UpdateOutcome::Rejected { nis });
        }
        self.consecutive_rejections = 0;
        // H = [I3 0]: K = P H^T S^-1 = P[:, 0..3] S^-1.
        let k: SMatrix<f64, STATE, 3> = self.p.fixed_columns::<3>(0) * s_inv;
        self.x += k * nu;
        self.x[2] = wrap_angle(self.x[2]);
        self.correct(&k, &s);
        self.stats.accepted += 1;
        Ok(UpdateOutcome::Accepted { nis })
    }

    /// Covariance update with the optimal gain, `P = P - K S K^T`, symmetrised against
    /// rounding: O(n^2 m) instead of the Joseph form's O(n^3) on the 19-wide state.
    /// Unused landmark slots stay zero (their rows of K are zero).
    pub(super) fn correct<const M: usize>(
        &mut self,
        k: &SMatrix<f64, STATE, M>,
        s: &SMatrix<f64, M, M>,
    ) {
        self.p -= k * s * k.transpose();
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

#[cfg(test)]
#[path = "pose_fusion_tests.rs"]
mod tests;
