//! FLL (fuzzylite language) import: text -> [`EngineDef`].
//!
//! Line-oriented like fuzzylite's `FllImporter`: `key: value` lines, `#` starts a comment,
//! sections `Engine:`, `InputVariable:`, `OutputVariable:`, `RuleBlock:`. Every error
//! carries the line and column and says what was expected. Rules and formulas are
//! resolved after the whole text is read, so sections may come in any order.
//! Extension: `conjunction: Function <formula in a, b>` (likewise for the other norms).

use super::activation::Activation;
use super::defuzzifier::Defuzzifier;
use super::engine_def::EngineDef;
use super::error::FuzzyError;
use super::function::Expr;
use super::norm::{SNorm, TNorm};
use super::rule::RuleBlock;
use super::rule_parser::parse_rule;
use super::term::{Term, TermKind, parse_number};
use super::variable::{InputVariable, OutputVariable};

#[derive(Clone, Copy, PartialEq)]
enum Section {
    None,
    Engine,
    Input,
    Output,
    Block,
}

/// fuzzylite's `Op.as_identifier`: keep alphanumerics and `_`, never start with a digit.
fn as_identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if s.is_empty() {
        s.push('_');
    }
    if s.chars().next().is_some_and(|c| c.is_numeric()) {
        s.insert(0, '_');
    }
    if s != name {
        tracing::warn!(name, renamed = %s, "FLL name is not an identifier; renamed as fuzzylite does");
    }
    s
}

fn col_of(line: &str, byte: usize) -> usize {
    line[..byte.min(line.len())].chars().count() + 1
}

fn parse_bool(v: &str, line: usize, col: usize) -> Result<bool, FuzzyError> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(FuzzyError::at(
            line,
            col,
            format!("expected 'true' or 'false', found '{v}'"),
        )),
    }
}

fn parse_tnorm(v: &str, line: usize, col: usize) -> Result<Option<TNorm>, FuzzyError> {
    TNorm::parse_spec(v).map_err(|m| FuzzyError::at(line, col, m))
}

fn parse_snorm(v: &str, line: usize, col: usize) -> Result<Option<SNorm>, FuzzyError> {
    SNorm::parse_spec(v).map_err(|m| FuzzyError::at(line, col, m))
}

fn parse_range(v: &str, line: usize, col: usize) -> Result<(f64, f64), FuzzyError> {
    let parts: Vec<&str> = v.split_whitespace().collect();
    if parts.len() != 2 {
        return Err(FuzzyError::at(
            line,
            col,
            format!("expected 'range: MINIMUM MAXIMUM', found '{v}'"),
        ));
    }
    let a = parse_number(parts[0]).ok_or_else(|| {
        FuzzyError::at(
            line,
            col,
            format!("expected a number, found '{}'", parts[0]),
        )
    })?;
    let b = parse_number(parts[1]).ok_or_else(|| {
        FuzzyError::at(
            line,
            col,
            format!("expected a number, found '{}'", parts[1]),
        )
    })?;
    Ok((a, b))
}

/// Split `NAME KIND PARAMS` of a term line, with the byte offsets of kind and params.
fn term_line(value: &str) -> Option<(&str, &str, &str, usize, usize)> {
    let v = value.trim_start();
    let name_end = v.find(char::is_whitespace)?;
    let name = &v[..name_end];
    let rest = v[name_end..].trim_start();
    let kind_end = rest.find(char::is_whitespace).unwrap_or(rest.len());
    let kind = &rest[..kind_end];
    let params = rest[kind_end..].trim();
    let params_off = value.len() - rest[kind_end..].trim_start().len();
    let kind_off = value.len() - rest.len();
    Some((name, kind, params, kind_off, params_off))
}

struct PendingRule {
    block: usize,
    text: String,
    line: usize,
    col: usize,
}

struct PendingFormula {
    names: Vec<String>,
    term: String,
    line: usize,
    col: usize,
}

