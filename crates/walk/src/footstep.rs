//! Footstep planner: an omnidirectional velocity command becomes the next footstep,
//! alternating feet and clamped to the gait limits.
//!
//! Convention (as NAOqi): a step is the landing foot's pose relative to the support
//! foot. Forward motion is split evenly over all steps (`dx = vx T`); lateral motion
//! and turning are taken by the *leading* foot only (the left foot when moving or
//! turning left), with twice the displacement (`dy = 2 vy T`, `dθ = 2 vθ T`), and the
//! trailing foot then closes to the nominal FootSeparation. So the feet never come
//! closer than FootSeparation·(1+cos MaxStepTheta)/2 ≥ MinFootSeparation, and the body
//! turns about its centre rather than about an ankle.

use super::WalkError;
use super::gait::GaitParams;
use super::support::Foot;
use ambit_geom::Pose2;

/// Omnidirectional walk command.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct VelocityCommand {
    /// Forward velocity (m/s).
    pub vx: f64,
    /// Lateral velocity, left positive (m/s).
    pub vy: f64,
    /// Yaw rate, counter-clockwise positive (rad/s).
    pub vtheta: f64,
    /// Normalised step frequency in [0, 1] (1 = MinStepPeriod 0.42 s, 0 = MaxStepPeriod
    /// 0.6 s), capped by MaxStepFrequency.
    pub frequency: f64,
}

impl VelocityCommand {
    /// A command at full step frequency.
    pub const fn new(vx: f64, vy: f64, vtheta: f64) -> Self {
        Self {
            vx,
            vy,
            vtheta,
            frequency: 1.0,
        }
    }

    /// Reject non-finite fields or a frequency outside [0, 1].
    pub fn validate(&self) -> Result<(), WalkError> {
        for (name, v) in [("vx", self.vx), ("vy", self.vy), ("vtheta", self.vtheta)] {
            if !v.is_finite() {
                return Err(WalkError::BadCommand {
                    field: name,
                    value: v,
                    hint: "give a finite velocity (m/s or rad/s)",
                });
            }
        }
        if !(0.0..=1.0).contains(&self.frequency) {
            return Err(WalkError::BadCommand {
                field: "frequency",
                value: self.frequency,
                hint: "the normalised step frequency must be within [0, 1]",
            });
        }
        Ok(())
    }

    /// Whether the command asks to stand still (all velocities below 1e-9).
    pub fn is_zero(&self) -> bool {
        self.vx.abs() < 1e-9 && self.vy.abs() < 1e-9 && self.vtheta.abs() < 1e-9
    }
}

/// One planned footstep.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Footstep {
    /// The foot that swings and lands.
    pub foot: Foot,
    /// Landing pose in the world frame.
    pub pose: Pose2,
    /// Landing pose relative to the support foot (within the gait limits).
    pub relative: Pose2,
    /// Step duration (s), double plus single support.
    pub period: f64,
}

/// Plans footsteps within the gait limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootstepPlanner {
    gait: GaitParams,
}

impl FootstepPlanner {
    /// A planner for these gait parameters.
    pub fn new(gait: GaitParams) -> Self {
        Self { gait }
    }

    /// The gait parameters.
    pub fn gait(&self) -> &GaitParams {
        &self.gait
    }

    /// Step period (s) for a command.
    pub fn period(&self, cmd: &VelocityCommand) -> f64 {
        self.gait.step_period(cmd.frequency)
    }

    /// The foot that should step first from standing: the leading foot of a lateral
    /// (then turning) command, else the left foot.
    pub fn first_swing(cmd: &VelocityCommand) -> Foot {
        if cmd.vy.abs() > 1e-9 {
            if cmd.vy > 0.0 {
                Foot::Left
            } else {
                Foot::Right
            }
        } else if cmd.vtheta < -1e-9 {
            Foot::Right
        } else {
            Foot::Left
        }
    }

    /// Body motion of one step (dx, dy, dθ in the walk frame) for a swing foot, before
    /// the footstep clamp: forward on every step, lateral and yaw on leading steps only,
    /// scaled together so that none exceeds its limit (keeps the command's direction).
    pub fn body_motion(&self, swing: Foot, cmd: &VelocityCommand) -> Pose2 {
        let t = self.period(cmd);
        let s = swing.sign();
        let dx = cmd.vx * t;
        let dy = if cmd.vy * s > 0.0 {
            2.0 * cmd.vy * t
        } else {
            0.0
        };
        let dth = if cmd.vtheta * s > 0.0 {
            2.0 * cmd.vtheta * t
        } else {
            0.0
        };
        let xlim = if dx >= 0.0 {
            self.gait.max_step_x()
        } else {
            -self.gait.min_step_x()
        };
        let ratio = (dx.abs() / xlim)
            .max(dy.abs() / self.gait.max_lateral_step())
            .max(dth.abs() / self.gait.max_step_theta());
        let k = if ratio > 1.0 { 1.0 / ratio } else { 1.0 };
        Pose2::new(dx * k, dy * k, dth * k)
    }

