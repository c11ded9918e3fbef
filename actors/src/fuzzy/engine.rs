//! [`FuzzyEngine`]: a compiled [`EngineDef`] that evaluates without allocating.
//!
//! One evaluation (`process`) does what fuzzylite's `Engine.process` does: clear the
//! outputs' fuzzy sets, activate each enabled rule block in order (a rule fires when its
//! degree exceeds the firing threshold, 1e-6 as in fuzzylite's C++ `Op::isGt`), then
//! defuzzify each output in order (no rule fired -> lock-previous, then the default,
//! NaN unless set; lock-range clamps). Output values written by earlier outputs are
//! visible to later `Function` terms of the same evaluation, as in fuzzylite.
//!
//! Speed: what depends only on the engine is precomputed when it is built — the
//! integration midpoints and, for outputs whose terms depend only on `x`, every term's
//! membership at every midpoint with the index range where it is non-zero. Integration
//! then only combines precomputed samples, over the support of the fired terms.

use super::activation::Activation;
use super::defuzzifier::{self, Defuzzifier, WeightedKind};
use super::engine_def::EngineDef;
use super::error::FuzzyError;
use super::hedge::Hedge;
use super::norm::{SNorm, TNorm, np_max};
use super::rule::{Antecedent, VariableRef};
use super::term::{Term, TermKind};

/// Degree above which a rule fires (fuzzylite's `macheps`).
pub const FIRING_THRESHOLD: f64 = 1e-6;

/// Most midpoint samples precomputed per output (terms x resolution), 8 MiB of f64.
const MAX_TABLE: usize = 1 << 20;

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
struct Table {
    /// `samples[t * res + i]` = membership of term `t` at midpoint `i`.
    samples: Vec<f64>,
    /// Per term, `[lo, hi)` of midpoints where the membership is non-zero.
    support: Vec<(usize, usize)>,
}

#[derive(Debug)]
struct OutputState {
    activated: Vec<ActivatedTerm>,
    /// Per-term grouped degree, first-appearance order and flags (weighted and Max fast path).
    group_degree: Vec<f64>,
    group_seen: Vec<bool>,
    group_order: Vec<usize>,
    /// Integration midpoints and scratch memberships (empty for weighted outputs).
    x: Vec<f64>,
    y: Vec<f64>,
    table: Option<Table>,
    /// The implication shared by every block concluding on this output, if one.
    implication: Option<TNorm>,
    /// Per term: how a weighted defuzzifier reads it (true = Tsukamoto inverse).
    tsukamoto: Vec<bool>,
}

/// A built engine: set inputs, `process`, read outputs. Evaluation allocates nothing.
#[derive(Debug)]
pub struct FuzzyEngine {
    def: EngineDef,
    n_in: usize,
    /// Current values: inputs then outputs.
    values: Vec<f64>,
    /// Per rule (all blocks, flattened): degree and whether it fired.
    rule_degree: Vec<f64>,
    rule_fired: Vec<bool>,
    block_start: Vec<usize>,
    outputs: Vec<OutputState>,
    order: Vec<(f64, usize)>,
    threshold: f64,
    /// Memberships of every input term at the current inputs (computed once per process:
    /// inputs do not change while rules are activated).
    mu: Vec<f64>,
    mu_start: Vec<usize>,
}

