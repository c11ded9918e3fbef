//! NAO gait parameters (paper Table I, NAOqi's names) with range-checked setters.
//!
//! The settable parameters keep Table I's min/max; the others are fixed facts of the
//! robot and have getters only. Every setter rejects a value outside its range (or not
//! finite) with an error naming the parameter, the value and the allowed range.

use serde::Deserialize;

use super::WalkError;

/// Range of one settable gait parameter (paper Table I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    /// NAOqi name, e.g. `"MaxStepX"`.
    pub name: &'static str,
    /// Table I default.
    pub default: f64,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// Unit of the value, for error messages.
    pub unit: &'static str,
}

impl ParamRange {
    fn check(&self, value: f64) -> Result<f64, WalkError> {
        if !value.is_finite() || value < self.min || value > self.max {
            return Err(WalkError::GaitOutOfRange {
                name: self.name,
                value,
                min: self.min,
                max: self.max,
                unit: self.unit,
            });
        }
        Ok(value)
    }
}

/// MaxStepX: maximum forward translation of a step along X (m).
pub const MAX_STEP_X: ParamRange = ParamRange {
    name: "MaxStepX",
    default: 0.04,
    min: 0.001,
    max: 0.08,
    unit: "m",
};
/// MaxStepY: absolute maximum lateral distance of the landing foot from the support
/// foot along Y (m). It includes the foot separation: the lateral step itself is at
/// most `MaxStepY - FootSeparation` (0.04 m by default), as on NAOqi.
pub const MAX_STEP_Y: ParamRange = ParamRange {
    name: "MaxStepY",
    default: 0.14,
    min: 0.101,
    max: 0.16,
    unit: "m",
};
/// MaxStepTheta: absolute maximum rotation of a step around Z (rad).
pub const MAX_STEP_THETA: ParamRange = ParamRange {
    name: "MaxStepTheta",
    default: 0.349,
    min: 0.001,
    max: 0.524,
    unit: "rad",
};
/// MaxStepFrequency: normalised step frequency (1 = MinStepPeriod, 0 = MaxStepPeriod).
pub const MAX_STEP_FREQUENCY: ParamRange = ParamRange {
    name: "MaxStepFrequency",
    default: 1.0,
    min: 0.0,
    max: 1.0,
    unit: "",
};
/// StepHeight: peak swing-foot elevation along Z (m).
pub const STEP_HEIGHT: ParamRange = ParamRange {
    name: "StepHeight",
    default: 0.02,
    min: 0.005,
    max: 0.04,
    unit: "m",
};
/// TorsoWx: peak torso rotation around X (rad).
pub const TORSO_WX: ParamRange = ParamRange {
    name: "TorsoWx",
    default: 0.0,
    min: -0.122,
    max: 0.122,
    unit: "rad",
};
/// TorsoWy: peak torso rotation around Y (rad).
pub const TORSO_WY: ParamRange = ParamRange {
    name: "TorsoWy",
    default: 0.0,
    min: -0.122,
    max: 0.122,
    unit: "rad",
};

/// MinStepX: maximum backward translation of a step along X (m); fixed.
pub const MIN_STEP_X: f64 = -0.04;
/// MinStepPeriod: shortest step duration (s); fixed.
pub const MIN_STEP_PERIOD: f64 = 0.42;
/// MaxStepPeriod: longest step duration (s); fixed.
pub const MAX_STEP_PERIOD: f64 = 0.6;
/// FootSeparation: nominal lateral distance between the feet (m); fixed.
pub const FOOT_SEPARATION: f64 = 0.1;
/// MinFootSeparation: minimum lateral distance between the feet (m); fixed.
pub const MIN_FOOT_SEPARATION: f64 = 0.088;

/// NAO gait parameters of paper Table I. Build with [`GaitParams::default`] and the
/// `set_*` methods, or from a [`GaitConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitParams {
    max_step_x: f64,
    max_step_y: f64,
    max_step_theta: f64,
    max_step_frequency: f64,
    step_height: f64,
    torso_wx: f64,
    torso_wy: f64,
}

