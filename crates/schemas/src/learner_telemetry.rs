//! What a learner reports each step.

use crate::Header;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// One learning step's numbers (Q-learning / FQL).
///
/// C layout (96 bytes, align 8):
/// ```c
/// struct ambit_LearnerTelemetry { ambit_Header header; uint64_t episode; uint64_t step;
///     double reward; double episode_return; double td_error; double q; double v_next;
///     double epsilon; uint32_t done; uint32_t reserved; };
/// ```
/// `episode` counts from 0; `step` is the step within the episode; `reward` r of this
/// step; `episode_return` the discounted return so far; `td_error`
/// `delta = r + gamma V(x') - Q(x, a)`; `q` = Q(x, a); `v_next` = V(x'); `epsilon` the
/// exploration rate in force; `done` 1 on the episode's last step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("ambit::LearnerTelemetry")]
pub struct LearnerTelemetry {
    /// Common header.
    pub header: Header,
    /// Episode index, from 0.
    pub episode: u64,
    /// Step within the episode, from 0.
    pub step: u64,
    /// Reward of this step.
    pub reward: f64,
    /// Discounted return of the episode so far.
    pub episode_return: f64,
    /// Temporal-difference error.
    pub td_error: f64,
    /// Q(x, a) of the action taken.
    pub q: f64,
    /// V(x') of the next state.
    pub v_next: f64,
    /// Exploration rate.
    pub epsilon: f64,
    /// 1 on an episode's last step, else 0.
    pub done: u32,
    /// Explicit padding, always 0.
    #[serde(skip)]
    pub reserved: u32,
}

crate::impl_message!(LearnerTelemetry, "ambit::LearnerTelemetry");
