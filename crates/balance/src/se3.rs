//! `Se3Spline`: spline interpolation on SE(3) through via points, with an initial twist,
//! a final stop and linear/angular speed limits (segments are stretched in time until
//! the limits hold).
//!
//! Translation: cubic Hermite in R^3. Rotation: per segment `R(s) = R_i exp([r(s)])`,
//! with `r` a cubic Hermite in the tangent space at `R_i` (so(3)); end tangents are
//! mapped through the exact right Jacobian so the angular velocity is continuous at
//! every via point. Via-point velocities are Catmull-Rom (central differences).

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3, Vector6};

use super::error::BalanceError;

/// Peak speeds the spline may reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLimits {
    /// Linear speed limit, m/s.
    pub linear_m_s: f64,
    /// Angular speed limit, rad/s.
    pub angular_rad_s: f64,
}

/// One segment, `t0 .. t0 + duration`.
#[derive(Debug, Clone, Copy)]
struct Segment {
    t0: f64,
    duration: f64,
    p0: Vector3<f64>,
    p1: Vector3<f64>,
    v0: Vector3<f64>,
    v1: Vector3<f64>,
    r_base: UnitQuaternion<f64>,
    r_end: Vector3<f64>,
    /// Tangent-space rates at both ends, rad/s.
    rd0: Vector3<f64>,
    rd1: Vector3<f64>,
}

/// A C1 pose trajectory on SE(3).
#[derive(Debug, Clone)]
pub struct Se3Spline {
    segments: Vec<Segment>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Right Jacobian of SO(3): body angular velocity = `J_r(r) * dr/dt` for `R exp([r])`.
pub fn right_jacobian(r: &Vector3<f64>) -> Matrix3<f64> {
    let th = r.norm();
    let k = skew(r);
    if th < 1e-6 {
        return Matrix3::identity() - k * 0.5 + k * k / 6.0;
    }
    Matrix3::identity() - k * ((1.0 - th.cos()) / (th * th))
        + k * k * ((th - th.sin()) / th.powi(3))
}

/// Cubic Hermite basis values and derivatives (per unit s) at `s` in [0, 1].
fn hermite(s: f64) -> ([f64; 4], [f64; 4]) {
    let (s2, s3) = (s * s, s * s * s);
    (
        [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ],
        [
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        ],
    )
}

impl Segment {
    fn eval(&self, t: f64) -> (Isometry3<f64>, Vector6<f64>) {
        let h = self.duration;
        let s = ((t - self.t0) / h).clamp(0.0, 1.0);
        let (b, db) = hermite(s);
        let p = self.p0 * b[0] + self.v0 * (h * b[1]) + self.p1 * b[2] + self.v1 * (h * b[3]);
        let v = (self.p0 * db[0] + self.p1 * db[2]) / h + self.v0 * db[1] + self.v1 * db[3];
        let r = self.rd0 * (h * b[1]) + self.r_end * b[2] + self.rd1 * (h * b[3]);
        let rd = self.r_end * (db[2] / h) + self.rd0 * db[1] + self.rd1 * db[3];
        let rot = self.r_base * UnitQuaternion::from_scaled_axis(r);
        let w = rot * (right_jacobian(&r) * rd);
        (
            Isometry3::from_parts(Translation3::from(p), rot),
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        )
    }

