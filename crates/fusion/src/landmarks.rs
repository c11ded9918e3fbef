//! EKF-SLAM on top of [`PoseFusion`]: landmarks that the robot's own camera sees,
//! associated by id, as range and bearing from the robot. A new id is added to the
//! state (position and cross-covariances from the inverse observation model); a known
//! one corrects robot and map together. This is what keeps the robot localised when
//! it walks out of the external Kinect's view.

use super::pose_fusion::{FusionError, MAX_LANDMARKS, PoseFusion, STATE};
use ambit_geom::wrap_angle;
use nalgebra::{Matrix2, SMatrix, Vector2};

/// 99.9 % quantile of chi-square with 2 degrees of freedom.
pub const CHI2_2DOF_999: f64 = 13.816;

/// What became of a landmark observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LandmarkOutcome {
    /// A new landmark entered the map in this slot.
    Added {
        /// Its slot.
        slot: usize,
    },
    /// A known landmark corrected the state; the normalised innovation squared.
    Updated {
        /// Normalised innovation squared.
        nis: f64,
    },
    /// Outside the gate (a wrong association or a reflection), not fused.
    Rejected {
        /// Normalised innovation squared.
        nis: f64,
    },
}

/// A landmark observation from the robot's camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandmarkObservation {
    /// The landmark's id (from its marker).
    pub id: u32,
    /// Distance from the robot, m.
    pub range: f64,
    /// Direction in the robot frame, rad (0 ahead, + left).
    pub bearing: f64,
    /// Range standard deviation, m.
    pub range_sigma: f64,
    /// Bearing standard deviation, rad.
    pub bearing_sigma: f64,
}

impl PoseFusion {
    /// Landmarks in the map.
    pub fn landmark_count(&self) -> usize {
        self.landmarks
    }

