//! The watchdog puts the run in safe mode when a watched actor's input goes stale
//! (judged from header stamps) or when it misses N consecutive deadlines, and not
//! otherwise. Tick indices below are hand-computed from the schedule.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Pub, Registry, RunReport, Sub};
use ambit_schemas::Blob64;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceConfig {
    /// Publishes on ticks `0..stop_after` only (a stalled or dead producer after that).
    stop_after: u64,
}

/// Publishes one blob per tick until `stop_after`.
struct Source {
    out: Pub<Blob64>,
    stop_after: u64,
}

impl Actor for Source {
    const KIND: &'static str = "test.source";
    type Config = SourceConfig;
    fn new(c: SourceConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("out")?,
            stop_after: c.stop_after,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        if ctx.tick_index() < self.stop_after {
            self.out.publish(&Blob64::default())?;
        }
        Ok(())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WatchedConfig {
    /// Ticks with these indices sleep `sleep_ms` (to overrun the deadline).
    #[serde(default)]
    slow_ticks: Vec<u64>,
    #[serde(default)]
    sleep_ms: u64,
    /// Fails (returns an error) on the tick with this index.
    #[serde(default)]
    fail_at_tick: Option<u64>,
}

/// Stands for the balancer: reads its input every tick and notes when it first sees
/// safe mode.
struct Watched {
    input: Sub<Blob64>,
    cfg: WatchedConfig,
    first_safe_tick: Option<u64>,
}

impl Actor for Watched {
    const KIND: &'static str = "test.watched";
    type Config = WatchedConfig;
    fn new(cfg: WatchedConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: ports.subscribe("in")?,
            cfg,
            first_safe_tick: None,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.input.latest()?;
        if ctx.safe_mode() && self.first_safe_tick.is_none() {
            self.first_safe_tick = Some(ctx.tick_index());
        }
        if self.cfg.fail_at_tick == Some(ctx.tick_index()) {
            return Err(ActorError::other("injected failure"));
        }
        if self.cfg.slow_ticks.contains(&ctx.tick_index()) {
            std::thread::sleep(std::time::Duration::from_millis(self.cfg.sleep_ms));
        }
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "watched": { "first_safe_tick": self.first_safe_tick } }))
    }
}

fn run(clock: &str, duration: &str, stop_after: u64, watched: &str) -> RunReport {
    // Sim runs at 50 Hz; real-clock runs at 10 Hz so that scheduling noise on shared
    // cores (tens of ms) stays well inside the margins of the miss tests.
    let (cycle, hz) = if clock == "sim" {
        ("20ms", 50)
    } else {
        ("100ms", 10)
    };
    let text = format!(
        "[runtime]\ncycle = \"{cycle}\"\nclock = \"{clock}\"\nduration = \"{duration}\"\n\
         [[actor]]\nname = \"src\"\nkind = \"test.source\"\nrate_hz = {hz}\n\
         publish = {{ out = \"a\" }}\nconfig = {{ stop_after = {stop_after} }}\n\
         [[actor]]\nname = \"balancer\"\nkind = \"test.watched\"\nrate_hz = {hz}\n\
         subscribe = {{ in = \"a\" }}\n{watched}\n"
    );
    let mut reg: Registry = ambit_actors::registry();
    reg.register::<Source>();
    reg.register::<Watched>();
    let checked = Manifest::parse("w.toml", &text)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    launcher::run(
        &checked,
        &reg,
        &RunOptions::default(),
        std::path::Path::new("/x"),
    )
    .unwrap()
}

/// Real-clock tests run one at a time: they measure deadlines on 2 shared cores.
static REAL_CLOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn first_safe_tick(r: &RunReport) -> Option<u64> {
    r.results["watched"]["first_safe_tick"].as_u64()
}

#[test]
fn a_stale_input_puts_the_run_in_safe_mode_at_the_first_tick_past_the_age() {
    // The source publishes at 0..=180 ms (ticks 0..9). With max age 50 ms the balancer's
    // input is 20, 40 ms old at 200, 220 ms, and 60 ms old at 240 ms (tick 12): the
    // watchdog trips after tick 12, so tick 13 is the first to see safe mode.
    let r = run("sim", "1s", 10, "watchdog = { max_input_age = \"50ms\" }");
    assert!(r.safe_mode);
    assert_eq!(first_safe_tick(&r), Some(13));
}