/// Parse FLL text. Errors are `line:column: message` (add the path with
/// [`FuzzyError::with_file`]).
pub fn parse_fll(text: &str) -> Result<EngineDef, FuzzyError> {
    let mut def = EngineDef::default();
    let mut section = Section::None;
    let mut rules: Vec<PendingRule> = Vec::new();
    let mut formulas: Vec<PendingFormula> = Vec::new();
    let expected_keys = |s: Section| -> &'static str {
        match s {
            Section::Engine => "description, InputVariable, OutputVariable, RuleBlock",
            Section::Input => "description, enabled, range, lock-range, term",
            Section::Output => {
                "description, enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous, term"
            }
            Section::Block => {
                "description, enabled, conjunction, disjunction, implication, activation, rule"
            }
            Section::None => "Engine, InputVariable, OutputVariable, RuleBlock",
        }
    };
    for (ln0, raw) in text.lines().enumerate() {
        let line_no = ln0 + 1;
        let content = raw.split('#').next().unwrap_or("");
        let trimmed = content.trim();
        if trimmed.is_empty() {
            continue;
        }
        let key_byte = content.len() - content.trim_start().len();
        let key_col = col_of(raw, key_byte);
        let Some(colon) = content.find(':') else {
            return Err(FuzzyError::at(
                line_no,
                key_col,
                format!("expected 'key: value', found '{trimmed}' (missing ':')"),
            ));
        };
        let key = content[..colon].trim();
        let after = &content[colon + 1..];
        let value = after.trim();
        let value_byte = colon + 1 + (after.len() - after.trim_start().len());
        let vcol = col_of(raw, value_byte);
        match key {
            "Engine" => {
                section = Section::Engine;
                def.name = value.to_string();
                continue;
            }
            "InputVariable" => {
                section = Section::Input;
                def.inputs.push(InputVariable::new(
                    as_identifier(value),
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                ));
                continue;
            }
            "OutputVariable" => {
                section = Section::Output;
                def.outputs.push(OutputVariable::new(
                    as_identifier(value),
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                ));
                continue;
            }
            "RuleBlock" => {
                section = Section::Block;
                let mut b = RuleBlock::new(value);
                b.activation = None;
                def.blocks.push(b);
                continue;
            }
            _ => {}
        }
        let bad_key = || {
            FuzzyError::at(
                line_no,
                key_col,
                format!(
                    "'{key}' is not a valid property here; expected one of: {}",
                    expected_keys(section)
                ),
            )
        };
        match section {
            Section::None => return Err(bad_key()),
            Section::Engine => match key {
                "description" => def.description = value.to_string(),
                _ => return Err(bad_key()),
            },
            Section::Input => {
                let Some(v) = def.inputs.last_mut() else {
                    return Err(bad_key());
                };
                match key {
                    "description" => v.description = value.to_string(),
                    "enabled" => v.enabled = parse_bool(value, line_no, vcol)?,
                    "range" => (v.minimum, v.maximum) = parse_range(value, line_no, vcol)?,
                    "lock-range" => v.lock_range = parse_bool(value, line_no, vcol)?,
                    "term" => {
                        let t = parse_term(after, raw, colon + 1, line_no, &mut formulas)?;
                        v.terms.push(t);
                    }
                    _ => return Err(bad_key()),
                }
            }
            Section::Output => {
                let Some(v) = def.outputs.last_mut() else {
                    return Err(bad_key());
                };
                match key {
                    "description" => v.description = value.to_string(),
                    "enabled" => v.enabled = parse_bool(value, line_no, vcol)?,
                    "range" => (v.minimum, v.maximum) = parse_range(value, line_no, vcol)?,
                    "lock-range" => v.lock_range = parse_bool(value, line_no, vcol)?,
                    "lock-previous" => v.lock_previous = parse_bool(value, line_no, vcol)?,
                    "default" => {
                        v.default_value = parse_number(value).ok_or_else(|| {
                            FuzzyError::at(
                                line_no,
                                vcol,
                                format!("expected a number (or nan), found '{value}'"),
                            )
                        })?
                    }
                    "aggregation" => v.aggregation = parse_snorm(value, line_no, vcol)?,
                    "defuzzifier" => {
                        v.defuzzifier =
                            Defuzzifier::parse(value).map_err(|e| e.or_at(line_no, vcol))?
                    }
                    "term" => {
                        let t = parse_term(after, raw, colon + 1, line_no, &mut formulas)?;
                        v.terms.push(t);
                    }
                    _ => return Err(bad_key()),
                }
            }
            Section::Block => {
                let n = def.blocks.len();
                let Some(b) = def.blocks.last_mut() else {
                    return Err(bad_key());
                };
                match key {
                    "description" => b.description = value.to_string(),
                    "enabled" => b.enabled = parse_bool(value, line_no, vcol)?,
                    "conjunction" => b.conjunction = parse_tnorm(value, line_no, vcol)?,
                    "disjunction" => b.disjunction = parse_snorm(value, line_no, vcol)?,
                    "implication" => b.implication = parse_tnorm(value, line_no, vcol)?,
                    "activation" => {
                        b.activation =
                            Activation::parse(value).map_err(|e| e.or_at(line_no, vcol))?
                    }
                    "rule" => rules.push(PendingRule {
                        block: n - 1,
                        text: value.to_string(),
                        line: line_no,
                        col: vcol,
                    }),
                    _ => return Err(bad_key()),
                }
            }
        }
    }
    for f in &formulas {
        for n in &f.names {
            if def.input_index(n).is_none() && def.output_index(n).is_none() {
                return Err(FuzzyError::at(
                    f.line,
                    f.col,
                    format!(
                        "undefined variable '{n}' in the formula of Function term '{}'",
                        f.term
                    ),
                ));
            }
        }
    }
    for r in rules {
        let rule = parse_rule(&r.text, &def.inputs, &def.outputs, &def.hedges)
            .map_err(|e| FuzzyError::at(r.line, r.col + e.column.saturating_sub(1), e.message))?;
        def.blocks[r.block].rules.push(rule);
    }
    Ok(def)
}

fn parse_term(
    after: &str,
    raw: &str,
    after_byte: usize,
    line: usize,
    formulas: &mut Vec<PendingFormula>,
) -> Result<Term, FuzzyError> {
    let lead = after.len() - after.trim_start().len();
    let vcol = col_of(raw, after_byte + lead);
    let Some((name, kind, params, kind_off, params_off)) = term_line(after) else {
        return Err(FuzzyError::at(
            line,
            vcol,
            format!(
                "expected 'term: NAME KIND PARAMETERS', found '{}'",
                after.trim()
            ),
        ));
    };
    let name = as_identifier(name);
    let kind_byte = after_byte + kind_off;
    let pcol = col_of(raw, after_byte + params_off);
    if kind == "Function" {
        let expr = Expr::parse(params)
            .map_err(|e| FuzzyError::at(line, pcol + e.column.saturating_sub(1), e.message))?;
        formulas.push(PendingFormula {
            names: expr.variable_names().to_vec(),
            term: name.clone(),
            line,
            col: pcol,
        });
        return Ok(Term::new(name, TermKind::Function { expr }));
    }
    if !super::term::TERM_KINDS.contains(&kind) {
        return Err(FuzzyError::at(
            line,
            col_of(raw, kind_byte),
            format!(
                "unknown term kind '{kind}' for term '{name}'; expected one of: {}",
                super::term::TERM_KINDS.join(", ")
            ),
        ));
    }
    Term::from_fll(&name, kind, params).map_err(|e| e.or_at(line, pcol))
}
