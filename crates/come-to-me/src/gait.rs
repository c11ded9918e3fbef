//! NAO's gait limits (paper Table I) and the walking speeds they imply.

use super::error::{TaskError, check_range};
use serde::{Deserialize, Serialize};

/// The settable NAO gait parameters of the paper's Table I, with their defaults; the
/// non-settable ones are associated constants. Units m, rad, s.
///
/// TorsoWx/TorsoWy and StepHeight do not change the ground-plane speed, so only
/// StepHeight is carried (for the walk engine); TorsoW* are left to the walk engine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitLimits {
    /// MaxStepX: largest forward step, m (default 0.04, settable 0.001-0.08).
    pub max_step_x: f64,
    /// MaxStepY: largest lateral foot placement, m, measured foot to foot, so the
    /// lateral stride is `max_step_y - FOOT_SEPARATION` (default 0.14, 0.101-0.16).
    pub max_step_y: f64,
    /// MaxStepTheta: largest swing-foot rotation per step, rad (default 0.349, 0.001-0.524).
    pub max_step_theta: f64,
    /// StepHeight: peak foot elevation, m (default 0.02, 0.005-0.04).
    pub step_height: f64,
    /// Normalised step frequency in [0, 1]: 0 = MaxStepPeriod, 1 = MinStepPeriod
    /// (default 1, the fastest gait).
    pub step_frequency: f64,
}

impl Default for GaitLimits {
    fn default() -> Self {
        Self {
            max_step_x: 0.04,
            max_step_y: 0.14,
            max_step_theta: 0.349,
            step_height: 0.02,
            step_frequency: 1.0,
        }
    }
}

impl GaitLimits {
    /// MinStepX: largest backward step, m (not settable).
    pub const MIN_STEP_X: f64 = -0.04;
    /// MinStepPeriod: shortest step duration, s (not settable).
    pub const MIN_STEP_PERIOD: f64 = 0.42;
    /// MaxStepPeriod: longest step duration, s (not settable).
    pub const MAX_STEP_PERIOD: f64 = 0.6;
    /// FootSeparation: nominal distance between the feet along y, m (not settable).
    pub const FOOT_SEPARATION: f64 = 0.1;
    /// MinFootSeparation: closest the feet may come along y, m (not settable).
    pub const MIN_FOOT_SEPARATION: f64 = 0.088;

    /// Checks every settable parameter against Table I's min/max.
    pub fn validate(&self) -> Result<(), TaskError> {
        check_range("gait.max_step_x", self.max_step_x, 0.001, 0.08, "m")?;
        check_range("gait.max_step_y", self.max_step_y, 0.101, 0.16, "m")?;
        check_range(
            "gait.max_step_theta",
            self.max_step_theta,
            0.001,
            0.524,
            "rad",
        )?;
        check_range("gait.step_height", self.step_height, 0.005, 0.04, "m")?;
        check_range("gait.step_frequency", self.step_frequency, 0.0, 1.0, "")
    }

    /// The step period at this step frequency, s: linear between MaxStepPeriod (0) and
    /// MinStepPeriod (1).
    pub fn step_period(&self) -> f64 {
        Self::MAX_STEP_PERIOD
            - self.step_frequency * (Self::MAX_STEP_PERIOD - Self::MIN_STEP_PERIOD)
    }

    /// The body velocity limits these steps imply.
    ///
    /// Forward/backward: one step of MaxStepX (MinStepX) per step period, since the feet
    /// take turns leading. Lateral and turning: a foot can only open sideways (rotate
    /// outward) by the stride and the other foot must close again in the next step, so
    /// the body gains one stride per TWO step periods: `(MaxStepY - FootSeparation) /
    /// 2T` and `MaxStepTheta / 2T`. Defaults: 0.0952 m/s forward, 0.0476 m/s lateral,
    /// 0.415 rad/s yaw.
    pub fn velocity_limits(&self) -> VelocityLimits {
        let t = self.step_period();
        VelocityLimits {
            vx_max: self.max_step_x / t,
            vx_min: Self::MIN_STEP_X / t,
            vy_max: (self.max_step_y - Self::FOOT_SEPARATION) / (2.0 * t),
            vtheta_max: self.max_step_theta / (2.0 * t),
        }
    }
}

