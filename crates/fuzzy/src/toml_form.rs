//! The TOML form of an engine, for writing a fuzzy system inline in a manifest.
//!
//! ```toml
//! name = "tipper"
//! [[input]]
//! name = "service"
//! range = [0.0, 10.0]
//! terms = [{ name = "poor", kind = "Trapezoid", params = [0.0, 0.0, 2.5, 5.0] }]
//! [[output]]
//! name = "tip"
//! range = [0.0, 30.0]
//! aggregation = "Maximum"
//! defuzzifier = "Centroid"          # or "Centroid 200", "WeightedAverage TakagiSugeno"
//! terms = [{ name = "cheap", kind = "Triangle", params = [0.0, 5.0, 10.0] }]
//! [[rule_block]]
//! implication = "Minimum"
//! activation = "General"
//! rules = ["if service is poor then tip is cheap"]
//! ```
//! Norms, activations and defuzzifiers are written as on FLL lines; `Function` terms
//! take `formula = "..."` instead of `params`; `height` is optional. Rule errors name the
//! block and rule and the column in the rule text.

use serde::{Deserialize, Serialize};

use super::activation::Activation;
use super::defuzzifier::Defuzzifier;
use super::engine_def::EngineDef;
use super::error::FuzzyError;
use super::fll_export::{activation_text, rule_text};
use super::function::Expr;
use super::hedge::Hedge;
use super::norm::{SNorm, TNorm};
use super::rule::RuleBlock;
use super::rule_parser::parse_rule;
use super::term::{Term, TermKind};
use super::variable::{InputVariable, OutputVariable};

fn yes() -> bool {
    true
}
fn nan() -> f64 {
    f64::NAN
}
fn none_str() -> String {
    "none".into()
}
fn is_true(b: &bool) -> bool {
    *b
}
fn is_false(b: &bool) -> bool {
    !*b
}

/// A term in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermToml {
    /// Name used in rules.
    pub name: String,
    /// FLL kind name (`Triangle`, `Function`, ...).
    pub kind: String,
    /// Numeric parameters in FLL order (not for Function).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<f64>,
    /// Formula of a Function term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formula: Option<String>,
    /// Height (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
}

/// An input variable in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputToml {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Enabled (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub enabled: bool,
    /// `[minimum, maximum]`.
    pub range: [f64; 2],
    /// Clamp to range.
    #[serde(default, skip_serializing_if = "is_false")]
    pub lock_range: bool,
    /// Terms.
    pub terms: Vec<TermToml>,
}

/// An output variable in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputToml {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Enabled (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub enabled: bool,
    /// `[minimum, maximum]`.
    pub range: [f64; 2],
    /// Clamp to range.
    #[serde(default, skip_serializing_if = "is_false")]
    pub lock_range: bool,
    /// Keep the previous value when no rule fires.
    #[serde(default, skip_serializing_if = "is_false")]
    pub lock_previous: bool,
    /// Value when no rule fires (default nan).
    #[serde(default = "nan")]
    pub default: f64,
    /// S-norm name or `none`.
    #[serde(default = "none_str")]
    pub aggregation: String,
    /// Defuzzifier as on an FLL line.
    pub defuzzifier: String,
    /// Terms.
    pub terms: Vec<TermToml>,
}

/// A rule block in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockToml {
    /// Name.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Enabled (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub enabled: bool,
    /// T-norm for `and`.
    #[serde(default = "none_str")]
    pub conjunction: String,
    /// S-norm for `or`.
    #[serde(default = "none_str")]
    pub disjunction: String,
    /// T-norm for implication.
    #[serde(default = "none_str")]
    pub implication: String,
    /// Activation as on an FLL line (default General).
    #[serde(default = "general")]
    pub activation: String,
    /// Rules as text.
    pub rules: Vec<String>,
}

fn general() -> String {
    "General".into()
}

/// A function hedge in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HedgeToml {
    /// Word used in rules.
    pub name: String,
    /// Formula in `x`.
    pub formula: String,
}

