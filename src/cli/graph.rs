//! `ambit graph MANIFEST [--format dot|mermaid]`: the actor/topic graph of a checked
//! manifest. Actors are boxes grouped by process; each topic is an edge from its
//! publisher to each subscriber, labelled `topic: type`; feedback edges are dashed. A
//! topic nobody in the manifest reads ends in a topic node of its own.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use ambit_runtime::manifest::ActorSpec;
use ambit_runtime::{CheckedManifest, Direction};
use anyhow::Result;
use clap::{Args, ValueEnum};

/// Output syntax.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum GraphFormat {
    /// Graphviz DOT (`dot -Tsvg`).
    Dot,
    /// Mermaid flowchart (renders in GitHub Markdown).
    Mermaid,
}

#[derive(Args)]
pub struct GraphArgs {
    /// Manifest file (TOML).
    pub manifest: PathBuf,
    /// Output syntax.
    #[arg(long, value_enum, default_value = "dot")]
    pub format: GraphFormat,
}

/// One edge of the graph: publisher actor -> subscriber actor (or topic node).
struct Edge {
    from: usize,
    to: Option<usize>,
    topic: String,
    type_name: &'static str,
    feedback: bool,
}

fn edges(c: &CheckedManifest) -> Vec<Edge> {
    let mut out = Vec::new();
    for p in c
        .bindings
        .iter()
        .filter(|b| b.direction == Direction::Publish)
    {
        let subs: Vec<_> = c
            .bindings
            .iter()
            .filter(|s| s.direction == Direction::Subscribe && s.topic == p.topic)
            .collect();
        if subs.is_empty() {
            out.push(Edge {
                from: p.actor,
                to: None,
                topic: p.topic.clone(),
                type_name: p.type_name,
                feedback: false,
            });
        }
        for s in subs {
            out.push(Edge {
                from: p.actor,
                to: Some(s.actor),
                topic: p.topic.clone(),
                type_name: p.type_name,
                feedback: s.feedback,
            });
        }
    }
    out
}

fn ident(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// Each process of the manifest that runs actors, with its actors' indices and
/// declarations.
fn processes(c: &CheckedManifest) -> Vec<(String, Vec<(usize, &ActorSpec)>)> {
    let m = &c.manifest;
    m.processes()
        .into_iter()
        .map(|p| {
            let members: Vec<_> = m
                .actors
                .iter()
                .enumerate()
                .filter(|(_, a)| a.process == p)
                .collect();
            (p, members)
        })
        .filter(|(_, members)| !members.is_empty())
        .collect()
}

/// The graph as Graphviz DOT.
pub fn dot(c: &CheckedManifest) -> String {
    let mut s = String::from("digraph ambit {\n  rankdir=LR;\n  node [shape=box];\n");
    for (p, members) in processes(c) {
        let _ = writeln!(
            s,
            "  subgraph cluster_{} {{\n    label=\"process {p}\";",
            ident(&p)
        );
        for (i, a) in members {
            let _ = writeln!(
                s,
                "    a{i} [label=\"{}\\n{} @ {} Hz\"];",
                a.name, a.kind, a.rate_hz
            );
        }
        s.push_str("  }\n");
    }
    for e in edges(c) {
        let label = format!("{}: {}", e.topic, e.type_name);
        let to = match e.to {
            Some(t) => format!("a{t}"),
            None => {
                let id = format!("t_{}", ident(&e.topic));
                let _ = writeln!(s, "  {id} [shape=ellipse, label=\"{}\"];", e.topic);
                id
            }
        };
        let style = if e.feedback { ", style=dashed" } else { "" };
        let _ = writeln!(s, "  a{} -> {to} [label=\"{label}\"{style}];", e.from);
    }
    s.push_str("}\n");
    s
}

/// The graph as a Mermaid flowchart.
pub fn mermaid(c: &CheckedManifest) -> String {
    let mut s = String::from("flowchart LR\n");
    for (p, members) in processes(c) {
        let _ = writeln!(s, "  subgraph {}[\"process {p}\"]", ident(&p));
        for (i, a) in members {
            let _ = writeln!(
                s,
                "    a{i}[\"{}<br/>{} @ {} Hz\"]",
                a.name, a.kind, a.rate_hz
            );
        }
        s.push_str("  end\n");
    }
    for e in edges(c) {
        let to = match e.to {
            Some(t) => format!("a{t}"),
            None => format!("t_{}([\"{}\"])", ident(&e.topic), e.topic),
        };
        let arrow = if e.feedback { "-.->" } else { "-->" };
        let _ = writeln!(
            s,
            "  a{} {arrow}|\"{}: {}\"| {to}",
            e.from, e.topic, e.type_name
        );
    }
    s
}

pub fn run(a: GraphArgs) -> Result<ExitCode> {
    let checked = match ambit_runtime::CheckedManifest::load(&a.manifest, crate::active_registry())
    {
        Ok(c) => c,
        Err(d) => {
            eprintln!("{d}");
            return Ok(ExitCode::from(2));
        }
    };
    print!(
        "{}",
        match a.format {
            GraphFormat::Dot => dot(&checked),
            GraphFormat::Mermaid => mermaid(&checked),
        }
    );
    Ok(ExitCode::SUCCESS)
}