    /// The next footstep of `swing`, given the support foot's world pose. The result's
    /// `relative` pose always satisfies the gait limits (see [`Self::within_limits`]).
    pub fn next_step(&self, swing: Foot, support: &Pose2, cmd: &VelocityCommand) -> Footstep {
        let d = self.body_motion(swing, cmd);
        let half = Pose2::new(0.0, swing.sign() * 0.5 * self.gait.foot_separation(), 0.0);
        // Walk frame midway between the feet at nominal separation, moved by d, then out
        // to the swing foot's side.
        let rel = half.compose(&d).compose(&half);
        let rel = self.clamp_relative(swing, rel);
        Footstep {
            foot: swing,
            pose: support.compose(&rel),
            relative: rel,
            period: self.period(cmd),
        }
    }

    /// Clamp a landing pose relative to the support foot into the gait limits.
    pub fn clamp_relative(&self, swing: Foot, rel: Pose2) -> Pose2 {
        let s = swing.sign();
        let g = &self.gait;
        let th = rel.theta.clamp(-g.max_step_theta(), g.max_step_theta());
        Pose2::new(
            rel.x.clamp(g.min_step_x(), g.max_step_x()),
            s * (s * rel.y).clamp(g.min_foot_separation(), g.max_step_y()),
            th,
        )
    }

    /// Whether a relative landing pose of `swing` respects the gait limits (1e-12 slack).
    pub fn within_limits(&self, swing: Foot, rel: &Pose2) -> bool {
        let g = &self.gait;
        let eps = 1e-12;
        let lat = swing.sign() * rel.y;
        rel.x <= g.max_step_x() + eps
            && rel.x >= g.min_step_x() - eps
            && lat >= g.min_foot_separation() - eps
            && lat <= g.max_step_y() + eps
            && rel.theta.abs() <= g.max_step_theta() + eps
    }

    /// Whether `foot` at `pose` is parallel to `other` at nominal separation
    /// (within 1e-9), i.e. the robot can stop without another step.
    pub fn is_closed(&self, foot: Foot, pose: &Pose2, other: &Pose2) -> bool {
        let r = other.between(pose);
        r.x.abs() < 1e-9
            && (foot.sign() * r.y - self.gait.foot_separation()).abs() < 1e-9
            && r.theta.abs() < 1e-9
    }

    /// Fill `out` with a footstep sequence alternating feet from standing, starting
    /// with [`Self::first_swing`]; returns the number written (all of `out`).
    pub fn plan(
        &self,
        left: &Pose2,
        right: &Pose2,
        cmd: &VelocityCommand,
        out: &mut [Footstep],
    ) -> usize {
        let mut swing = Self::first_swing(cmd);
        let (mut l, mut r) = (*left, *right);
        for slot in out.iter_mut() {
            let support = if swing == Foot::Left { r } else { l };
            let step = self.next_step(swing, &support, cmd);
            match swing {
                Foot::Left => l = step.pose,
                Foot::Right => r = step.pose,
            }
            *slot = step;
            swing = swing.other();
        }
        out.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feet() -> (Pose2, Pose2) {
        (Pose2::new(0.0, 0.05, 0.0), Pose2::new(0.0, -0.05, 0.0))
    }

    #[test]
    fn default_forward_step_is_4cm_in_042s() {
        let p = FootstepPlanner::new(GaitParams::default());
        let (l, r) = feet();
        let cmd = VelocityCommand::new(1.0, 0.0, 0.0);
        let mut steps = [p.next_step(Foot::Left, &r, &cmd); 4];
        p.plan(&l, &r, &cmd, &mut steps);
        for s in &steps {
            assert!((s.relative.x - 0.04).abs() < 1e-12);
            assert!((s.relative.y.abs() - 0.1).abs() < 1e-12);
            assert_eq!(s.period, 0.42);
        }
        assert_eq!(steps[0].foot, Foot::Left);
        assert_eq!(steps[1].foot, Foot::Right);
        assert!((steps[3].pose.x - 0.16).abs() < 1e-12);
    }

    #[test]
    fn lateral_step_leads_with_the_foot_on_that_side() {
        let p = FootstepPlanner::new(GaitParams::default());
        let (l, r) = feet();
        let cmd = VelocityCommand::new(0.0, -1.0, 0.0);
        let mut steps = [p.next_step(Foot::Left, &r, &cmd); 2];
        p.plan(&l, &r, &cmd, &mut steps);
        assert_eq!(steps[0].foot, Foot::Right);
        assert!((steps[0].relative.y + 0.14).abs() < 1e-12);
        assert!((steps[1].relative.y - 0.1).abs() < 1e-12);
    }
}