impl Default for GaitParams {
    fn default() -> Self {
        Self {
            max_step_x: MAX_STEP_X.default,
            max_step_y: MAX_STEP_Y.default,
            max_step_theta: MAX_STEP_THETA.default,
            max_step_frequency: MAX_STEP_FREQUENCY.default,
            step_height: STEP_HEIGHT.default,
            torso_wx: TORSO_WX.default,
            torso_wy: TORSO_WY.default,
        }
    }
}

impl GaitParams {
    /// MaxStepX (m).
    pub fn max_step_x(&self) -> f64 {
        self.max_step_x
    }
    /// MinStepX (m), fixed at -0.04.
    pub fn min_step_x(&self) -> f64 {
        MIN_STEP_X
    }
    /// MaxStepY (m): largest lateral distance of the landing foot from the support foot.
    pub fn max_step_y(&self) -> f64 {
        self.max_step_y
    }
    /// Largest lateral displacement of one step (m): `MaxStepY - FootSeparation`.
    pub fn max_lateral_step(&self) -> f64 {
        self.max_step_y - FOOT_SEPARATION
    }
    /// MaxStepTheta (rad).
    pub fn max_step_theta(&self) -> f64 {
        self.max_step_theta
    }
    /// MaxStepFrequency (normalised, 0..1).
    pub fn max_step_frequency(&self) -> f64 {
        self.max_step_frequency
    }
    /// MinStepPeriod (s), fixed at 0.42.
    pub fn min_step_period(&self) -> f64 {
        MIN_STEP_PERIOD
    }
    /// MaxStepPeriod (s), fixed at 0.6.
    pub fn max_step_period(&self) -> f64 {
        MAX_STEP_PERIOD
    }
    /// StepHeight (m).
    pub fn step_height(&self) -> f64 {
        self.step_height
    }
    /// TorsoWx (rad).
    pub fn torso_wx(&self) -> f64 {
        self.torso_wx
    }
    /// TorsoWy (rad).
    pub fn torso_wy(&self) -> f64 {
        self.torso_wy
    }
    /// FootSeparation (m), fixed at 0.1.
    pub fn foot_separation(&self) -> f64 {
        FOOT_SEPARATION
    }
    /// MinFootSeparation (m), fixed at 0.088.
    pub fn min_foot_separation(&self) -> f64 {
        MIN_FOOT_SEPARATION
    }

    /// Step period (s) for a normalised frequency in [0, 1], capped by MaxStepFrequency:
    /// 1 gives MinStepPeriod, 0 gives MaxStepPeriod.
    pub fn step_period(&self, frequency: f64) -> f64 {
        let f = frequency.clamp(0.0, 1.0).min(self.max_step_frequency);
        MAX_STEP_PERIOD - f * (MAX_STEP_PERIOD - MIN_STEP_PERIOD)
    }

    /// Set MaxStepX (m), within [0.001, 0.08].
    pub fn set_max_step_x(&mut self, v: f64) -> Result<(), WalkError> {
        self.max_step_x = MAX_STEP_X.check(v)?;
        Ok(())
    }
    /// Set MaxStepY (m), within [0.101, 0.16].
    pub fn set_max_step_y(&mut self, v: f64) -> Result<(), WalkError> {
        self.max_step_y = MAX_STEP_Y.check(v)?;
        Ok(())
    }
    /// Set MaxStepTheta (rad), within [0.001, 0.524].
    pub fn set_max_step_theta(&mut self, v: f64) -> Result<(), WalkError> {
        self.max_step_theta = MAX_STEP_THETA.check(v)?;
        Ok(())
    }
    /// Set MaxStepFrequency (normalised), within [0, 1].
    pub fn set_max_step_frequency(&mut self, v: f64) -> Result<(), WalkError> {
        self.max_step_frequency = MAX_STEP_FREQUENCY.check(v)?;
        Ok(())
    }
    /// Set StepHeight (m), within [0.005, 0.04].
    pub fn set_step_height(&mut self, v: f64) -> Result<(), WalkError> {
        self.step_height = STEP_HEIGHT.check(v)?;
        Ok(())
    }
    /// Set TorsoWx (rad), within [-0.122, 0.122].
    pub fn set_torso_wx(&mut self, v: f64) -> Result<(), WalkError> {
        self.torso_wx = TORSO_WX.check(v)?;
        Ok(())
    }
    /// Set TorsoWy (rad), within [-0.122, 0.122].
    pub fn set_torso_wy(&mut self, v: f64) -> Result<(), WalkError> {
        self.torso_wy = TORSO_WY.check(v)?;
        Ok(())
    }
}

