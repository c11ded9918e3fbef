//! [`FuzzyEngine`]: a compiled [`EngineDef`] that evaluates without allocating.
//!
//! One evaluation (`process`) does what fuzzylite's `Engine.process` does: clear the
//! outputs' fuzzy sets, activate each enabled rule block in order (a rule fires when its
//! degree exceeds the firing threshold: above 0 by default, as in pyfuzzylite 8), then
//! defuzzify each output in order (no rule fired -> lock-previous, then the default,
//! NaN unless set; lock-range clamps). Output values written by earlier outputs are
//! visible to later `Function` terms of the same evaluation, as in fuzzylite.
//!
//! Speed: what depends only on the engine is precomputed when it is built — the
//! integration midpoints and, for outputs whose terms depend only on `x`, every term's
//! membership at every midpoint with the index range where it is non-zero. Integration
//! then only combines precomputed samples, over the support of the fired terms.

use super::activation::Activation;

use super::engine_def::EngineDef;

use super::hedge::Hedge;
use super::norm::{SNorm, TNorm};
use super::rule::{Antecedent, VariableRef};

/// Degree above which a rule fires by default: any positive degree, as pyfuzzylite 8
/// (`triggered = activation_degree > 0`), the reference for results.
pub const FIRING_THRESHOLD: f64 = 0.0;

/// Degree above which the fuzzylite 6 C++ engine fires a rule (its `Op::isGt` with
/// `macheps` 1e-6); only for like-for-like comparisons with that binary.
pub const FUZZYLITE6_FIRING_THRESHOLD: f64 = 1e-6;

/// Most midpoint samples precomputed per output (terms x resolution), 8 MiB of f64.
pub(super) const MAX_TABLE: usize = 1 << 20;

/// The kind of engine, inferred as fuzzylite does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineType {
    /// Integral defuzzifiers, implication not (only) AlgebraicProduct.
    Mamdani,
    /// Integral defuzzifiers, AlgebraicProduct implication everywhere.
    Larsen,
    /// Weighted defuzzifiers, Constant/Linear/Function terms.
    TakagiSugeno,
    /// Weighted defuzzifiers, monotonic terms.
    Tsukamoto,
    /// Weighted defuzzifiers, other terms.
    InverseTsukamoto,
    /// Outputs of different kinds.
    Hybrid,
    /// Something is missing (e.g. a defuzzifier).
    Unknown,
}

/// One activated term in an output's fuzzy set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivatedTerm {
    /// Term index in the output.
    pub term: usize,
    /// Rule block whose implication applies.
    pub block: usize,
    /// Activation degree (after consequent hedges; NaN -> 0, +inf -> 1).
    pub degree: f64,
}

#[derive(Debug)]
pub(super) struct Table {
    /// `samples[t * res + i]` = membership of term `t` at midpoint `i`.
    pub(super) samples: Vec<f64>,
    /// Per term, `[lo, hi)` of midpoints where the membership is non-zero.
    pub(super) support: Vec<(usize, usize)>,
}

#[derive(Debug)]
pub(super) struct OutputState {
    pub(super) activated: Vec<ActivatedTerm>,
    /// Per-term grouped degree, first-appearance order and flags (weighted and Max fast path).
    pub(super) group_degree: Vec<f64>,
    pub(super) group_seen: Vec<bool>,
    pub(super) group_order: Vec<usize>,
    /// Integration midpoints and scratch memberships (empty for weighted outputs).
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) table: Option<Table>,
    /// The implication shared by every block concluding on this output, if one.
    pub(super) implication: Option<TNorm>,
    /// Per term: how a weighted defuzzifier reads it (true = Tsukamoto inverse).
    pub(super) tsukamoto: Vec<bool>,
}

/// A built engine: set inputs, `process`, read outputs. Evaluation allocates nothing.
#[derive(Debug)]
pub struct FuzzyEngine {
    pub(super) def: EngineDef,
    pub(super) n_in: usize,
    /// Current values: inputs then outputs.
    pub(super) values: Vec<f64>,
    /// Per rule (all blocks, flattened): degree and whether it fired.
    pub(super) rule_degree: Vec<f64>,
    pub(super) rule_fired: Vec<bool>,
    pub(super) block_start: Vec<usize>,
    pub(super) outputs: Vec<OutputState>,
    pub(super) order: Vec<(f64, usize)>,
    pub(super) threshold: f64,
    /// Memberships of every input term at the current inputs (computed once per process:
    /// inputs do not change while rules are activated).
    pub(super) mu: Vec<f64>,
    pub(super) mu_start: Vec<usize>,
}

#[inline(always)]
pub(super) fn activated_degree(d: f64) -> f64 {
    // fuzzylite's Activated.degree: nan -> 0, -inf -> 0, +inf -> 1
    if d.is_nan() || d == f64::NEG_INFINITY {
        0.0
    } else if d == f64::INFINITY {
        1.0
    } else {
        d
    }
}

