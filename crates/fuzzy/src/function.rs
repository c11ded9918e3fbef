//! fuzzylite's expression language for `Function` terms, function hedges and norms.
//!
//! Grammar and precedence follow pyfuzzylite's `FunctionFactory`: `!` `~` (100, right),
//! `^` `**` `.-` `.+` (90, right), `*` `/` `%` (80), `+` `-` (70), `and` (60), `or` (50),
//! plus the functions `gt ge eq neq le lt min max acos asin atan ceil cos cosh exp abs fabs
//! floor log log10 round sin sinh sqrt tan tanh log1p acosh asinh atanh pow atan2 fmod pi`.
//! As extensions, a prefix `-`/`+` is accepted and numbers may use exponents (`1e-3`).
//!
//! A formula compiles once to postfix code; evaluation runs on a fixed-size stack array,
//! so it never allocates.

use super::error::FuzzyError;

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

fn unary_fn(name: &str) -> Option<Un> {
    Some(match name {
        "acos" => Un::Acos,
        "asin" => Un::Asin,
        "atan" => Un::Atan,
        "ceil" => Un::Ceil,
        "cos" => Un::Cos,
        "cosh" => Un::Cosh,
        "exp" => Un::Exp,
        "abs" | "fabs" => Un::Abs,
        "floor" => Un::Floor,
        "log" => Un::Log,
        "log10" => Un::Log10,
        "round" => Un::Round,
        "sin" => Un::Sin,
        "sinh" => Un::Sinh,
        "sqrt" => Un::Sqrt,
        "tan" => Un::Tan,
        "tanh" => Un::Tanh,
        "log1p" => Un::Log1p,
        "acosh" => Un::Acosh,
        "asinh" => Un::Asinh,
        "atanh" => Un::Atanh,
        _ => return None,
    })
}

fn binary_fn(name: &str) -> Option<Bin> {
    Some(match name {
        "gt" => Bin::Gt,
        "ge" => Bin::Ge,
        "eq" => Bin::Eq,
        "neq" => Bin::Neq,
        "le" => Bin::Le,
        "lt" => Bin::Lt,
        "min" => Bin::Min,
        "max" => Bin::Max,
        "pow" => Bin::Pow,
        "atan2" => Bin::Atan2,
        "fmod" => Bin::Fmod,
        _ => return None,
    })
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(&'static str),
    LParen,
    RParen,
    Comma,
}

fn lex(formula: &str) -> Result<Vec<(Tok, usize)>, FuzzyError> {
    let chars: Vec<(usize, char)> = formula.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (pos, c) = chars[i];
        let col = formula[..pos].chars().count() + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let next = chars.get(i + 1).map(|p| p.1);
        if c.is_ascii_digit() || (c == '.' && next.is_some_and(|n| n.is_ascii_digit())) {
            let start = i;
            while i < chars.len() && (chars[i].1.is_ascii_digit() || chars[i].1 == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i].1 == 'e' || chars[i].1 == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j].1 == '+' || chars[j].1 == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].1.is_ascii_digit() {
                    while j < chars.len() && chars[j].1.is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let text: String = chars[start..i].iter().map(|p| p.1).collect();
            let v: f64 = text.parse().map_err(|_| {
                FuzzyError::at(1, col, format!("expected a number, found '{text}'"))
            })?;
            out.push((Tok::Num(v), col));
            continue;
        }
        if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].1.is_alphanumeric() || chars[i].1 == '_') {
                i += 1;
            }
            let text: String = chars[start..i].iter().map(|p| p.1).collect();
            out.push((Tok::Ident(text), col));
            continue;
        }
        let two: Option<&'static str> = match (c, next) {
            ('*', Some('*')) => Some("**"),
            ('.', Some('-')) => Some(".-"),
            ('.', Some('+')) => Some(".+"),
            _ => None,
        };
        if let Some(op) = two {
            out.push((Tok::Op(op), col));
            i += 2;
            continue;
        }
        let tok = match c {
            '(' => Tok::LParen,
            ')' => Tok::RParen,
            ',' => Tok::Comma,
            '!' => Tok::Op("!"),
            '~' => Tok::Op("~"),
            '^' => Tok::Op("^"),
            '*' => Tok::Op("*"),
            '/' => Tok::Op("/"),
            '%' => Tok::Op("%"),
            '+' => Tok::Op("+"),
            '-' => Tok::Op("-"),
            _ => {
                return Err(FuzzyError::at(
                    1,
                    col,
                    format!(
                        "unexpected character '{c}' in formula, expected a number, name, operator or parenthesis"
                    ),
                ));
            }
        };
        out.push((tok, col));
        i += 1;
    }
    Ok(out)
}

