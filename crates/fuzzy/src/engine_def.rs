//! [`EngineDef`]: the complete description of a fuzzy engine (what FLL and TOML encode).

use super::error::FuzzyError;
use super::hedge::Hedge;
use super::rule::{Rule, RuleBlock};
use super::rule_parser::parse_rule;
use super::variable::{InputVariable, OutputVariable};

/// Everything that defines an engine; [`FuzzyEngine::new`] compiles it for evaluation.
///
/// [`FuzzyEngine::new`]: super::engine::FuzzyEngine::new
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EngineDef {
    /// Engine name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Inputs, in order (FLD columns follow this order).
    pub inputs: Vec<InputVariable>,
    /// Outputs, in order (defuzzified in this order).
    pub outputs: Vec<OutputVariable>,
    /// Rule blocks, activated in order.
    pub blocks: Vec<RuleBlock>,
    /// Extra hedges usable in rules (function hedges), besides the built-in six.
    pub hedges: Vec<Hedge>,
}

impl EngineDef {
    /// An empty engine called `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..Self::default()
        }
    }

    /// Parse `text` as a rule against this engine's variables (`if ... then ... [with w]`).
    pub fn parse_rule(&self, text: &str) -> Result<Rule, FuzzyError> {
        parse_rule(text, &self.inputs, &self.outputs, &self.hedges)
    }

    /// Index of the input called `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|v| v.name == name)
    }

    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|v| v.name == name)
    }
}
