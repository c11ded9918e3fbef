//! Checks that need the registry: kinds, configs, ports and their types, publisher
//! counts and cycles; and the topological order of actors.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::rc::Rc;

use super::Manifest;
use super::diag::{Diagnostic, Diagnostics, SourceMap, closest};
use crate::actor::{Direction, Ports};
use crate::error::ActorError;
use crate::registry::Registry;

/// A port as the checked manifest binds it.
#[derive(Debug, Clone)]
pub struct PortBinding {
    /// Index of the actor in `manifest.actors`.
    pub actor: usize,
    /// Actor-local port name.
    pub port: String,
    /// Topic.
    pub topic: String,
    /// Payload type name.
    pub type_name: &'static str,
    /// Publish or subscribe.
    pub direction: Direction,
    /// A feedback subscription (excluded from the order).
    pub feedback: bool,
}

/// A manifest that passed every check.
#[derive(Debug, Clone)]
pub struct CheckedManifest {
    /// The manifest.
    pub manifest: Manifest,
    /// Every declared port.
    pub bindings: Vec<PortBinding>,
    /// Actor indices in topological order of their topics (ties: manifest order).
    pub order: Vec<usize>,
}

impl CheckedManifest {
    /// Parses and checks manifest text in one pass and reports every problem found, in
    /// source order: a TOML syntax error (or a field of the wrong name or type) stops the
    /// pass, any other problem does not, so e.g. a rate that does not fit the cycle and an
    /// unknown actor kind are reported together.
    pub fn parse(file: &str, text: &str, registry: &Registry) -> Result<Self, Diagnostics> {
        let (manifest, diags) = super::parse::parse(file, text).map_err(Diagnostics)?;
        manifest.check_after(registry, diags)
    }

    /// Reads, parses and checks a manifest file in one pass (see [`Self::parse`]).
    pub fn load(path: &std::path::Path, registry: &Registry) -> Result<Self, Diagnostics> {
        let (file, text) = Manifest::read(path)?;
        Self::parse(&file, &text, registry)
    }

    /// Topic -> payload type name, for every topic of the run.
    pub fn topic_types(&self) -> BTreeMap<&str, &'static str> {
        self.bindings
            .iter()
            .map(|b| (b.topic.as_str(), b.type_name))
            .collect()
    }
}

impl Manifest {
    /// Runs every check that needs the registry. Collects all problems, not the first.
    pub fn check(self, registry: &Registry) -> Result<CheckedManifest, Diagnostics> {
        self.check_after(registry, Vec::new())
    }

