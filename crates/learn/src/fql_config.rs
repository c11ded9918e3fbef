//! FQL(lambda) hyper-parameters: discount, learning rate, trace kind and decay,
//! exploration strategy, initial q. Serde forms are what manifests and checkpoints carry.

/// How a rule picks its action.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Exploration {
    /// Per rule: with probability epsilon a uniformly random action, else the greedy one.
    /// Epsilon is multiplied by `decay` after each episode, down to `min`.
    EpsilonGreedy {
        /// Initial epsilon in [0, 1].
        epsilon: f64,
        /// Per-episode factor in [0, 1].
        decay: f64,
        /// Floor in [0, 1].
        min: f64,
    },
    /// Jouffe's directed exploration: `argmax_j q[i,j] + theta / exp(n[i,j]) + s_f * u`,
    /// `n[i,j]` = times rule i fired (phi > 0) having chosen j, `u` uniform in [0, 1).
    Directed {
        /// Weight of the novelty bonus (units of q).
        theta: f64,
        /// Scale of the random term (units of q).
        noise: f64,
    },
}

/// Eligibility trace kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceKind {
    /// `e[i,U_i] += phi_i` after the decay.
    Accumulating,
    /// `e[i,U_i] = max(gamma lambda e[i,U_i], phi_i)` and the other actions of a firing
    /// rule reset to 0 (Singh & Sutton's replacing traces, weighted by phi).
    Replacing,
}

/// FQL(lambda) hyper-parameters.
/// Missing fields take [`FqlConfig::default`]'s values (so a manifest names only what
/// it changes).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FqlConfig {
    /// Discount gamma in [0, 1].
    pub gamma: f64,
    /// Learning rate beta in (0, 1].
    pub beta: f64,
    /// Trace decay lambda in [0, 1].
    pub lambda: f64,
    /// Trace kind.
    pub trace: TraceKind,
    /// Exploration strategy.
    pub exploration: Exploration,
    /// Every q starts here (optimistic: `r_max / (1 - gamma)`).
    pub initial_q: f64,
    /// A rule whose largest trace falls below this is dropped from the update set
    /// (0 keeps every touched rule forever).
    pub trace_cutoff: f64,
}

impl Default for FqlConfig {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            beta: 0.1,
            lambda: 0.9,
            trace: TraceKind::Accumulating,
            exploration: Exploration::EpsilonGreedy {
                epsilon: 0.0,
                decay: 1.0,
                min: 0.0,
            },
            initial_q: 0.0,
            trace_cutoff: 1e-6,
        }
    }
}