    /// A landmark's estimated map position and covariance, if mapped.
    pub fn landmark(&self, id: u32) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let i = self.landmark_ids[..self.landmarks]
            .iter()
            .position(|&l| l == id)?;
        let j = 3 + 2 * i;
        Some((
            self.x.fixed_rows::<2>(j).into_owned(),
            self.p.fixed_view::<2, 2>(j, j).into_owned(),
        ))
    }

    /// Fuses one landmark observation (adds the landmark if its id is new).
    pub fn update_landmark(
        &mut self,
        o: &LandmarkObservation,
    ) -> Result<LandmarkOutcome, FusionError> {
        let finite = [o.range, o.bearing, o.range_sigma, o.bearing_sigma]
            .iter()
            .all(|v| v.is_finite());
        if !finite || o.range <= 0.0 || o.range_sigma <= 0.0 || o.bearing_sigma <= 0.0 {
            return Err(FusionError::BadLandmark(format!(
                "landmark {}: range {} m, bearing {} rad, sigmas {} / {}: send finite values, range and sigmas > 0",
                o.id, o.range, o.bearing, o.range_sigma, o.bearing_sigma
            )));
        }
        let r = Matrix2::from_diagonal(&Vector2::new(
            o.range_sigma.powi(2),
            o.bearing_sigma.powi(2),
        ));
        let (x, y, th) = (self.x[0], self.x[1], self.x[2]);
        let Some(i) = self.landmark_ids[..self.landmarks]
            .iter()
            .position(|&l| l == o.id)
        else {
            return self.add_landmark(o, &r);
        };
        let j = 3 + 2 * i;
        let (dx, dy) = (self.x[j] - x, self.x[j + 1] - y);
        let q = dx * dx + dy * dy;
        let rr = q.sqrt();
        let predicted = Vector2::new(rr, wrap_angle(dy.atan2(dx) - th));
        let mut nu = Vector2::new(o.range, o.bearing) - predicted;
        nu.y = wrap_angle(nu.y);
        let mut h = SMatrix::<f64, 2, STATE>::zeros();
        h[(0, 0)] = -dx / rr;
        h[(0, 1)] = -dy / rr;
        h[(1, 0)] = dy / q;
        h[(1, 1)] = -dx / q;
        h[(1, 2)] = -1.0;
        h[(0, j)] = dx / rr;
        h[(0, j + 1)] = dy / rr;
        h[(1, j)] = -dy / q;
        h[(1, j + 1)] = dx / q;
        let s = h * self.p * h.transpose() + r;
        let s_inv = s.try_inverse().ok_or(FusionError::Singular)?;
        let nis = (nu.transpose() * s_inv * nu)[(0, 0)];
        if nis > CHI2_2DOF_999 {
            self.stats.landmark_rejected += 1;
            return Ok(LandmarkOutcome::Rejected { nis });
        }
        let k: SMatrix<f64, STATE, 2> = self.p * h.transpose() * s_inv;
        self.x += k * nu;
        self.x[2] = wrap_angle(self.x[2]);
        self.correct(&k, &s);
        self.stats.landmark_updates += 1;
        Ok(LandmarkOutcome::Updated { nis })
    }

    /// Inverse observation model: the landmark at range/bearing from the robot, with
    /// covariance `G_r P_rr G_r^T + G_z R G_z^T` and cross-covariance `G_r P_r,:`.
    fn add_landmark(
        &mut self,
        o: &LandmarkObservation,
        r: &Matrix2<f64>,
    ) -> Result<LandmarkOutcome, FusionError> {
        if self.landmarks == MAX_LANDMARKS {
            return Err(FusionError::BadLandmark(format!(
                "landmark {}: the map is full ({MAX_LANDMARKS} landmarks)",
                o.id
            )));
        }
        let slot = self.landmarks;
        let j = 3 + 2 * slot;
        let a = self.x[2] + o.bearing;
        let (s, c) = a.sin_cos();
        self.x[j] = self.x[0] + o.range * c;
        self.x[j + 1] = self.x[1] + o.range * s;
        let gr = SMatrix::<f64, 2, 3>::new(1.0, 0.0, -o.range * s, 0.0, 1.0, o.range * c);
        let gz = Matrix2::new(c, -o.range * s, s, o.range * c);
        let prr = self.p.fixed_view::<3, 3>(0, 0).into_owned();
        let pll = gr * prr * gr.transpose() + gz * r * gz.transpose();
        // Cross terms with the robot and every earlier landmark.
        let cross = gr * self.p.fixed_view::<3, STATE>(0, 0);
        for col in 0..j {
            self.p[(j, col)] = cross[(0, col)];
            self.p[(j + 1, col)] = cross[(1, col)];
            self.p[(col, j)] = cross[(0, col)];
            self.p[(col, j + 1)] = cross[(1, col)];
        }
        self.p.fixed_view_mut::<2, 2>(j, j).copy_from(&pll);
        self.landmark_ids[slot] = o.id;
        self.landmarks += 1;
        self.stats.landmarks_mapped += 1;
        Ok(LandmarkOutcome::Added { slot })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose_fusion::{OdometryNoise, PoseFusionConfig};
    use ambit_perception::kinect_camera::CameraExtrinsics;
    use core::f64::consts::FRAC_PI_2;
    use nalgebra::Vector3;

    fn filter() -> PoseFusion {
        PoseFusion::new(&PoseFusionConfig {
            initial: [1.0, 2.0, FRAC_PI_2],
            initial_sigma: [0.1, 0.1, 0.01],
            odometry: OdometryNoise::default(),
            camera: CameraExtrinsics {
                position: [0.0, 0.0, 1.0],
                yaw: 0.0,
                pitch: 0.0,
            },
            camera_sigma: [0.01, 0.02],
            gate: 16.266,
            reinit_after: 30,
        })
    }

    fn obs(id: u32, range: f64, bearing: f64) -> LandmarkObservation {
        LandmarkObservation {
            id,
            range,
            bearing,
            range_sigma: 0.02,
            bearing_sigma: 0.01,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn a_new_landmark_enters_with_hand_computed_covariance() {
        // Robot at (1, 2) facing +y; 2 m away at bearing -pi/2 is map (3, 2), direction 0.
        // G_r = [[1,0,0],[0,1,2]], G_z = [[1,0],[0,2]]; P_rr = diag(0.01, 0.01, 1e-4),
        // R = diag(4e-4, 1e-4): P_ll = diag(0.01 + 4e-4, 0.01 + 4e-4 + 4 * 1e-4).
        let mut f = filter();
        assert_eq!(
            f.update_landmark(&obs(7, 2.0, -FRAC_PI_2)).unwrap(),
            LandmarkOutcome::Added { slot: 0 }
        );
        let (l, p) = f.landmark(7).unwrap();
        assert!((l - Vector2::new(3.0, 2.0)).norm() < 1e-12, "{l}");
        assert!(
            close(p[(0, 0)], 0.0104) && close(p[(1, 1)], 0.0108) && p[(0, 1)].abs() < 1e-12,
            "{p}"
        );
        // Cross-covariance G_r P_rr = [[0.01, 0, 0], [0, 0.01, 2e-4]].
        assert!(
            close(f.p[(3, 0)], 0.01)
                && close(f.p[(4, 1)], 0.01)
                && close(f.p[(4, 2)], 2e-4)
                && close(f.p[(2, 4)], 2e-4)
        );
        assert_eq!(f.landmark_count(), 1);
    }

    #[test]
    fn reobserving_shrinks_uncertainty_and_corrects_the_robot() {
        let mut f = filter();
        f.update_landmark(&obs(1, 2.0, -FRAC_PI_2)).unwrap();
        let before = f.covariance()[(0, 0)] + f.landmark(1).unwrap().1[(0, 0)];
        // The same measurement again: no innovation, less uncertainty.
        let LandmarkOutcome::Updated { nis } = f.update_landmark(&obs(1, 2.0, -FRAC_PI_2)).unwrap()
        else {
            panic!()
        };
        assert!(nis.abs() < 1e-12);
        assert!((f.state() - Vector3::new(1.0, 2.0, FRAC_PI_2)).norm() < 1e-12);
        let after = f.covariance()[(0, 0)] + f.landmark(1).unwrap().1[(0, 0)];
        assert!(after < before);
        // A well-mapped landmark pulls a slipping robot back. Odometry that claims
        // 0.1 m with sigma 0.05 m (it slipped: the robot stayed at x = 1) is corrected
        // by the landmark still measured 2 m away: S ~ 0.0025 + 4e-4, so about 85 % of
        // the 0.1 m innovation goes back to the robot.
        f.noise.trans_per_m = 0.5;
        for _ in 0..20 {
            f.update_landmark(&obs(1, 2.0, -FRAC_PI_2)).unwrap();
        }
        f.predict(0.0, -0.1, 0.0); // robot frame -y = map +x at yaw pi/2
        assert!((f.state().x - 1.1).abs() < 1e-9);
        let LandmarkOutcome::Updated { nis } = f.update_landmark(&obs(1, 2.0, -FRAC_PI_2)).unwrap()
        else {
            panic!()
        };
        assert!(nis > 2.0 && nis < 5.0, "{nis}");
        assert!(f.state().x < 1.03, "{}", f.state().x);
    }

    #[test]
    fn gates_and_refuses() {
        let mut f = filter();
        f.update_landmark(&obs(1, 2.0, -FRAC_PI_2)).unwrap();
        assert!(matches!(
            f.update_landmark(&obs(1, 3.0, -FRAC_PI_2)).unwrap(),
            LandmarkOutcome::Rejected { .. }
        ));
        assert!(
            f.update_landmark(&obs(2, f64::NAN, 0.0))
                .unwrap_err()
                .to_string()
                .contains("landmark 2")
        );
        for id in 10..17 {
            f.update_landmark(&obs(id, 1.0 + id as f64 * 0.1, 0.3))
                .unwrap();
        }
        assert!(
            f.update_landmark(&obs(99, 1.0, 0.0))
                .unwrap_err()
                .to_string()
                .contains("map is full")
        );
    }
}
