//! The walk's timeline of support segments (stand, step, settle) and the ZMP reference
//! each one implies. The engine keeps a queue of committed segments that always covers
//! the preview window, so a reference sample never changes once the controller has
//! seen it: a new command only shapes segments that start beyond the window.

use super::footstep::{Footstep, FootstepPlanner, VelocityCommand};
use super::support::{Foot, sole_centre};
use ambit_geom::Pose2;

/// Durations of the phases that do not come from the step period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PhaseTiming {
    /// Double-support share of each step period (0..1).
    pub double_support_ratio: f64,
    /// Double support before the first step from standing (s).
    pub start_duration: f64,
    /// Double support shifting the ZMP back to the middle after the last step (s).
    pub settle_duration: f64,
}

/// Ground poses of both feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Feet {
    pub left: Pose2,
    pub right: Pose2,
}

impl Feet {
    pub fn get(&self, f: Foot) -> Pose2 {
        match f {
            Foot::Left => self.left,
            Foot::Right => self.right,
        }
    }
    pub fn set(&mut self, f: Foot, p: Pose2) {
        match f {
            Foot::Left => self.left = p,
            Foot::Right => self.right = p,
        }
    }
    /// Midpoint of the two sole centres (m): the standing ZMP.
    pub fn mid_zmp(&self) -> [f64; 2] {
        let l = centre(Foot::Left, &self.left);
        let r = centre(Foot::Right, &self.right);
        [0.5 * (l[0] + r[0]), 0.5 * (l[1] + r[1])]
    }
}

/// Sole centre of a foot in the world frame (m).
pub(crate) fn centre(foot: Foot, pose: &Pose2) -> [f64; 2] {
    pose.to_parent(sole_centre(foot))
}

/// One segment of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Segment {
    /// Standing in double support, ZMP held; `duration` is infinite until a command
    /// asks to walk.
    Stand { zmp: [f64; 2], duration: f64 },
    /// One step: double support moving the ZMP from `zmp_from` to the support foot,
    /// then single support while `step.foot` swings from `from` to `step.pose`.
    Step {
        step: Footstep,
        from: Pose2,
        support: Pose2,
        zmp_from: [f64; 2],
        ds: f64,
        ss: f64,
    },
    /// Double support moving the ZMP from the last support foot to the middle.
    Settle {
        zmp_from: [f64; 2],
        zmp_to: [f64; 2],
        duration: f64,
    },
}

impl Segment {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            Segment::Stand { duration, .. } => *duration,
            Segment::Step { ds, ss, .. } => ds + ss,
            Segment::Settle { duration, .. } => *duration,
        }
    }

    /// ZMP reference (m) at `t` seconds into the segment (linear shifts in double
    /// support, held on the support sole's centre in single support).
    pub fn zmp_at(&self, t: f64) -> [f64; 2] {
        match self {
            Segment::Stand { zmp, .. } => *zmp,
            Segment::Step {
                step,
                support,
                zmp_from,
                ds,
                ..
            } => {
                let to = centre(step.foot.other(), support);
                if t < *ds {
                    lerp(*zmp_from, to, t / ds)
                } else {
                    to
                }
            }
            Segment::Settle {
                zmp_from,
                zmp_to,
                duration,
            } => lerp(*zmp_from, *zmp_to, (t / duration).min(1.0)),
        }
    }

    /// Apply this segment's landing (if a step) to the feet.
    pub fn land(&self, feet: &mut Feet) {
        if let Segment::Step { step, .. } = self {
            feet.set(step.foot, step.pose);
        }
    }

    /// The segment after this one, given the feet at its end and the command.
    pub fn next(
        &self,
        feet: &Feet,
        cmd: &VelocityCommand,
        planner: &FootstepPlanner,
        timing: &PhaseTiming,
    ) -> Segment {
        match self {
            Segment::Stand { .. } | Segment::Settle { .. } => {
                if cmd.is_zero() {
                    return Segment::Stand {
                        zmp: feet.mid_zmp(),
                        duration: f64::INFINITY,
                    };
                }
                let swing = FootstepPlanner::first_swing(cmd);
                let support = feet.get(swing.other());
                let step = planner.next_step(swing, &support, cmd);
                Segment::Step {
                    step,
                    from: feet.get(swing),
                    support,
                    zmp_from: feet.mid_zmp(),
                    ds: timing.start_duration,
                    ss: step.period * (1.0 - timing.double_support_ratio),
                }
            }
            Segment::Step { step, support, .. } => {
                let old_support = step.foot.other();
                if cmd.is_zero() && planner.is_closed(step.foot, &step.pose, support) {
                    return Segment::Settle {
                        zmp_from: centre(old_support, support),
                        zmp_to: feet.mid_zmp(),
                        duration: timing.settle_duration,
                    };
                }
                let next = planner.next_step(old_support, &step.pose, cmd);
                Segment::Step {
                    step: next,
                    from: *support,
                    support: step.pose,
                    zmp_from: centre(old_support, support),
                    ds: next.period * timing.double_support_ratio,
                    ss: next.period * (1.0 - timing.double_support_ratio),
                }
            }
        }
    }
}

/// A segment scheduled at an absolute start time (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scheduled {
    pub segment: Segment,
    pub start: f64,
}

impl Scheduled {
    pub fn end(&self) -> f64 {
        self.start + self.segment.duration()
    }
}

fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
}
