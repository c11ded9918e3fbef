//! `kind = "python"`: the actor table's `path`, `class` and `python` fields and its
//! typed ports, parsed here and checked without starting anything (the file exists, it
//! defines the class at top level, every port's type is a schema type).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use toml::Spanned;

use super::diag::{Diagnostic, SourceMap, closest};
use crate::actor::{Direction, Ports};

/// The kind name of Python actors.
pub const PYTHON_KIND: &str = "python";

/// A port's message type as the manifest names it (`type = "WalkCommand"`).
#[derive(Debug, Clone)]
pub struct PortType {
    /// The name as written (`WalkCommand` or `ambit::WalkCommand`).
    pub name: String,
    pub(crate) span: Range<usize>,
}

/// The Python side of a `kind = "python"` actor.
#[derive(Debug, Clone)]
pub struct PythonSpec {
    /// The Python file, as written (relative paths resolve against the manifest's
    /// [`base_dir`](super::Manifest::base_dir)).
    pub path: String,
    /// The class in that file the actor instantiates.
    pub class: String,
    /// The interpreter, as written (`None`: `$AMBIT_PYTHON`, else `python3`).
    pub python: Option<String>,
    /// Publisher port -> message type.
    pub publish: BTreeMap<String, PortType>,
    /// Subscriber port -> message type.
    pub subscribe: BTreeMap<String, PortType>,
    pub(crate) path_span: Range<usize>,
    pub(crate) class_span: Range<usize>,
}

impl PythonSpec {
    /// The interpreter a run starts: the manifest's `python`, else `$AMBIT_PYTHON`, else
    /// `python3`.
    pub fn interpreter(&self) -> String {
        self.python
            .clone()
            .or_else(|| std::env::var("AMBIT_PYTHON").ok())
            .unwrap_or_else(|| "python3".into())
    }
}

/// The schema type a manifest names (`WalkCommand` or `ambit::WalkCommand`).
pub fn schema_type(name: &str) -> Option<ambit_schemas::registry::TypeInfo> {
    let full = if name.starts_with("ambit::") {
        name.to_string()
    } else {
        format!("ambit::{name}")
    };
    ambit_schemas::registry::find(&full)
}

/// The top-level classes a Python source defines (`class Name:` / `class Name(...):` at
/// column 0), in order. A static scan: nothing is imported or run.
pub fn top_level_classes(source: &str) -> Vec<&str> {
    source
        .lines()
        .filter_map(|l| l.strip_prefix("class"))
        .filter(|rest| rest.starts_with([' ', '\t']))
        .filter_map(|rest| {
            let rest = rest.trim_start();
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            let (name, after) = rest.split_at(end);
            let ok = !name.is_empty() && after.trim_start().starts_with(['(', ':']);
            ok.then_some(name)
        })
        .collect()
}

/// The `path`, `class` and `python` fields of an actor table.
pub(super) struct PythonFields {
    pub path: Option<Spanned<String>>,
    pub class: Option<Spanned<String>>,
    pub python: Option<Spanned<String>>,
}

/// The [`PythonSpec`] of a `kind = "python"` actor (`None` for other kinds); refuses the
/// Python fields and port types on other kinds and requires them on Python actors.
pub(super) fn python_spec(
    map: &SourceMap<'_>,
    kind: &str,
    kind_span: Option<std::ops::Range<usize>>,
    f: PythonFields,
    (publish, pub_types): (&BTreeMap<String, String>, BTreeMap<String, PortType>),
    (subscribe, sub_types): (&BTreeMap<String, String>, BTreeMap<String, PortType>),
    diags: &mut Vec<Diagnostic>,
) -> Option<PythonSpec> {
    if kind != PYTHON_KIND {
        for (field, v) in [
            ("path", &f.path),
            ("class", &f.class),
            ("python", &f.python),
        ] {
            if let Some(v) = v {
                diags.push(map.at(
                    Some(v.span()),
                    format!(
                        "`{field}` is a field of kind = \"python\" actors only, not of `{kind}`"
                    ),
                    "remove it (a Rust kind's files go in its config table)",
                ));
            }
        }
        for t in pub_types.values().chain(sub_types.values()) {
            diags.push(map.at(
                Some(t.span.clone()),
                format!("a port `type` is for kind = \"python\" actors only (`{kind}` declares its own port types)"),
                "map the port to its topic only: port = \"topic\" or port = { topic = \"...\" }",
            ));
        }
        return None;
    }
    let mut missing = false;
    for (field, v) in [("path", &f.path), ("class", &f.class)] {
        if v.is_none() {
            missing = true;
            diags.push(map.at(
                kind_span.clone(),
                format!("a kind = \"python\" actor needs `{field}`"),
                "add path = \"policies/expert.py\" (relative to the manifest) and class = \"Expert\"",
            ));
        }
    }
    for (ports, types, word) in [
        (publish, &pub_types, "publish"),
        (subscribe, &sub_types, "subscribe"),
    ] {
        for port in ports.keys().filter(|p| !types.contains_key(*p)) {
            missing = true;
            diags.push(map.at(
                kind_span.clone(),
                format!("{word} port `{port}` of a kind = \"python\" actor has no type"),
                format!(
                    "give its message type: {port} = {{ topic = \"{}\", type = \"WalkCommand\" }}",
                    ports[port]
                ),
            ));
        }
    }
    if missing {
        return None;
    }
    let (path, class) = (f.path?, f.class?);
    Some(PythonSpec {
        path_span: path.span(),
        class_span: class.span(),
        path: path.into_inner(),
        class: class.into_inner(),
        python: f.python.map(|p| p.into_inner()),
        publish: pub_types,
        subscribe: sub_types,
    })
}

