//! FLL export: [`EngineDef`] -> text that [`parse_fll`] reads back to the same engine.
//!
//! Layout follows fuzzylite's `FllExporter`. Numbers are written with 3 decimals when
//! that is exact (as fuzzylite writes them) and otherwise in full, so a round trip
//! preserves every result.
//!
//! [`parse_fll`]: super::fll::parse_fll

use std::fmt::Write;

use super::engine_def::EngineDef;
use super::error::FuzzyError;
use super::hedge::Hedge;
use super::norm::{SNorm, TNorm};
use super::rule::{Antecedent, Rule, VariableRef};
use super::term::{Term, TermKind};

/// A number as FLL writes it (`nan`, `inf`, `-inf`, 3 decimals when exact, else in full).
pub fn fmt_number(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let three = format!("{v:.3}");
    if three.parse::<f64>().ok() == Some(v) {
        three
    } else {
        format!("{v}")
    }
}

fn tnorm(t: &Option<TNorm>) -> Result<String, FuzzyError> {
    TNorm::spec(t).map_err(|m| FuzzyError::new(format!("{m} (FLL)")))
}

fn snorm(s: &Option<SNorm>) -> Result<String, FuzzyError> {
    SNorm::spec(s).map_err(|m| FuzzyError::new(format!("{m} (FLL)")))
}

/// The parameter text of a term (after its kind) in FLL.
pub fn term_parameters(t: &Term) -> String {
    if let TermKind::Function { expr } = &t.kind {
        return expr.formula().to_string();
    }
    let mut p: Vec<String> = t.parameters().into_iter().map(fmt_number).collect();
    let heightless = matches!(t.kind, TermKind::Constant { .. } | TermKind::Linear { .. });
    if !heightless && t.height != 1.0 {
        p.push(fmt_number(t.height));
    }
    p.join(" ")
}

fn term_line(t: &Term) -> String {
    let p = term_parameters(t);
    if p.is_empty() {
        format!("  term: {} {}\n", t.name, t.kind_name())
    } else {
        format!("  term: {} {} {p}\n", t.name, t.kind_name())
    }
}

fn hedges_text(h: &[Hedge]) -> String {
    h.iter().map(|h| format!("{} ", h.name())).collect()
}

fn antecedent_text(def: &EngineDef, a: &Antecedent) -> String {
    match a {
        Antecedent::Proposition {
            variable,
            hedges,
            term,
        } => {
            let (name, tname) = match *variable {
                VariableRef::Input(i) => {
                    let v = &def.inputs[i];
                    (v.name.as_str(), term.map(|t| v.terms[t].name.as_str()))
                }
                VariableRef::Output(o) => {
                    let v = &def.outputs[o];
                    (v.name.as_str(), term.map(|t| v.terms[t].name.as_str()))
                }
            };
            let h = hedges_text(hedges);
            match tname {
                Some(t) => format!("{name} is {h}{t}"),
                None => format!("{name} is {}", h.trim_end()),
            }
        }
        Antecedent::And(l, r) => {
            let side = |x: &Antecedent, right: bool| {
                let s = antecedent_text(def, x);
                if matches!(x, Antecedent::Or(..)) || (right && matches!(x, Antecedent::And(..))) {
                    format!("({s})")
                } else {
                    s
                }
            };
            format!("{} and {}", side(l, false), side(r, true))
        }
        Antecedent::Or(l, r) => {
            let s = antecedent_text(def, r);
            let rs = if matches!(**r, Antecedent::Or(..)) {
                format!("({s})")
            } else {
                s
            };
            format!("{} or {rs}", antecedent_text(def, l))
        }
    }
}

/// The text of a rule, regenerated from its structure.
pub fn rule_text(def: &EngineDef, rule: &Rule) -> String {
    let mut s = format!("if {} then ", antecedent_text(def, &rule.antecedent));
    let cons: Vec<String> = rule
        .conclusions
        .iter()
        .map(|c| {
            let v = &def.outputs[c.output];
            format!(
                "{} is {}{}",
                v.name,
                hedges_text(&c.hedges),
                v.terms[c.term].name
            )
        })
        .collect();
    s += &cons.join(" and ");
    if rule.weight != 1.0 {
        s += &format!(" with {}", fmt_number(rule.weight));
    }
    s
}

