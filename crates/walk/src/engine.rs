//! `WalkEngine`: one 20 ms tick turns a velocity command into the CoM (3D-LIPM under
//! ZMP preview control), the ZMP, both foot poses and the support phase.
//!
//! Each tick first extends a queue of committed segments (stand, steps, settle) with
//! the current command until it covers the preview window, samples the ZMP reference
//! from it, applies the preview control law on both horizontal axes, then advances
//! time by one period. Committing the whole window (the default commit horizon) means
//! a reference sample never changes after the controller has seen it (an abrupt change
//! would kick the ZMP out of a single foot); the price is latency: a new command shapes
//! the steps that start after the window, 0.8 s plus the step in progress (first
//! lift-off 1.22 s after a command from standing). `timing.commit_horizon` trades this
//! back: 0.6 s still kept a 28 mm worst margin under random commands, 0.3 s fell.
//! Nothing is allocated after [`WalkEngine::new`].

use std::collections::VecDeque;

use serde::Deserialize;

use super::WalkError;
use super::footstep::{Footstep, FootstepPlanner, VelocityCommand};
use super::gait::{GaitConfig, GaitParams};
use super::preview::{AxisState, PreviewConfig, PreviewController};
use super::support::{Foot, SupportPolygon, feet_midpoint};
use super::swing::{FootPose, SwingTrajectory};
use super::timeline::{Feet, PhaseTiming, Scheduled, Segment};
use super::walk_state::{SupportPhase, TorsoPose, WalkState};
use ambit_geom::{Pose2, wrap_angle};

/// Settings of the walk engine (manifest form).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkConfig {
    /// Settable gait parameters (paper Table I, NAOqi names).
    pub gait: GaitConfig,
    /// Preview controller settings (period, CoM height, horizon, weights).
    pub preview: PreviewConfig,
    /// Timing of the support phases.
    pub timing: TimingConfig,
}

/// Timing of the support phases.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingConfig {
    /// Double-support share of each step period, in (0, 0.8].
    pub double_support_ratio: f64,
    /// Double support before the first step from standing (s), > 0.
    pub start_duration: f64,
    /// Double support back to the middle after the last step (s), > 0.
    pub settle_duration: f64,
    /// How far ahead segments are committed (s), in [0, preview window]. Beyond it the
    /// window is filled with provisional segments re-planned from each tick's command.
    /// The full window (the default, `None`) never changes a reference sample once
    /// seen; shorter horizons react faster to a new command but let abrupt changes
    /// kick the ZMP.
    pub commit_horizon: Option<f64>,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            double_support_ratio: 0.25,
            start_duration: 0.4,
            settle_duration: 0.4,
            commit_horizon: None,
        }
    }
}

/// The walk engine: footstep planner, ZMP preview controller, swing trajectories.
#[derive(Debug, Clone)]
pub struct WalkEngine {
    planner: FootstepPlanner,
    preview: PreviewController,
    timing: PhaseTiming,
    axes: [AxisState; 2],
    /// Feet in contact now (a swinging foot at its lift-off pose).
    feet: Feet,
    /// Feet after every queued segment.
    tail_feet: Feet,
    /// Committed segments from now to beyond the commit horizon.
    queue: VecDeque<Scheduled>,
    /// Commit horizon (s).
    commit_horizon: f64,
    tick: u64,
    reference: [Vec<f64>; 2],
    state: WalkState,
}

impl WalkEngine {
    /// Build an engine standing at the origin (feet at y = ±FootSeparation/2).
    pub fn new(config: &WalkConfig) -> Result<Self, WalkError> {
        let gait = GaitParams::try_from(config.gait)?;
        let t = &config.timing;
        let checks = [
            (
                "timing.double_support_ratio",
                t.double_support_ratio,
                t.double_support_ratio > 0.0 && t.double_support_ratio <= 0.8,
                "must be within (0, 0.8]",
            ),
            (
                "timing.start_duration",
                t.start_duration,
                t.start_duration > 0.0 && t.start_duration.is_finite(),
                "must be a finite positive time (s)",
            ),
            (
                "timing.settle_duration",
                t.settle_duration,
                t.settle_duration > 0.0 && t.settle_duration.is_finite(),
                "must be a finite positive time (s)",
            ),
        ];
        for (field, value, ok, hint) in checks {
            if !ok {
                return Err(WalkError::BadWalkConfig { field, value, hint });
            }
        }
        let preview = PreviewController::new(config.preview)?;
        let window_s = preview.gains_preview().len() as f64 * config.preview.dt;
        let commit_horizon = t.commit_horizon.unwrap_or(window_s);
        if !(commit_horizon.is_finite() && (0.0..=window_s + 1e-12).contains(&commit_horizon)) {
            return Err(WalkError::BadWalkConfig {
                field: "timing.commit_horizon",
                value: commit_horizon,
                hint: "must be within [0, preview window = horizon x dt] seconds",
            });
        }
        let n = preview.gains_preview().len();
        // Enough slots for the window plus the segment in progress and the one after.
        let shortest = gait
            .min_step_period()
            .min(t.start_duration)
            .min(t.settle_duration)
            .max(config.preview.dt);
        let window = n as f64 * config.preview.dt;
        let capacity = (window / shortest).ceil() as usize + 4;
        let mut engine = Self {
            planner: FootstepPlanner::new(gait),
            preview,
            timing: PhaseTiming {
                double_support_ratio: t.double_support_ratio,
                start_duration: t.start_duration,
                settle_duration: t.settle_duration,
            },
            axes: [AxisState::default(); 2],
            feet: Feet {
                left: Pose2::default(),
                right: Pose2::default(),
            },
            tail_feet: Feet {
                left: Pose2::default(),
                right: Pose2::default(),
            },
            queue: VecDeque::with_capacity(capacity),
            commit_horizon,
            tick: 0,
            reference: [vec![0.0; n + 1], vec![0.0; n + 1]],
            state: WalkState {
                tick: 0,
                time_s: 0.0,
                phase: SupportPhase::Double,
                com: [0.0; 3],
                com_velocity: [0.0; 3],
                com_acceleration: [0.0; 3],
                zmp: [0.0; 2],
                zmp_reference: [0.0; 2],
                left: FootPose::default(),
                right: FootPose::default(),
                torso: TorsoPose::default(),
                support: SupportPolygon::single(Foot::Left, &Pose2::default()),
                support_margin: 0.0,
                falling: false,
                step: None,
            },
        };
        engine.reset(Pose2::default());
        Ok(engine)
    }

