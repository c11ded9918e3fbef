//! The scheduler on the sim clock: multi-rate tick counts, same-cycle delivery in
//! topological order, and bit-identical streams for a seed.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{Actor, ActorError, Context, Manifest, Ports, Pub, Registry, RunReport, Sub};
use ambit_schemas::{Blob, Blob64};
use rand::RngCore;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Publishes 64 random bytes from its seeded stream every tick.
struct Noise {
    out: Pub<Blob64>,
}

impl Actor for Noise {
    const KIND: &'static str = "test.noise";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            out: ports.publish("out")?,
        })
    }
    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let mut bytes = [0u8; 64];
        ctx.rng().fill_bytes(&mut bytes);
        self.out
            .publish_with(|m| m.fill(64).copy_from_slice(&bytes))
    }
}

/// Hashes everything it receives: seq, stamp and payload (FNV-1a).
struct Digest {
    input: Sub<Blob64>,
    hash: u64,
    count: u64,
}

impl Actor for Digest {
    const KIND: &'static str = "test.digest";
    type Config = Empty;
    fn new(_: Empty, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            input: ports.subscribe("in")?,
            hash: 0xcbf29ce484222325,
            count: 0,
        })
    }
    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        let (mut h, mut n) = (self.hash, 0);
        self.input.drain(|m| {
            n += 1;
            for b in m
                .header
                .seq
                .to_le_bytes()
                .iter()
                .chain(&m.header.stamp_ns.to_le_bytes())
                .chain(m.bytes())
            {
                h = (h ^ *b as u64).wrapping_mul(0x100000001b3);
            }
        })?;
        self.hash = h;
        self.count += n;
        Ok(())
    }
    fn results(&self) -> Option<serde_json::Value> {
        Some(
            serde_json::json!({ "digest": { "hash": format!("{:016x}", self.hash), "count": self.count } }),
        )
    }
}

fn registry() -> Registry {
    let mut r = ambit_actors::registry();
    r.register::<Noise>().register::<Digest>();
    r
}

fn run(text: &str, seed: u64) -> RunReport {
    let checked = Manifest::parse("t.toml", text)
        .and_then(|m| m.check(&registry()))
        .unwrap_or_else(|d| panic!("{d}"));
    let opts = RunOptions {
        seed: Some(seed),
        ..Default::default()
    };
    launcher::run(
        &checked,
        &registry(),
        &opts,
        std::path::Path::new("/nonexistent"),
    )
    .unwrap()
}

#[test]
fn multi_rate_tick_counts_over_a_sim_run() {
    let text = "[runtime]\ncycle = \"100ms\"\nclock = \"sim\"\nduration = \"2s\"\n\
        [[actor]]\nname = \"kinect\"\nkind = \"core.counter\"\nrate_hz = 30\npublish = { out = \"k\" }\n\
        [[actor]]\nname = \"control\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"c\" }\n\
        [[actor]]\nname = \"context\"\nkind = \"core.counter\"\nrate_hz = 1000\npublish = { out = \"x\" }\n\
        [[actor]]\nname = \"slow\"\nkind = \"core.counter\"\nrate_hz = 2\npublish = { out = \"s\" }\n";
    let r = run(text, 1);
    let ticks: Vec<u64> = r.actors.iter().map(|a| a.ticks).collect();
    assert_eq!(ticks, vec![60, 100, 2000, 4]);
    assert_eq!(r.duration_ns, 2_000_000_000);
    assert!(r.actors.iter().all(|a| a.deadline_misses == 0));
}

#[test]
fn downstream_reads_upstream_in_the_same_cycle() {
    // Manifest order is sink-first; the topological order must still run the source first.
    let text = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
        [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"b\" }\n\
        [[actor]]\nname = \"mid\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"a\" }\npublish = { out = \"b\" }\n\
        [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\n";
    let r = run(text, 1);
    let sink = &r.results["sink"];
    assert_eq!(sink["received"], 50);
    assert_eq!(sink["lost"], 0);
    assert_eq!(sink["corrupt"], 0);
    // Sim stamps are release times: same-cycle delivery means zero latency.
    assert_eq!(sink["latency_ns"]["max"], 1, "{sink}"); // histograms clamp 0 to 1 ns
    let topic_b = r.topics.iter().find(|t| t.name == "b").unwrap();
    assert_eq!(
        (topic_b.published, topic_b.received, topic_b.lost),
        (50, 50, 0)
    );
}

#[test]
fn feedback_subscription_reads_the_previous_cycle() {
    let text = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"1s\"\n\
        [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = { topic = \"a\", feedback = true } }\n\
        [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\n";
    let r = run(text, 1);
    let sink = &r.results["sink"];
    // The sink runs first in each cycle, so it reads the previous cycle's sample: 20 ms old.
    let p50 = sink["latency_ns"]["p50"].as_u64().unwrap();
    assert!((19_980_000..=20_020_000).contains(&p50), "{sink}");
    assert_eq!(sink["received"], 49);
}

const NOISY: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"2s\"\n\
    [[actor]]\nname = \"noise\"\nkind = \"test.noise\"\nrate_hz = 50\npublish = { out = \"n\" }\n\
    [[actor]]\nname = \"digest\"\nkind = \"test.digest\"\nrate_hz = 50\nsubscribe = { in = \"n\" }\n";

#[test]
fn seeded_sim_runs_are_bit_identical() {
    let a = run(NOISY, 42);
    let b = run(NOISY, 42);
    let c = run(NOISY, 43);
    assert_eq!(a.results["digest"]["count"], 100);
    assert_eq!(a.results["digest"], b.results["digest"]);
    assert_ne!(a.results["digest"]["hash"], c.results["digest"]["hash"]);
}
