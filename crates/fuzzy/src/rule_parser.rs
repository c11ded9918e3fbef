//! Parser of rule text: `if A is t and (B is very u or C is any) then O is v [with w]`.
//!
//! Errors give the 1-based column in the rule text and say what was expected; undefined
//! variables and terms are named together with what exists.

use super::error::FuzzyError;
use super::hedge::Hedge;
use super::rule::{Antecedent, Conclusion, Rule, VariableRef};
use super::term::parse_number;
use super::variable::{InputVariable, OutputVariable};

fn tokens(text: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut start = 0;
    for (col0, c) in text.chars().enumerate() {
        let col = col0 + 1;
        if c.is_whitespace() || c == '(' || c == ')' {
            if !cur.is_empty() {
                out.push((std::mem::take(&mut cur), start));
            }
            if c == '(' || c == ')' {
                out.push((c.to_string(), col));
            }
        } else {
            if cur.is_empty() {
                start = col;
            }
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        out.push((cur, start));
    }
    out
}

struct P<'a> {
    toks: Vec<(String, usize)>,
    pos: usize,
    end: usize,
    inputs: &'a [InputVariable],
    outputs: &'a [OutputVariable],
    hedges: &'a [Hedge],
}

impl P<'_> {
    fn peek(&self) -> Option<&str> {
        self.toks.get(self.pos).map(|t| t.0.as_str())
    }
    fn col(&self) -> usize {
        self.toks.get(self.pos).map_or(self.end, |t| t.1)
    }
    fn err(&self, msg: String) -> FuzzyError {
        FuzzyError::at(0, self.col(), msg)
    }
    fn found(&self) -> String {
        match self.peek() {
            Some(t) => format!("'{t}'"),
            None => "end of rule".to_string(),
        }
    }
    fn hedge(&self, word: &str) -> Option<Hedge> {
        Hedge::builtin(word).or_else(|| self.hedges.iter().find(|h| h.name() == word).cloned())
    }

    fn variable_names(&self) -> String {
        let ins: Vec<&str> = self.inputs.iter().map(|v| v.name.as_str()).collect();
        let outs: Vec<&str> = self.outputs.iter().map(|v| v.name.as_str()).collect();
        format!("inputs: {}; outputs: {}", ins.join(", "), outs.join(", "))
    }

    fn or_expr(&mut self, depth: usize) -> Result<Antecedent, FuzzyError> {
        if depth > 100 {
            return Err(self.err("antecedent nested too deeply".into()));
        }
        let mut left = self.and_expr(depth)?;
        while self.peek() == Some("or") {
            self.pos += 1;
            let right = self.and_expr(depth)?;
            left = Antecedent::Or(Box::new(left), Box::new(right));
        }
        Ok(left)
    }

    fn and_expr(&mut self, depth: usize) -> Result<Antecedent, FuzzyError> {
        let mut left = self.primary(depth)?;
        while self.peek() == Some("and") {
            self.pos += 1;
            let right = self.primary(depth)?;
            left = Antecedent::And(Box::new(left), Box::new(right));
        }
        Ok(left)
    }

    fn primary(&mut self, depth: usize) -> Result<Antecedent, FuzzyError> {
        if self.peek() == Some("(") {
            self.pos += 1;
            let inner = self.or_expr(depth + 1)?;
            if self.peek() != Some(")") {
                return Err(self.err(format!(
                    "expected ')' or 'and'/'or', found {}",
                    self.found()
                )));
            }
            self.pos += 1;
            return Ok(inner);
        }
        let Some(name) = self.peek().map(str::to_string) else {
            return Err(self.err("expected a variable, found end of rule".into()));
        };
        if name == "then" || name == ")" || name == "and" || name == "or" {
            return Err(self.err(format!("expected a variable, found '{name}'")));
        }
        // fuzzylite looks names up in a dict built in declaration order (inputs, then
        // outputs): a later declaration of the same name wins
        let (variable, terms): (VariableRef, Vec<&str>) =
            if let Some(o) = self.outputs.iter().rposition(|v| v.name == name) {
                (
                    VariableRef::Output(o),
                    self.outputs[o]
                        .terms
                        .iter()
                        .map(|t| t.name.as_str())
                        .collect(),
                )
            } else if let Some(i) = self.inputs.iter().rposition(|v| v.name == name) {
                (
                    VariableRef::Input(i),
                    self.inputs[i]
                        .terms
                        .iter()
                        .map(|t| t.name.as_str())
                        .collect(),
                )
            } else {
                return Err(self.err(format!(
                    "undefined variable '{name}' ({})",
                    self.variable_names()
                )));
            };
        self.pos += 1;
        if self.peek() != Some("is") {
            return Err(self.err(format!(
                "expected keyword 'is' after '{name}', found {}",
                self.found()
            )));
        }
        self.pos += 1;
        let mut hedges = Vec::new();
        loop {
            let Some(word) = self.peek().map(str::to_string) else {
                return Err(self.err(format!(
                    "expected a hedge or a term of '{name}', found end of rule"
                )));
            };
            if let Some(h) = self.hedge(&word) {
                self.pos += 1;
                let any = h == Hedge::Any;
                hedges.push(h);
                if any {
                    return Ok(Antecedent::Proposition {
                        variable,
                        hedges,
                        term: None,
                    });
                }
                continue;
            }
            if let Some(t) = terms.iter().rposition(|t| *t == word) {
                self.pos += 1;
                return Ok(Antecedent::Proposition {
                    variable,
                    hedges,
                    term: Some(t),
                });
            }
            return Err(self.err(format!(
                "variable '{name}' has no term '{word}' (terms: {}; hedges: any, extremely, not, seldom, somewhat, very)",
                terms.join(", ")
            )));
        }
    }

    fn conclusions(&mut self) -> Result<Vec<Conclusion>, FuzzyError> {
        let mut out = Vec::new();
        loop {
            let Some(name) = self.peek().map(str::to_string) else {
                return Err(self.err("expected an output variable, found end of rule".into()));
            };
            let Some(o) = self.outputs.iter().rposition(|v| v.name == name) else {
                let msg = if self.inputs.iter().any(|v| v.name == name) {
                    format!("'{name}' is an input variable; a consequent needs an output variable")
                } else {
                    format!(
                        "undefined output variable '{name}' ({})",
                        self.variable_names()
                    )
                };
                return Err(self.err(msg));
            };
            self.pos += 1;
            if self.peek() != Some("is") {
                return Err(self.err(format!(
                    "expected keyword 'is' after '{name}', found {}",
                    self.found()
                )));
            }
            self.pos += 1;
            let mut hedges = Vec::new();
            let term = loop {
                let Some(word) = self.peek().map(str::to_string) else {
                    return Err(self.err(format!(
                        "expected a hedge or a term of '{name}', found end of rule"
                    )));
                };
                if let Some(h) = self.hedge(&word) {
                    self.pos += 1;
                    hedges.push(h);
                    continue;
                }
                if let Some(t) = self.outputs[o].term_index(&word) {
                    self.pos += 1;
                    break t;
                }
                let terms: Vec<&str> = self.outputs[o]
                    .terms
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect();
                return Err(self.err(format!(
                    "output '{name}' has no term '{word}' (terms: {})",
                    terms.join(", ")
                )));
            };
            out.push(Conclusion {
                output: o,
                hedges,
                term,
            });
            match self.peek() {
                Some("and") => self.pos += 1,
                _ => return Ok(out),
            }
        }
    }
}

