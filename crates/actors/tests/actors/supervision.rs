//! Supervision: a failing or panicking actor is isolated and handled by its policy
//! (restart with backoff and a limit, then stop-run / safe-mode / continue), and
//! deadline misses by theirs (skip, warn, safe-mode, stop), while the others keep ticking.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Registry, RunError, RunReport};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FlakyConfig {
    /// Fails on this tick of each incarnation.
    fail_at: u64,
    #[serde(default)]
    panic: bool,
    /// Sleeps this long every tick (to miss deadlines on the real clock), ms.
    #[serde(default)]
    sleep_ms: u64,
}

struct Flaky {
    cfg: FlakyConfig,
    ticks: u64,
    saw_safe_mode: bool,
}

impl Actor for Flaky {
    const KIND: &'static str = "test.flaky";
    type Config = FlakyConfig;
    fn new(cfg: FlakyConfig, _: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            cfg,
            ticks: 0,
            saw_safe_mode: false,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.ticks += 1;
        self.saw_safe_mode |= ctx.safe_mode();
        if self.cfg.sleep_ms > 0 {
            std::thread::sleep(std::time::Duration::from_millis(self.cfg.sleep_ms));
        }
        if self.ticks == self.cfg.fail_at {
            if self.cfg.panic {
                panic!("injected panic at tick {}", self.ticks);
            }
            return Err(ActorError::other(format!(
                "injected failure at tick {}",
                self.ticks
            )));
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "flaky": { "saw_safe_mode": self.saw_safe_mode } }))
    }
}

fn run(flaky: &str, clock: &str) -> Result<RunReport, RunError> {
    let text = format!(
        "[runtime]\ncycle = \"20ms\"\nclock = \"{clock}\"\nduration = \"2s\"\n\
         [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = {{ out = \"a\" }}\n\
         [[actor]]\nname = \"flaky\"\nkind = \"test.flaky\"\nrate_hz = 50\n{flaky}\n\
         [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = {{ in = \"a\" }}\n"
    );
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Flaky>();
    let checked = Manifest::parse("s.toml", &text)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    launcher::run(
        &checked,
        &reg,
        &RunOptions::default(),
        std::path::Path::new("/x"),
    )
}

fn actor<'a>(r: &'a RunReport, name: &str) -> &'a ambit_runtime::metrics::ActorReport {
    r.actors.iter().find(|a| a.name == name).unwrap()
}

fn others_unaffected(r: &RunReport) {
    assert_eq!(actor(r, "src").ticks, 100);
    assert_eq!(actor(r, "sink").ticks, 100);
    assert_eq!(r.results["sink"]["received"], 100);
    assert_eq!(r.results["sink"]["lost"], 0);
}

#[test]
fn a_panicking_actor_is_restarted_with_backoff_up_to_its_limit() {
    let r = run("restart = \"on-failure\"\nrestart_limit = 3\nrestart_backoff = \"100ms\"\non_give_up = \"continue\"\nconfig = { fail_at = 5, panic = true }", "sim").unwrap();
    let f = actor(&r, "flaky");
    assert_eq!(f.restarts, 3);
    // 4 incarnations of 5 ticks; backoffs 100, 200, 400 ms = 5 + 10 + 20 skipped releases.
    assert_eq!(f.ticks, 20);
    others_unaffected(&r);
    assert!(!r.safe_mode);
}

#[test]
fn restart_always_has_no_limit() {
    let r = run(
        "restart = \"always\"\nrestart_backoff = \"20ms\"\nconfig = { fail_at = 1 }",
        "sim",
    )
    .unwrap();
    let f = actor(&r, "flaky");
    // Backoff doubles: restarts at 20, 40, 80, ... ms after each failure.
    assert!(f.restarts >= 5, "{f:?}");
    others_unaffected(&r);
}

#[test]
fn giving_up_stops_the_run_by_default_naming_the_actor() {
    let e = run("config = { fail_at = 3, panic = true }", "sim").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("actor `flaky`") && msg.contains("injected panic at tick 3"),
        "{msg}"
    );
}

#[test]
fn giving_up_into_safe_mode_keeps_the_others_running() {
    let r = run(
        "on_give_up = \"safe-mode\"\nconfig = { fail_at = 10 }",
        "sim",
    )
    .unwrap();
    assert!(r.safe_mode);
    assert_eq!(actor(&r, "flaky").ticks, 10);
    others_unaffected(&r);
}

#[test]
fn deadline_miss_policy_stop_ends_the_run() {
    let e = run(
        "on_miss = \"stop\"\nconfig = { fail_at = 0, sleep_ms = 30 }",
        "real",
    )
    .unwrap_err();
    assert!(
        matches!(e, RunError::Deadline { ref actor, .. } if actor == "flaky"),
        "{e}"
    );
}

#[test]
fn deadline_miss_policy_safe_mode_is_seen_by_actors() {
    let r = run(
        "on_miss = \"safe-mode\"\nconfig = { fail_at = 0, sleep_ms = 30 }",
        "real",
    )
    .unwrap();
    assert!(r.safe_mode);
    assert!(actor(&r, "flaky").deadline_misses > 0);
    assert_eq!(r.results["flaky"]["saw_safe_mode"], true);
}

#[test]
fn unknown_policy_values_are_refused_with_the_choices() {
    let text = "[runtime]\ncycle = \"20ms\"\n[[actor]]\nname = \"a\"\nkind = \"core.counter\"\nrate_hz = 50\nrestart = \"sometimes\"\n";
    let d = Manifest::parse("p.toml", text).unwrap_err();
    let s = d.to_string();
    assert!(
        s.starts_with("p.toml:7:")
            && s.contains("unknown variant `sometimes`")
            && s.contains("on-failure"),
        "{s}"
    );
}