#[inline(always)]
fn activated_degree(d: f64) -> f64 {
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

/// Grouped degree of `term` in an output's fuzzy set: aggregation (or sum) over its entries.
fn grouped(activated: &[ActivatedTerm], term: usize, aggregation: Option<&SNorm>) -> f64 {
    let mut acc: Option<f64> = None;
    for a in activated.iter().filter(|a| a.term == term) {
        acc = Some(match acc {
            None => a.degree,
            Some(prev) => activated_degree(match aggregation {
                Some(s) => s.compute(prev, a.degree),
                None => prev + a.degree,
            }),
        });
    }
    acc.unwrap_or(0.0)
}

/// Centroid sums `(sum x y, sum y)` over `x` (midpoints `lo..lo + x.len()`, the union
/// of the groups' supports) of the aggregated set `y = max_g T(d_g, m_g)`, in few passes:
/// the widest group writes `y` over its support (the rest of the range is zeroed), the
/// others take the maximum over their supports, and the last one is fused with the sums
/// over the whole range (zeros outside its support leave the maximum unchanged).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn max_centroid(
    x: &[f64],
    y: &mut [f64],
    table: &Table,
    res: usize,
    lo: usize,
    groups: &[usize],
    degree: &[f64],
    imp: impl Fn(f64, f64) -> f64,
) -> (f64, f64) {
    let n = x.len();
    let samples = &table.samples;
    let y = &mut y[..n];
    let width = |t: usize| table.support[t].1.saturating_sub(table.support[t].0);
    let Some(widest) = (0..groups.len()).max_by_key(|&g| width(groups[g])) else {
        return (0.0, 0.0);
    };
    let last = if groups.len() == 1 {
        widest
    } else if widest == groups.len() - 1 {
        groups.len() - 2
    } else {
        groups.len() - 1
    };
    if groups.len() == 1 {
        y.iter_mut().for_each(|v| *v = 0.0);
    } else {
        let t = groups[widest];
        let (l, h) = table.support[t];
        let (l, h) = (l.max(lo) - lo, h.min(lo + n).max(lo) - lo);
        y[..l].iter_mut().for_each(|v| *v = 0.0);
        y[h..].iter_mut().for_each(|v| *v = 0.0);
        let d = degree[t];
        for (yv, m) in y[l..h]
            .iter_mut()
            .zip(&samples[t * res + lo + l..t * res + lo + h])
        {
            *yv = imp(d, *m);
        }
        for (g, &t) in groups.iter().enumerate() {
            if g == widest || g == last {
                continue;
            }
            let (l, h) = table.support[t];
            let d = degree[t];
            for (yv, m) in y[l - lo..h - lo]
                .iter_mut()
                .zip(&samples[t * res + l..t * res + h])
            {
                let v = imp(d, *m);
                *yv = if v > *yv { v } else { *yv };
            }
        }
    }
    // the last group fused with the sums over its support, plain sums elsewhere
    let t = groups[last];
    let d = degree[t];
    let (l, h) = table.support[t];
    let (l, h) = (l.max(lo) - lo, h.min(lo + n).max(lo) - lo);
    let mut sxy = [0.0f64; 8];
    let mut sy = [0.0f64; 8];
    let plain = |xs: &[f64], ys: &[f64], sxy: &mut [f64; 8], sy: &mut [f64; 8]| {
        let xc = xs.chunks_exact(8);
        let yc = ys.chunks_exact(8);
        let (xr, yr) = (xc.remainder(), yc.remainder());
        for (xs, ys) in xc.zip(yc) {
            for k in 0..8 {
                sxy[k] += xs[k] * ys[k];
                sy[k] += ys[k];
            }
        }
        for (k, (xi, yi)) in xr.iter().zip(yr).enumerate() {
            sxy[k] += xi * yi;
            sy[k] += yi;
        }
    };
    plain(&x[..l], &y[..l], &mut sxy, &mut sy);
    plain(&x[h..], &y[h..], &mut sxy, &mut sy);
    let r = &samples[t * res + lo + l..t * res + lo + h];
    let (x, y) = (&x[l..h], &y[l..h]);
    let xc = x.chunks_exact(8);
    let yc = y.chunks_exact(8);
    let rc = r.chunks_exact(8);
    let (xr, yr, rr) = (xc.remainder(), yc.remainder(), rc.remainder());
    for ((xs, ys), ms) in xc.zip(yc).zip(rc) {
        for k in 0..8 {
            let v = imp(d, ms[k]);
            let yv = if v > ys[k] { v } else { ys[k] };
            sxy[k] += xs[k] * yv;
            sy[k] += yv;
        }
    }
    for (k, ((xi, yi), m)) in xr.iter().zip(yr).zip(rr).enumerate() {
        let v = imp(d, *m);
        let yv = if v > *yi { v } else { *yi };
        sxy[k] += xi * yv;
        sy[k] += yv;
    }
    let fold = |a: [f64; 8]| ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
    (fold(sxy), fold(sy))
}