/// Parse one rule against the given variables. Error columns are 1-based in `text`
/// (the line is 0: the caller adds it).
pub fn parse_rule(
    text: &str,
    inputs: &[InputVariable],
    outputs: &[OutputVariable],
    hedges: &[Hedge],
) -> Result<Rule, FuzzyError> {
    let text = text.split('#').next().unwrap_or("").trim();
    let mut p = P {
        toks: tokens(text),
        pos: 0,
        end: text.chars().count() + 1,
        inputs,
        outputs,
        hedges,
    };
    if p.peek() != Some("if") {
        return Err(p.err(format!("expected keyword 'if', found {}", p.found())));
    }
    p.pos += 1;
    let antecedent = p.or_expr(0)?;
    if p.peek() != Some("then") {
        return Err(p.err(format!(
            "expected 'and', 'or' or keyword 'then', found {}",
            p.found()
        )));
    }
    p.pos += 1;
    let conclusions = p.conclusions()?;
    let mut weight = 1.0;
    if p.peek() == Some("with") {
        p.pos += 1;
        let Some(w) = p.peek().map(str::to_string) else {
            return Err(p.err("expected the rule weight after 'with', found end of rule".into()));
        };
        weight = parse_number(&w)
            .ok_or_else(|| p.err(format!("expected a number as rule weight, found '{w}'")))?;
        p.pos += 1;
    }
    if p.peek().is_some() {
        return Err(p.err(format!(
            "expected 'and', 'with' or end of rule, found {}",
            p.found()
        )));
    }
    Ok(Rule {
        text: text.to_string(),
        enabled: true,
        weight,
        antecedent,
        conclusions,
    })
}
