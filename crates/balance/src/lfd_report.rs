//! The paper's LfD metrics (eq. 7-9, 11; [`ambit_lfd`]) of a tracked torso path: the
//! torso positions the balancer reached (the robot's trajectory) against the positions
//! its targets asked for (the demonstration, e.g. the hula-hoop checkpoint path through
//! the SE(3) spline), both sampled once per tick. Eq. 10 (discounted reward) needs a task
//! reward, which a tracking run does not have, so it is not reported here.

use ambit_lfd::{
    Feature, GmmConfig, LfdError, Resampling, Trajectory, end_point_mse, path_matching,
    path_matching_dtw, path_similarity, probabilistic_metric,
};

/// Samples resampled in time for eq. 8.
const PATH_SAMPLES: usize = 100;
/// Sakoe-Chiba band of the DTW match, samples (0.2 s at 50 Hz).
const DTW_BAND: usize = 10;
/// GMM components of eq. 11 (with the normalised phase as a 4th coordinate).
const GMM_COMPONENTS: usize = 4;

/// Bounded recorder of the two paths, allocated once.
#[derive(Debug, Clone)]
pub struct TorsoPaths {
    reached: Vec<f64>,
    wanted: Vec<f64>,
    capacity: usize,
}

impl TorsoPaths {
    /// Room for `samples` ticks (3 coordinates each), allocated now.
    pub fn with_capacity(samples: usize) -> Self {
        Self {
            reached: Vec::with_capacity(3 * samples),
            wanted: Vec::with_capacity(3 * samples),
            capacity: samples,
        }
    }

    /// Records one tick: reached and wanted torso position (m, one frame). Beyond the
    /// capacity ticks are not recorded (no allocation on the tick path).
    pub fn push(&mut self, reached: [f64; 3], wanted: [f64; 3]) {
        if self.reached.len() / 3 < self.capacity {
            self.reached.extend_from_slice(&reached);
            self.wanted.extend_from_slice(&wanted);
        }
    }

    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.reached.len() / 3
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.reached.is_empty()
    }

    /// The metrics with tick period `dt_s` (s), as `results.balance.lfd`.
    pub fn report(&self, dt_s: f64) -> Result<serde_json::Value, LfdError> {
        let robot = [Trajectory::uniform(3, dt_s, self.reached.clone())?];
        let demo = [Trajectory::uniform(3, dt_s, self.wanted.clone())?];
        let n = PATH_SAMPLES.min(self.len()).max(2);
        let sse = -path_matching(&robot, &demo, Resampling::Time(n))?;
        let dtw = -path_matching_dtw(&robot, &demo, Some(DTW_BAND))?;
        let feature = |f: Feature| -> Result<serde_json::Value, LfdError> {
            let s = path_similarity(&robot, &demo, f)?;
            Ok(serde_json::json!({ "robot": s.robot_mean, "demo": s.demo_mean }))
        };
        let (loglik, _) =
            probabilistic_metric(&robot, &demo, &GmmConfig::new(GMM_COMPONENTS), true)?;
        Ok(serde_json::json!({
            "samples": self.len(),
            "end_point_error_m": end_point_mse(&robot, &demo)?.sqrt(),
            "path_rms_error_m": (sse / n as f64).sqrt(),
            "dtw_cost_m": dtw,
            "jerk_cost_m2_per_s5": feature(Feature::JerkCost)?,
            "duration_s": feature(Feature::Duration)?,
            "peak_speed_m_per_s": feature(Feature::PeakSpeed)?,
            "arc_length_m": feature(Feature::ArcLength)?,
            "gmm_mean_log_likelihood": loglik,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_offset_by_1_cm_scores_1_cm() {
        let mut p = TorsoPaths::with_capacity(50);
        for i in 0..50 {
            let x = 0.001 * i as f64;
            p.push([x, 0.01, 0.3], [x, 0.0, 0.3]);
        }
        let r = p.report(0.02).unwrap();
        let close = |k: &str, v: f64| {
            let got = r[k].as_f64().unwrap();
            assert!((got - v).abs() < 1e-9, "{k}: {got} vs {v}");
        };
        close("end_point_error_m", 0.01);
        close("path_rms_error_m", 0.01);
        assert_eq!(r["samples"], 50);
        let len = &r["arc_length_m"];
        assert!((len["robot"].as_f64().unwrap() - len["demo"].as_f64().unwrap()).abs() < 1e-12);
        assert!(r["gmm_mean_log_likelihood"].as_f64().unwrap().is_finite());
    }

    #[test]
    fn recording_stops_at_the_capacity() {
        let mut p = TorsoPaths::with_capacity(3);
        for _ in 0..10 {
            p.push([0.0; 3], [0.0; 3]);
        }
        assert_eq!(p.len(), 3);
    }
}
