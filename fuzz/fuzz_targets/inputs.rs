//! The bodies of the fuzz targets, one function per parser at a trust boundary. Each
//! takes arbitrary bytes and panics only when the parser breaks its contract (a panic
//! inside the parser, an error without a place, a non-finite number let through).
//! Shared by the cargo-fuzz targets (`fuzz/fuzz_targets/*.rs`) and by
//! `tests/fuzz_corpus.rs`, which replays `fuzz/corpus/<target>/*` in ordinary CI.

#![allow(dead_code)] // each fuzz binary uses one of these

use std::cell::Cell;
use std::collections::BTreeMap;
use std::rc::Rc;

use ambit_actors::convert::{context_event_from_document, skeleton_from_bodies};
use ambit_fuzzy::{FuzzyEngine, from_toml, parse_fll};
use ambit_perception::body_frame::BodyFrame;
use ambit_perception::context_doc::to_context_document;
use ambit_perception::context_document::ContextDocument;
use ambit_perception::kinect_json::parse_kinect_frame;
use ambit_runtime::{Manifest, Ports, TopicLimits};
use ambit_schemas::{ContextEvent, Skeleton, Validate};

/// The manifest parser and checker: `Ok`, or diagnostics that each name a line and
/// column inside the text and carry a message and a hint.
pub fn manifest(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let registry = ambit_actors::registry();
    if let Err(d) = Manifest::parse("fuzz.toml", text).and_then(|m| m.check(&registry)) {
        assert!(!d.0.is_empty(), "an error without a diagnostic");
        let lines = text.split('\n').count();
        for x in &d.0 {
            assert!(
                x.line >= 1 && x.line <= lines,
                "line {} of {lines}: {x}",
                x.line
            );
            assert!(x.column >= 1, "{x}");
            assert!(!x.message.is_empty() && !x.hint.is_empty(), "{x}");
        }
    }
}

/// The FLL and TOML fuzzy-system parsers; an engine that builds evaluates.
pub fn fll(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for def in [parse_fll(text), from_toml(text)].into_iter().flatten() {
        if let Ok(mut e) = FuzzyEngine::new(def) {
            let n = e.n_inputs();
            e.set_inputs(&vec![0.5; n]);
            e.process();
        }
    }
}

/// The WebSocket ingress decoders (Kinect JSON frames, JSON-LD context documents):
/// whatever they accept, turned into its bus message, passes validation (no NaN,
/// infinity or out-of-range value).
pub fn ingress_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut bodies = BodyFrame::default();
    if parse_kinect_frame(text, &mut bodies).is_ok() {
        let mut skeleton = Skeleton::default();
        skeleton_from_bodies(&bodies, &mut skeleton);
        assert_eq!(skeleton.validate(), Ok(()), "accepted frame: {text}");
    }
    let mut document = ContextDocument::default();
    if to_context_document(text, &mut document).is_ok() {
        let mut event = ContextEvent::default();
        assert_eq!(
            context_event_from_document(&document, &mut event),
            Ok(()),
            "accepted document: {text}"
        );
        assert_eq!(event.validate(), Ok(()), "accepted document: {text}");
    }
}

/// The MCAP reader behind `--replay` and `core.replay`: a recording either loads into
/// typed tracks or is refused with an error; a file cut short loads up to its last
/// complete record.
pub fn mcap(data: &[u8]) {
    let Ok(raw) = ambit_runtime::replay::parse_topics(data, "fuzz.mcap", None) else {
        return;
    };
    let empty = BTreeMap::new();
    let limits = |_: &str| TopicLimits::default();
    let mut ports = Ports::standalone(None, &empty, &empty, &limits, Rc::new(Cell::new(0)));
    let _ = ambit_runtime::replay::load_tracks(&raw, &mut ports);
}
