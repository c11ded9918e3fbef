//! Choosing actions: the greedy read-outs and the exploring per-rule choice of a step.

use rand::Rng;

use super::{Exploration, Fql, FqlAction, FqlError, argmax};
use crate::partition::Firing;

impl Fql {
    /// The greedy action at `x` (no exploration, no learning); for vector actions the
    /// first dimension, see [`Self::greedy_vector`].
    pub fn greedy_action(&self, x: &[f64]) -> Result<FqlAction, FqlError> {
        let mut f = self.partition.firing_buffer();
        self.partition.fire(x, &mut f)?;
        let mut out = vec![0.0; self.dims];
        Ok(self.greedy_firing(&f, &mut out))
    }

    /// The greedy global action of a firing, written into `out` (one value per
    /// dimension, `out.len() >= n_dims`); returns its first dimension and vote.
    /// Allocates the vote buffer (not for a hot path).
    pub fn greedy_firing(&self, firing: &Firing, out: &mut [f64]) -> FqlAction {
        let mut votes = vec![0.0; self.m];
        let dims = self.dims;
        out[..dims].fill(0.0);
        for (i, p) in firing.iter() {
            let j = self.row_argmax(i);
            let a = &self.actions[(i * self.m + j) * dims..(i * self.m + j + 1) * dims];
            for (o, v) in out.iter_mut().zip(a) {
                *o += p * v;
            }
            votes[j] += p;
        }
        FqlAction {
            value: out[0],
            index: argmax(&votes),
        }
    }

    /// The greedy global action at `x`, one value per dimension.
    pub fn greedy_vector(&self, x: &[f64]) -> Result<Vec<f64>, FqlError> {
        let mut f = self.partition.firing_buffer();
        self.partition.fire(x, &mut f)?;
        let mut out = vec![0.0; self.dims];
        self.greedy_firing(&f, &mut out);
        Ok(out)
    }

    /// Per-rule choice on `cur`, global action, Q(x,a), then the trace update.
    pub(super) fn choose(&mut self, rng: &mut impl Rng) -> FqlAction {
        let m = self.m;
        let dims = self.dims;
        self.chosen.clear();
        self.votes.fill(0.0);
        self.global.fill(0.0);
        let mut q_sa = 0.0;
        for (i, p) in self.cur.iter() {
            let row = &self.q[i * m..(i + 1) * m];
            let j = match self.config.exploration {
                Exploration::EpsilonGreedy { .. } => {
                    if self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon {
                        rng.random_range(0..m)
                    } else {
                        argmax(row)
                    }
                }
                Exploration::Directed { theta, noise } => {
                    let visits = &self.visits[i * m..(i + 1) * m];
                    let mut best = (0, f64::NEG_INFINITY);
                    for (j, (&qv, &n)) in row.iter().zip(visits).enumerate() {
                        let u = if noise > 0.0 {
                            noise * rng.random::<f64>()
                        } else {
                            0.0
                        };
                        let score = qv + theta / n.exp() + u;
                        if score > best.1 {
                            best = (j, score);
                        }
                    }
                    best.0
                }
            };
            self.chosen.push(j);
            self.visits[i * m + j] += 1.0;
            let a = &self.actions[(i * m + j) * dims..(i * m + j + 1) * dims];
            for (g, v) in self.global.iter_mut().zip(a) {
                *g += p * v;
            }
            q_sa += p * row[j];
            self.votes[j] += p;
        }
        self.q_sa = q_sa;
        self.update_traces();
        FqlAction {
            value: self.global[0],
            index: argmax(&self.votes),
        }
    }
}
