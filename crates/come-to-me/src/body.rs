//! The simulated NAO body on the ground plane: velocity-limited, acceleration-limited,
//! slipping, with dead-reckoned odometry and a fall predicate.

use super::error::{TaskError, check_range};
use super::gait::{VelocityLimits, WalkVelocity};
use ambit_geom::Pose2;
use ambit_geom::noise::normal;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Foot slip: how the true motion departs from what the walk engine believes it did.
/// Biases are drawn once per episode (a real NAO drifts systematically, e.g. curving
/// when told to walk straight); the random walks add per-step noise whose variance
/// grows with the distance walked. Units in the field names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipConfig {
    /// SD of the per-episode relative stride error (true/believed - 1), unitless.
    pub scale_bias_sd: f64,
    /// SD of the per-episode yaw drift per metre walked, rad/m.
    pub yaw_bias_sd_per_m: f64,
    /// SD of the per-episode relative turn error, unitless.
    pub turn_scale_bias_sd: f64,
    /// Position random walk, m per sqrt(m walked).
    pub position_rw: f64,
    /// Heading random walk, rad per sqrt(m walked + 0.1 m/rad x rad turned).
    pub yaw_rw: f64,
}

impl Default for SlipConfig {
    fn default() -> Self {
        Self {
            scale_bias_sd: 0.05,
            yaw_bias_sd_per_m: 0.05,
            turn_scale_bias_sd: 0.05,
            position_rw: 0.01,
            yaw_rw: 0.02,
        }
    }
}

/// How the body follows commands.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyConfig {
    /// Time to go from standing to full speed on any axis, s (default one step, 0.42 s):
    /// the walk engine changes speed step by step. Acceleration limits are
    /// `limit / accel_time_s` per axis.
    pub accel_time_s: f64,
    /// The fall threshold on the low-passed normalised velocity demand, see
    /// [`SimBody::demand`] (default 1.2).
    pub fall_demand: f64,
    /// Time constant of the demand's low-pass filter, s (default 0.1 s: the swing in
    /// progress is committed, the next step can be re-planned).
    pub fall_time_constant_s: f64,
    /// Foot slip.
    pub slip: SlipConfig,
}

impl Default for BodyConfig {
    fn default() -> Self {
        Self {
            accel_time_s: 0.42,
            fall_demand: 1.2,
            fall_time_constant_s: 0.1,
            slip: SlipConfig::default(),
        }
    }
}

impl BodyConfig {
    /// Acceleration limits `[x m/s^2, y m/s^2, theta rad/s^2]` for these velocity limits:
    /// full speed on any axis in `accel_time_s`.
    pub fn accel_limits(&self, limits: VelocityLimits) -> [f64; 3] {
        let t = self.accel_time_s;
        [limits.vx_max / t, limits.vy_max / t, limits.vtheta_max / t]
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range("body.accel_time_s", self.accel_time_s, 0.02, 5.0, "s")?;
        check_range("body.fall_demand", self.fall_demand, 0.0, 10.0, "")?;
        check_range(
            "body.fall_time_constant_s",
            self.fall_time_constant_s,
            0.001,
            10.0,
            "s",
        )?;
        let s = &self.slip;
        check_range("body.slip.scale_bias_sd", s.scale_bias_sd, 0.0, 0.5, "")?;
        check_range(
            "body.slip.yaw_bias_sd_per_m",
            s.yaw_bias_sd_per_m,
            0.0,
            1.0,
            "rad/m",
        )?;
        check_range(
            "body.slip.turn_scale_bias_sd",
            s.turn_scale_bias_sd,
            0.0,
            0.5,
            "",
        )?;
        check_range(
            "body.slip.position_rw",
            s.position_rw,
            0.0,
            0.5,
            "m/sqrt(m)",
        )?;
        check_range("body.slip.yaw_rw", s.yaw_rw, 0.0, 1.0, "rad/sqrt(m)")
    }
}

/// The simulated body: true pose in the map frame, odometry pose in the odometry frame
/// (equal to the true start pose at reset, so that drift is `truth - odometry`), and the
/// body velocity in the robot frame.
#[derive(Debug, Clone)]
pub struct SimBody {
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

impl SimBody {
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

