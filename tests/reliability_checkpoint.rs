//! Learned state survives a crash: `learning.fql` with `checkpoint_every = 1` is
//! SIGKILLed mid-run and loses at most one episode; the next run resumes from the
//! checkpoint; `ambit run --resume` refuses a missing, truncated or corrupt checkpoint
//! naming the file.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use ambit_learn::persist::{load_checkpoint, save_checkpoint};
use ambit_learn::{Fql, FqlConfig, FuzzyPartition, InputTerms};
use ambit_runtime::launcher::RunOptions;
use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Registry, RunReport, Sub};
use ambit_schemas::{FuzzyActivation, LearnerTelemetry, WalkCommand};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskConfig {
    /// Appends the number of completed episodes here at each episode end.
    log: String,
}

/// Distance d to a goal from 2.0 m, d -= 0.5 s * vx per tick, reward -0.1 per step and
/// +10 at d < 0.25 (terminal); episodes are cut after 60 steps.
struct LineTask {
    partition: FuzzyPartition,
    firing: ambit_learn::Firing,
    command: Sub<WalkCommand>,
    activation: Pub<FuzzyActivation>,
    reward: Pub<LearnerTelemetry>,
    log: std::fs::File,
    d: f64,
    steps: u32,
    fresh: bool,
    episodes: u64,
}

fn terms() -> Vec<InputTerms> {
    vec![InputTerms::new(
        "distance",
        vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5],
    )]
}

impl Actor for LineTask {
    const KIND: &'static str = "test.line_task";
    type Config = TaskConfig;
    fn new(c: TaskConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let partition = FuzzyPartition::new(terms()).unwrap();
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&c.log)
            .map_err(|e| ActorError::Config(format!("{}: {e}", c.log)))?;
        Ok(Self {
            firing: partition.firing_buffer(),
            partition,
            command: ports.subscribe("command")?,
            activation: ports.publish("activation")?,
            reward: ports.publish("reward")?,
            log,
            d: 2.0,
            steps: 0,
            fresh: true,
            episodes: 0,
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        let cmd = self.command.latest()?.copied();
        if self.fresh {
            self.fresh = false;
        } else {
            let vx = cmd.map_or(0.0, |c| c.vx);
            self.d = (self.d - 0.5 * vx).clamp(0.0, 3.0);
            self.steps += 1;
            let reached = self.d < 0.25;
            let cut = self.steps >= 60;
            let r = if reached { 10.0 } else { -0.1 };
            self.reward.publish_with(|m| {
                m.reward = r;
                m.done = u32::from(reached || cut);
            })?;
            if reached || cut {
                self.episodes += 1;
                writeln!(self.log, "{}", self.episodes)
                    .map_err(|e| ActorError::other(e.to_string()))?;
                (self.d, self.steps, self.fresh) = (2.0, 0, true);
                return self.publish_state(if reached { 0.0 } else { 2.0 });
            }
        }
        self.publish_state(self.d)
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "task": { "episodes": self.episodes } }))
    }
}

impl LineTask {
    fn publish_state(&mut self, d: f64) -> Result<(), ActorError> {
        self.partition.fire(&[d], &mut self.firing).unwrap();
        let mut dense = [0.0; 6];
        for (i, p) in self.firing.iter() {
            dense[i] = p;
        }
        self.activation.publish_with(|m| m.set(&dense).unwrap())
    }
}

const LEARNER: &str = r#"config = { inputs = [{ name = "distance", peaks = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5] }], actions = [-0.2, 0.0, 0.2], axis = "vx", checkpoint = "CKPT", checkpoint_every = 1, fql = { gamma = 0.95, beta = 0.2, lambda = 0.8, initial_q = 0.0, exploration = { epsilon_greedy = { epsilon = 0.5, decay = 0.97, min = 0.0 } } } }"#;

/// The task and the learner at `hz` on `clock`; the learner checkpoints to `ckpt`.
fn manifest(clock: &str, hz: u32, duration: &str, ckpt: &Path, log: &Path) -> String {
    format!(
        "[runtime]\ncycle = \"{cycle}ms\"\nclock = \"{clock}\"\nduration = \"{duration}\"\n\
         [[actor]]\nname = \"task\"\nkind = \"test.line_task\"\nrate_hz = {hz}\n\
         subscribe = {{ command = {{ topic = \"walk/command\", feedback = true }} }}\n\
         publish = {{ activation = \"fuzzy/activations\", reward = \"task/reward\" }}\n\
         config = {{ log = \"{log}\" }}\n\
         [[actor]]\nname = \"learner\"\nkind = \"learning.fql\"\nrate_hz = {hz}\n\
         subscribe = {{ activation = \"fuzzy/activations\", reward = \"task/reward\" }}\n\
         publish = {{ command = \"walk/command\", telemetry = \"learner/telemetry\" }}\n{}\n",
        LEARNER.replace("CKPT", &ckpt.display().to_string()),
        cycle = 1000 / hz,
        log = log.display()
    )
}

