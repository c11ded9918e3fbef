//! The scheduler's own cost: 500 cycles (10 s) of the five-actor chain on the sim clock,
//! so the per-cycle overhead of the table, ports and metrics shows without sleeping.

use ambit_runtime::launcher::{self, RunOptions};
use ambit_runtime::{ClockKind, Manifest};
use criterion::{Criterion, criterion_group, criterion_main};

const CHAIN: &str = "[runtime]\ncycle = \"20ms\"\nclock = \"sim\"\nduration = \"10s\"\n\
    [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\nconfig = { payload_bytes = 1024 }\n\
    [[actor]]\nname = \"r1\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"a\" }\npublish = { out = \"b\" }\nconfig = { payload_bytes = 1024 }\n\
    [[actor]]\nname = \"r2\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"b\" }\npublish = { out = \"c\" }\nconfig = { payload_bytes = 1024 }\n\
    [[actor]]\nname = \"r3\"\nkind = \"core.relay\"\nrate_hz = 50\nsubscribe = { in = \"c\" }\npublish = { out = \"d\" }\nconfig = { payload_bytes = 1024 }\n\
    [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"d\" }\nconfig = { payload_bytes = 1024 }\n";

fn benches(c: &mut Criterion) {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    let registry = ambit_actors::registry();
    let checked = Manifest::parse("chain", CHAIN)
        .unwrap()
        .check(&registry)
        .unwrap();
    let opts = RunOptions {
        clock: Some(ClockKind::Sim),
        ..Default::default()
    };
    c.bench_function("cycle/sim_chain_500_cycles", |b| {
        b.iter(|| {
            let r = launcher::run(
                &checked,
                &registry,
                &opts,
                std::path::Path::new("/nonexistent"),
            )
            .unwrap();
            assert_eq!(r.results["sink"]["received"], 500);
        })
    });
}

criterion_group! { name = cycle; config = Criterion::default().sample_size(20); targets = benches }
criterion_main!(cycle);