    /// Advances the body by `dt` seconds under `cmd`. The command is clamped to the gait
    /// limits, the velocity follows it within the acceleration limits, the odometry
    /// integrates the believed displacement and the truth the slipped one. Returns
    /// `true` if the body fell on this step (it then stands still for good).
    pub fn step(&mut self, cmd: WalkVelocity, dt: f64, rng: &mut ChaCha8Rng) -> bool {
        if self.fallen {
            return false;
        }
        let cmd = self.limits.clamp(cmd);
        self.last_demand = self.demand(&cmd);
        let alpha = 1.0 - (-dt / self.config.fall_time_constant_s).exp();
        self.filtered_demand += alpha * (self.last_demand - self.filtered_demand);
        if self.filtered_demand > self.config.fall_demand {
            self.fallen = true;
            self.velocity = WalkVelocity::STOP;
            return true;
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
        false
    }

    /// Marks the body fallen (it stands still for good): the hook for an external fall
    /// detector, e.g. the bus version's ZMP-outside-the-support-polygon test.
    pub fn fall(&mut self) {
        self.fallen = true;
        self.velocity = WalkVelocity::STOP;
    }

    /// True pose in the map frame.
    pub fn truth(&self) -> Pose2 {
        self.truth
    }
    /// Dead-reckoned pose (odometry frame = true start pose).
    pub fn odometry(&self) -> Pose2 {
        self.odometry
    }
    /// Current body velocity in the robot frame (what the walk engine executes).
    pub fn velocity(&self) -> WalkVelocity {
        self.velocity
    }
    /// Distance walked so far (believed), m.
    pub fn walked_m(&self) -> f64 {
        self.walked_m
    }
    /// Whether the body has fallen.
    pub fn fallen(&self) -> bool {
        self.fallen
    }
    /// The demand of the last command, see [`SimBody::demand`].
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

/// The slip of one episode: the biases of [`SlipConfig`] drawn once, then per-increment
/// noise. Shared by the headless [`SimBody`] and the bus world (which slips the walk
/// engine's leg-odometry increments), so both drift alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipModel {
    config: SlipConfig,
    scale_bias: f64,
    yaw_bias_per_m: f64,
    turn_scale_bias: f64,
}

impl SlipModel {
    /// Draws the episode's biases from `rng` (three normal draws, in field order).
    pub fn new(config: SlipConfig, rng: &mut ChaCha8Rng) -> Self {
        Self {
            config,
            scale_bias: normal(rng, config.scale_bias_sd),
            yaw_bias_per_m: normal(rng, config.yaw_bias_sd_per_m),
            turn_scale_bias: normal(rng, config.turn_scale_bias_sd),
        }
    }

    /// The true pose increment for a believed body-frame displacement `dx`, `dy` (m)
    /// and turn `dth` (rad): biases plus random walks whose variance grows with the
    /// distance walked and the angle turned. Always three normal draws.
    pub fn apply(&self, dx: f64, dy: f64, dth: f64, rng: &mut ChaCha8Rng) -> Pose2 {
        let s = &self.config;
        let ds = dx.hypot(dy);
        let scale = 1.0 + self.scale_bias;
        let rw = s.position_rw * ds.sqrt();
        let tx = dx * scale + normal(rng, rw);
        let ty = dy * scale + normal(rng, rw);
        let tth = dth * (1.0 + self.turn_scale_bias)
            + self.yaw_bias_per_m * ds
            + normal(rng, s.yaw_rw * (ds + 0.1 * dth.abs()).sqrt());
        arc_delta(tx, ty, tth)
    }
}

/// A body-frame displacement as a pose increment, translating along the midpoint
/// heading of the turn.
pub fn arc_delta(dx: f64, dy: f64, dth: f64) -> Pose2 {
    let (s, c) = (0.5 * dth).sin_cos();
    Pose2 {
        x: c * dx - s * dy,
        y: s * dx + c * dy,
        theta: dth,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::GaitLimits;
    use rand::SeedableRng;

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
        let mut b = SimBody::new(l, quiet(), Pose2::default(), &mut rng);
        let cmd = WalkVelocity::new(1.0, 0.0, 0.0);
        // Full speed after accel_time = 0.42 s = 21 steps of 20 ms.
        for _ in 0..21 {
            b.step(cmd, 0.02, &mut rng);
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

    fn cruise(b: &mut SimBody, rng: &mut ChaCha8Rng) {
        for _ in 0..30 {
            assert!(!b.step(WalkVelocity::new(1.0, 0.0, 0.0), 0.02, rng));
        }
    }

    #[test]
    fn held_reversal_at_full_speed_falls_but_a_stop_does_not() {
        let l = GaitLimits::default().velocity_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut b = SimBody::new(l, quiet(), Pose2::default(), &mut rng);
        cruise(&mut b, &mut rng);
        let mut stop = b.clone();
        assert!(!stop.step(WalkVelocity::STOP, 0.02, &mut rng));
        assert!((stop.last_demand() - 1.0).abs() < 1e-12);
        for _ in 0..100 {
            assert!(!stop.step(WalkVelocity::STOP, 0.02, &mut rng));
        }
        // Continuous-filter peak 0.61; the discrete one is close.
        let mut reverse = b.clone();
        let mut fell_at = None;
        for k in 0..50 {
            if reverse.step(WalkVelocity::new(-1.0, 0.0, 0.0), 0.02, &mut rng) {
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
        assert!(!blip.step(WalkVelocity::new(-1.0, 0.0, 0.0), 0.02, &mut rng));
        assert!((blip.last_demand() - 2.0).abs() < 0.02);
        for _ in 0..50 {
            assert!(!blip.step(WalkVelocity::new(1.0, 0.0, 0.0), 0.02, &mut rng));
        }
    }

    #[test]
    fn starting_on_all_axes_at_once_does_not_fall() {
        let l = GaitLimits::default().velocity_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut b = SimBody::new(l, quiet(), Pose2::default(), &mut rng);
        let mut peak: f64 = 0.0;
        for _ in 0..60 {
            assert!(!b.step(WalkVelocity::new(1.0, 1.0, 1.0), 0.02, &mut rng));
            peak = peak.max(b.filtered_demand());
        }
        // Continuous-filter peak: 1.05 (sqrt(3) decaying over 0.42 s).
        assert!(peak > 0.95 && peak < 1.15, "peak {peak}");
    }
}