fn registry() -> Registry {
    let mut reg: Registry = ambit::registry();
    reg.register::<LineTask>();
    reg
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CHILD_ENV: &str = "AMBIT_TEST_CRASH_CHILD_DIR";

/// The child process of `sigkill_mid_run_loses_at_most_one_episode_and_the_next_run_resumes`
/// (this test binary again, running that test with [`CHILD_ENV`] set): the real-clock
/// learner that the test kills.
fn crash_child(dir: &Path) {
    let text = manifest(
        "real",
        200,
        "60s",
        &dir.join("learner.ckpt"),
        &dir.join("episodes.log"),
    );
    ambit_testkit::run_manifest("crash.toml", &text, &registry(), &RunOptions::default()).unwrap();
}

fn last_logged(log: &Path) -> u64 {
    std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .rev()
        .find_map(|l| l.trim().parse().ok())
        .unwrap_or(0)
}

#[test]
fn sigkill_mid_run_loses_at_most_one_episode_and_the_next_run_resumes() {
    if let Some(dir) = std::env::var_os(CHILD_ENV) {
        // Started by this test below as the process it kills.
        return crash_child(Path::new(&dir));
    }
    let dir = scratch("crash");
    let (ckpt, log) = (dir.join("learner.ckpt"), dir.join("episodes.log"));
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "sigkill_mid_run_loses_at_most_one_episode_and_the_next_run_resumes",
            "--exact",
            "--nocapture",
        ])
        .env(CHILD_ENV, &dir)
        .spawn()
        .unwrap();
    // Wait for 5 saved episodes (200 Hz: an episode is 18..60 steps, 0.1..0.3 s).
    let until = Instant::now() + Duration::from_secs(120);
    loop {
        if load_checkpoint(&ckpt).is_ok_and(|c| c.episodes >= 5) {
            break;
        }
        assert!(
            Instant::now() < until,
            "no checkpoint with 5 episodes in 120 s"
        );
        assert!(child.try_wait().unwrap().is_none(), "the child ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(130)); // land somewhere inside an episode
    child.kill().unwrap(); // SIGKILL: no stop(), no final save
    child.wait().unwrap();
    let saved = load_checkpoint(&ckpt).expect("the checkpoint is intact after SIGKILL");
    let completed = last_logged(&log);
    assert!(
        saved.episodes <= completed && completed <= saved.episodes + 1,
        "{completed} episodes completed, {} saved",
        saved.episodes
    );

    // Resume in the simulated clock: the learner starts from the saved episode count and
    // its epsilon keeps decaying from the saved value (0.97 per episode).
    let text = manifest("sim", 50, "20s", &ckpt, &dir.join("resumed.log"));
    let r: RunReport =
        ambit_testkit::run_manifest("resume.toml", &text, &registry(), &RunOptions::default())
            .unwrap();
    let new = r.results["task"]["episodes"].as_u64().unwrap();
    let learner = &r.results["learner"];
    assert!(new > 5, "{:?}", r.results);
    assert_eq!(learner["episodes"].as_u64().unwrap(), saved.episodes + new);
    let eps = learner["epsilon"].as_f64().unwrap();
    let expected = saved.epsilon * 0.97f64.powi(new as i32);
    assert!((eps - expected).abs() < 1e-12, "{eps} vs {expected}");
    let after = load_checkpoint(&ckpt).unwrap();
    assert_eq!(after.episodes, saved.episodes + new, "saved again at stop");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A valid checkpoint of the learner in [`LEARNER`] after `episodes` episodes.
fn write_valid(path: &Path, episodes: u64) {
    let p = FuzzyPartition::new(terms()).unwrap();
    let mut fql = Fql::new(p, &[-0.2, 0.0, 0.2], FqlConfig::default()).unwrap();
    for _ in 0..episodes {
        fql.end_episode();
    }
    save_checkpoint(path, &fql.checkpoint("bus", 0)).unwrap();
}

/// `ambit run --resume` on a learner-only manifest; returns (success, stderr).
fn ambit_resume(dir: &Path, ckpt: &Path) -> (bool, String) {
    let m = dir.join("resume.toml");
    std::fs::write(
        &m,
        format!(
            "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"100ms\"\n\
             [[actor]]\nname = \"learner\"\nkind = \"learning.fql\"\nrate_hz = 50\n{}\n",
            LEARNER.replace("CKPT", &ckpt.display().to_string())
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ambit"))
        .arg("run")
        .arg(&m)
        .arg("--resume")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn resume_refuses_missing_truncated_and_corrupt_checkpoints_naming_the_file() {
    let dir = scratch("resume-cli");
    let ckpt = dir.join("learner.ckpt");
    let name = ckpt.display().to_string();

    let (ok, err) = ambit_resume(&dir, &ckpt);
    assert!(
        !ok && err.contains(&name) && err.contains("does not exist"),
        "{err}"
    );

    write_valid(&ckpt, 7);
    let (ok, err) = ambit_resume(&dir, &ckpt);
    assert!(ok, "{err}");
    assert!(
        err.contains(&format!(
            "resuming learner `learner` from {name} after 7 episodes"
        )),
        "{err}"
    );

    let good = std::fs::read(&ckpt).unwrap();
    std::fs::write(&ckpt, &good[..good.len() - 10]).unwrap();
    let (ok, err) = ambit_resume(&dir, &ckpt);
    assert!(
        !ok && err.contains(&name) && err.contains("truncated"),
        "{err}"
    );

    let mut bad = good.clone();
    let i = bad.len() - 20;
    bad[i] ^= 0x01; // one flipped bit in the body
    std::fs::write(&ckpt, &bad).unwrap();
    let (ok, err) = ambit_resume(&dir, &ckpt);
    assert!(
        !ok && err.contains(&name) && err.contains("checksum mismatch"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