#[test]
fn a_fresh_input_never_trips_the_watchdog() {
    let r = run(
        "sim",
        "1s",
        1_000_000,
        "watchdog = { max_input_age = \"20ms\", inputs = [\"in\"], misses = 1 }",
    );
    assert!(!r.safe_mode);
    assert_eq!(first_safe_tick(&r), None);
    assert_eq!(r.actors[1].ticks, 50);
}

#[test]
fn an_input_that_never_arrives_is_stale_too() {
    // No sample at all: the age counts from the start, 60 ms > 50 ms at tick 3.
    let r = run("sim", "1s", 0, "watchdog = { max_input_age = \"50ms\" }");
    assert!(r.safe_mode);
    assert_eq!(first_safe_tick(&r), Some(4));
}

#[test]
#[ignore = "real clock: its ticks sleep past their deadlines; .ci/run runs it"]
fn three_consecutive_deadline_misses_enter_safe_mode() {
    let _one_at_a_time = REAL_CLOCK.lock().unwrap_or_else(|p| p.into_inner());
    // 100 ms period, ticks 5, 6, 7 sleep 120 ms: each overruns its deadline by 20, 40,
    // 60 ms (the 2nd and 3rd start 20, 40 ms late); the third miss trips the watchdog, so
    // tick 8 is the first to see safe mode (7 if noise turned a late start into a skip).
    let r = run(
        "real",
        "1500ms",
        1_000_000,
        "watchdog = { misses = 3 }\nconfig = { slow_ticks = [5, 6, 7], sleep_ms = 120 }",
    );
    assert!(r.safe_mode, "{:?}", r.actors);
    assert!(r.actors[1].deadline_misses >= 3);
    let t = first_safe_tick(&r).expect("the balancer saw safe mode");
    assert!((7..=8).contains(&t), "first safe tick {t}");
}

#[test]
#[ignore = "real clock: its ticks sleep past their deadlines; .ci/run runs it"]
fn two_misses_then_an_on_time_tick_do_not_trip_three() {
    let _one_at_a_time = REAL_CLOCK.lock().unwrap_or_else(|p| p.into_inner());
    // Ticks 5, 6 overrun (by 20 and 40 ms); tick 7 starts 40 ms late but within its
    // 100 ms deadline and is quick: two consecutive misses, then the count restarts.
    let r = run(
        "real",
        "1500ms",
        1_000_000,
        // The input age on the real clock counts from the run's start, not from 0.
        "watchdog = { misses = 3, max_input_age = \"1s\" }\n\
         config = { slow_ticks = [5, 6], sleep_ms = 120 }",
    );
    assert!(r.actors[1].deadline_misses >= 2);
    // The report names when each miss happened and by how much: tick 5 finished 20 ms
    // past its deadline. It was released at 600 ms: a real-clock process starts at the
    // first whole cycle after it is up (cycle 1), and times count from the run's start.
    let first = r.actors[1].first_misses[0];
    assert_eq!(
        (first.release_ns, first.late_start),
        (600_000_000, false),
        "{first:?}"
    );
    assert!(
        (15_000_000..60_000_000).contains(&first.late_ns),
        "{first:?}"
    );
    assert_eq!(
        r.actors[1].first_misses.len() as u64,
        r.actors[1].deadline_misses
    );
    assert!(!r.safe_mode, "{:?}", r.actors);
    assert_eq!(first_safe_tick(&r), None);
}

#[test]
fn a_watched_actor_that_is_down_misses_its_cycles() {
    // Fails at tick 5 (100 ms); restart after 100 ms, so the releases at 120, 140, 160
    // and 180 ms are down: the third trips `misses = 3`. The rebuilt actor's first tick
    // (index 6, at 200 ms) sees safe mode.
    let run_with = |misses: u32| {
        run(
            "sim",
            "1s",
            1_000_000,
            &format!(
                "restart = \"on-failure\"\nrestart_backoff = \"100ms\"\n\
                 watchdog = {{ misses = {misses} }}\nconfig = {{ fail_at_tick = 5 }}"
            ),
        )
    };
    let r = run_with(3);
    assert!(r.safe_mode);
    assert_eq!(first_safe_tick(&r), Some(6));
    assert_eq!(r.actors[1].restarts, 1);
    // Four down releases do not trip five.
    let r = run_with(5);
    assert!(!r.safe_mode);
    assert_eq!(first_safe_tick(&r), None);
}
