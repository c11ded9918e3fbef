//! The kinematic body: NAO on the ground plane as velocity and acceleration limits, foot
//! slip, dead-reckoned odometry and a fall predicate (a stand-in for the ZMP test of
//! the legged body). The headless experiment's body, and `fusion.sim_robot`'s.

use super::body::{Body, BodyConfig, SlipModel, arc_delta};
use super::gait::{VelocityLimits, WalkVelocity};
use ambit_geom::Pose2;
use rand_chacha::ChaCha8Rng;
use std::convert::Infallible;

/// The kinematic body: the commanded velocity clamped to the gait limits, reached
/// within the acceleration limits, integrated into the odometry as believed and into
/// the truth slipped. The odometry frame is the true start pose, so drift is
/// `truth - odometry`; the velocity is in the robot frame.
#[derive(Debug, Clone)]
pub struct KinematicBody {
    limits: VelocityLimits,
    accel: [f64; 3],
    config: BodyConfig,
    truth: Pose2,
    odometry: Pose2,
    velocity: WalkVelocity,
    slip: SlipModel,
    walked_m: f64,
    fallen: bool,
    last_demand: f64,
    filtered_demand: f64,
}

impl KinematicBody {
    /// A standing body at `start`, with the per-episode slip biases drawn from `rng`.
    pub fn new(
        limits: VelocityLimits,
        config: BodyConfig,
        start: Pose2,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        Self {
            limits,
            accel: config.accel_limits(limits),
            config,
            truth: start,
            odometry: start,
            velocity: WalkVelocity::STOP,
            slip: SlipModel::new(config.slip, rng),
            walked_m: 0.0,
            fallen: false,
            last_demand: 0.0,
            filtered_demand: 0.0,
        }
    }

    /// The normalised velocity demand of a (clamped) command: the change it asks of the
    /// current body velocity, per axis as a fraction of that axis' limit, combined as a
    /// Euclidean norm. This is the fall predicate's stand-in for the ZMP test of the bus
    /// version: the walk engine must absorb the demanded change within about one step,
    /// which shifts the ZMP by `(z_c / g) * a`. The body falls when the demand,
    /// low-passed with `fall_time_constant_s`, exceeds `fall_demand`. With the defaults
    /// (0.1 s, 1.2; hand-computed for the continuous filter): a full stop from full
    /// speed peaks at 0.61 and a start on all three axes at once at 1.05 (both safe),
    /// a held full reversal peaks at 1.47 (falls after about 0.1 s), and a one-tick
    /// reversal blip (an exploratory action) adds only 0.36.
    pub fn demand(&self, cmd: &WalkVelocity) -> f64 {
        let l = &self.limits;
        let fx = (cmd.vx - self.velocity.vx) / l.vx_max;
        let fy = (cmd.vy - self.velocity.vy) / l.vy_max;
        let ft = (cmd.vtheta - self.velocity.vtheta) / l.vtheta_max;
        (fx * fx + fy * fy + ft * ft).sqrt()
    }

    /// The demand of the last command, see [`KinematicBody::demand`].
    pub fn last_demand(&self) -> f64 {
        self.last_demand
    }
    /// The low-passed demand the fall predicate compares with `fall_demand`.
    pub fn filtered_demand(&self) -> f64 {
        self.filtered_demand
    }
    /// The velocity limits in force.
    pub fn limits(&self) -> VelocityLimits {
        self.limits
    }
    /// Acceleration limits `[x m/s^2, y m/s^2, theta rad/s^2]`.
    pub fn accel_limits(&self) -> [f64; 3] {
        self.accel
    }
}

impl Body for KinematicBody {
    type Command = WalkVelocity;
    type Error = Infallible;

    fn reset(&mut self, start: Pose2, rng: &mut ChaCha8Rng) {
        *self = Self::new(self.limits, self.config, start, rng);
    }

