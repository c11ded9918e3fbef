//! Prior knowledge for FQL, the paper's point being that it cuts learning time:
//!
//! - **expert rules** ("if distance is far then forward"): a partial antecedent (one
//!   optional term per input) and an action; every rule of the grid that matches gets its
//!   q for that action raised;
//! - **demonstrations**: state-action pairs from a demonstrator; at each demonstrated
//!   state every firing rule's q for the demonstrated action is raised in proportion to
//!   its strength phi;
//! - **vector demonstrations** (d-dimensional actions, e.g. a walk command `[vx, vtheta]`):
//!   every firing rule credits its candidate nearest to the demonstrated vector (distance
//!   scaled per dimension by the candidates' spread), and the credit is normalised per rule
//!   so a rule's prior is `bonus x` the share of its demonstrated weight that went to
//!   each candidate: a rule demonstrated 10,000 times gets no larger q than one shown 10
//!   times, only a surer one. (Raw sums made the long-active "human unknown" rule's q
//!   dwarf the return scale.)

use super::fql::{Fql, FqlError};
use super::partition::MAX_INPUTS;

/// The action a demonstrator took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DemoAction {
    /// Index into the rule's candidate actions (a discrete environment's action).
    Index(usize),
    /// A continuous action value; each rule credits its nearest candidate.
    Value(f64),
}

impl Fql {
    /// Apply an expert rule: for every rule whose term of input `d` equals
    /// `antecedent[d]` (or any term when `None`), add `bonus` to `q[rule, action]`.
    /// Returns how many rules matched.
    pub fn apply_expert_rule(
        &mut self,
        antecedent: &[Option<usize>],
        action: usize,
        bonus: f64,
    ) -> Result<usize, FqlError> {
        let n_in = self.partition.n_inputs();
        if antecedent.len() != n_in {
            return Err(FqlError::Index(format!(
                "expert rule has {} antecedents, the partition has {n_in} inputs",
                antecedent.len()
            )));
        }
        for (d, t) in antecedent.iter().enumerate() {
            let k = self.partition.inputs()[d].peaks.len();
            if let Some(t) = t
                && *t >= k
            {
                let name = &self.partition.inputs()[d].name;
                return Err(FqlError::Index(format!(
                    "expert rule: input '{name}' has terms 0..{k}, got {t}"
                )));
            }
        }
        if action >= self.m {
            return Err(FqlError::Index(format!(
                "expert rule: action {action} outside 0..{}",
                self.m
            )));
        }
        if !bonus.is_finite() {
            return Err(FqlError::Index(format!(
                "expert rule: bonus {bonus} is not finite"
            )));
        }
        let mut terms = [0usize; MAX_INPUTS];
        let mut matched = 0;
        for rule in 0..self.n_rules {
            self.partition.rule_terms(rule, &mut terms[..n_in]);
            if antecedent
                .iter()
                .zip(&terms[..n_in])
                .all(|(a, t)| a.is_none_or(|a| a == *t))
            {
                self.q[rule * self.m + action] += bonus;
                matched += 1;
            }
        }
        Ok(matched)
    }

    /// Learn from demonstrated `(state, action)` pairs: `q[i, j*] += bonus * phi_i(x)`
    /// where `j*` is the demonstrated action (or rule i's candidate nearest to it).
    pub fn apply_demonstrations<'a>(
        &mut self,
        pairs: impl IntoIterator<Item = (&'a [f64], DemoAction)>,
        bonus: f64,
    ) -> Result<usize, FqlError> {
        if !bonus.is_finite() {
            return Err(FqlError::Index(format!(
                "demonstration bonus {bonus} is not finite"
            )));
        }
        let mut firing = self.partition.firing_buffer();
        let mut count = 0;
        for (x, act) in pairs {
            self.partition.fire(x, &mut firing)?;
            for (i, p) in firing.iter() {
                let j = match act {
                    DemoAction::Index(j) if j < self.m => j,
                    DemoAction::Index(j) => {
                        return Err(FqlError::Index(format!(
                            "demonstrated action {j} outside 0..{}",
                            self.m
                        )));
                    }
                    DemoAction::Value(_) if self.dims != 1 => {
                        return Err(FqlError::Index(format!(
                            "a scalar demonstrated value for {}-dimensional actions; use apply_vector_demonstrations",
                            self.dims
                        )));
                    }
                    DemoAction::Value(v) => {
                        let cands = &self.actions[i * self.m..(i + 1) * self.m];
                        let mut best = 0;
                        for (j, c) in cands.iter().enumerate() {
                            if (c - v).abs() < (cands[best] - v).abs() {
                                best = j;
                            }
                        }
                        best
                    }
                };
                self.q[i * self.m + j] += bonus * p;
            }
            count += 1;
        }
        Ok(count)
    }

    /// The candidate of rule `i` nearest to `action` (per-dimension distance divided by
    /// `scale[d]`).
    fn nearest_candidate(&self, i: usize, action: &[f64], scale: &[f64]) -> usize {
        let (m, dims) = (self.m, self.dims);
        let mut best = (0, f64::INFINITY);
        for j in 0..m {
            let c = &self.actions[(i * m + j) * dims..(i * m + j + 1) * dims];
            let d2: f64 = c
                .iter()
                .zip(action)
                .zip(scale)
                .map(|((c, a), s)| ((c - a) / s).powi(2))
                .sum();
            if d2 < best.1 {
                best = (j, d2);
            }
        }
        best.0
    }

    /// Initialise q from demonstrated `(state, action vector)` pairs, normalised per rule:
    /// `q[i,j] += bonus * W[i,j] / sum_k W[i,k]` where `W[i,j]` sums phi_i over the
    /// pairs whose action is nearest to candidate j of rule i. Returns the pairs used.
    pub fn apply_vector_demonstrations<'a>(
        &mut self,
        pairs: impl IntoIterator<Item = (&'a [f64], &'a [f64])>,
        bonus: f64,
    ) -> Result<usize, FqlError> {
        if !bonus.is_finite() {
            return Err(FqlError::Index(format!(
                "demonstration bonus {bonus} is not finite"
            )));
        }
        let (m, dims) = (self.m, self.dims);
        // Per-dimension spread of all candidates, so m/s and rad/s weigh alike.
        let mut scale = vec![0.0; dims];
        for (d, s) in scale.iter_mut().enumerate() {
            let vals = self.actions.iter().skip(d).step_by(dims);
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
            *s = if hi > lo { hi - lo } else { 1.0 };
        }
        let mut w = vec![0.0; self.n_rules * m];
        let mut firing = self.partition.firing_buffer();
        let mut count = 0;
        for (x, a) in pairs {
            if a.len() != dims || a.iter().any(|v| !v.is_finite()) {
                return Err(FqlError::Index(format!(
                    "demonstrated action {a:?}: expected {dims} finite values"
                )));
            }
            self.partition.fire(x, &mut firing)?;
            for (i, p) in firing.iter() {
                let j = self.nearest_candidate(i, a, &scale);
                w[i * m + j] += p;
            }
            count += 1;
        }
        for i in 0..self.n_rules {
            let row = &w[i * m..(i + 1) * m];
            let total: f64 = row.iter().sum();
            if total > 0.0 {
                for (q, wv) in self.q[i * m..(i + 1) * m].iter_mut().zip(row) {
                    *q += bonus * wv / total;
                }
            }
        }
        Ok(count)
    }
}