    /// Stand still at `body` (walk frame midway between the feet), CoM at rest over the
    /// middle of the soles.
    pub fn reset(&mut self, body: Pose2) {
        let half = 0.5 * self.planner.gait().foot_separation();
        self.feet = Feet {
            left: body.compose(&Pose2::new(0.0, half, 0.0)),
            right: body.compose(&Pose2::new(0.0, -half, 0.0)),
        };
        let zmp = self.feet.mid_zmp();
        self.tail_feet = self.feet;
        self.axes = [AxisState::at(zmp[0]), AxisState::at(zmp[1])];
        self.queue.clear();
        self.queue.push_back(Scheduled {
            segment: Segment::Stand {
                zmp,
                duration: f64::INFINITY,
            },
            start: 0.0,
        });
        self.tick = 0;
        self.state.time_s = 0.0;
        self.state.zmp_reference = zmp;
        self.update_state();
    }

    /// The gait parameters in use.
    pub fn gait(&self) -> &GaitParams {
        self.planner.gait()
    }
    /// The footstep planner.
    pub fn planner(&self) -> &FootstepPlanner {
        &self.planner
    }
    /// The preview controller.
    pub fn preview(&self) -> &PreviewController {
        &self.preview
    }
    /// Control period (s).
    pub fn dt(&self) -> f64 {
        self.preview.config().dt
    }
    /// The latest state.
    pub fn state(&self) -> &WalkState {
        &self.state
    }
    /// The ZMP reference window the last tick used, p_ref(k + j) for j = 0..=N, as
    /// (x samples, y samples) in m.
    pub fn reference_window(&self) -> (&[f64], &[f64]) {
        (&self.reference[0], &self.reference[1])
    }

    /// The committed footsteps, from the one in progress to the last planned (world
    /// poses), e.g. for plots.
    pub fn planned_steps(&self) -> impl Iterator<Item = &Footstep> {
        self.queue.iter().filter_map(|s| match &s.segment {
            Segment::Step { step, .. } => Some(step),
            _ => None,
        })
    }

    /// Slots of the segment queue; it never grows after [`WalkEngine::new`] (the tick
    /// does not allocate), which tests check through this.
    pub fn queue_capacity(&self) -> usize {
        self.queue.capacity()
    }

    /// Whether the engine stands still with nothing planned.
    pub fn is_standing(&self) -> bool {
        self.queue.len() == 1
            && matches!(
                self.queue[0].segment,
                Segment::Stand { duration, .. } if duration.is_infinite()
            )
    }

    fn now(&self) -> f64 {
        self.tick as f64 * self.dt()
    }

    fn front(&self) -> &Scheduled {
        // The queue always covers now; see `extend`.
        &self.queue[0]
    }

    /// Commit segments with this command until the queue covers the commit horizon.
    fn extend(&mut self, cmd: &VelocityCommand) {
        let horizon_end = self.now() + self.commit_horizon;
        if let Some(last) = self.queue.back_mut()
            && let Segment::Stand { duration, .. } = &mut last.segment
            && duration.is_infinite()
            && !cmd.is_zero()
        {
            // Start walking where the commit horizon ends (by default the window's
            // far end, so the first step enters the preview from there).
            *duration = (horizon_end - last.start).max(0.0);
        }
        while let Some(last) = self.queue.back().copied()
            && last.end() <= horizon_end
        {
            let next = last
                .segment
                .next(&self.tail_feet, cmd, &self.planner, &self.timing);
            next.land(&mut self.tail_feet);
            self.queue.push_back(Scheduled {
                segment: next,
                start: last.end(),
            });
        }
    }

