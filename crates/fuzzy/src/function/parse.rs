//! Compiling a formula: the lexer, the precedence-climbing parser and its postfix code.

use super::{Bin, Expr, Instr, MAX_STACK, Un};
use crate::error::FuzzyError;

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
    pub(super) fn compile(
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
}
