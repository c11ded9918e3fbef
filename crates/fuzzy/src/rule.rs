//! Rules and rule blocks, resolved to variable and term indices of an [`EngineDef`].
//!
//! [`EngineDef`]: super::engine_def::EngineDef

use super::activation::Activation;
use super::hedge::Hedge;
use super::norm::{SNorm, TNorm};

/// Which variable a proposition is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableRef {
    /// Index into the engine's inputs.
    Input(usize),
    /// Index into the engine's outputs (chained: its activation degree so far).
    Output(usize),
}

/// The `if` part of a rule.
#[derive(Debug, Clone, PartialEq)]
pub enum Antecedent {
    /// `variable is [hedges] term`; `term` is `None` when the last hedge is `any`.
    Proposition {
        /// The variable.
        variable: VariableRef,
        /// Hedges in written order (applied right to left).
        hedges: Vec<Hedge>,
        /// Term index in the variable.
        term: Option<usize>,
    },
    /// Conjunction (the block's t-norm).
    And(Box<Antecedent>, Box<Antecedent>),
    /// Disjunction (the block's s-norm).
    Or(Box<Antecedent>, Box<Antecedent>),
}

/// One `output is [hedges] term` of the `then` part.
#[derive(Debug, Clone, PartialEq)]
pub struct Conclusion {
    /// Output index.
    pub output: usize,
    /// Hedges in written order (applied right to left to the rule's degree).
    pub hedges: Vec<Hedge>,
    /// Term index in the output.
    pub term: usize,
}

/// An if-then rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// The rule as written (without `rule:`), for messages and export.
    pub text: String,
    /// Whether the rule may fire.
    pub enabled: bool,
    /// Multiplies the antecedent's degree (`with w`).
    pub weight: f64,
    /// The condition.
    pub antecedent: Antecedent,
    /// The conclusions, in written order.
    pub conclusions: Vec<Conclusion>,
}

/// A block of rules sharing operators and an activation method.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBlock {
    /// Name (may be empty).
    pub name: String,
    /// Free text.
    pub description: String,
    /// A disabled block is skipped.
    pub enabled: bool,
    /// `and` operator.
    pub conjunction: Option<TNorm>,
    /// `or` operator.
    pub disjunction: Option<SNorm>,
    /// Clips/scales consequent terms of integral outputs.
    pub implication: Option<TNorm>,
    /// Which rules fire.
    pub activation: Option<Activation>,
    /// The rules, in order.
    pub rules: Vec<Rule>,
}

impl RuleBlock {
    /// An enabled block with General activation and no operators.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            enabled: true,
            conjunction: None,
            disjunction: None,
            implication: None,
            activation: Some(Activation::General),
            rules: Vec::new(),
        }
    }
}

impl Antecedent {
    /// Whether an `and` occurs.
    pub fn uses_and(&self) -> bool {
        match self {
            Self::Proposition { .. } => false,
            Self::And(..) => true,
            Self::Or(a, b) => a.uses_and() || b.uses_and(),
        }
    }

    /// Whether an `or` occurs.
    pub fn uses_or(&self) -> bool {
        match self {
            Self::Proposition { .. } => false,
            Self::Or(..) => true,
            Self::And(a, b) => a.uses_or() || b.uses_or(),
        }
    }
}