    /// [`Self::check`], adding its problems to `diags` (those found before it).
    fn check_after(
        self,
        registry: &Registry,
        mut diags: Vec<Diagnostic>,
    ) -> Result<CheckedManifest, Diagnostics> {
        let map = SourceMap {
            file: &self.file,
            text: &self.text,
        };
        let mut bindings = Vec::new();
        let clock = Rc::new(Cell::new(0));
        let base = self.base_dir();
        for (i, a) in self.actors.iter().enumerate() {
            let limits = |t: &str| self.limits(t);
            let mut ports =
                Ports::standalone(None, &a.publish, &a.subscribe, &limits, clock.clone());
            ports.set_base_dir(&base);
            let declared_ok = match (&a.python, a.kind == super::PYTHON_KIND) {
                (Some(py), _) => {
                    super::python::declare(&a.name, py, &base, &map, &mut ports, &mut diags)
                }
                // parse reported a Python actor without its fields already
                (None, true) => false,
                (None, false) => build_for_check(registry, a, &map, &mut ports, &mut diags),
            };
            if !declared_ok {
                continue;
            }
            let declared = ports.declared().to_vec();
            for (mapped, dir) in [
                (&a.publish, Direction::Publish),
                (&a.subscribe, Direction::Subscribe),
            ] {
                for port in mapped.keys() {
                    if !declared
                        .iter()
                        .any(|d| &d.port == port && d.direction == dir)
                    {
                        let have: Vec<_> = declared
                            .iter()
                            .filter(|d| d.direction == dir)
                            .map(|d| d.port.as_str())
                            .collect();
                        let word = if dir == Direction::Publish {
                            "publish"
                        } else {
                            "subscribe"
                        };
                        diags.push(map.at(
                            a.port_spans.get(port).cloned().or(Some(a.span.clone())),
                            format!(
                                "actor `{}` ({}) has no {word} port `{port}`",
                                a.name, a.kind
                            ),
                            if have.is_empty() {
                                format!("{} has no {word} ports", a.kind)
                            } else {
                                format!("its {word} ports are: {}", have.join(", "))
                            },
                        ));
                    }
                }
            }
            for d in declared {
                bindings.push(PortBinding {
                    actor: i,
                    feedback: d.direction == Direction::Subscribe && a.feedback.contains(&d.port),
                    port: d.port,
                    topic: d.topic,
                    type_name: d.type_name,
                    direction: d.direction,
                });
            }
        }
        let span_of = |b: &PortBinding| {
            let a = &self.actors[b.actor];
            a.port_spans.get(&b.port).cloned().unwrap_or(a.span.clone())
        };
        // One type per topic; publisher and subscriber counts within limits.
        let mut by_topic: BTreeMap<&str, Vec<&PortBinding>> = BTreeMap::new();
        for b in &bindings {
            by_topic.entry(b.topic.as_str()).or_default().push(b);
        }
        for (topic, bs) in &by_topic {
            let first = bs[0];
            for b in bs.iter().skip(1) {
                if b.type_name != first.type_name {
                    diags.push(map.at(
                        Some(span_of(b)),
                        format!(
                            "topic `{topic}` is {} as {} by actor `{}` but {} as {} by actor `{}`",
                            verb(first.direction),
                            first.type_name,
                            self.actors[first.actor].name,
                            verb(b.direction),
                            b.type_name,
                            self.actors[b.actor].name
                        ),
                        "a topic carries one type: map one of the ports to another topic",
                    ));
                }
            }
            let limits = self.limits(topic);
            let pubs: Vec<_> = bs
                .iter()
                .filter(|b| b.direction == Direction::Publish)
                .collect();
            if pubs.len() > limits.max_publishers {
                let b = pubs[limits.max_publishers];
                diags.push(map.at(
                    Some(span_of(b)),
                    format!("topic `{topic}` has {} publishers but allows {}", pubs.len(), limits.max_publishers),
                    format!("add [[topic]] name = \"{topic}\" with max_publishers = {}, or publish on another topic", pubs.len()),
                ));
            }
            let subs = bs
                .iter()
                .filter(|b| b.direction == Direction::Subscribe)
                .count();
            if subs > limits.max_subscribers {
                diags.push(map.at(
                    Some(span_of(bs[bs.len() - 1])),
                    format!(
                        "topic `{topic}` has {subs} subscribers but allows {}",
                        limits.max_subscribers
                    ),
                    format!("add [[topic]] name = \"{topic}\" with max_subscribers = {subs}"),
                ));
            }
        }
        // cycles among the actors that passed, whatever else is wrong
        let order = match topo_order(&self, &bindings) {
            Ok(order) => order,
            Err(cycle) => {
                diags.push(cycle_diagnostic(&self, &map, &bindings, &cycle));
                Vec::new()
            }
        };
        if !diags.is_empty() {
            diags.sort_by_key(|d| (d.line, d.column));
            return Err(Diagnostics(diags));
        }
        Ok(CheckedManifest {
            manifest: self,
            bindings,
            order,
        })
    }
}

/// Builds a Rust actor with unconnected `ports` to learn its ports; false (with the
/// problem in `diags`) when its kind is unknown or it refuses its config.
fn build_for_check(
    registry: &Registry,
    a: &super::ActorSpec,
    map: &SourceMap<'_>,
    ports: &mut Ports<'_>,
    diags: &mut Vec<Diagnostic>,
) -> bool {
    let Some(factory) = registry.get(&a.kind) else {
        let hint = match closest(&a.kind, registry.kinds().chain([super::PYTHON_KIND])) {
            Some(k) => format!("did you mean `{k}`? (`ambit kinds` lists all kinds)"),
            None => format!(
                "known kinds: {}",
                registry.kinds().collect::<Vec<_>>().join(", ")
            ),
        };
        diags.push(map.at(
            Some(a.kind_span.clone()),
            format!("unknown actor kind `{}`", a.kind),
            hint,
        ));
        return false;
    };
    match factory(a.config.clone(), ports) {
        Ok(_) => {}
        Err(ActorError::Config(msg)) => {
            let span = a.config_span.clone().unwrap_or(a.span.clone());
            let at = field_in(&msg)
                .and_then(|f| map.find_key(span.clone(), f))
                .unwrap_or(span);
            diags.push(map.at(
                        Some(at),
                        format!("config of actor `{}` ({}): {msg}", a.name, a.kind),
                        "fix the config table to the kind's fields (the kind's `Config` type documents them)",
                    ));
            return false;
        }
        Err(e) => {
            diags.push(map.at(
                Some(a.span.clone()),
                format!("actor `{}` ({}) refuses its setup: {e}", a.name, a.kind),
                "fix the actor's config or port maps",
            ));
            return false;
        }
    }
    true
}