struct Parser<'a> {
    toks: &'a [(Tok, usize)],
    pos: usize,
    code: Vec<Instr>,
    names: Vec<String>,
    args: (Option<&'static str>, Option<&'static str>),
    end_col: usize,
    depth: usize,
}

fn binary_op(tok: &Tok) -> Option<(Bin, u8, bool)> {
    // (op, precedence, right-associative)
    match tok {
        Tok::Op("^") | Tok::Op("**") => Some((Bin::Pow, 90, true)),
        Tok::Op("*") => Some((Bin::Mul, 80, false)),
        Tok::Op("/") => Some((Bin::Div, 80, false)),
        Tok::Op("%") => Some((Bin::Rem, 80, false)),
        Tok::Op("+") => Some((Bin::Add, 70, false)),
        Tok::Op("-") => Some((Bin::Sub, 70, false)),
        Tok::Ident(w) if w == "and" => Some((Bin::And, 60, false)),
        Tok::Ident(w) if w == "or" => Some((Bin::Or, 50, false)),
        _ => None,
    }
}

impl Parser<'_> {
    fn col(&self) -> usize {
        self.toks.get(self.pos).map_or(self.end_col, |t| t.1)
    }

    fn err(&self, msg: impl Into<String>) -> FuzzyError {
        FuzzyError::at(1, self.col(), msg)
    }

    fn expr(&mut self, min_prec: u8) -> Result<(), FuzzyError> {
        self.depth += 1;
        if self.depth > 200 {
            return Err(self.err("formula nested too deeply"));
        }
        self.unary()?;
        while let Some((tok, _)) = self.toks.get(self.pos) {
            let Some((op, prec, right)) = binary_op(tok) else {
                break;
            };
            if prec < min_prec {
                break;
            }
            self.pos += 1;
            self.expr(if right { prec } else { prec + 1 })?;
            self.code.push(Instr::Bin(op));
        }
        self.depth -= 1;
        Ok(())
    }

    fn unary(&mut self) -> Result<(), FuzzyError> {
        match self.toks.get(self.pos).map(|t| &t.0) {
            Some(Tok::Op("!")) | Some(Tok::Op("~")) => {
                let neg = matches!(self.toks[self.pos].0, Tok::Op("~"));
                self.pos += 1;
                self.unary()?;
                self.code
                    .push(Instr::Un(if neg { Un::Neg } else { Un::Not }));
                Ok(())
            }
            Some(Tok::Op(".-")) | Some(Tok::Op(".+")) | Some(Tok::Op("-")) | Some(Tok::Op("+")) => {
                let neg = matches!(self.toks[self.pos].0, Tok::Op(".-") | Tok::Op("-"));
                self.pos += 1;
                self.depth += 1;
                if self.depth > 200 {
                    return Err(self.err("formula nested too deeply"));
                }
                self.expr(90)?;
                self.depth -= 1;
                self.code
                    .push(Instr::Un(if neg { Un::Neg } else { Un::Pos }));
                Ok(())
            }
            _ => self.primary(),
        }
    }

    fn expect(&mut self, want: Tok, what: &str) -> Result<(), FuzzyError> {
        match self.toks.get(self.pos) {
            Some((t, _)) if *t == want => {
                self.pos += 1;
                Ok(())
            }
            Some((t, _)) => Err(self.err(format!("expected {what}, found {}", show(t)))),
            None => Err(self.err(format!("expected {what}, found end of formula"))),
        }
    }

    fn primary(&mut self) -> Result<(), FuzzyError> {
        let Some((tok, _)) = self.toks.get(self.pos).cloned() else {
            return Err(self.err("expected a number, name, function or '(', found end of formula"));
        };
        match tok {
            Tok::Num(v) => {
                self.pos += 1;
                self.code.push(Instr::Const(v));
            }
            Tok::LParen => {
                self.pos += 1;
                self.expr(0)?;
                self.expect(Tok::RParen, "')'")?;
            }
            Tok::Ident(name) => {
                self.pos += 1;
                let call = matches!(self.toks.get(self.pos), Some((Tok::LParen, _)));
                if name == "pi" {
                    if call {
                        self.pos += 1;
                        self.expect(Tok::RParen, "')' after 'pi('")?;
                    }
                    self.code.push(Instr::Const(std::f64::consts::PI));
                } else if let Some(u) = unary_fn(&name) {
                    if !call {
                        return Err(self.err(format!("expected '(' after function '{name}'")));
                    }
                    self.pos += 1;
                    self.expr(0)?;
                    self.expect(
                        Tok::RParen,
                        &format!("')' closing '{name}(' (it takes 1 argument)"),
                    )?;
                    self.code.push(Instr::Un(u));
                } else if let Some(b) = binary_fn(&name) {
                    if !call {
                        return Err(self.err(format!("expected '(' after function '{name}'")));
                    }
                    self.pos += 1;
                    self.expr(0)?;
                    self.expect(Tok::Comma, &format!("',' ('{name}' takes 2 arguments)"))?;
                    self.expr(0)?;
                    self.expect(Tok::RParen, &format!("')' closing '{name}('"))?;
                    self.code.push(Instr::Bin(b));
                } else if name == "and" || name == "or" {
                    return Err(self.err(format!("expected an operand before '{name}'")));
                } else if call {
                    return Err(self.err(format!("unknown function '{name}'")));
                } else if name == "nan" || name == "NaN" {
                    self.code.push(Instr::Const(f64::NAN));
                } else if name == "inf" || name == "infinity" {
                    self.code.push(Instr::Const(f64::INFINITY));
                } else if Some(name.as_str()) == self.args.0 {
                    self.code.push(Instr::X);
                } else if Some(name.as_str()) == self.args.1 {
                    self.code.push(Instr::B);
                } else {
                    let k = match self.names.iter().position(|n| *n == name) {
                        Some(k) => k,
                        None => {
                            self.names.push(name);
                            self.names.len() - 1
                        }
                    };
                    if k > u16::MAX as usize {
                        return Err(self.err("too many variables in formula"));
                    }
                    self.code.push(Instr::Var(k as u16));
                }
            }
            other => {
                return Err(self.err(format!(
                    "expected a number, name, function or '(', found {}",
                    show(&other)
                )));
            }
        }
        Ok(())
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number {v}"),
        Tok::Ident(s) => format!("'{s}'"),
        Tok::Op(o) => format!("'{o}'"),
        Tok::LParen => "'('".into(),
        Tok::RParen => "')'".into(),
        Tok::Comma => "','".into(),
    }
}