fn hedge_chain(hedges: &[Hedge], mut x: f64) -> f64 {
    for h in hedges.iter().rev() {
        x = h.hedge(x);
    }
    x
}

/// Two degrees of one term combined by the output's aggregation (summed without one),
/// as fuzzylite groups an output's activated terms.
#[inline]
pub(super) fn aggregate(prev: f64, degree: f64, aggregation: Option<&SNorm>) -> f64 {
    activated_degree(match aggregation {
        Some(s) => s.compute(prev, degree),
        None => prev + degree,
    })
}

/// Grouped degree of `term` in an output's fuzzy set: aggregation (or sum) over its entries.
pub(super) fn grouped(
    activated: &[ActivatedTerm],
    term: usize,
    aggregation: Option<&SNorm>,
) -> f64 {
    let mut acc: Option<f64> = None;
    for a in activated.iter().filter(|a| a.term == term) {
        acc = Some(match acc {
            None => a.degree,
            Some(prev) => aggregate(prev, a.degree, aggregation),
        });
    }
    acc.unwrap_or(0.0)
}

impl FuzzyEngine {
    /// The definition this engine was built from (formulas bound).
    pub fn def(&self) -> &EngineDef {
        &self.def
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_in
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.def.outputs.len()
    }

    /// Index of the input called `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.def.input_index(name)
    }

    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.def.output_index(name)
    }

    /// Change the firing threshold (default [`FIRING_THRESHOLD`], any positive degree);
    /// [`FUZZYLITE6_FIRING_THRESHOLD`] drops degrees <= 1e-6 as fuzzylite 6 C++ does.
    pub fn set_firing_threshold(&mut self, threshold: f64) {
        self.threshold = threshold;
    }

    /// Set input `i` (clamped to its range if lock-range). Panics if `i` is out of range.
    #[inline]
    pub fn set_input(&mut self, i: usize, value: f64) {
        let v = &self.def.inputs[i];
        self.values[i] = if v.lock_range {
            value.max(v.minimum).min(v.maximum)
        } else {
            value
        };
    }

    /// Set every input from `inputs` (extra values ignored).
    pub fn set_inputs(&mut self, inputs: &[f64]) {
        for (i, &v) in inputs.iter().take(self.n_in).enumerate() {
            self.set_input(i, v);
        }
    }

    /// Current value of input `i` (after lock-range).
    pub fn input(&self, i: usize) -> f64 {
        self.values[i]
    }

    /// Value of output `o` from the last `process` (NaN before).
    pub fn output(&self, o: usize) -> f64 {
        self.values[self.n_in + o]
    }

    /// All output values from the last `process`.
    pub fn outputs(&self) -> &[f64] {
        &self.values[self.n_in..]
    }

    /// Forget inputs, outputs and previous values (as fuzzylite's `restart`).
    pub fn restart(&mut self) {
        self.values.iter_mut().for_each(|v| *v = f64::NAN);
        for o in &mut self.outputs {
            o.activated.clear();
        }
        self.rule_degree.iter_mut().for_each(|d| *d = 0.0);
        self.rule_fired.iter_mut().for_each(|f| *f = false);
    }

    /// Set inputs, process, and copy outputs into `out` (up to its length).
    pub fn evaluate(&mut self, inputs: &[f64], out: &mut [f64]) {
        self.set_inputs(inputs);
        self.process();
        for (dst, src) in out.iter_mut().zip(self.outputs()) {
            *dst = *src;
        }
    }

    /// Run one inference with the current inputs.
    pub fn process(&mut self) {
        for o in &mut self.outputs {
            o.activated.clear();
        }
        for (i, v) in self.def.inputs.iter().enumerate() {
            let x = self.values[i];
            let mu = &mut self.mu[self.mu_start[i]..self.mu_start[i] + v.terms.len()];
            for (m, t) in mu.iter_mut().zip(&v.terms) {
                *m = t.membership(x, &self.values, self.n_in);
            }
        }
        for b in 0..self.def.blocks.len() {
            if self.def.blocks[b].enabled {
                self.activate_block(b);
            }
        }
        for o in 0..self.outputs.len() {
            self.defuzzify(o);
        }
    }

    fn antecedent_degree(&self, node: &Antecedent, b: usize) -> f64 {
        match node {
            Antecedent::Proposition {
                variable,
                hedges,
                term,
            } => {
                let enabled = match *variable {
                    VariableRef::Input(i) => self.def.inputs[i].enabled,
                    VariableRef::Output(o) => self.def.outputs[o].enabled,
                };
                if !enabled {
                    return 0.0;
                }
                let Some(t) = *term else {
                    // last hedge is `any`
                    return hedge_chain(hedges, f64::NAN);
                };
                let mu = match *variable {
                    VariableRef::Input(i) => self.mu[self.mu_start[i] + t],
                    VariableRef::Output(o) => grouped(
                        &self.outputs[o].activated,
                        t,
                        self.def.outputs[o].aggregation.as_ref(),
                    ),
                };
                hedge_chain(hedges, mu)
            }
            Antecedent::And(l, r) => {
                let (a, c) = (self.antecedent_degree(l, b), self.antecedent_degree(r, b));
                match &self.def.blocks[b].conjunction {
                    Some(t) => t.compute(a, c),
                    None => f64::NAN,
                }
            }
            Antecedent::Or(l, r) => {
                let (a, c) = (self.antecedent_degree(l, b), self.antecedent_degree(r, b));
                match &self.def.blocks[b].disjunction {
                    Some(s) => s.compute(a, c),
                    None => f64::NAN,
                }
            }
        }
    }

    #[inline]
    fn rule_degree_of(&self, b: usize, r: usize) -> f64 {
        let rule = &self.def.blocks[b].rules[r];
        rule.weight * self.antecedent_degree(&rule.antecedent, b)
    }

    #[inline]
    fn trigger(&mut self, b: usize, r: usize) {
        let k = self.block_start[b] + r;
        let rule = &self.def.blocks[b].rules[r];
        if !rule.enabled {
            return;
        }
        self.rule_fired[k] = true;
        let mut degree = self.rule_degree[k];
        for c in &rule.conclusions {
            if !self.def.outputs[c.output].enabled {
                continue;
            }
            // fuzzylite applies conclusion hedges cumulatively to the running degree
            degree = hedge_chain(&c.hedges, degree);
            self.outputs[c.output].activated.push(ActivatedTerm {
                term: c.term,
                block: b,
                degree: activated_degree(degree),
            });
        }
    }

    /// Compute (and store) the degree of rule `r` of block `b`.
    #[inline]
    fn compute_degree(&mut self, b: usize, r: usize) -> f64 {
        let d = self.rule_degree_of(b, r);
        self.rule_degree[self.block_start[b] + r] = d;
        d
    }

    fn activate_block(&mut self, b: usize) {
        let start = self.block_start[b];
        let n = self.def.blocks[b].rules.len();
        let threshold = self.threshold;
        for r in 0..n {
            self.rule_degree[start + r] = 0.0;
            self.rule_fired[start + r] = false;
        }
        let Some(activation) = self.def.blocks[b].activation.clone() else {
            return;
        };
        // As in fuzzylite, sequential methods trigger each rule right after computing its
        // degree, so a later rule sees the conclusions of earlier ones (chained outputs).
        match activation {
            Activation::General => {
                for r in 0..n {
                    if self.compute_degree(b, r) > threshold {
                        self.trigger(b, r);
                    }
                }
            }
            Activation::Threshold {
                comparator,
                threshold: t,
            } => {
                for r in 0..n {
                    let d = self.compute_degree(b, r);
                    if d > threshold && comparator.holds(d, t) {
                        self.trigger(b, r);
                    }
                }
            }
            Activation::First {
                rules,
                threshold: t,
            }
            | Activation::Last {
                rules,
                threshold: t,
            } => {
                let first = matches!(activation, Activation::First { .. });
                let mut fired = 0;
                for j in 0..n {
                    let r = if first { j } else { n - 1 - j };
                    let d = self.compute_degree(b, r);
                    if fired < rules && d > threshold && d >= t {
                        self.trigger(b, r);
                        fired += 1;
                    }
                }
            }
            Activation::Highest { rules } | Activation::Lowest { rules } => {
                let highest = matches!(activation, Activation::Highest { .. });
                self.order.clear();
                for r in 0..n {
                    let d = self.compute_degree(b, r);
                    if d > threshold {
                        self.order.push((d, r));
                    }
                }
                // heap order of fuzzylite: by degree, ties by rule index
                if highest {
                    self.order
                        .sort_unstable_by(|a, c| c.0.total_cmp(&a.0).then(a.1.cmp(&c.1)));
                } else {
                    self.order
                        .sort_unstable_by(|a, c| a.0.total_cmp(&c.0).then(a.1.cmp(&c.1)));
                }
                for j in 0..rules.min(self.order.len()) {
                    let r = self.order[j].1;
                    self.trigger(b, r);
                }
            }
            Activation::Proportional => {
                let mut sum = 0.0;
                for r in 0..n {
                    let d = self.compute_degree(b, r);
                    if d > threshold {
                        sum += d;
                    }
                }
                for r in 0..n {
                    let d = self.rule_degree[start + r];
                    if d > threshold {
                        self.rule_degree[start + r] = d / sum;
                        self.trigger(b, r);
                    }
                }
            }
        }
    }
}
