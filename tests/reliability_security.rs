//! The shared memory of a run is owner-only: every iceoryx2 file a run creates (sample
//! data segments in /dev/shm, service and node records under /tmp/iceoryx2) has no
//! group or other permission bits, even when the run is started with `umask 000`.

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

/// (path, mode) of every file under `dir` (recursively) modified at or after `since`.
fn files_since(dir: &Path, since: SystemTime, out: &mut Vec<(String, u32)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        // Files of other runs may vanish between listing and stat: skip those.
        let Ok(md) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if md.is_dir() {
            files_since(&p, since, out);
        } else if md.modified().is_ok_and(|m| m >= since) && md.uid() == my_uid() {
            out.push((p.display().to_string(), md.permissions().mode() & 0o777));
        }
    }
}

/// This process's user id, read from /proc (no libc call needed).
fn my_uid() -> u32 {
    std::fs::metadata("/proc/self").unwrap().uid()
}

#[test]
fn a_runs_shared_memory_files_are_owner_only_even_under_umask_000() {
    let since = SystemTime::now() - Duration::from_secs(1);
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("manifests/pipeline-demo.toml");
    let domain = format!("umask{}", std::process::id());
    let mut run = Command::new("sh")
        .arg("-c")
        .arg(r#"umask 000 && exec "$0" run "$1" --clock real --duration 60s --domain "$2""#)
        .arg(env!("CARGO_BIN_EXE_ambit"))
        .arg(&manifest)
        .arg(&domain)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Each scheduler opens its metrics topic after it built all its actors: once both
    // processes' are live, every port of the demo has its files.
    let t0 = Instant::now();
    let want = ["_metrics/main", "_metrics/edge"];
    loop {
        let live = ambit_runtime::bus::live_topics(Some(&domain)).unwrap();
        if want.iter().all(|w| live.iter().any(|t| t.topic == *w)) {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20) && run.try_wait().unwrap().is_none(),
            "the demo never started both processes: {live:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut files = Vec::new();
    files_since(Path::new("/dev/shm"), since, &mut files);
    files_since(Path::new("/tmp/iceoryx2"), since, &mut files);
    let stopped = Command::new("kill")
        .args(["-TERM", &run.id().to_string()])
        .status()
        .unwrap();
    assert!(stopped.success());
    assert!(run.wait().unwrap().success());
    let data = files
        .iter()
        .filter(|(p, _)| p.starts_with("/dev/shm/iox2_"))
        .count();
    assert!(data >= 5, "the demo's topics have data segments: {files:?}");
    let open: Vec<String> = files
        .iter()
        .filter(|(_, m)| m & 0o077 != 0)
        .map(|(p, m)| format!("{p} (mode {m:o})"))
        .collect();
    assert!(open.is_empty(), "readable by group or others: {open:?}");
}
