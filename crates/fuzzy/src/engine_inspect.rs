//! Introspection of a [`FuzzyEngine`] after `process`: rule degrees, fired rules,
//! normalised firing strengths (FQL's phi), activated output terms, engine type.

use super::defuzzifier::{Defuzzifier, WeightedKind};
use super::engine::{ActivatedTerm, EngineType, FuzzyEngine, grouped};
use super::norm::TNorm;
use super::term::TermKind;

impl FuzzyEngine {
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