fn stack_need(code: &[Instr]) -> usize {
    let (mut d, mut m) = (0usize, 0usize);
    for i in code {
        match i {
            Instr::Const(_) | Instr::X | Instr::B | Instr::Var(_) => d += 1,
            Instr::Un(_) => {}
            Instr::Bin(_) => d = d.saturating_sub(1),
        }
        m = m.max(d);
    }
    m
}

impl Expr {
    fn compile(
        formula: &str,
        args: (Option<&'static str>, Option<&'static str>),
    ) -> Result<Self, FuzzyError> {
        let toks = lex(formula)?;
        let end_col = formula.chars().count() + 1;
        if toks.is_empty() {
            return Err(FuzzyError::at(1, 1, "expected a formula, found nothing"));
        }
        let mut p = Parser {
            toks: &toks,
            pos: 0,
            code: Vec::new(),
            names: Vec::new(),
            args,
            end_col,
            depth: 0,
        };
        p.expr(0)?;
        if p.pos < toks.len() {
            return Err(p.err(format!(
                "expected an operator or end of formula, found {}",
                show(&toks[p.pos].0)
            )));
        }
        if stack_need(&p.code) > MAX_STACK {
            return Err(FuzzyError::at(
                1,
                1,
                format!("formula needs more than {MAX_STACK} stack slots; simplify it"),
            ));
        }
        let bound = p.names.is_empty();
        Ok(Self {
            formula: formula.trim().to_string(),
            code: p.code,
            names: p.names,
            bound,
        })
    }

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