impl FuzzyEngine {
    /// Compile `def`. Checks that every operator the rules need exists, that formulas and
    /// Linear terms refer to existing variables, and precomputes the integration samples.
    pub fn new(def: EngineDef) -> Result<Self, FuzzyError> {
        let mut def = def;
        let n_in = def.inputs.len();
        let names: Vec<String> = def
            .inputs
            .iter()
            .map(|v| v.name.clone())
            .chain(def.outputs.iter().map(|v| v.name.clone()))
            .collect();
        let lookup = |n: &str| names.iter().position(|m| m == n);
        let bind_terms = |terms: &mut [Term], var: &str| -> Result<(), FuzzyError> {
            for t in terms {
                let tname = t.name.clone();
                match &mut t.kind {
                    TermKind::Function { expr } => expr.bind(lookup).map_err(|e| {
                        FuzzyError::new(format!("term '{var}.{tname}': {}", e.message))
                    })?,
                    TermKind::Linear { coefficients }
                        if coefficients.len() != n_in && coefficients.len() != n_in + 1 =>
                    {
                        return Err(FuzzyError::new(format!(
                            "Linear term '{var}.{tname}' has {} coefficients; expected {n_in} (one per input) or {} (plus a constant)",
                            coefficients.len(),
                            n_in + 1
                        )));
                    }
                    _ => {}
                }
            }
            Ok(())
        };
        for v in &mut def.inputs {
            let name = v.name.clone();
            bind_terms(&mut v.terms, &name)?;
        }
        for v in &mut def.outputs {
            let name = v.name.clone();
            bind_terms(&mut v.terms, &name)?;
        }
        for h in &mut def.hedges {
            if let Hedge::Function { name, expr } = h {
                let n = name.clone();
                expr.bind(|_| None).map_err(|e| {
                    FuzzyError::new(format!(
                        "hedge '{n}': {} (a hedge may only use x)",
                        e.message
                    ))
                })?;
            }
        }

        // Operators the rules need.
        let mut conclusions_per_output = vec![0usize; def.outputs.len()];
        let mut implications: Vec<Vec<Option<TNorm>>> = vec![Vec::new(); def.outputs.len()];
        for (b, block) in def.blocks.iter().enumerate() {
            let label = if block.name.is_empty() {
                format!("#{}", b + 1)
            } else {
                format!("'{}'", block.name)
            };
            if block.enabled && block.activation.is_none() && !block.rules.is_empty() {
                return Err(FuzzyError::new(format!(
                    "rule block {label} has no activation method; add e.g. 'activation: General'"
                )));
            }
            for rule in &block.rules {
                if rule.antecedent.uses_and() && block.conjunction.is_none() {
                    return Err(FuzzyError::new(format!(
                        "rule block {label} has no conjunction but rule '{}' uses 'and'; set e.g. 'conjunction: Minimum'",
                        rule.text
                    )));
                }
                if rule.antecedent.uses_or() && block.disjunction.is_none() {
                    return Err(FuzzyError::new(format!(
                        "rule block {label} has no disjunction but rule '{}' uses 'or'; set e.g. 'disjunction: Maximum'",
                        rule.text
                    )));
                }
                for c in &rule.conclusions {
                    let out = def
                        .outputs
                        .get(c.output)
                        .ok_or_else(|| FuzzyError::new("conclusion refers to a missing output"))?;
                    if c.term >= out.terms.len() {
                        return Err(FuzzyError::new(format!(
                            "conclusion refers to a missing term of '{}'",
                            out.name
                        )));
                    }
                    conclusions_per_output[c.output] += 1;
                    let integral = out.defuzzifier.is_some_and(|d| d.is_integral());
                    if integral && block.implication.is_none() {
                        return Err(FuzzyError::new(format!(
                            "rule block {label} has no implication but output '{}' uses an integral defuzzifier; set e.g. 'implication: Minimum'",
                            out.name
                        )));
                    }
                    if !implications[c.output].contains(&block.implication) {
                        implications[c.output].push(block.implication.clone());
                    }
                }
            }
        }

        let mut outputs = Vec::with_capacity(def.outputs.len());
        for (o, var) in def.outputs.iter().enumerate() {
            let Some(defuzz) = var.defuzzifier else {
                return Err(FuzzyError::new(format!(
                    "output '{}' has no defuzzifier; set e.g. 'defuzzifier: Centroid'",
                    var.name
                )));
            };
            if defuzz.is_integral() && var.aggregation.is_none() && conclusions_per_output[o] > 0 {
                return Err(FuzzyError::new(format!(
                    "output '{}' uses {} but has no aggregation; set e.g. 'aggregation: Maximum'",
                    var.name,
                    defuzz.name()
                )));
            }
            let n_terms = var.terms.len();
            let (mut x, mut y, mut table) = (Vec::new(), Vec::new(), None);
            if let Some(res) = defuzz.resolution() {
                let dx = (var.maximum - var.minimum) / res as f64;
                x = (0..res)
                    .map(|i| var.minimum + (i as f64 + 0.5) * dx)
                    .collect();
                y = vec![0.0; res];
                let static_terms = var.terms.iter().all(|t| !t.depends_on_engine());
                if static_terms && n_terms * res <= MAX_TABLE {
                    let mut samples = Vec::with_capacity(n_terms * res);
                    let mut support = Vec::with_capacity(n_terms);
                    for t in &var.terms {
                        let start = samples.len();
                        samples.extend(x.iter().map(|&xi| t.membership(xi, &[], n_in)));
                        let row = &samples[start..];
                        let lo = row.iter().position(|v| *v != 0.0).unwrap_or(0);
                        let hi = row.iter().rposition(|v| *v != 0.0).map_or(0, |i| i + 1);
                        support.push((lo, hi.max(lo)));
                    }
                    // The fast path assumes finite memberships in [0, 1], where skipping
                    // zeros and using f64::max/min is exact.
                    if samples.iter().all(|v| (0.0..=1.0).contains(v)) {
                        table = Some(Table { samples, support });
                    }
                }
            }
            let implication = match implications[o].as_slice() {
                [one] => one.clone(),
                _ => None,
            };
            let tsukamoto =
                var.terms
                    .iter()
                    .map(|t| match defuzz {
                        Defuzzifier::WeightedAverage { kind }
                        | Defuzzifier::WeightedSum { kind } => match kind {
                            WeightedKind::Tsukamoto => true,
                            WeightedKind::TakagiSugeno => false,
                            WeightedKind::Automatic => {
                                !matches!(
                                    t.kind,
                                    TermKind::Constant { .. }
                                        | TermKind::Linear { .. }
                                        | TermKind::Function { .. }
                                ) && t.is_monotonic()
                            }
                        },
                        _ => false,
                    })
                    .collect();
            outputs.push(OutputState {
                activated: Vec::with_capacity(conclusions_per_output[o]),
                group_degree: vec![0.0; n_terms],
                group_seen: vec![false; n_terms],
                group_order: Vec::with_capacity(n_terms),
                x,
                y,
                table,
                implication,
                tsukamoto,
            });
        }
        let mut block_start = Vec::with_capacity(def.blocks.len() + 1);
        let mut n_rules = 0;
        for b in &def.blocks {
            block_start.push(n_rules);
            n_rules += b.rules.len();
        }
        block_start.push(n_rules);
        let max_block = def.blocks.iter().map(|b| b.rules.len()).max().unwrap_or(0);
        let n_values = n_in + def.outputs.len();
        let mut mu_start = Vec::with_capacity(n_in);
        let mut mu_len = 0;
        for v in &def.inputs {
            mu_start.push(mu_len);
            mu_len += v.terms.len();
        }
        Ok(Self {
            def,
            n_in,
            values: vec![f64::NAN; n_values],
            rule_degree: vec![0.0; n_rules],
            rule_fired: vec![false; n_rules],
            block_start,
            outputs,
            order: Vec::with_capacity(max_block),
            threshold: FIRING_THRESHOLD,
            mu: vec![0.0; mu_len],
            mu_start,
        })
    }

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

