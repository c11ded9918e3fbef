//! Replays the fuzz corpus (`fuzz/corpus/<target>/*`) and the inputs that once crashed
//! a target (`tests/fixtures/fuzz/<target>/*`) through the same target bodies that
//! cargo-fuzz runs, on stable cargo, so that CI checks every input on every change;
//! and checks that the seeds a human can judge are accepted or refused as they should.

#[path = "../fuzz/fuzz_targets/inputs.rs"]
mod inputs;

use std::path::Path;

/// Every file of `fuzz/corpus/<target>` and `tests/fixtures/fuzz/<target>`, by name.
fn inputs_of(target: &str) -> Vec<(String, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in [root.join("fuzz/corpus"), root.join("tests/fixtures/fuzz")] {
        let Ok(entries) = std::fs::read_dir(dir.join(target)) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_file() {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn replay(target: &str, at_least: usize, body: fn(&[u8])) {
    let all = inputs_of(target);
    assert!(
        all.len() >= at_least,
        "{target}: {} inputs, expected at least {at_least}",
        all.len()
    );
    for (name, data) in &all {
        let r = std::panic::catch_unwind(|| body(data));
        assert!(r.is_ok(), "{target}: input {name} breaks the target");
    }
}

#[test]
fn manifest_corpus_replays() {
    replay("manifest", 10, inputs::manifest);
}

#[test]
fn fll_corpus_replays() {
    replay("fll_parser", 4, inputs::fll);
}

#[test]
fn ingress_json_corpus_replays() {
    replay("ingress_json", 15, inputs::ingress_json);
}

#[test]
fn mcap_corpus_replays() {
    replay("mcap_reader", 10, inputs::mcap);
}

fn seed(target: &str, name: &str) -> Vec<u8> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fuzz/corpus/{target}/{name}"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn ingress_seeds_are_accepted_or_refused_as_written() {
    use ambit_perception::body_frame::BodyFrame;
    use ambit_perception::context_doc::to_context_document;
    use ambit_perception::context_document::ContextDocument;
    use ambit_perception::kinect_json::parse_kinect_frame;
    let frame = |name: &str| {
        let text = String::from_utf8(seed("ingress_json", name)).unwrap();
        parse_kinect_frame(&text, &mut BodyFrame::default()).map(|_| ())
    };
    assert_eq!(frame("kinect-frame.json"), Ok(()));
    assert_eq!(frame("kinect-frame-stamp.json"), Ok(()));
    for bad in [
        "kinect-frame-nan.json",
        "kinect-frame-overflow.json",
        "kinect-frame-24-joints.json",
        "truncated.json",
    ] {
        assert!(frame(bad).is_err(), "{bad} was accepted");
    }
    let doc = |name: &str| {
        let text = String::from_utf8(seed("ingress_json", name)).unwrap();
        to_context_document(&text, &mut ContextDocument::default()).is_ok()
    };
    assert!(doc("context-observation.json"));
    assert!(!doc("context-observation-bad-time.json"));
    assert!(!doc("context-no-context.json"));
}

#[test]
fn mcap_seeds_load_their_messages_and_cut_files_load_less_or_are_refused() {
    use ambit_runtime::replay::parse_topics;
    let count = |name: &str| {
        parse_topics(&seed("mcap_reader", name), name, None)
            .map(|t| t.values().map(|(_, v)| v.len()).sum::<usize>())
    };
    // Both recordings were made by `ambit run --record` (2 and 4 messages).
    assert_eq!(count("blob1k-two-messages"), Ok(2));
    assert_eq!(count("hula-hoop-joints"), Ok(4));
    assert!(count("hula-hoop-joints-cut-half").map_or(true, |n| n < 4));
    assert!(count("empty").is_err());
}

#[test]
fn manifest_seeds_check_or_fail_as_written() {
    let check = |name: &str| {
        let text = String::from_utf8(seed("manifest", name)).unwrap();
        ambit_runtime::Manifest::parse(name, &text)
            .and_then(|m| m.check(&ambit::registry()))
            .map(|_| ())
    };
    assert_eq!(check("pipeline-demo.toml"), Ok(()));
    assert_eq!(check("watchdog-ok.toml"), Ok(()));
    let d = check("watchdog-bad-input.toml").unwrap_err();
    // misses = 0, "5" without a unit, and the unknown input `inn`: all three at once.
    assert_eq!(d.0.len(), 3, "{d}");
    assert!(check("nan-rate.toml").is_err());
    assert!(check("cycle.toml").is_err());
}