/// The diagnostic for a cycle of actors, with the feedback mark that breaks it.
fn cycle_diagnostic(
    m: &Manifest,
    map: &SourceMap<'_>,
    bindings: &[PortBinding],
    cycle: &[(usize, String)],
) -> Diagnostic {
    let Some((start, _)) = cycle.first() else {
        // unreachable when the order is incomplete, kept so bad input never panics
        return map.at(
            None,
            "cycle in the actor graph",
            "mark one subscription of the loop as feedback = true",
        );
    };
    let path: Vec<String> = cycle
        .iter()
        .map(|(a, t)| format!("{} -[{t}]->", m.actors[*a].name))
        .collect();
    let first = &m.actors[*start];
    let last_topic = &cycle[cycle.len() - 1].1;
    let closing_sub = bindings
        .iter()
        .find(|b| {
            b.actor == *start && b.direction == Direction::Subscribe && &b.topic == last_topic
        })
        .map(|b| b.port.clone())
        .unwrap_or_else(|| "port".into());
    map.at(
        Some(first.span.clone()),
        format!("cycle in the actor graph: {} {}", path.join(" "), first.name),
        format!(
            "mark one subscription of the loop as feedback, e.g. in actor `{}`: subscribe = {{ {closing_sub} = {{ topic = \"{last_topic}\", feedback = true }} }} (it then reads the previous cycle's sample)",
            first.name
        ),
    )
}

fn verb(d: Direction) -> &'static str {
    match d {
        Direction::Publish => "published",
        Direction::Subscribe => "subscribed",
    }
}

/// The field a serde error message names (`unknown field `x``, `missing field `x``).
fn field_in(msg: &str) -> Option<&str> {
    let start = msg.find('`')? + 1;
    let end = start + msg[start..].find('`')?;
    Some(&msg[start..end])
}

/// Kahn's algorithm over actor -> actor edges (publisher to non-feedback subscriber),
/// ties broken by manifest order. On a cycle, returns it as (actor, topic to next).
fn topo_order(
    m: &Manifest,
    bindings: &[super::PortBinding],
) -> Result<Vec<usize>, Vec<(usize, String)>> {
    let n = m.actors.len();
    let mut edges: Vec<Vec<(usize, String)>> = vec![Vec::new(); n];
    let mut indeg = vec![0usize; n];
    for p in bindings
        .iter()
        .filter(|b| b.direction == Direction::Publish)
    {
        for s in bindings
            .iter()
            .filter(|b| b.direction == Direction::Subscribe && !b.feedback && b.topic == p.topic)
        {
            if p.actor != s.actor && !edges[p.actor].iter().any(|(t, _)| *t == s.actor) {
                edges[p.actor].push((s.actor, p.topic.clone()));
                indeg[s.actor] += 1;
            }
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut done = vec![false; n];
    while order.len() < n {
        let Some(next) = (0..n).find(|&i| !done[i] && indeg[i] == 0) else {
            // Every remaining node has a remaining predecessor, so walking predecessors
            // must repeat a node: the nodes between the repeats are a cycle. (Walking
            // successors could end in a node that is only fed by the cycle.)
            let mut seen = vec![(0..n).find(|&i| !done[i]).unwrap_or(0)];
            // topics[k]: the topic of the edge seen[k] -> seen[k - 1]
            let mut topics = vec![String::new()];
            loop {
                let at = seen[seen.len() - 1];
                let Some((p, topic)) = (0..n).filter(|&p| !done[p]).find_map(|p| {
                    edges[p]
                        .iter()
                        .find(|(t, _)| *t == at)
                        .map(|(_, topic)| (p, topic.clone()))
                }) else {
                    return Err(Vec::new());
                };
                if let Some(j) = seen.iter().position(|&a| a == p) {
                    let mut cycle = vec![(p, topic)];
                    for m in (j + 1..seen.len()).rev() {
                        cycle.push((seen[m], std::mem::take(&mut topics[m])));
                    }
                    return Err(cycle);
                }
                seen.push(p);
                topics.push(topic);
            }
        };
        done[next] = true;
        order.push(next);
        for (to, _) in &edges[next] {
            indeg[*to] -= 1;
        }
    }
    Ok(order)
}