/// Body velocity limits derived from [`GaitLimits`], m/s and rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VelocityLimits {
    /// Largest forward speed, m/s.
    pub vx_max: f64,
    /// Largest backward speed (negative), m/s.
    pub vx_min: f64,
    /// Largest lateral speed either way, m/s.
    pub vy_max: f64,
    /// Largest yaw rate either way, rad/s.
    pub vtheta_max: f64,
}

impl VelocityLimits {
    /// Clamps a command into the limits (NAOqi clamps to its gait limits too);
    /// non-finite components become 0 (stand still on that axis), so a NaN from a
    /// learner cannot reach the body.
    pub fn clamp(&self, v: WalkVelocity) -> WalkVelocity {
        let fin = |x: f64| if x.is_finite() { x } else { 0.0 };
        WalkVelocity {
            vx: fin(v.vx).clamp(self.vx_min, self.vx_max),
            vy: fin(v.vy).clamp(-self.vy_max, self.vy_max),
            vtheta: fin(v.vtheta).clamp(-self.vtheta_max, self.vtheta_max),
        }
    }
}

/// A walk command in the robot frame: `vx` forward m/s, `vy` left m/s, `vtheta`
/// counter-clockwise rad/s. The plain-struct twin of [`ambit_schemas::WalkCommand`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WalkVelocity {
    /// Forward velocity, m/s.
    pub vx: f64,
    /// Leftward velocity, m/s.
    pub vy: f64,
    /// Counter-clockwise yaw rate, rad/s.
    pub vtheta: f64,
}

impl WalkVelocity {
    /// Stand still.
    pub const STOP: WalkVelocity = WalkVelocity {
        vx: 0.0,
        vy: 0.0,
        vtheta: 0.0,
    };

    /// A command from its three components.
    pub fn new(vx: f64, vy: f64, vtheta: f64) -> Self {
        Self { vx, vy, vtheta }
    }

    /// The bus message for this command, at full step frequency.
    pub fn to_command(self, header: ambit_schemas::Header) -> ambit_schemas::WalkCommand {
        ambit_schemas::WalkCommand {
            header,
            vx: self.vx,
            vy: self.vy,
            vtheta: self.vtheta,
            step_frequency: 1.0,
        }
    }
}

impl From<ambit_schemas::WalkCommand> for WalkVelocity {
    fn from(c: ambit_schemas::WalkCommand) -> Self {
        Self::new(c.vx, c.vy, c.vtheta)
    }
}

impl From<&ambit_schemas::WalkCommand> for WalkVelocity {
    fn from(c: &ambit_schemas::WalkCommand) -> Self {
        Self::new(c.vx, c.vy, c.vtheta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_speeds_follow_table_one() {
        let v = GaitLimits::default().velocity_limits();
        assert!((v.vx_max - 0.04 / 0.42).abs() < 1e-12);
        assert!((v.vx_min + 0.04 / 0.42).abs() < 1e-12);
        assert!((v.vy_max - 0.04 / 0.84).abs() < 1e-12);
        assert!((v.vtheta_max - 0.349 / 0.84).abs() < 1e-12);
    }

    #[test]
    fn slowest_step_frequency_uses_max_period() {
        let g = GaitLimits {
            step_frequency: 0.0,
            ..GaitLimits::default()
        };
        assert!((g.step_period() - 0.6).abs() < 1e-12);
        assert!((g.velocity_limits().vx_max - 0.04 / 0.6).abs() < 1e-12);
    }

    #[test]
    fn out_of_table_values_are_rejected_by_name() {
        let g = GaitLimits {
            max_step_x: 0.09,
            ..GaitLimits::default()
        };
        let e = g.validate().unwrap_err().to_string();
        assert!(e.contains("gait.max_step_x") && e.contains("0.08"), "{e}");
        assert!(GaitLimits::default().validate().is_ok());
    }

    #[test]
    fn clamp_limits_and_neutralises_nan() {
        let l = GaitLimits::default().velocity_limits();
        let c = l.clamp(WalkVelocity::new(1.0, f64::NAN, -9.0));
        assert_eq!(c.vx, l.vx_max);
        assert_eq!(c.vy, 0.0);
        assert_eq!(c.vtheta, -l.vtheta_max);
    }
}
