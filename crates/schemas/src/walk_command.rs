//! Velocity command to the walk engine.

use crate::Header;
use crate::validate::{Validate, ValidationError, in_range};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// A walk velocity in the robot frame (NAO's `moveToward` semantics, in SI units).
///
/// C layout (56 bytes, align 8):
/// ```c
/// struct ambit_WalkCommand { ambit_Header header; double vx, vy, vtheta, step_frequency; };
/// ```
/// `vx` forward m/s, `vy` left m/s, `vtheta` counter-clockwise rad/s,
/// `step_frequency` normalised to `[0, 1]` (0 = MaxStepPeriod 0.6 s, 1 = MinStepPeriod
/// 0.42 s). All zeros means stand still.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::WalkCommand")]
pub struct WalkCommand {
    /// Common header.
    pub header: Header,
    /// Forward velocity, m/s.
    pub vx: f64,
    /// Leftward velocity, m/s.
    pub vy: f64,
    /// Counter-clockwise yaw rate, rad/s.
    pub vtheta: f64,
    /// Normalised step frequency, `[0, 1]`.
    pub step_frequency: f64,
}

crate::impl_message!(WalkCommand, "ambit::WalkCommand");

impl WalkCommand {
    /// Largest speed accepted by [`Validate`], m/s (NAO: 0.08 m step / 0.42 s < 0.2 m/s;
    /// the bound only rejects nonsense, the walk engine clamps to the gait limits).
    pub const MAX_SPEED: f64 = 1.0;
    /// Largest yaw rate accepted by [`Validate`], rad/s.
    pub const MAX_YAW_RATE: f64 = 3.0;
}

impl Validate for WalkCommand {
    fn validate(&self) -> Result<(), ValidationError> {
        in_range(self.vx, -Self::MAX_SPEED, Self::MAX_SPEED, "m/s", || {
            "vx".into()
        })?;
        in_range(self.vy, -Self::MAX_SPEED, Self::MAX_SPEED, "m/s", || {
            "vy".into()
        })?;
        in_range(
            self.vtheta,
            -Self::MAX_YAW_RATE,
            Self::MAX_YAW_RATE,
            "rad/s",
            || "vtheta".into(),
        )?;
        in_range(self.step_frequency, 0.0, 1.0, "(normalised)", || {
            "step_frequency".into()
        })
    }
}