    /// Change the firing threshold (default [`FIRING_THRESHOLD`]); `0.0` fires every
    /// rule with a positive degree, as pyfuzzylite does.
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

    fn rule_degree_of(&self, b: usize, r: usize) -> f64 {
        let rule = &self.def.blocks[b].rules[r];
        rule.weight * self.antecedent_degree(&rule.antecedent, b)
    }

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

    fn defuzzify(&mut self, o: usize) {
        let var = &self.def.outputs[o];
        if !var.enabled {
            return;
        }
        let Some(defuzz) = var.defuzzifier else {
            return;
        };
        let raw = if defuzz.is_integral() {
            self.integrate(o, &defuzz)
        } else {
            self.weighted(o, &defuzz)
        };
        let var = &self.def.outputs[o];
        let previous = self.values[self.n_in + o];
        let mut v = raw;
        if var.lock_previous && v.is_nan() {
            v = previous;
        }
        if v.is_nan() && !var.default_value.is_nan() {
            v = var.default_value;
        }
        if var.lock_range {
            v = v.max(var.minimum).min(var.maximum);
        }
        self.values[self.n_in + o] = v;
    }

    fn group(&mut self, o: usize) {
        let aggregation = self.def.outputs[o].aggregation.as_ref();
        let st = &mut self.outputs[o];
        for &t in &st.group_order {
            st.group_seen[t] = false;
        }
        st.group_order.clear();
        for a in &st.activated {
            if !st.group_seen[a.term] {
                st.group_seen[a.term] = true;
                st.group_order.push(a.term);
                st.group_degree[a.term] = a.degree;
            } else {
                let prev = st.group_degree[a.term];
                st.group_degree[a.term] = activated_degree(match aggregation {
                    Some(s) => s.compute(prev, a.degree),
                    None => prev + a.degree,
                });
            }
        }
    }