    /// The command is clamped to the gait limits, the velocity follows it within the
    /// acceleration limits, the odometry integrates the believed displacement and the
    /// truth the slipped one. A fallen body stands still for good; it falls when the
    /// low-passed [`demand`](KinematicBody::demand) exceeds `fall_demand`.
    fn step(
        &mut self,
        cmd: WalkVelocity,
        dt: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<bool, Infallible> {
        if self.fallen {
            return Ok(false);
        }
        let cmd = self.limits.clamp(cmd);
        self.last_demand = self.demand(&cmd);
        let alpha = 1.0 - (-dt / self.config.fall_time_constant_s).exp();
        self.filtered_demand += alpha * (self.last_demand - self.filtered_demand);
        if self.filtered_demand > self.config.fall_demand {
            self.fallen = true;
            self.velocity = WalkVelocity::STOP;
            return Ok(true);
        }
        let toward = |v: f64, target: f64, a: f64| v + (target - v).clamp(-a * dt, a * dt);
        self.velocity = WalkVelocity {
            vx: toward(self.velocity.vx, cmd.vx, self.accel[0]),
            vy: toward(self.velocity.vy, cmd.vy, self.accel[1]),
            vtheta: toward(self.velocity.vtheta, cmd.vtheta, self.accel[2]),
        };
        let v = self.velocity;
        let (dx, dy, dth) = (v.vx * dt, v.vy * dt, v.vtheta * dt);
        // Midpoint heading keeps arcs accurate to second order.
        let believed = arc_delta(dx, dy, dth);
        self.odometry = self.odometry.compose(&believed);

        self.walked_m += dx.hypot(dy);
        self.truth = self.truth.compose(&self.slip.apply(dx, dy, dth, rng));
        Ok(false)
    }

    /// Marks the body fallen (it stands still for good), e.g. from a ZMP test.
    fn fall(&mut self) {
        self.fallen = true;
        self.velocity = WalkVelocity::STOP;
    }

    fn truth(&self) -> Pose2 {
        self.truth
    }
    fn odometry(&self) -> Pose2 {
        self.odometry
    }
    fn velocity(&self) -> WalkVelocity {
        self.velocity
    }
    fn walked_m(&self) -> f64 {
        self.walked_m
    }
    fn fallen(&self) -> bool {
        self.fallen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::SlipConfig;
    use crate::gait::GaitLimits;
    use rand::SeedableRng;

    /// One 20 ms step; `true` if the body fell on it.
    fn step(b: &mut KinematicBody, cmd: WalkVelocity, rng: &mut ChaCha8Rng) -> bool {
        let Ok(fell) = b.step(cmd, 0.02, rng);
        fell
    }

    fn quiet() -> BodyConfig {
        BodyConfig {
            slip: SlipConfig {
                scale_bias_sd: 0.0,
                yaw_bias_sd_per_m: 0.0,
                turn_scale_bias_sd: 0.0,
                position_rw: 0.0,
                yaw_rw: 0.0,
            },
            ..BodyConfig::default()
        }
    }

    #[test]
    fn accelerates_at_the_limit_then_cruises() {
        let l = GaitLimits::default().velocity_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut b = KinematicBody::new(l, quiet(), Pose2::default(), &mut rng);
        let cmd = WalkVelocity::new(1.0, 0.0, 0.0);
        // Full speed after accel_time = 0.42 s = 21 steps of 20 ms.
        for _ in 0..21 {
            step(&mut b, cmd, &mut rng);
        }
        assert!((b.velocity().vx - l.vx_max).abs() < 1e-12);
        // Distance of the ramp: 1/2 v T = 0.5 * 0.0952 * 0.42 = 0.02 m (discrete: sum
        // of k/21 * v * dt for k = 1..21 = 11/21 * 0.42 * v).
        let ramp = l.vx_max * 0.02 * (1..=21).map(|k| k as f64 / 21.0).sum::<f64>();
        assert!(
            (b.truth().x - ramp).abs() < 1e-12,
            "{} vs {ramp}",
            b.truth().x
        );
        assert_eq!(b.truth(), b.odometry());
    }

    fn cruise(b: &mut KinematicBody, rng: &mut ChaCha8Rng) {
        for _ in 0..30 {
            assert!(!step(b, WalkVelocity::new(1.0, 0.0, 0.0), rng));
        }
    }

    #[test]
    fn held_reversal_at_full_speed_falls_but_a_stop_does_not() {
        let l = GaitLimits::default().velocity_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut b = KinematicBody::new(l, quiet(), Pose2::default(), &mut rng);
        cruise(&mut b, &mut rng);
        let mut stop = b.clone();
        assert!(!step(&mut stop, WalkVelocity::STOP, &mut rng));
        assert!((stop.last_demand() - 1.0).abs() < 1e-12);
        for _ in 0..100 {
            assert!(!step(&mut stop, WalkVelocity::STOP, &mut rng));
        }
        // Continuous-filter peak 0.61; the discrete one is close.
        let mut reverse = b.clone();
        let mut fell_at = None;
        for k in 0..50 {
            if step(&mut reverse, WalkVelocity::new(-1.0, 0.0, 0.0), &mut rng) {
                fell_at = Some(k);
                break;
            }
        }
        // Filter crosses 1.2 after u = t/tau of about 1.1 (about 0.11 s = 5-6 ticks).
        let k = fell_at.expect("a held reversal at full speed must fall");
        assert!((3..=8).contains(&k), "fell at tick {k}");
        assert!(reverse.fallen());
        // A one-tick blip back and forth stays up.
        let mut blip = b.clone();
        assert!(!step(
            &mut blip,
            WalkVelocity::new(-1.0, 0.0, 0.0),
            &mut rng
        ));
        assert!((blip.last_demand() - 2.0).abs() < 0.02);
        for _ in 0..50 {
            assert!(!step(&mut blip, WalkVelocity::new(1.0, 0.0, 0.0), &mut rng));
        }
    }

    #[test]
    fn starting_on_all_axes_at_once_does_not_fall() {
        let l = GaitLimits::default().velocity_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut b = KinematicBody::new(l, quiet(), Pose2::default(), &mut rng);
        let mut peak: f64 = 0.0;
        for _ in 0..60 {
            assert!(!step(&mut b, WalkVelocity::new(1.0, 1.0, 1.0), &mut rng));
            peak = peak.max(b.filtered_demand());
        }
        // Continuous-filter peak: 1.05 (sqrt(3) decaying over 0.42 s).
        assert!(peak > 0.95 && peak < 1.15, "peak {peak}");
    }
}
