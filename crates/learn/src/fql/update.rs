//! Learning: episode start and end, the TD update of a step, and the eligibility traces.

use rand::Rng;

use super::{Exploration, Fql, FqlAction, FqlError, FqlStep, TraceKind, Transition};
use crate::partition::Firing;

impl Fql {
    /// Start an episode at `x`: clear traces, choose and return the first action.
    pub fn begin(&mut self, x: &[f64], rng: &mut impl Rng) -> Result<FqlAction, FqlError> {
        self.partition.fire(x, &mut self.next)?;
        self.begin_prepared(rng)
    }

    /// [`Self::begin`] from a firing computed elsewhere (e.g. the fuzzy engine).
    pub fn begin_firing(
        &mut self,
        firing: &Firing,
        rng: &mut impl Rng,
    ) -> Result<FqlAction, FqlError> {
        self.load_next(firing)?;
        self.begin_prepared(rng)
    }

    fn begin_prepared(&mut self, rng: &mut impl Rng) -> Result<FqlAction, FqlError> {
        for &i in &self.active {
            self.e[i * self.m..(i + 1) * self.m].fill(0.0);
            self.in_active[i] = false;
        }
        self.active.clear();
        std::mem::swap(&mut self.cur, &mut self.next);
        self.in_episode = true;
        Ok(self.choose(rng))
    }

    /// Learn from `(r, x')` and, unless the episode ended, choose the next action at `x'`.
    pub fn step(
        &mut self,
        reward: f64,
        x_next: &[f64],
        end: Transition,
        rng: &mut impl Rng,
    ) -> Result<FqlStep, FqlError> {
        if !self.in_episode {
            return Err(FqlError::NoEpisode);
        }
        self.partition.fire(x_next, &mut self.next)?;
        Ok(self.step_prepared(reward, end, rng))
    }

    /// [`Self::step`] from a firing computed elsewhere.
    pub fn step_firing(
        &mut self,
        reward: f64,
        firing: &Firing,
        end: Transition,
        rng: &mut impl Rng,
    ) -> Result<FqlStep, FqlError> {
        if !self.in_episode {
            return Err(FqlError::NoEpisode);
        }
        self.load_next(firing)?;
        Ok(self.step_prepared(reward, end, rng))
    }

    fn load_next(&mut self, firing: &Firing) -> Result<(), FqlError> {
        if firing.n_rules() != self.n_rules {
            return Err(FqlError::Index(format!(
                "firing is over {} rules, the learner has {}",
                firing.n_rules(),
                self.n_rules
            )));
        }
        self.next.copy_from(firing);
        Ok(())
    }

    fn step_prepared(&mut self, reward: f64, end: Transition, rng: &mut impl Rng) -> FqlStep {
        let v_next = if end == Transition::Terminated {
            0.0
        } else {
            self.value_of(&self.next)
        };
        let delta = reward + self.config.gamma * v_next - self.q_sa;
        let bd = self.config.beta * delta;
        let m = self.m;
        for &i in &self.active {
            let (q, e) = (&mut self.q[i * m..(i + 1) * m], &self.e[i * m..(i + 1) * m]);
            for (qv, ev) in q.iter_mut().zip(e) {
                *qv += bd * ev;
            }
        }
        if end != Transition::Continue {
            self.in_episode = false;
            return FqlStep {
                delta,
                action: None,
            };
        }
        std::mem::swap(&mut self.cur, &mut self.next);
        FqlStep {
            delta,
            action: Some(self.choose(rng)),
        }
    }

    pub(super) fn update_traces(&mut self) {
        let m = self.m;
        let decay = self.config.gamma * self.config.lambda;
        let cutoff = self.config.trace_cutoff;
        let mut k = 0;
        while k < self.active.len() {
            let i = self.active[k];
            let row = &mut self.e[i * m..(i + 1) * m];
            let mut peak: f64 = 0.0;
            for ev in row.iter_mut() {
                *ev *= decay;
                peak = peak.max(ev.abs());
            }
            if peak < cutoff {
                row.fill(0.0);
                self.in_active[i] = false;
                self.active.swap_remove(k);
            } else {
                k += 1;
            }
        }
        for (k, (i, p)) in self.cur.iter().enumerate() {
            let j = self.chosen[k];
            let row = &mut self.e[i * m..(i + 1) * m];
            match self.config.trace {
                TraceKind::Accumulating => row[j] += p,
                TraceKind::Replacing => {
                    let keep = row[j].max(p);
                    row.fill(0.0);
                    row[j] = keep;
                }
            }
            if !self.in_active[i] {
                self.in_active[i] = true;
                self.active.push(i);
            }
        }
    }

    /// Close an episode: count it and decay epsilon (epsilon-greedy only).
    pub fn end_episode(&mut self) {
        self.episodes += 1;
        self.in_episode = false;
        if let Exploration::EpsilonGreedy { decay, min, .. } = self.config.exploration {
            self.epsilon = (self.epsilon * decay).max(min);
        }
    }
}
