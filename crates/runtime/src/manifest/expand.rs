//! `${VAR}` and `${VAR:-default}` in the manifest's strings, from the environment:
//! `url = "${NAO_URL:-tcp://nao.local:9559}"` (as in sh, the default also replaces a
//! variable set to the empty string).
//!
//! Expanded before the TOML is read, inside string literals only (basic `"..."`,
//! literal `'...'` and their multi-line forms; comments, keys outside quotes and
//! numbers are left alone), so every string of every table takes it. `$$` is a literal
//! `$`. A value is escaped for the string it lands in, and never adds a line, so later
//! diagnostics keep their line numbers. A variable that is unset, with no default, is an
//! error at its place in the manifest.

use super::diag::{Diagnostic, SourceMap};

/// `text` with every `${...}` inside a string literal replaced through `lookup`, or the
/// unset variables' places.
pub(super) fn expand_env(
    map: &SourceMap<'_>,
    lookup: &dyn Fn(&str) -> Option<String>,
) -> Result<String, Vec<Diagnostic>> {
    let text = map.text;
    let b = text.as_bytes();
    let (mut out, mut errs) = (String::with_capacity(text.len()), Vec::new());
    let mut i = 0;
    // (closing delimiter, escapes allowed) of the string literal we are in.
    let mut inside: Option<(&'static str, bool)> = None;
    while i < b.len() {
        let rest = &text[i..];
        match inside {
            None => {
                let (open, close, esc) = if rest.starts_with("\"\"\"") {
                    ("\"\"\"", "\"\"\"", true)
                } else if rest.starts_with("'''") {
                    ("'''", "'''", false)
                } else if rest.starts_with('"') {
                    ("\"", "\"", true)
                } else if rest.starts_with('\'') {
                    ("'", "'", false)
                } else if rest.starts_with('#') {
                    let end = rest.find('\n').unwrap_or(rest.len());
                    out.push_str(&rest[..end]);
                    i += end;
                    continue;
                } else {
                    let c = rest.chars().next().unwrap_or_default();
                    out.push(c);
                    i += c.len_utf8();
                    continue;
                };
                out.push_str(open);
                i += open.len();
                inside = Some((close, esc));
            }
            Some((close, esc)) => {
                if esc && rest.starts_with('\\') {
                    let n = rest.chars().nth(1).map_or(0, char::len_utf8);
                    out.push_str(&rest[..1 + n]);
                    i += 1 + n;
                } else if rest.starts_with(close) {
                    out.push_str(close);
                    i += close.len();
                    inside = None;
                } else if rest.starts_with("$$") {
                    out.push('$');
                    i += 2;
                } else if rest.starts_with("${") {
                    let line = &rest[..rest.find('\n').unwrap_or(rest.len())];
                    let Some(end) = line.find('}') else {
                        errs.push(map.at(
                            Some(i..i + 2),
                            "`${` without its closing `}`",
                            "write `${NAME}` or `${NAME:-default}`; `$$` is a literal `$`",
                        ));
                        break;
                    };
                    let body = &rest[2..end];
                    let (name, default) = match body.split_once(":-") {
                        Some((n, d)) => (n, Some(d)),
                        None => (body, None),
                    };
                    let valid = !name.is_empty()
                        && name.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_')
                        && !name.as_bytes()[0].is_ascii_digit();
                    if !valid {
                        errs.push(map.at(
                            Some(i..i + end + 1),
                            format!("`${{{body}}}`: `{name}` is not an environment variable name"),
                            "names are letters, digits and `_`, not starting with a digit",
                        ));
                    } else {
                        // As in sh: `:-` takes the default for an unset or empty variable.
                        let value = match (lookup(name), default) {
                            (Some(v), Some(d)) if v.is_empty() => Some(d.to_string()),
                            (None, d) => d.map(str::to_string),
                            (v, _) => v,
                        };
                        match value {
                            Some(v) if !esc && v.contains(['\'', '\n', '\r']) => {
                                errs.push(map.at(
                                    Some(i..i + end + 1),
                                    format!("`{name}`'s value has a quote or a line break, which a '...' string cannot hold"),
                                    "use a \"...\" string here",
                                ))
                            }
                            Some(v) => out.push_str(&escape(&v, esc)),
                            None => errs.push(map.at(
                                Some(i..i + end + 1),
                                format!("environment variable `{name}` is not set"),
                                format!(
                                    "set it (`export {name}=...`) or give a default: `${{{name}:-...}}`"
                                ),
                            )),
                        }
                    }
                    i += end + 1;
                } else {
                    let c = rest.chars().next().unwrap_or_default();
                    out.push(c);
                    i += c.len_utf8();
                }
            }
        }
    }
    if errs.is_empty() { Ok(out) } else { Err(errs) }
}

/// `v` as the body of a basic string (`esc`: quotes, backslashes and control
/// characters escaped) or of a literal one (as is: the caller refuses `'` and breaks).
fn escape(v: &str, esc: bool) -> String {
    let mut s = String::with_capacity(v.len());
    for c in v.chars() {
        match c {
            '"' | '\\' if esc => {
                s.push('\\');
                s.push(c);
            }
            '\n' if esc => s.push_str("\\n"),
            '\r' if esc => s.push_str("\\r"),
            '\t' if esc => s.push_str("\\t"),
            _ => s.push(c),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(text: &str) -> Result<String, Vec<Diagnostic>> {
        let env = |n: &str| match n {
            "NAO_URL" => Some("tcp://10.0.0.7:9559".to_string()),
            "QUOTE" => Some("a\"b\\c\nd".to_string()),
            "EMPTY" => Some(String::new()),
            _ => None,
        };
        expand_env(
            &SourceMap {
                file: "m.toml",
                text,
            },
            &env,
        )
    }

    #[test]
    fn set_variables_and_defaults_expand_in_strings() {
        let t = "url = \"${NAO_URL:-tcp://nao.local:9559}\"\nb = '${UNSET:-x y}'\nc = \"${EMPTY:-d}${EMPTY}\"";
        assert_eq!(
            run(t).unwrap(),
            "url = \"tcp://10.0.0.7:9559\"\nb = 'x y'\nc = \"d\""
        );
        // Nested tables and arrays are strings too.
        let t = "config = { u = [\"p=${NAO_URL}\", \"${UNSET:-}\"] }";
        assert_eq!(
            run(t).unwrap(),
            "config = { u = [\"p=tcp://10.0.0.7:9559\", \"\"] }"
        );
    }

    #[test]
    fn comments_and_escapes_are_left_alone_and_values_escaped() {
        let t = "# ${UNSET}\na = \"\\\"${QUOTE}\" # ${UNSET}\nb = \"$$HOME $x\"";
        let out = run(t).unwrap();
        assert_eq!(
            out,
            "# ${UNSET}\na = \"\\\"a\\\"b\\\\c\\nd\" # ${UNSET}\nb = \"$HOME $x\""
        );
        let v: toml::Table = toml::from_str(&out).unwrap();
        assert_eq!(v["a"].as_str(), Some("\"a\"b\\c\nd"));
    }

    #[test]
    fn an_unset_variable_without_default_is_reported_at_its_line() {
        let t = "[runtime]\ncycle = \"20ms\"\n\n[[actor]]\nconfig = { url = \"${NAO_URL}\", k = \"${NAO_KEY}\" }\n";
        let e = run(t).unwrap_err();
        assert_eq!(e.len(), 1);
        assert_eq!((e[0].line, e[0].column), (5, 37));
        assert_eq!(e[0].message, "environment variable `NAO_KEY` is not set");
        assert!(e[0].hint.contains("${NAO_KEY:-...}"), "{}", e[0].hint);
        let e = run("a = \"${1X}\"\nb = \"${OPEN\"").unwrap_err();
        assert_eq!(e.len(), 2);
        assert_eq!((e[0].line, e[1].line), (1, 2));
    }
}
