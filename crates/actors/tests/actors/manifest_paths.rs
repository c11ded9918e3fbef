//! Files named in actor configs resolve against the manifest's directory (or its
//! `[runtime] base_dir`), not against the working directory: a manifest runs the same
//! from anywhere, and a missing file is reported at the path that was looked up.

use std::path::Path;

use ambit_runtime::Manifest;

const TIPPING: &str = include_str!("../../../fuzzy/tests/fixtures/fuzzy/tipping.fll");

fn manifest(base_dir: Option<&str>) -> String {
    let base = base_dir.map_or(String::new(), |d| format!("base_dir = {d:?}\n"));
    format!(
        r#"[runtime]
cycle = "20ms"
clock = "sim"
duration = "1s"
{base}
[[actor]]
name = "fuzzy"
kind = "fuzzy.engine"
rate_hz = 50
subscribe = {{ human = "robot/human" }}
publish = {{ activation = "fuzzy/activation", command = "walk/command" }}
config = {{ fll = "fis/tipping.fll", inputs = {{ quality = "human.distance", service = "human.distance" }}, outputs = {{ tip = "vx" }} }}
"#
    )
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

fn check(path: &Path) -> Result<(), String> {
    Manifest::load(path)
        .and_then(|m| m.check(&ambit_actors::registry()))
        .map(|_| ())
        .map_err(|d| d.to_string())
}

#[test]
fn an_fll_file_resolves_beside_the_manifest_not_the_working_directory() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("lab/run.toml");
    write(&m, &manifest(None));
    // The working directory (the package root) has no fis/tipping.fll.
    assert!(!Path::new("fis/tipping.fll").exists());
    let err = check(&m).unwrap_err();
    let looked_up = dir.path().join("lab/fis/tipping.fll");
    assert!(err.contains(&looked_up.display().to_string()), "{err}");
    write(&looked_up, TIPPING);
    check(&m).unwrap();
}

#[test]
fn base_dir_moves_where_relative_files_resolve() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("generated/run.toml");
    write(&m, &manifest(Some("../sources")));
    write(&dir.path().join("sources/fis/tipping.fll"), TIPPING);
    check(&m).unwrap();
    // An absolute base_dir is taken as it is.
    let abs = dir.path().join("sources").display().to_string();
    write(&m, &manifest(Some(&abs)));
    check(&m).unwrap();
}

#[test]
fn an_empty_base_dir_is_refused_with_the_fix() {
    let err = Manifest::parse("x.toml", &manifest(Some(" ")))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("base_dir is empty") && err.contains("leave base_dir out"),
        "{err}"
    );
}