/// A whole engine in TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineToml {
    /// Engine name.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Function hedges usable in rules.
    #[serde(default, rename = "hedge", skip_serializing_if = "Vec::is_empty")]
    pub hedges: Vec<HedgeToml>,
    /// Inputs.
    #[serde(default, rename = "input")]
    pub inputs: Vec<InputToml>,
    /// Outputs.
    #[serde(default, rename = "output")]
    pub outputs: Vec<OutputToml>,
    /// Rule blocks.
    #[serde(default, rename = "rule_block")]
    pub blocks: Vec<BlockToml>,
}

fn term_from(t: &TermToml, var: &str) -> Result<Term, FuzzyError> {
    let ctx = |e: FuzzyError| FuzzyError::new(format!("variable '{var}': {}", e.message));
    let mut term = if t.kind == "Function" {
        let f = t.formula.as_deref().ok_or_else(|| {
            FuzzyError::new(format!(
                "variable '{var}', term '{}': a Function term needs formula = \"...\"",
                t.name
            ))
        })?;
        let expr = Expr::parse(f).map_err(|e| {
            FuzzyError::new(format!(
                "variable '{var}', term '{}', formula column {}: {}",
                t.name, e.column, e.message
            ))
        })?;
        Term::new(t.name.clone(), TermKind::Function { expr })
    } else {
        Term::from_values(&t.name, &t.kind, t.params.clone()).map_err(ctx)?
    };
    if let Some(h) = t.height {
        term.height = h;
    }
    Ok(term)
}

fn term_to(t: &Term) -> TermToml {
    let formula = match &t.kind {
        TermKind::Function { expr } => Some(expr.formula().to_string()),
        _ => None,
    };
    let heightless = matches!(
        t.kind,
        TermKind::Constant { .. } | TermKind::Linear { .. } | TermKind::Function { .. }
    );
    TermToml {
        name: t.name.clone(),
        kind: t.kind_name().into(),
        params: t.parameters(),
        formula,
        height: (!heightless && t.height != 1.0).then_some(t.height),
    }
}

fn tnorm(s: &str, what: &str) -> Result<Option<TNorm>, FuzzyError> {
    TNorm::parse_spec(s).map_err(|m| FuzzyError::new(format!("{what}: {m}")))
}

fn snorm(s: &str, what: &str) -> Result<Option<SNorm>, FuzzyError> {
    SNorm::parse_spec(s).map_err(|m| FuzzyError::new(format!("{what}: {m}")))
}

fn tn_text(t: &Option<TNorm>) -> Result<String, FuzzyError> {
    TNorm::spec(t).map_err(|m| FuzzyError::new(format!("{m} (TOML form)")))
}

fn sn_text(t: &Option<SNorm>) -> Result<String, FuzzyError> {
    SNorm::spec(t).map_err(|m| FuzzyError::new(format!("{m} (TOML form)")))
}

impl EngineToml {
    /// Convert to an engine definition (rules parsed against the variables).
    pub fn to_def(&self) -> Result<EngineDef, FuzzyError> {
        let mut def = EngineDef::new(self.name.clone());
        def.description = self.description.clone();
        for h in &self.hedges {
            let expr = Expr::parse(&h.formula)
                .map_err(|e| FuzzyError::new(format!("hedge '{}': {}", h.name, e.message)))?;
            def.hedges.push(Hedge::Function {
                name: h.name.clone(),
                expr,
            });
        }
        for v in &self.inputs {
            let mut iv = InputVariable::new(v.name.clone(), v.range[0], v.range[1]);
            iv.description = v.description.clone();
            iv.enabled = v.enabled;
            iv.lock_range = v.lock_range;
            iv.terms = v
                .terms
                .iter()
                .map(|t| term_from(t, &v.name))
                .collect::<Result<_, _>>()?;
            def.inputs.push(iv);
        }
        for v in &self.outputs {
            let mut ov = OutputVariable::new(v.name.clone(), v.range[0], v.range[1]);
            ov.description = v.description.clone();
            ov.enabled = v.enabled;
            ov.lock_range = v.lock_range;
            ov.lock_previous = v.lock_previous;
            ov.default_value = v.default;
            ov.aggregation = snorm(&v.aggregation, &format!("output '{}' aggregation", v.name))?;
            ov.defuzzifier = Defuzzifier::parse(&v.defuzzifier)
                .map_err(|e| FuzzyError::new(format!("output '{}': {}", v.name, e.message)))?;
            ov.terms = v
                .terms
                .iter()
                .map(|t| term_from(t, &v.name))
                .collect::<Result<_, _>>()?;
            def.outputs.push(ov);
        }
        for (bi, b) in self.blocks.iter().enumerate() {
            let what = format!("rule_block[{bi}]");
            let mut rb = RuleBlock::new(b.name.clone());
            rb.description = b.description.clone();
            rb.enabled = b.enabled;
            rb.conjunction = tnorm(&b.conjunction, &format!("{what} conjunction"))?;
            rb.disjunction = snorm(&b.disjunction, &format!("{what} disjunction"))?;
            rb.implication = tnorm(&b.implication, &format!("{what} implication"))?;
            rb.activation = Activation::parse(&b.activation)
                .map_err(|e| FuzzyError::new(format!("{what}: {}", e.message)))?;
            for (ri, r) in b.rules.iter().enumerate() {
                let rule = parse_rule(r, &def.inputs, &def.outputs, &def.hedges).map_err(|e| {
                    FuzzyError::new(format!(
                        "{what}.rules[{ri}], column {}: {}",
                        e.column, e.message
                    ))
                })?;
                rb.rules.push(rule);
            }
            def.blocks.push(rb);
        }
        Ok(def)
    }

