//! # ambit-fuzzy: fuzzy inference compatible with fuzzylite (same FLL, same results)
//!
//! No bus, no clock: the bus binding is `fuzzy.engine` in ambit-actors.
//!
//! Where things are:
//! - [`term`]: the 23 membership-function kinds (Triangle ... Function), their degrees in
//!   `term/membership.rs`; [`function`]: the expression language of `Function` terms,
//!   hedges and norms (`function/parse.rs` compiles a formula, `function/eval.rs` runs it).
//! - [`norm`] (t-norms, s-norms), [`hedge`], [`activation`], [`defuzzifier`]: operators.
//! - [`variable`], [`rule`], [`engine_def`]: the description of an engine ([`EngineDef`]),
//!   [`rule_parser`] reads rule text into it.
//! - [`engine`]: [`FuzzyEngine`], the compiled engine: `set_input`, `process`, `output`,
//!   plus introspection (rule degrees, activated terms, normalised firing strengths).
//! - [`fll`] / [`fll_export`]: FLL import/export; [`toml_form`]: the same engine as TOML.

//!
//! ```
//! use ambit_fuzzy::FuzzyEngine;
//! let fll = "Engine: e\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: high Ramp 0 1\n\
//! OutputVariable: y\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: Centroid\n\
//!   term: small Triangle 0 0.25 0.5\n  term: big Triangle 0.5 0.75 1\n\
//! RuleBlock:\n  implication: Minimum\n  activation: General\n\
//!   rule: if x is low then y is small\n  rule: if x is high then y is big\n";
//! let mut e = FuzzyEngine::from_fll(fll).unwrap();
//! e.set_input(0, 0.0);
//! e.process();
//! assert!((e.output(0) - 0.25).abs() < 1e-9);
//! ```

pub mod activation;
pub mod defuzzifier;
pub mod engine;
mod engine_build;
pub mod engine_def;
mod engine_defuzz;
mod engine_inspect;
pub mod error;
pub mod fll;
pub mod fll_export;
pub mod function;
pub mod hedge;
pub mod norm;
pub mod rule;
pub mod rule_parser;
pub mod term;
mod term_fll;
pub mod toml_form;
pub mod variable;

pub use activation::{Activation, Comparator};
pub use defuzzifier::{Defuzzifier, WeightedKind};
pub use engine::{
    ActivatedTerm, EngineType, FIRING_THRESHOLD, FUZZYLITE6_FIRING_THRESHOLD, FuzzyEngine,
};
pub use engine_def::EngineDef;
pub use error::FuzzyError;
pub use fll::parse_fll;
pub use fll_export::to_fll;
pub use function::Expr;
pub use hedge::Hedge;
pub use norm::{SNorm, TNorm};
pub use rule::{Antecedent, Conclusion, Rule, RuleBlock, VariableRef};
pub use term::{Term, TermKind};
pub use toml_form::{from_toml, to_toml};
pub use variable::{InputVariable, OutputVariable};

impl FuzzyEngine {
    /// Parse FLL text and build the engine.
    pub fn from_fll(text: &str) -> Result<Self, FuzzyError> {
        Self::new(parse_fll(text)?)
    }

    /// Parse the TOML form and build the engine.
    pub fn from_toml(text: &str) -> Result<Self, FuzzyError> {
        Self::new(from_toml(text)?)
    }
}