    fn run(&self, x: f64, b: f64, values: &[f64]) -> f64 {
        let mut st = [0.0f64; MAX_STACK];
        let mut n = 0usize;
        for ins in &self.code {
            match *ins {
                Instr::Const(v) => {
                    st[n] = v;
                    n += 1;
                }
                Instr::X => {
                    st[n] = x;
                    n += 1;
                }
                Instr::B => {
                    st[n] = b;
                    n += 1;
                }
                Instr::Var(k) => {
                    st[n] = if self.bound {
                        values.get(k as usize).copied().unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    };
                    n += 1;
                }
                Instr::Un(u) => st[n - 1] = un(u, st[n - 1]),
                Instr::Bin(o) => {
                    n -= 1;
                    st[n - 1] = bin(o, st[n - 1], st[n]);
                }
            }
        }
        if n == 1 { st[0] } else { f64::NAN }
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

fn un(u: Un, a: f64) -> f64 {
    match u {
        Un::Not => truth(a == 0.0),
        Un::Neg => -a,
        Un::Pos => a,
        Un::Acos => a.acos(),
        Un::Asin => a.asin(),
        Un::Atan => a.atan(),
        Un::Ceil => a.ceil(),
        Un::Cos => a.cos(),
        Un::Cosh => a.cosh(),
        Un::Exp => a.exp(),
        Un::Abs => a.abs(),
        Un::Floor => a.floor(),
        Un::Log => a.ln(),
        Un::Log10 => a.log10(),
        // numpy rounds half to even
        Un::Round => a.round_ties_even(),
        Un::Sin => a.sin(),
        Un::Sinh => a.sinh(),
        Un::Sqrt => a.sqrt(),
        Un::Tan => a.tan(),
        Un::Tanh => a.tanh(),
        Un::Log1p => a.ln_1p(),
        Un::Acosh => a.acosh(),
        Un::Asinh => a.asinh(),
        Un::Atanh => a.atanh(),
    }
}

fn bin(o: Bin, a: f64, b: f64) -> f64 {
    match o {
        Bin::Pow => a.powf(b),
        Bin::Mul => a * b,
        Bin::Div => a / b,
        // numpy.remainder: result has the sign of the divisor
        Bin::Rem => {
            let r = a % b;
            if r != 0.0 && ((r < 0.0) != (b < 0.0)) {
                r + b
            } else {
                r
            }
        }
        Bin::Add => a + b,
        Bin::Sub => a - b,
        Bin::And => truth(a != 0.0 && b != 0.0),
        Bin::Or => truth(a != 0.0 || b != 0.0),
        Bin::Gt => truth(a > b),
        Bin::Ge => truth(a >= b || (a.is_nan() && b.is_nan())),
        Bin::Eq => truth(a == b || (a.is_nan() && b.is_nan())),
        Bin::Neq => truth(!(a == b || (a.is_nan() && b.is_nan()))),
        Bin::Le => truth(a <= b || (a.is_nan() && b.is_nan())),
        Bin::Lt => truth(a < b),
        // Python's builtin min/max keep the first argument unless the second compares less/greater
        Bin::Min => {
            if b < a {
                b
            } else {
                a
            }
        }
        Bin::Max => {
            if b > a {
                b
            } else {
                a
            }
        }
        Bin::Atan2 => a.atan2(b),
        Bin::Fmod => a % b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(f: &str, x: f64) -> f64 {
        Expr::parse(f).unwrap().eval(x, &[])
    }

    #[test]
    fn precedence_matches_fuzzylite() {
        assert_eq!(ev("1 + 2 * 3", 0.0), 7.0);
        assert_eq!(ev("2 ^ 3 ^ 2", 0.0), 512.0); // right associative
        assert_eq!(ev("10 - 4 - 3", 0.0), 3.0); // left associative
        assert_eq!(ev("~x ^ 2", 3.0), 9.0); // ~ binds tighter than ^
        assert_eq!(ev(".-x ^ 2", 3.0), -9.0); // .- binds looser than ^
        assert_eq!(ev("-x ^ 2", 3.0), -9.0);
        assert_eq!(ev("1 or 0 and 0", 0.0), 1.0); // and before or
        assert_eq!(ev("(1 + 2) * 3", 0.0), 9.0);
        assert_eq!(ev("x * -1", 2.0), -2.0);
        assert_eq!(ev("1e-3 * 1000", 0.0), 1.0);
    }

    #[test]
    fn functions_evaluate() {
        assert_eq!(ev("max(1, 2) + min(3, 4)", 0.0), 5.0);
        assert_eq!(ev("lt(x, 0.333) + gt(x, 1) + eq(x, 0.5)", 0.5), 1.0);
        assert!((ev("sin(pi / 2)", 0.0) - 1.0).abs() < 1e-15);
        assert_eq!(ev("-7 % 3", 0.0), 2.0);
        assert_eq!(ev("fmod(-7, 3)", 0.0), -1.0);
        assert_eq!(ev("round(2.5)", 0.0), 2.0);
        assert_eq!(ev("pow(2, 10)", 0.0), 1024.0);
        assert!((ev("atan2(1, 1)", 0.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert_eq!(ev("!0 + !3", 0.0), 1.0);
    }

    #[test]
    fn variables_bind_to_slots() {
        let mut e = Expr::parse("a_var * 2 + x").unwrap();
        assert_eq!(e.variable_names(), ["a_var"]);
        assert!(e.eval(1.0, &[5.0]).is_nan());
        e.bind(|n| (n == "a_var").then_some(1)).unwrap();
        assert_eq!(e.eval(1.0, &[0.0, 5.0]), 11.0);
        let mut f = Expr::parse("missing + 1").unwrap();
        let err = f.bind(|_| None).unwrap_err();
        assert!(
            err.message.contains("undefined variable 'missing'"),
            "{err}"
        );
    }

    #[test]
    fn errors_name_the_column_and_expectation() {
        let e = Expr::parse("1 + * 2").unwrap_err();
        assert_eq!(e.column, 5, "{e}");
        assert!(e.message.contains("expected a number"), "{e}");
        let e = Expr::parse("max(1 2)").unwrap_err();
        assert!(e.message.contains("expected ','"), "{e}");
        let e = Expr::parse("foo(1)").unwrap_err();
        assert!(e.message.contains("unknown function 'foo'"), "{e}");
        assert!(Expr::parse("(1 + 2").is_err());
        assert!(Expr::parse("").is_err());
        assert!(Expr::parse("1 $ 2").is_err());
    }

    #[test]
    fn norm_formulas_use_a_and_b() {
        let e = Expr::parse_norm("a * b").unwrap();
        assert_eq!(e.eval_ab(0.5, 0.4), 0.2);
        assert!(Expr::parse_norm("a * c").is_err());
    }
}