    fn weighted(&mut self, o: usize, defuzz: &Defuzzifier) -> f64 {
        if self.outputs[o].activated.is_empty() {
            return f64::NAN;
        }
        self.group(o);
        let var = &self.def.outputs[o];
        let st = &self.outputs[o];
        let (mut ws, mut w) = (0.0, 0.0);
        for &t in &st.group_order {
            let d = st.group_degree[t];
            let term = &var.terms[t];
            let z = if st.tsukamoto[t] {
                term.tsukamoto(d)
            } else {
                term.membership(d, &self.values, self.n_in)
            };
            ws += d * z;
            w += d;
        }
        let avg = ws / w;
        match defuzz {
            Defuzzifier::WeightedSum { .. } => avg * w,
            _ => avg,
        }
    }

    fn integrate(&mut self, o: usize, defuzz: &Defuzzifier) -> f64 {
        if self.outputs[o].activated.is_empty() {
            return f64::NAN;
        }
        let builtin_agg = self.def.outputs[o]
            .aggregation
            .as_ref()
            .is_some_and(|s| !matches!(s, SNorm::Function(_) | SNorm::Lambda(_)));
        let fast = builtin_agg
            && self.outputs[o].table.is_some()
            && self.outputs[o]
                .implication
                .as_ref()
                .is_some_and(|t| !matches!(t, TNorm::Function(_) | TNorm::Lambda(_)));
        let max_agg = matches!(self.def.outputs[o].aggregation, Some(SNorm::Maximum));
        if fast && max_agg {
            self.group(o);
        }
        let Self {
            def,
            outputs,
            values,
            n_in,
            ..
        } = self;
        let var = &def.outputs[o];
        let st = &mut outputs[o];
        let Some(agg) = var.aggregation.as_ref() else {
            return f64::NAN;
        };
        if fast {
            let (Some(table), Some(implication)) = (st.table.as_ref(), st.implication.as_ref())
            else {
                return f64::NAN;
            };
            let res = st.x.len();
            // the range to integrate: the union of the fired terms' supports (or everything)
            let (mut lo, mut hi) = (res, 0);
            if !matches!(defuzz, Defuzzifier::Bisector { .. }) {
                for a in &st.activated {
                    let (l, h) = table.support[a.term];
                    if l < h {
                        lo = lo.min(l);
                        hi = hi.max(h);
                    }
                }
                if lo >= hi {
                    return f64::NAN;
                }
            } else {
                (lo, hi) = (0, res);
            }
            if max_agg && matches!(defuzz, Defuzzifier::Centroid { .. }) {
                let (groups, degree) = (&st.group_order[..], &st.group_degree[..]);
                let (x, y) = (&st.x[lo..hi], &mut st.y[lo..hi]);
                let (sxy, sy) = match implication {
                    TNorm::Minimum => max_centroid(x, y, table, res, lo, groups, degree, |d, m| {
                        if d < m { d } else { m }
                    }),
                    TNorm::AlgebraicProduct => {
                        max_centroid(x, y, table, res, lo, groups, degree, |d, m| d * m)
                    }
                    imp => max_centroid(x, y, table, res, lo, groups, degree, |d, m| {
                        imp.compute(d, m)
                    }),
                };
                return sxy / sy;
            }
            st.y[lo..hi].iter_mut().for_each(|v| *v = 0.0);
            let y = &mut st.y;
            if max_agg {
                // max_r T(d_r, m) = T(max_r d_r, m) for any t-norm (monotone): group first
                for &t in &st.group_order {
                    let d = st.group_degree[t];
                    let (l, h) = table.support[t];
                    let row = &table.samples[t * res + l..t * res + h];
                    let ys = &mut y[l..h];
                    match implication {
                        // plain comparisons compile to minpd/maxpd; samples are finite here
                        TNorm::Minimum => ys.iter_mut().zip(row).for_each(|(yv, m)| {
                            let t = if d < *m { d } else { *m };
                            *yv = if t > *yv { t } else { *yv };
                        }),
                        TNorm::AlgebraicProduct => ys.iter_mut().zip(row).for_each(|(yv, m)| {
                            let t = d * m;
                            *yv = if t > *yv { t } else { *yv };
                        }),
                        imp => ys
                            .iter_mut()
                            .zip(row)
                            .for_each(|(yv, m)| *yv = np_max(*yv, imp.compute(d, *m))),
                    }
                }
            } else {
                for a in &st.activated {
                    let (l, h) = table.support[a.term];
                    let row = &table.samples[a.term * res + l..a.term * res + h];
                    let d = a.degree;
                    y[l..h]
                        .iter_mut()
                        .zip(row)
                        .for_each(|(yv, m)| *yv = agg.compute(*yv, implication.compute(d, *m)));
                }
            }
            return defuzzifier::integral(defuzz, &st.x[lo..hi], &st.y[lo..hi]);
        }
        // General path: evaluate every fired term at every midpoint, in rule order.
        for (i, &xi) in st.x.iter().enumerate() {
            let mut yv = 0.0;
            for a in &st.activated {
                let m = var.terms[a.term].membership(xi, values, *n_in);
                let v = def.blocks[a.block]
                    .implication
                    .as_ref()
                    .map_or(f64::NAN, |t| t.compute(a.degree, m));
                yv = agg.compute(yv, v);
            }
            st.y[i] = yv;
        }
        defuzzifier::integral(defuzz, &st.x, &st.y)
    }

