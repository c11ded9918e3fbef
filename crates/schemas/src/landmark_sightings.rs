//! Landmarks the robot's own camera sees: range and bearing by id, for EKF-SLAM.

use crate::Header;
use crate::validate::{Validate, ValidationError, in_range};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Most sightings one [`LandmarkSightings`] carries.
pub const MAX_SIGHTINGS: usize = 16;

/// One landmark seen from the robot (e.g. a fiducial marker decoded by its camera).
///
/// C layout (40 bytes, align 8):
/// ```c
/// struct ambit_LandmarkSighting { uint32_t id; uint32_t reserved; double range;
///                                 double bearing; double range_sigma;
///                                 double bearing_sigma; };
/// ```
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::LandmarkSighting")]
pub struct LandmarkSighting {
    /// The landmark's id (association is by id).
    pub id: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
    /// Ground distance from the robot, m (> 0).
    pub range: f64,
    /// Direction in the robot frame, rad (0 ahead, + left), in [-pi, pi].
    pub bearing: f64,
    /// Standard deviation of `range`, m (> 0).
    pub range_sigma: f64,
    /// Standard deviation of `bearing`, rad (> 0).
    pub bearing_sigma: f64,
}

/// The landmarks one camera frame saw ([`crate::Frame::Robot`]); the first `count`
/// entries are meaningful, the rest 0.
///
/// C layout (672 bytes, align 8):
/// ```c
/// struct ambit_LandmarkSightings { ambit_Header header; uint32_t count; uint32_t reserved;
///                                  ambit_LandmarkSighting sightings[16]; };
/// ```
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::LandmarkSightings")]
pub struct LandmarkSightings {
    /// Common header.
    pub header: Header,
    /// Meaningful entries of `sightings` (at most 16).
    pub count: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
    /// The sightings.
    pub sightings: [LandmarkSighting; MAX_SIGHTINGS],
}

crate::impl_message!(LandmarkSightings, "ambit::LandmarkSightings");

impl LandmarkSightings {
    /// The meaningful sightings (`sightings[..count]`, clamped to 16).
    pub fn active(&self) -> &[LandmarkSighting] {
        &self.sightings[..(self.count as usize).min(MAX_SIGHTINGS)]
    }

    /// Appends a sighting; `false` (and nothing changed) when full.
    pub fn push(&mut self, s: LandmarkSighting) -> bool {
        let n = self.count as usize;
        if n >= MAX_SIGHTINGS {
            return false;
        }
        self.sightings[n] = s;
        self.count += 1;
        true
    }
}

impl Validate for LandmarkSightings {
    fn validate(&self) -> Result<(), ValidationError> {
        in_range(
            self.count as f64,
            0.0,
            MAX_SIGHTINGS as f64,
            "count",
            || "count".into(),
        )?;
        for (i, s) in self.active().iter().enumerate() {
            let at = |f: &str| format!("sightings[{i}].{f}");
            in_range(s.range, f64::MIN_POSITIVE, 1e3, "m", || at("range"))?;
            in_range(
                s.bearing,
                -core::f64::consts::PI,
                core::f64::consts::PI,
                "rad",
                || at("bearing"),
            )?;
            in_range(s.range_sigma, f64::MIN_POSITIVE, 1e3, "m", || {
                at("range_sigma")
            })?;
            in_range(s.bearing_sigma, f64::MIN_POSITIVE, 10.0, "rad", || {
                at("bearing_sigma")
            })?;
        }
        Ok(())
    }
}
