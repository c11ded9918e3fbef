//! The robot's own camera as a landmark sensor: which mapped landmarks (fiducial
//! markers with ids) are in its field of view and range from the robot's true pose,
//! and their range and bearing with Gaussian noise. The simulated side of
//! [`super::landmarks`] (`fusion.sim_robot` publishes its sightings).

use super::landmarks::LandmarkObservation;
use ambit_geom::Pose2;
use ambit_geom::noise::normal;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// A landmark in the map.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapLandmark {
    /// Its id (from its marker).
    pub id: u32,
    /// Map position `[x, y]`, m.
    pub position: [f64; 2],
}

/// The camera's field of view, range and noise.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandmarkCameraConfig {
    /// Horizontal field of view, rad (NAO V5 top camera: 60.97 deg).
    pub hfov_rad: f64,
    /// Farthest marker it decodes, m.
    pub max_range_m: f64,
    /// Range noise standard deviation, m.
    pub range_sigma: f64,
    /// Bearing noise standard deviation, rad.
    pub bearing_sigma: f64,
}

impl Default for LandmarkCameraConfig {
    fn default() -> Self {
        Self {
            hfov_rad: 60.97_f64.to_radians(),
            max_range_m: 4.0,
            range_sigma: 0.03,
            bearing_sigma: 0.01,
        }
    }
}

impl LandmarkCameraConfig {
    /// Checks the settings (`Err` names the field and the fix).
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v > lo && v <= hi;
        if !ok(self.hfov_rad, 0.0, core::f64::consts::TAU) {
            return Err(format!(
                "camera.hfov_rad = {}: give (0, 2 pi] rad",
                self.hfov_rad
            ));
        }
        if !ok(self.max_range_m, 0.0, 100.0) {
            return Err(format!(
                "camera.max_range_m = {}: give (0, 100] m",
                self.max_range_m
            ));
        }
        if !ok(self.range_sigma, 0.0, 10.0) || !ok(self.bearing_sigma, 0.0, 1.0) {
            return Err(format!(
                "camera.range_sigma = {}, bearing_sigma = {}: give sigmas > 0 (m, rad)",
                self.range_sigma, self.bearing_sigma
            ));
        }
        Ok(())
    }

    /// The landmarks seen from `truth`, in map order, lazily: each one's noise is drawn
    /// from `rng` only when the iterator reaches it, so a consumer that stops early (a
    /// full message) leaves the stream where it stopped. Allocation-free.
    pub fn sight<'a>(
        &'a self,
        truth: Pose2,
        landmarks: &'a [MapLandmark],
        rng: &'a mut ChaCha8Rng,
    ) -> impl Iterator<Item = LandmarkObservation> + 'a {
        landmarks.iter().filter_map(move |l| {
            let (range, bearing) = truth.range_bearing(l.position);
            if range > self.max_range_m || range <= 0.0 || bearing.abs() > 0.5 * self.hfov_rad {
                return None;
            }
            Some(LandmarkObservation {
                id: l.id,
                range: (range + normal(rng, self.range_sigma)).max(1e-3),
                bearing: ambit_geom::wrap_angle(bearing + normal(rng, self.bearing_sigma)),
                range_sigma: self.range_sigma,
                bearing_sigma: self.bearing_sigma,
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sees_what_is_in_view_and_range() {
        let cam = LandmarkCameraConfig {
            range_sigma: 1e-9,
            bearing_sigma: 1e-9,
            ..Default::default()
        };
        let map = [
            MapLandmark {
                id: 1,
                position: [2.0, 0.0],
            }, // 2 m ahead
            MapLandmark {
                id: 2,
                position: [1.0, 1.0],
            }, // 45 deg left: outside +-30.5 deg
            MapLandmark {
                id: 3,
                position: [5.0, 0.0],
            }, // 5 m: too far
            MapLandmark {
                id: 4,
                position: [1.0, -0.5],
            }, // -26.6 deg: in view
            MapLandmark {
                id: 5,
                position: [-1.0, 0.0],
            }, // behind
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let seen: Vec<(u32, f64, f64)> = cam
            .sight(Pose2::new(0.0, 0.0, 0.0), &map, &mut rng)
            .map(|s| (s.id, s.range, s.bearing))
            .collect();
        assert_eq!(seen.len(), 2, "{seen:?}");
        assert_eq!(seen[0].0, 1);
        assert!((seen[0].1 - 2.0).abs() < 1e-6 && seen[0].2.abs() < 1e-6);
        assert_eq!(seen[1].0, 4);
        assert!((seen[1].1 - 1.25f64.sqrt()).abs() < 1e-6);
        assert!((seen[1].2 - (-0.5f64).atan2(1.0)).abs() < 1e-6);
        // From (1, 0) facing +y only landmark 2 is in view, straight ahead at 1 m.
        let seen: Vec<LandmarkObservation> = cam
            .sight(
                Pose2::new(1.0, 0.0, core::f64::consts::FRAC_PI_2),
                &map,
                &mut rng,
            )
            .collect();
        assert_eq!(seen.iter().map(|s| s.id).collect::<Vec<_>>(), vec![2]);
        assert!((seen[0].range - 1.0).abs() < 1e-6);
    }
}
