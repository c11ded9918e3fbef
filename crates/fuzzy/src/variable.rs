//! Linguistic variables: inputs (set by the caller) and outputs (set by defuzzification).

use super::defuzzifier::Defuzzifier;
use super::norm::SNorm;
use super::term::Term;

/// An input variable: a named value on a range, partitioned by terms.
#[derive(Debug, Clone, PartialEq)]
pub struct InputVariable {
    /// Name used in rules and formulas.
    pub name: String,
    /// Free text.
    pub description: String,
    /// A disabled variable makes its propositions 0.
    pub enabled: bool,
    /// Lower end of the range (in the variable's own units).
    pub minimum: f64,
    /// Upper end of the range.
    pub maximum: f64,
    /// Clamp values set to the range.
    pub lock_range: bool,
    /// The terms, in declaration order.
    pub terms: Vec<Term>,
}

/// An output variable: the defuzzified value of the rules' conclusions about it.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputVariable {
    /// Name used in rules and formulas.
    pub name: String,
    /// Free text.
    pub description: String,
    /// A disabled variable is neither activated nor defuzzified.
    pub enabled: bool,
    /// Lower end of the range (also the integration range).
    pub minimum: f64,
    /// Upper end of the range.
    pub maximum: f64,
    /// Clamp the defuzzified value to the range.
    pub lock_range: bool,
    /// When no rule fired, keep the previous value instead of the default.
    pub lock_previous: bool,
    /// Value when no rule fired (NaN unless set).
    pub default_value: f64,
    /// How activated terms combine (required by integral defuzzifiers).
    pub aggregation: Option<SNorm>,
    /// How the fuzzy set becomes a number.
    pub defuzzifier: Option<Defuzzifier>,
    /// The terms, in declaration order.
    pub terms: Vec<Term>,
}

impl InputVariable {
    /// An enabled input on `[minimum, maximum]` without terms.
    pub fn new(name: impl Into<String>, minimum: f64, maximum: f64) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            enabled: true,
            minimum,
            maximum,
            lock_range: false,
            terms: Vec::new(),
        }
    }

    /// Index of the term called `name` (the last one if several share it, as fuzzylite).
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().rposition(|t| t.name == name)
    }
}

impl OutputVariable {
    /// An enabled output on `[minimum, maximum]` with default NaN, no terms, no operators.
    pub fn new(name: impl Into<String>, minimum: f64, maximum: f64) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            enabled: true,
            minimum,
            maximum,
            lock_range: false,
            lock_previous: false,
            default_value: f64::NAN,
            aggregation: None,
            defuzzifier: None,
            terms: Vec::new(),
        }
    }

    /// Index of the term called `name` (the last one if several share it, as fuzzylite).
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().rposition(|t| t.name == name)
    }
}
