//! `ambit check` on `kind = "python"` actors: the file, the class and each port's type
//! are checked without starting Python, and every problem names its manifest line.
//! (No Python needed: the class is found by reading the file.)

use ambit_runtime::{CheckedManifest, Diagnostic};

/// The fixture's directory: manifests below are named as if they lived there, so
/// `path = "relay.py"` resolves to `tests/fixtures/python/relay.py`.
const FILE: &str = "tests/fixtures/python/check.toml";

const RT: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\n";

fn check(text: &str) -> Result<CheckedManifest, Vec<Diagnostic>> {
    CheckedManifest::parse(FILE, text, &ambit::registry()).map_err(|d| d.0)
}

/// The one diagnostic containing `msg`, at `line:col`, with `hint` in its hint.
fn expect(text: &str, line: usize, col: usize, msg: &str, hint: &str) {
    let d = check(text).expect_err("manifest was accepted");
    let Some(first) = d.iter().find(|d| d.message.contains(msg)) else {
        panic!(
            "no diagnostic with `{msg}` in:\n{}",
            ambit_runtime::Diagnostics(d)
        );
    };
    assert_eq!((first.line, first.column), (line, col), "{first}");
    assert!(first.hint.contains(hint), "hint of {first}");
}

fn relay(path: &str, class: &str, ports: &str) -> String {
    format!(
        "{RT}[[actor]]\nname = \"relay\"\nkind = \"python\"\nrate_hz = 50\npath = \"{path}\"\nclass = \"{class}\"\n{ports}\n"
    )
}

const PORTS: &str = "subscribe = { in = { topic = \"demo/a\", type = \"Blob64\" } }\npublish = { out = { topic = \"demo/b\", type = \"ambit::Blob64\" } }";

#[test]
fn a_python_actor_checks_and_binds_its_typed_ports() {
    let c = check(&relay("relay.py", "Relay", PORTS)).unwrap();
    let types = c.topic_types();
    assert_eq!(types["demo/a"], "ambit::Blob64");
    assert_eq!(types["demo/b"], "ambit::Blob64");
    // The fixture the run tests use checks too.
    CheckedManifest::load(
        std::path::Path::new("tests/fixtures/python/relay.toml"),
        &ambit::registry(),
    )
    .unwrap();
}

#[test]
fn a_missing_file_is_refused_at_its_path() {
    expect(
        &relay("nope.py", "Relay", PORTS),
        8,
        8,
        "cannot read `tests/fixtures/python/nope.py`",
        "relative to `tests/fixtures/python`",
    );
}

#[test]
fn a_class_the_file_does_not_define_is_refused_at_class() {
    expect(
        &relay("relay.py", "Rely", PORTS),
        9,
        9,
        "defines no top-level class `Rely`",
        "did you mean `Relay`?",
    );
}

#[test]
fn a_port_type_that_is_no_schema_type_is_refused_at_the_port() {
    let ports = "subscribe = { in = { topic = \"demo/a\", type = \"Blob65\" } }";
    expect(
        &relay("relay.py", "Relay", ports),
        10,
        20,
        "port `in` has type `Blob65`, which is not a schema type",
        "did you mean `Blob64`?",
    );
}

#[test]
fn python_ports_need_a_type_and_python_actors_a_file_and_class() {
    let text = format!(
        "{RT}[[actor]]\nname = \"relay\"\nkind = \"python\"\nrate_hz = 50\npublish = {{ out = \"demo/b\" }}\n"
    );
    let d = check(&text).unwrap_err();
    let msgs: Vec<&str> = d.iter().map(|d| d.message.as_str()).collect();
    assert!(
        msgs.contains(&"a kind = \"python\" actor needs `path`"),
        "{msgs:?}"
    );
    assert!(
        msgs.contains(&"a kind = \"python\" actor needs `class`"),
        "{msgs:?}"
    );
    assert!(
        msgs.contains(&"publish port `out` of a kind = \"python\" actor has no type"),
        "{msgs:?}"
    );
    assert!(d.iter().all(|d| d.line == 6), "at the kind line: {d:?}");
}

#[test]
fn python_fields_and_port_types_on_a_rust_kind_are_refused() {
    let text = format!(
        "{RT}[[actor]]\nname = \"c\"\nkind = \"core.counter\"\nrate_hz = 50\npath = \"x.py\"\npublish = {{ out = {{ topic = \"demo/a\", type = \"Blob64\" }} }}\n"
    );
    let d = check(&text).unwrap_err();
    assert_eq!(d.len(), 2, "{d:?}");
    assert!(
        d[0].message
            .contains("`path` is a field of kind = \"python\" actors only")
    );
    assert_eq!((d[0].line, d[0].column), (8, 8));
    assert!(
        d[1].message
            .contains("a port `type` is for kind = \"python\" actors only")
    );
    assert_eq!(d[1].line, 9);
}

#[test]
fn a_python_port_whose_type_differs_from_the_topics_is_a_type_mismatch() {
    // core.checker subscribes demo/b as Blob64; the Python actor publishes WalkCommand.
    let text = format!(
        "{}[[actor]]\nname = \"checker\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = {{ in = \"demo/b\" }}\n",
        relay(
            "relay.py",
            "Relay",
            "publish = { out = { topic = \"demo/b\", type = \"WalkCommand\" } }"
        )
    );
    let d = check(&text).unwrap_err();
    assert!(
        d.iter().any(|d| d.message.contains("topic `demo/b` is published as ambit::WalkCommand by actor `relay` but subscribed as ambit::Blob64 by actor `checker`")),
        "{d:?}"
    );
}

#[test]
fn a_typo_of_the_python_kind_suggests_it() {
    expect(
        &format!("{RT}[[actor]]\nname = \"r\"\nkind = \"pyhton\"\nrate_hz = 50\n"),
        6,
        8,
        "unknown actor kind `pyhton`",
        "did you mean `python`?",
    );
}
