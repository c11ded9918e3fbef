//! What the NAOqi bridge's tests share: the stand-in, the fixture's run, the record.
//! `mod naoqi_support;` in tests/naoqi_bridge.rs and tests/naoqi_safety.rs.

#![allow(dead_code)] // each test binary uses a part

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};

use ambit_runtime::RunReport;
use ambit_runtime::launcher::RunOptions;
use serde_json::Value;

pub const FIXTURE: &str = "tests/fixtures/python/naoqi.toml";
pub const URL_VAR: &str = "${NAO_URL:-tcp://127.0.0.1:9559}";
pub const PERIOD_S: f64 = 0.02;

pub fn python() -> PathBuf {
    ambit_testkit::python_with(&["qi", "iceoryx2", "ambit.naoqi"])
}

/// The stand-in on `url`, recording its calls into `record`; its endpoint and the rest
/// of its stdout.
pub fn stand_in(
    url: &str,
    record: &Path,
) -> (Child, String, std::io::Lines<BufReader<ChildStdout>>) {
    let mut child = Command::new(python())
        .args(["-m", "ambit.naoqi_standin", "--url", url, "--record"])
        .arg(record)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let endpoint = lines
        .by_ref()
        .map_while(Result::ok)
        .find_map(|l| l.strip_prefix("listening ").map(str::to_string))
        .expect("the stand-in printed no endpoint");
    (child, endpoint, lines)
}

/// SIGTERM (the stand-in writes its record) and wait.
pub fn terminate(mut child: Child) {
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    child.wait().unwrap();
}

/// The fixture on the stand-in at `endpoint`; the bridge writes what it sent to `sent`.
pub fn run(endpoint: &str, duration: &str, sent: &Path) -> RunReport {
    let config = format!(
        "url = \"{endpoint}\", sent_log = {:?}",
        sent.display().to_string()
    );
    let text = std::fs::read_to_string(FIXTURE)
        .unwrap()
        .replace(&format!("url = \"{URL_VAR}\""), &config)
        .replace("duration = \"1.2s\"", &format!("duration = \"{duration}\""));
    ambit_testkit::run_manifest(FIXTURE, &text, &ambit::registry(), &RunOptions::default()).unwrap()
}

pub fn calls<'a>(record: &'a Value, method: &'a str) -> impl Iterator<Item = &'a Value> + 'a {
    record
        .as_array()
        .unwrap()
        .iter()
        .filter(move |c| c["method"] == method)
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
