//! Supervision: what happens when an actor fails (its tick returns an error or
//! panics) or misses a deadline. Policies come from the manifest; this module is the
//! state machine, the scheduler applies it.

use serde::Deserialize;

/// When a failed actor is rebuilt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    /// A failure is final (then `on_give_up` applies).
    #[default]
    Never,
    /// Rebuild after a failure, at most `restart_limit` times.
    OnFailure,
    /// Rebuild after every failure, without a limit.
    Always,
}

/// What the run does when an actor is not (or no longer) restarted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GiveUp {
    /// End the run with the actor's error.
    #[default]
    StopRun,
    /// Put the run in safe mode (the walk stands, the balancer holds its stance) and
    /// keep the other actors running.
    SafeMode,
    /// Keep the other actors running without it.
    Continue,
}

/// What a deadline miss does (a tick that could only start after its deadline, or
/// that finished after it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MissPolicy {
    /// Count it; a late start is skipped and the actor runs at its next period.
    #[default]
    Skip,
    /// Count it and log a warning; a late start still runs (late).
    Warn,
    /// Count it, skip a late start, and put the run in safe mode.
    SafeMode,
    /// Count it and end the run with an error.
    Stop,
}

/// An actor's supervision settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Supervision {
    /// Restart policy.
    pub restart: RestartPolicy,
    /// Most restarts under `on-failure`.
    pub restart_limit: u32,
    /// Delay before the first restart, ns; doubles with each further restart.
    pub backoff_ns: u64,
    /// What happens once the actor is not restarted.
    pub on_give_up: GiveUp,
    /// Deadline-miss policy.
    pub on_miss: MissPolicy,
}

impl Default for Supervision {
    fn default() -> Self {
        Self {
            restart: RestartPolicy::Never,
            restart_limit: 3,
            backoff_ns: 100_000_000,
            on_give_up: GiveUp::StopRun,
            on_miss: MissPolicy::Skip,
        }
    }
}

/// The state of one supervised actor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Health {
    /// Ticking.
    Up,
    /// Failed; rebuilt at the first release at or after `until_ns`.
    Down {
        /// Earliest restart time on the run's clock, ns.
        until_ns: u64,
    },
    /// Not restarted any more.
    GaveUp,
}

/// What the scheduler must do after a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Rebuild the actor at `at_ns`.
    RestartAt(u64),
    /// Apply the give-up policy.
    GiveUp(GiveUp),
}

/// Decides restarts with exponential backoff.
#[derive(Debug, Clone)]
pub struct Supervisor {
    policy: Supervision,
    restarts: u32,
    /// Current health.
    pub health: Health,
}

impl Supervisor {
    /// A supervisor for an actor that is up.
    pub fn new(policy: Supervision) -> Self {
        Self {
            policy,
            restarts: 0,
            health: Health::Up,
        }
    }

    /// Restarts so far.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// The actor failed at `now_ns`.
    pub fn failed(&mut self, now_ns: u64) -> Verdict {
        let allowed = match self.policy.restart {
            RestartPolicy::Never => false,
            RestartPolicy::OnFailure => self.restarts < self.policy.restart_limit,
            RestartPolicy::Always => true,
        };
        if !allowed {
            self.health = Health::GaveUp;
            return Verdict::GiveUp(self.policy.on_give_up);
        }
        let backoff = self
            .policy
            .backoff_ns
            .saturating_mul(1u64 << self.restarts.min(20));
        let at = now_ns.saturating_add(backoff);
        self.health = Health::Down { until_ns: at };
        Verdict::RestartAt(at)
    }

    /// The actor was rebuilt.
    pub fn restarted(&mut self) {
        self.restarts += 1;
        self.health = Health::Up;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_then_gives_up_at_the_limit() {
        let p = Supervision {
            restart: RestartPolicy::OnFailure,
            restart_limit: 2,
            backoff_ns: 10,
            on_give_up: GiveUp::Continue,
            on_miss: MissPolicy::Skip,
        };
        let mut s = Supervisor::new(p);
        assert_eq!(s.failed(100), Verdict::RestartAt(110));
        s.restarted();
        assert_eq!(s.failed(200), Verdict::RestartAt(220));
        s.restarted();
        assert_eq!(s.failed(300), Verdict::GiveUp(GiveUp::Continue));
        assert_eq!(s.health, Health::GaveUp);
        assert_eq!(s.restarts(), 2);
    }

    #[test]
    fn never_gives_up_at_once_and_always_has_no_limit() {
        let mut n = Supervisor::new(Supervision::default());
        assert_eq!(n.failed(0), Verdict::GiveUp(GiveUp::StopRun));
        let mut a = Supervisor::new(Supervision {
            restart: RestartPolicy::Always,
            restart_limit: 0,
            ..Default::default()
        });
        for _ in 0..10 {
            assert!(matches!(a.failed(0), Verdict::RestartAt(_)));
            a.restarted();
        }
    }
}