    // ---- introspection -------------------------------------------------------------

    /// Degrees of the rules of block `b` from the last `process` (weight included;
    /// Proportional activation stores the normalised degree of fired rules).
    pub fn rule_degrees(&self, b: usize) -> &[f64] {
        &self.rule_degree[self.block_start[b]..self.block_start[b + 1]]
    }

    /// Which rules of block `b` fired in the last `process`.
    pub fn rules_fired(&self, b: usize) -> &[bool] {
        &self.rule_fired[self.block_start[b]..self.block_start[b + 1]]
    }

    /// Normalised firing strengths of block `b`, `phi_r = alpha_r / sum(alpha)` over the
    /// fired rules (0 for rules that did not fire), written to `out` (length = rules).
    /// Returns `sum(alpha)`; all zeros when nothing fired.
    pub fn normalized_firing(&self, b: usize, out: &mut [f64]) -> f64 {
        let degrees = self.rule_degrees(b);
        let fired = self.rules_fired(b);
        let mut sum = 0.0;
        for (d, f) in degrees.iter().zip(fired) {
            if *f {
                sum += d;
            }
        }
        for ((dst, d), f) in out.iter_mut().zip(degrees).zip(fired) {
            *dst = if *f && sum > 0.0 { d / sum } else { 0.0 };
        }
        sum
    }