    fn peak_speeds(&self) -> (f64, f64) {
        let mut peak = (0.0_f64, 0.0_f64);
        for i in 0..=32 {
            let (_, tw) = self.eval(self.t0 + self.duration * i as f64 / 32.0);
            peak.0 = peak.0.max(tw.fixed_rows::<3>(0).norm());
            peak.1 = peak.1.max(tw.fixed_rows::<3>(3).norm());
        }
        peak
    }
}

impl Se3Spline {
    /// Spline from `start` (moving with world twist `start_twist`, `[v; omega]`) through
    /// `waypoints` (pose, nominal segment duration s), stopping at the last one. Segments
    /// are stretched until `limits` hold (sampled at 33 points per segment).
    pub fn new(
        start: Isometry3<f64>,
        start_twist: Vector6<f64>,
        waypoints: &[(Isometry3<f64>, f64)],
        limits: SpeedLimits,
    ) -> Result<Self, BalanceError> {
        if waypoints.is_empty() {
            return Err(BalanceError::Config(
                "SE3 spline: give at least one waypoint".into(),
            ));
        }
        if waypoints.iter().any(|(_, d)| !(d.is_finite() && *d > 0.0)) {
            return Err(BalanceError::Config(
                "SE3 spline: segment durations must be > 0 s".into(),
            ));
        }
        if !(limits.linear_m_s > 0.0 && limits.angular_rad_s > 0.0) {
            return Err(BalanceError::Config(
                "SE3 spline: speed limits must be > 0".into(),
            ));
        }
        if start_twist.fixed_rows::<3>(0).norm() > limits.linear_m_s
            || start_twist.fixed_rows::<3>(3).norm() > limits.angular_rad_s
        {
            return Err(BalanceError::Config(
                "SE3 spline: the initial twist already exceeds the speed limits".into(),
            ));
        }
        let mut poses = vec![start];
        poses.extend(waypoints.iter().map(|(p, _)| *p));
        let mut durations: Vec<f64> = waypoints.iter().map(|(_, d)| *d).collect();
        let mut spline = Self::build(&poses, &durations, &start_twist);
        for _ in 0..20 {
            let mut ok = true;
            for (k, seg) in spline.segments.iter().enumerate() {
                let (lin, ang) = seg.peak_speeds();
                let ratio = (lin / limits.linear_m_s).max(ang / limits.angular_rad_s);
                if ratio > 1.0 + 1e-9 {
                    durations[k] *= ratio * 1.02;
                    ok = false;
                }
            }
            if ok {
                return Ok(spline);
            }
            spline = Self::build(&poses, &durations, &start_twist);
        }
        Err(BalanceError::Config(
            "SE3 spline: could not meet the speed limits (raise them or slow the path)".into(),
        ))
    }

    fn build(poses: &[Isometry3<f64>], durations: &[f64], start_twist: &Vector6<f64>) -> Self {
        let n = poses.len();
        let mut times = vec![0.0; n];
        for i in 1..n {
            times[i] = times[i - 1] + durations[i - 1];
        }
        // Via-point twists: given at the start, zero at the end, central differences between.
        let mut vel = vec![Vector3::zeros(); n];
        let mut omg = vec![Vector3::zeros(); n];
        vel[0] = start_twist.fixed_rows::<3>(0).into_owned();
        omg[0] = start_twist.fixed_rows::<3>(3).into_owned();
        for i in 1..n - 1 {
            let dt = times[i + 1] - times[i - 1];
            vel[i] = (poses[i + 1].translation.vector - poses[i - 1].translation.vector) / dt;
            omg[i] = (poses[i + 1].rotation * poses[i - 1].rotation.inverse()).scaled_axis() / dt;
        }
        let segments = (0..n - 1)
            .map(|i| {
                let r_base = poses[i].rotation;
                let r_end = (r_base.inverse() * poses[i + 1].rotation).scaled_axis();
                let jr_inv = right_jacobian(&r_end)
                    .try_inverse()
                    .unwrap_or_else(Matrix3::identity);
                Segment {
                    t0: times[i],
                    duration: durations[i],
                    p0: poses[i].translation.vector,
                    p1: poses[i + 1].translation.vector,
                    v0: vel[i],
                    v1: vel[i + 1],
                    r_base,
                    r_end,
                    rd0: r_base.inverse() * omg[i],
                    rd1: jr_inv * (poses[i + 1].rotation.inverse() * omg[i + 1]),
                }
            })
            .collect();
        Self { segments }
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        let last = self.segments.last().expect("at least one segment");
        last.t0 + last.duration
    }

    /// Times (s) at which the spline passes the waypoints.
    pub fn waypoint_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.segments.iter().map(|s| s.t0 + s.duration)
    }

    /// Pose and world twist `[v; omega]` at time `t` (clamped to [0, duration]).
    pub fn sample(&self, t: f64) -> (Isometry3<f64>, Vector6<f64>) {
        let t = t.clamp(0.0, self.duration());
        let k = self
            .segments
            .iter()
            .position(|s| t <= s.t0 + s.duration)
            .unwrap_or(self.segments.len() - 1);
        self.segments[k].eval(t)
    }
}
