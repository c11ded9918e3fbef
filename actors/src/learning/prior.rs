//! Prior knowledge for FQL, the paper's point being that it cuts learning time:
//!
//! - **expert rules** ("if distance is far then forward"): a partial antecedent (one
//!   optional term per input) and an action; every rule of the grid that matches gets its
//!   q for that action raised;
//! - **demonstrations**: state-action pairs from a demonstrator; at each demonstrated
//!   state every firing rule's q for the demonstrated action is raised in proportion to
//!   its strength phi.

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
}