/// Serde form of the settable gait parameters (manifest `config`), NAOqi names.
/// Missing fields keep Table I's defaults; unknown or fixed ones are rejected.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GaitConfig {
    /// MaxStepX (m).
    #[serde(rename = "MaxStepX")]
    pub max_step_x: Option<f64>,
    /// MaxStepY (m).
    #[serde(rename = "MaxStepY")]
    pub max_step_y: Option<f64>,
    /// MaxStepTheta (rad).
    #[serde(rename = "MaxStepTheta")]
    pub max_step_theta: Option<f64>,
    /// MaxStepFrequency (normalised).
    #[serde(rename = "MaxStepFrequency")]
    pub max_step_frequency: Option<f64>,
    /// StepHeight (m).
    #[serde(rename = "StepHeight")]
    pub step_height: Option<f64>,
    /// TorsoWx (rad).
    #[serde(rename = "TorsoWx")]
    pub torso_wx: Option<f64>,
    /// TorsoWy (rad).
    #[serde(rename = "TorsoWy")]
    pub torso_wy: Option<f64>,
}

impl TryFrom<GaitConfig> for GaitParams {
    type Error = WalkError;

    fn try_from(c: GaitConfig) -> Result<Self, WalkError> {
        let mut p = GaitParams::default();
        if let Some(v) = c.max_step_x {
            p.set_max_step_x(v)?;
        }
        if let Some(v) = c.max_step_y {
            p.set_max_step_y(v)?;
        }
        if let Some(v) = c.max_step_theta {
            p.set_max_step_theta(v)?;
        }
        if let Some(v) = c.max_step_frequency {
            p.set_max_step_frequency(v)?;
        }
        if let Some(v) = c.step_height {
            p.set_step_height(v)?;
        }
        if let Some(v) = c.torso_wx {
            p.set_torso_wx(v)?;
        }
        if let Some(v) = c.torso_wy {
            p.set_torso_wy(v)?;
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_one() {
        let g = GaitParams::default();
        assert_eq!(g.max_step_x(), 0.04);
        assert_eq!(g.min_step_x(), -0.04);
        assert_eq!(g.max_step_y(), 0.14);
        assert_eq!(g.max_step_theta(), 0.349);
        assert_eq!(g.step_height(), 0.02);
        assert_eq!(g.step_period(1.0), 0.42);
        assert_eq!(g.step_period(0.0), 0.6);
        assert!((g.max_lateral_step() - 0.04).abs() < 1e-12);
    }

    #[test]
    fn setter_rejects_out_of_range_with_name() {
        let mut g = GaitParams::default();
        let e = g.set_max_step_x(0.09).unwrap_err().to_string();
        assert!(e.contains("MaxStepX") && e.contains("0.08"), "{e}");
        assert!(g.set_step_height(f64::NAN).is_err());
        assert_eq!(g.max_step_x(), 0.04, "a rejected value must not be stored");
        g.set_max_step_x(0.08).unwrap();
        assert_eq!(g.max_step_x(), 0.08);
    }
}