/// Checks a Python actor's file, class and port types, and declares its ports on
/// `ports` (so the topic checks see their types). Returns false when it found a
/// problem (pushed to `diags`).
pub(super) fn declare(
    name: &str,
    py: &PythonSpec,
    base: &Path,
    map: &SourceMap<'_>,
    ports: &mut Ports<'_>,
    diags: &mut Vec<Diagnostic>,
) -> bool {
    let before = diags.len();
    let file = base.join(&py.path);
    match std::fs::read_to_string(&file) {
        Err(e) => diags.push(map.at(
            Some(py.path_span.clone()),
            format!("actor `{name}`: cannot read `{}`: {e}", file.display()),
            format!(
                "give the Python file's path relative to {} (or an absolute path)",
                if base.as_os_str().is_empty() {
                    "the working directory".to_string()
                } else {
                    format!("`{}`", base.display())
                }
            ),
        )),
        Ok(source) => {
            let classes = top_level_classes(&source);
            if !classes.contains(&py.class.as_str()) {
                let hint = match closest(&py.class, classes.iter().copied()) {
                    Some(c) => format!("did you mean `{c}`?"),
                    None if classes.is_empty() => {
                        format!("`{}` defines no top-level class", file.display())
                    }
                    None => format!("its top-level classes are: {}", classes.join(", ")),
                };
                diags.push(map.at(
                    Some(py.class_span.clone()),
                    format!(
                        "actor `{name}`: `{}` defines no top-level class `{}`",
                        file.display(),
                        py.class
                    ),
                    hint,
                ));
            }
        }
    }
    for (ports_of, dir) in [
        (&py.publish, Direction::Publish),
        (&py.subscribe, Direction::Subscribe),
    ] {
        for (port, ty) in ports_of {
            match schema_type(&ty.name) {
                Some(info) => ports.declare_typed(port, dir, info.name, info.size),
                None => {
                    let known: Vec<&str> = ambit_schemas::registry::all_types()
                        .iter()
                        .map(|t| t.name.trim_start_matches("ambit::"))
                        .collect();
                    let short = ty.name.trim_start_matches("ambit::");
                    let hint = match closest(short, known.iter().copied()) {
                        Some(k) => format!("did you mean `{k}`? (types: {})", known.join(", ")),
                        None => format!("the schema types are: {}", known.join(", ")),
                    };
                    diags.push(map.at(
                        Some(ty.span.clone()),
                        format!(
                            "actor `{name}`: port `{port}` has type `{}`, which is not a schema type",
                            ty.name
                        ),
                        hint,
                    ));
                }
            }
        }
    }
    diags.len() == before
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_top_level_classes_only() {
        let src = "import x\nclass Expert:\n    class Inner:\n        pass\nclass  Other(Base):\nclassy = 1\nclass Bad\n# class Commented:\n";
        assert_eq!(top_level_classes(src), vec!["Expert", "Other"]);
    }

    #[test]
    fn schema_types_by_short_or_full_name() {
        assert_eq!(
            schema_type("WalkCommand").unwrap().name,
            "ambit::WalkCommand"
        );
        assert_eq!(schema_type("ambit::Pose").unwrap().size, 368);
        assert!(schema_type("Walkcommand").is_none());
    }
}
