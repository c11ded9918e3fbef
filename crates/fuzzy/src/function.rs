//! fuzzylite's expression language for `Function` terms, function hedges and norms.
//!
//! Grammar and precedence follow pyfuzzylite's `FunctionFactory`: `!` `~` (100, right),
//! `^` `**` `.-` `.+` (90, right), `*` `/` `%` (80), `+` `-` (70), `and` (60), `or` (50),
//! plus the functions `gt ge eq neq le lt min max acos asin atan ceil cos cosh exp abs fabs
//! floor log log10 round sin sinh sqrt tan tanh log1p acosh asinh atanh pow atan2 fmod pi`.
//! As extensions, a prefix `-`/`+` is accepted and numbers may use exponents (`1e-3`).
//!
//! A formula compiles once to postfix code (`function/parse.rs`); evaluation runs on a
//! fixed-size stack array, so it never allocates (`function/eval.rs`).

use super::error::FuzzyError;

mod eval;
mod parse;
#[cfg(test)]
mod tests;

/// Deepest evaluation stack a formula may need.
pub const MAX_STACK: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Un {
    Not,
    Neg,
    Pos,
    Acos,
    Asin,
    Atan,
    Ceil,
    Cos,
    Cosh,
    Exp,
    Abs,
    Floor,
    Log,
    Log10,
    Round,
    Sin,
    Sinh,
    Sqrt,
    Tan,
    Tanh,
    Log1p,
    Acosh,
    Asinh,
    Atanh,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bin {
    Pow,
    Mul,
    Div,
    Rem,
    Add,
    Sub,
    And,
    Or,
    Gt,
    Ge,
    Eq,
    Neq,
    Le,
    Lt,
    Min,
    Max,
    Atan2,
    Fmod,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Instr {
    Const(f64),
    /// The argument `x` (or `a` for norms).
    X,
    /// `b` for norms.
    B,
    /// A named variable, index into `Expr::names` (unbound) or into the value slice (bound).
    Var(u16),
    Un(Un),
    Bin(Bin),
}

/// A compiled formula.
#[derive(Debug, Clone)]
pub struct Expr {
    formula: String,
    code: Vec<Instr>,
    names: Vec<String>,
    bound: bool,
}

impl PartialEq for Expr {
    fn eq(&self, other: &Self) -> bool {
        self.formula == other.formula
    }
}

impl Expr {
    /// Compile a formula in `x` and engine variables (a `Function` term or hedge).
    pub fn parse(formula: &str) -> Result<Self, FuzzyError> {
        Self::compile(formula, (Some("x"), None))
    }

    /// Compile a formula in `a` and `b` (a norm); other names are errors.
    pub fn parse_norm(formula: &str) -> Result<Self, FuzzyError> {
        let e = Self::compile(formula, (Some("a"), Some("b")))?;
        if let Some(n) = e.names.first() {
            return Err(FuzzyError::new(format!(
                "undefined variable '{n}' in norm formula '{formula}' (a norm may only use a and b)"
            )));
        }
        Ok(e)
    }

    /// The formula as written.
    pub fn formula(&self) -> &str {
        &self.formula
    }

    /// Names of the variables the formula refers to (besides `x`).
    pub fn variable_names(&self) -> &[String] {
        &self.names
    }

    /// Whether all variables are resolved (always true for formulas using only `x`).
    pub fn is_bound(&self) -> bool {
        self.bound
    }

    /// Resolve the named variables to slots of the value slice given to [`Expr::eval`];
    /// `lookup` returns the slot of a name, `None` if undefined.
    pub fn bind(
        &mut self,
        mut lookup: impl FnMut(&str) -> Option<usize>,
    ) -> Result<(), FuzzyError> {
        if self.bound {
            return Ok(());
        }
        let mut slots = Vec::with_capacity(self.names.len());
        for n in &self.names {
            match lookup(n) {
                Some(s) if s <= u16::MAX as usize => slots.push(s as u16),
                _ => {
                    return Err(FuzzyError::new(format!(
                        "undefined variable '{n}' in formula '{}'",
                        self.formula
                    )));
                }
            }
        }
        for i in &mut self.code {
            if let Instr::Var(k) = i {
                *k = slots[*k as usize];
            }
        }
        self.bound = true;
        Ok(())
    }

    /// Evaluate at `x` with bound variables read from `values`; NaN if unbound or a slot
    /// is out of range.
    #[inline]
    pub fn eval(&self, x: f64, values: &[f64]) -> f64 {
        self.run(x, f64::NAN, values)
    }

    /// Evaluate a norm formula at `(a, b)`.
    #[inline]
    pub fn eval_ab(&self, a: f64, b: f64) -> f64 {
        self.run(a, b, &[])
    }
}