    /// The TOML form of an engine definition.
    pub fn from_def(def: &EngineDef) -> Result<Self, FuzzyError> {
        let mut hedges = Vec::new();
        for h in &def.hedges {
            match h {
                Hedge::Function { name, expr } => hedges.push(HedgeToml {
                    name: name.clone(),
                    formula: expr.formula().into(),
                }),
                Hedge::Lambda { name, .. } => {
                    return Err(FuzzyError::new(format!(
                        "hedge '{name}' is a Lambda and cannot be written as TOML"
                    )));
                }
                _ => {}
            }
        }
        let mut outputs = Vec::new();
        for v in &def.outputs {
            outputs.push(OutputToml {
                name: v.name.clone(),
                description: v.description.clone(),
                enabled: v.enabled,
                range: [v.minimum, v.maximum],
                lock_range: v.lock_range,
                lock_previous: v.lock_previous,
                default: v.default_value,
                aggregation: sn_text(&v.aggregation)?,
                defuzzifier: match &v.defuzzifier {
                    None => "none".into(),
                    Some(d) => {
                        let p = d.parameters();
                        if p.is_empty() {
                            d.name().into()
                        } else {
                            format!("{} {p}", d.name())
                        }
                    }
                },
                terms: v.terms.iter().map(term_to).collect(),
            });
        }
        let mut blocks = Vec::new();
        for b in &def.blocks {
            blocks.push(BlockToml {
                name: b.name.clone(),
                description: b.description.clone(),
                enabled: b.enabled,
                conjunction: tn_text(&b.conjunction)?,
                disjunction: sn_text(&b.disjunction)?,
                implication: tn_text(&b.implication)?,
                activation: activation_text(b.activation.as_ref()),
                rules: b.rules.iter().map(|r| rule_text(def, r)).collect(),
            });
        }
        Ok(Self {
            name: def.name.clone(),
            description: def.description.clone(),
            hedges,
            inputs: def
                .inputs
                .iter()
                .map(|v| InputToml {
                    name: v.name.clone(),
                    description: v.description.clone(),
                    enabled: v.enabled,
                    range: [v.minimum, v.maximum],
                    lock_range: v.lock_range,
                    terms: v.terms.iter().map(term_to).collect(),
                })
                .collect(),
            outputs,
            blocks,
        })
    }
}

/// Parse the TOML form into an engine definition. TOML syntax errors carry line and column.
pub fn from_toml(text: &str) -> Result<EngineDef, FuzzyError> {
    let t: EngineToml = toml::from_str(text).map_err(|e| {
        let (line, col) = e
            .span()
            .map(|s| {
                let before = &text[..s.start.min(text.len())];
                (
                    before.matches('\n').count() + 1,
                    before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1,
                )
            })
            .unwrap_or((0, 0));
        FuzzyError::at(line, col, e.message().to_string())
    })?;
    t.to_def()
}

/// Write an engine definition as TOML.
pub fn to_toml(def: &EngineDef) -> Result<String, FuzzyError> {
    let t = EngineToml::from_def(def)?;
    toml::to_string(&t).map_err(|e| FuzzyError::new(format!("cannot write TOML: {e}")))
}
