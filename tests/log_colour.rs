//! Logs off a terminal are plain text: `ambit run ... 2> log` writes no ANSI escape.

use std::process::{Command, Stdio};

const MANIFEST: &str = "[runtime]
cycle = \"10ms\"
clock = \"sim\"
duration = \"100ms\"

[[actor]]
name = \"c\"
kind = \"core.counter\"
rate_hz = 100
";

/// stderr of `ambit run` on a short sim run, through a pipe, with `env` set.
fn run_stderr(env: &[(&str, &str)]) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("ambit-log-colour-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plain.toml");
    std::fs::write(&path, MANIFEST).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ambit"));
    cmd.arg("run")
        .arg(&path)
        .env("RUST_LOG", "debug")
        .env_remove("NO_COLOR")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stderr
}

fn assert_plain(stderr: &[u8]) {
    let text = String::from_utf8_lossy(stderr);
    assert!(!text.trim().is_empty(), "the run logged nothing");
    assert!(!stderr.contains(&0x1b), "ESC in the log:\n{text:?}");
}

#[test]
fn a_log_through_a_pipe_has_no_ansi_escapes() {
    assert_plain(&run_stderr(&[]));
}

#[test]
fn no_color_keeps_the_log_plain() {
    assert_plain(&run_stderr(&[("NO_COLOR", "1")]));
}