    /// Walk frame (odometry) midway between the ground poses of the feet.
    pub fn body_pose(&self) -> Pose2 {
        feet_midpoint(&self.feet.left, &self.feet.right)
    }

    /// Advance one control period with this command (clamped to the gait limits by the
    /// planner). Errors on a non-finite command or a frequency outside [0, 1].
    pub fn tick(&mut self, cmd: &VelocityCommand) -> Result<&WalkState, WalkError> {
        cmd.validate()?;
        let dt = self.dt();
        // 1. Commit segments to cover the commit horizon, then sample p_ref(k + j),
        //    j = 0..=N, from the queue and, beyond it, provisional segments.
        self.extend(cmd);
        {
            let now = self.now();
            let mut i = 0;
            let mut cur = self.queue[0];
            let mut provisional_feet = self.tail_feet;
            let [rx, ry] = &mut self.reference;
            for (j, (x, y)) in rx.iter_mut().zip(ry.iter_mut()).enumerate() {
                let t = now + j as f64 * dt;
                while t >= cur.end() {
                    if i + 1 < self.queue.len() {
                        i += 1;
                        cur = self.queue[i];
                    } else {
                        i = self.queue.len();
                        let next =
                            cur.segment
                                .next(&provisional_feet, cmd, &self.planner, &self.timing);
                        next.land(&mut provisional_feet);
                        cur = Scheduled {
                            segment: next,
                            start: cur.end(),
                        };
                    }
                }
                let p = cur.segment.zmp_at(t - cur.start);
                *x = p[0];
                *y = p[1];
            }
        }
        // 2. Preview control on both axes.
        for (axis, r) in self.axes.iter_mut().zip(&self.reference) {
            self.preview.step(axis, r)?;
        }
        // 3. Advance time, retiring finished segments (their steps have landed).
        self.tick += 1;
        let now = self.now();
        while self.queue.len() > 1 && now >= self.queue[0].end() {
            if let Some(done) = self.queue.pop_front() {
                done.segment.land(&mut self.feet);
            }
        }
        self.state.time_s = now;
        self.state.zmp_reference = [self.reference[0][1], self.reference[1][1]];
        self.update_state();
        Ok(&self.state)
    }

    fn update_state(&mut self) {
        let zc = self.preview.config().com_height;
        let gait = *self.planner.gait();
        let front = *self.front();
        let elapsed = self.now() - front.start;
        let (phase, left, right, step) = match &front.segment {
            Segment::Step {
                step, from, ds, ss, ..
            } => {
                let swing_pose = if elapsed < *ds {
                    FootPose {
                        pose: *from,
                        z: 0.0,
                    }
                } else {
                    SwingTrajectory {
                        from: *from,
                        to: step.pose,
                        height: gait.step_height(),
                    }
                    .at((elapsed - ds) / ss)
                };
                let stance = FootPose {
                    pose: self.feet.get(step.foot.other()),
                    z: 0.0,
                };
                let phase = if elapsed < *ds {
                    SupportPhase::Double
                } else if step.foot == Foot::Left {
                    SupportPhase::Right
                } else {
                    SupportPhase::Left
                };
                let (l, r) = match step.foot {
                    Foot::Left => (swing_pose, stance),
                    Foot::Right => (stance, swing_pose),
                };
                (phase, l, r, Some(*step))
            }
            _ => (
                SupportPhase::Double,
                FootPose {
                    pose: self.feet.left,
                    z: 0.0,
                },
                FootPose {
                    pose: self.feet.right,
                    z: 0.0,
                },
                None,
            ),
        };
        let support = match phase {
            SupportPhase::Double => SupportPolygon::double(&left.pose, &right.pose),
            SupportPhase::Left => SupportPolygon::single(Foot::Left, &left.pose),
            SupportPhase::Right => SupportPolygon::single(Foot::Right, &right.pose),
        };
        let [ax, ay] = &self.axes;
        let zmp = [self.preview.zmp(ax), self.preview.zmp(ay)];
        let margin = support.margin(zmp);
        let dth = wrap_angle(left.pose.theta - right.pose.theta);
        let s = &mut self.state;
        s.tick = self.tick;
        s.phase = phase;
        s.com = [ax.x[0], ay.x[0], zc];
        s.com_velocity = [ax.x[1], ay.x[1], 0.0];
        s.com_acceleration = [ax.x[2], ay.x[2], 0.0];
        s.zmp = zmp;
        s.left = left;
        s.right = right;
        s.torso = TorsoPose {
            position: s.com,
            roll: gait.torso_wx(),
            pitch: gait.torso_wy(),
            yaw: wrap_angle(right.pose.theta + 0.5 * dth),
        };
        s.support = support;
        s.support_margin = margin;
        s.falling = margin < -1e-12;
        s.step = step;
    }
}
