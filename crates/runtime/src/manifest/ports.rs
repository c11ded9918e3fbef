//! The `publish` and `subscribe` maps of an actor table: port -> topic, or port ->
//! `{ topic, feedback, type }` (`type` for `kind = "python"` only).

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::python::PortType;

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawSub {
    Topic(String),
    Detailed {
        /// Default: the port's own name.
        topic: Option<String>,
        #[serde(default)]
        feedback: bool,
        /// The message type (`kind = "python"` only).
        #[serde(rename = "type")]
        ty: Option<String>,
    },
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawPub {
    Topic(String),
    Detailed {
        /// Default: the port's own name.
        topic: Option<String>,
        /// The message type (`kind = "python"` only).
        #[serde(rename = "type")]
        ty: String,
    },
}

/// The port maps of one actor, parsed.
pub(super) struct PortMaps {
    /// Publisher port -> topic.
    pub publish: BTreeMap<String, String>,
    /// Subscriber port -> topic.
    pub subscribe: BTreeMap<String, String>,
    /// Subscriber ports marked `feedback`.
    pub feedback: BTreeSet<String>,
    /// Where each port's entry is.
    pub port_spans: BTreeMap<String, Range<usize>>,
    /// Publisher port -> `type`, where given.
    pub pub_types: BTreeMap<String, PortType>,
    /// Subscriber port -> `type`, where given.
    pub sub_types: BTreeMap<String, PortType>,
}

/// Reads the raw maps; a detailed entry without `topic` maps the port to its own name.
pub(super) fn port_maps(
    publish_raw: BTreeMap<String, Spanned<RawPub>>,
    subscribe_raw: BTreeMap<String, Spanned<RawSub>>,
) -> PortMaps {
    let mut subscribe = BTreeMap::new();
    let mut feedback = BTreeSet::new();
    let mut port_spans = BTreeMap::new();
    let mut sub_types = BTreeMap::new();
    let mut pub_types = BTreeMap::new();
    for (port, s) in subscribe_raw {
        let sp = s.span();
        port_spans.insert(port.clone(), sp.clone());
        match s.into_inner() {
            RawSub::Topic(t) => {
                subscribe.insert(port, t);
            }
            RawSub::Detailed {
                topic,
                feedback: fb,
                ty,
            } => {
                if fb {
                    feedback.insert(port.clone());
                }
                if let Some(ty) = ty {
                    sub_types.insert(port.clone(), PortType { name: ty, span: sp });
                }
                subscribe.insert(port.clone(), topic.unwrap_or(port));
            }
        }
    }
    let mut publish = BTreeMap::new();
    for (port, t) in publish_raw {
        let sp = t.span();
        port_spans.insert(port.clone(), sp.clone());
        match t.into_inner() {
            RawPub::Topic(t) => {
                publish.insert(port, t);
            }
            RawPub::Detailed { topic, ty } => {
                pub_types.insert(port.clone(), PortType { name: ty, span: sp });
                publish.insert(port.clone(), topic.unwrap_or(port));
            }
        }
    }
    PortMaps {
        publish,
        subscribe,
        feedback,
        port_spans,
        pub_types,
        sub_types,
    }
}
