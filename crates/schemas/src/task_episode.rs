//! An episode boundary of a task (the come-to-me referee's start / end events).

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One episode boundary: published by the task when an episode starts (the robot is
/// placed at its start pose: walk, fusion and belief restart their state on it) and when
/// it ends (with the outcome, judged on the true state, and the run's progress).
///
/// C layout (128 bytes, align 8):
/// ```c
/// struct ambit_TaskEpisode { ambit_Header header; uint64_t episode; uint64_t budget;
///     uint64_t episodes_to_criterion; uint32_t phase; uint32_t termination;
///     uint32_t success; uint32_t moving_human; double time_s; double optimal_s;
///     double time_limit_s; double episode_return; double window_success_rate;
///     double start_x; double start_y; double start_yaw; };
/// ```
/// `episode` counts from 0; `budget` the run's episode budget; `episodes_to_criterion`
/// the 1-based episode count at which the criterion was first met, 0 while it is not;
/// `phase` [`TaskEpisode::START`] or [`TaskEpisode::END`]; `termination` 0 while
/// running, [`TaskEpisode::REACHED`], [`TaskEpisode::FELL`] or [`TaskEpisode::TIMEOUT`];
/// `success` 1 when reached within the time limit; `moving_human` 1 when the human
/// walks; `time_s` episode time at the end (0 at the start), `optimal_s` the reference
/// time, `time_limit_s` the success time limit, all s; `episode_return` the sum of
/// rewards; `window_success_rate` the success rate over the criterion window after this
/// episode (0..1); `start_x`, `start_y` m and `start_yaw` rad the robot's true start
/// pose in the map frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::TaskEpisode")]
pub struct TaskEpisode {
    /// Common header.
    pub header: Header,
    /// Episode index, from 0.
    pub episode: u64,
    /// Episode budget of the run.
    pub budget: u64,
    /// Episodes to the criterion (1-based count), 0 while not met.
    pub episodes_to_criterion: u64,
    /// [`TaskEpisode::START`] or [`TaskEpisode::END`].
    pub phase: u32,
    /// 0 while running, else why the episode ended.
    pub termination: u32,
    /// 1 when the episode was a success (reached in time).
    pub success: u32,
    /// 1 when the human walks in this episode.
    pub moving_human: u32,
    /// Episode time at the end, s (0 at the start).
    pub time_s: f64,
    /// Reference ("optimal") time, s.
    pub optimal_s: f64,
    /// Time limit of the success criterion, s.
    pub time_limit_s: f64,
    /// Sum of the episode's rewards (0 at the start).
    pub episode_return: f64,
    /// Success rate over the criterion window after this episode, 0..1.
    pub window_success_rate: f64,
    /// Robot's true start x in the map, m.
    pub start_x: f64,
    /// Robot's true start y in the map, m.
    pub start_y: f64,
    /// Robot's true start yaw in the map, rad.
    pub start_yaw: f64,
}

crate::impl_message!(TaskEpisode, "ambit::TaskEpisode");

impl TaskEpisode {
    /// `phase`: the episode starts (the robot stands at its start pose).
    pub const START: u32 = 0;
    /// `phase`: the episode ended (outcome fields set).
    pub const END: u32 = 1;
    /// `termination`: the robot came to the human.
    pub const REACHED: u32 = 1;
    /// `termination`: the robot fell.
    pub const FELL: u32 = 2;
    /// `termination`: the hard timeout passed.
    pub const TIMEOUT: u32 = 3;

    /// Whether this is an episode start.
    pub fn is_start(&self) -> bool {
        self.phase == Self::START
    }
    /// Whether this is an episode end.
    pub fn is_end(&self) -> bool {
        self.phase == Self::END
    }
}