    /// The activated terms of output `o` from the last `process`, in firing order.
    pub fn activated(&self, o: usize) -> &[ActivatedTerm] {
        &self.outputs[o].activated
    }

    /// Grouped activation degree of term `t` of output `o` (aggregation over its entries).
    pub fn activation_degree(&self, o: usize, t: usize) -> f64 {
        grouped(
            &self.outputs[o].activated,
            t,
            self.def.outputs[o].aggregation.as_ref(),
        )
    }

    /// Membership of the aggregated (activated) fuzzy set of output `o` at `x`.
    pub fn aggregated_membership(&self, o: usize, x: f64) -> f64 {
        let var = &self.def.outputs[o];
        let mut y = 0.0;
        for a in &self.outputs[o].activated {
            let m = var.terms[a.term].membership(x, &self.values, self.n_in);
            let v = self.def.blocks[a.block]
                .implication
                .as_ref()
                .map_or(f64::NAN, |t| t.compute(a.degree, m));
            y = var
                .aggregation
                .as_ref()
                .map_or(f64::NAN, |s| s.compute(y, v));
        }
        y
    }

    /// Memberships of input `i`'s terms at its current value, written to `out`.
    pub fn fuzzify_input(&self, i: usize, out: &mut [f64]) {
        let x = self.values[i];
        for (dst, t) in out.iter_mut().zip(&self.def.inputs[i].terms) {
            *dst = t.membership(x, &self.values, self.n_in);
        }
    }

    /// The engine type, inferred as fuzzylite does.
    pub fn engine_type(&self) -> EngineType {
        let outs = &self.def.outputs;
        if outs.is_empty() {
            return EngineType::Unknown;
        }
        let integral = outs
            .iter()
            .all(|v| v.defuzzifier.is_some_and(|d| d.is_integral()));
        if integral {
            let larsen = !self.def.blocks.is_empty()
                && self
                    .def
                    .blocks
                    .iter()
                    .all(|b| b.implication == Some(TNorm::AlgebraicProduct));
            return if larsen {
                EngineType::Larsen
            } else {
                EngineType::Mamdani
            };
        }
        let weighted_kind = |v: &super::variable::OutputVariable| -> Option<WeightedKind> {
            match v.defuzzifier {
                Some(Defuzzifier::WeightedAverage { kind })
                | Some(Defuzzifier::WeightedSum { kind }) => {
                    if kind != WeightedKind::Automatic {
                        return Some(kind);
                    }
                    let ts = v.terms.iter().all(|t| {
                        matches!(
                            t.kind,
                            TermKind::Constant { .. }
                                | TermKind::Linear { .. }
                                | TermKind::Function { .. }
                        )
                    });
                    let tk = v.terms.iter().all(|t| t.is_monotonic());
                    Some(if ts {
                        WeightedKind::TakagiSugeno
                    } else if tk {
                        WeightedKind::Tsukamoto
                    } else {
                        WeightedKind::Automatic
                    })
                }
                _ => None,
            }
        };
        let kinds: Vec<Option<WeightedKind>> = outs.iter().map(weighted_kind).collect();
        if kinds.iter().all(|k| *k == Some(WeightedKind::TakagiSugeno)) {
            EngineType::TakagiSugeno
        } else if kinds.iter().all(|k| *k == Some(WeightedKind::Tsukamoto)) {
            EngineType::Tsukamoto
        } else if kinds.iter().all(|k| *k == Some(WeightedKind::Automatic)) {
            EngineType::InverseTsukamoto
        } else if outs.iter().all(|v| v.defuzzifier.is_some()) {
            EngineType::Hybrid
        } else {
            EngineType::Unknown
        }
    }
}