/// Write `def` as FLL.
pub fn to_fll(def: &EngineDef) -> Result<String, FuzzyError> {
    if def
        .hedges
        .iter()
        .any(|h| matches!(h, Hedge::Function { .. } | Hedge::Lambda { .. }))
    {
        return Err(FuzzyError::new(
            "custom hedges cannot be written as FLL (fuzzylite has no syntax for them); use the TOML form",
        ));
    }
    let mut s = String::new();
    let _ = writeln!(s, "Engine: {}", def.name);
    if !def.description.is_empty() {
        let _ = writeln!(s, "  description: {}", def.description);
    }
    for v in &def.inputs {
        let _ = writeln!(s, "InputVariable: {}", v.name);
        if !v.description.is_empty() {
            let _ = writeln!(s, "  description: {}", v.description);
        }
        let _ = writeln!(s, "  enabled: {}", v.enabled);
        let _ = writeln!(
            s,
            "  range: {} {}",
            fmt_number(v.minimum),
            fmt_number(v.maximum)
        );
        let _ = writeln!(s, "  lock-range: {}", v.lock_range);
        for t in &v.terms {
            s += &term_line(t);
        }
    }
    for v in &def.outputs {
        let _ = writeln!(s, "OutputVariable: {}", v.name);
        if !v.description.is_empty() {
            let _ = writeln!(s, "  description: {}", v.description);
        }
        let _ = writeln!(s, "  enabled: {}", v.enabled);
        let _ = writeln!(
            s,
            "  range: {} {}",
            fmt_number(v.minimum),
            fmt_number(v.maximum)
        );
        let _ = writeln!(s, "  lock-range: {}", v.lock_range);
        let _ = writeln!(s, "  aggregation: {}", snorm(&v.aggregation)?);
        match &v.defuzzifier {
            None => {
                let _ = writeln!(s, "  defuzzifier: none");
            }
            Some(d) => {
                let p = d.parameters();
                let _ = if p.is_empty() {
                    writeln!(s, "  defuzzifier: {}", d.name())
                } else {
                    writeln!(s, "  defuzzifier: {} {p}", d.name())
                };
            }
        }
        let _ = writeln!(s, "  default: {}", fmt_number(v.default_value));
        let _ = writeln!(s, "  lock-previous: {}", v.lock_previous);
        for t in &v.terms {
            s += &term_line(t);
        }
    }
    for b in &def.blocks {
        let _ = if b.name.is_empty() {
            writeln!(s, "RuleBlock:")
        } else {
            writeln!(s, "RuleBlock: {}", b.name)
        };
        if !b.description.is_empty() {
            let _ = writeln!(s, "  description: {}", b.description);
        }
        let _ = writeln!(s, "  enabled: {}", b.enabled);
        let _ = writeln!(s, "  conjunction: {}", tnorm(&b.conjunction)?);
        let _ = writeln!(s, "  disjunction: {}", snorm(&b.disjunction)?);
        let _ = writeln!(s, "  implication: {}", tnorm(&b.implication)?);
        let _ = writeln!(
            s,
            "  activation: {}",
            activation_text(b.activation.as_ref())
        );
        for r in &b.rules {
            let _ = writeln!(s, "  rule: {}", rule_text(def, r));
        }
    }
    Ok(s)
}

/// The FLL value of an `activation:` line.
pub fn activation_text(a: Option<&super::activation::Activation>) -> String {
    use super::activation::Activation as A;
    match a {
        None => "none".into(),
        Some(A::General) => "General".into(),
        Some(A::Proportional) => "Proportional".into(),
        Some(A::First { rules, threshold }) => format!("First {rules} {}", fmt_number(*threshold)),
        Some(A::Last { rules, threshold }) => format!("Last {rules} {}", fmt_number(*threshold)),
        Some(A::Highest { rules }) => format!("Highest {rules}"),
        Some(A::Lowest { rules }) => format!("Lowest {rules}"),
        Some(A::Threshold {
            comparator,
            threshold,
        }) => format!(
            "Threshold {} {}",
            comparator.symbol(),
            fmt_number(*threshold)
        ),
    }
}
