//! Building a [`FuzzyEngine`]: checks, name binding and precomputed integration samples.

use super::defuzzifier::{Defuzzifier, WeightedKind};
use super::engine::{FIRING_THRESHOLD, FuzzyEngine, MAX_TABLE, OutputState, Table};
use super::engine_def::EngineDef;
use super::error::FuzzyError;
use super::hedge::Hedge;
use super::norm::TNorm;
use super::term::{Term, TermKind};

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
        // the last variable of a name wins, as in fuzzylite's name dict
        let lookup = |n: &str| names.iter().rposition(|m| m == n);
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
}
