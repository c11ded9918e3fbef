//! Actors of one process spread over scheduler threads (real clock).

use ambit_runtime::Manifest;
use ambit_runtime::launcher::{self, RunOptions};

#[test]
fn two_scheduler_threads_run_side_by_side() {
    let text = "[runtime]\ncycle = \"20ms\"\nduration = \"1s\"\n\
        [[topic]]\nname = \"ctx\"\nbuffer = 64\noverflow = \"block\"\n\
        [[actor]]\nname = \"src\"\nkind = \"core.counter\"\nrate_hz = 50\npublish = { out = \"a\" }\n\
        [[actor]]\nname = \"sink\"\nkind = \"core.checker\"\nrate_hz = 50\nsubscribe = { in = \"a\" }\n\
        [[actor]]\nname = \"fast\"\nkind = \"core.counter\"\nrate_hz = 1000\nthread = \"context\"\npublish = { out = \"ctx\" }\nconfig = { payload_bytes = 256 }\n\
        [[actor]]\nname = \"fast_sink\"\nkind = \"core.checker\"\nrate_hz = 1000\nthread = \"context\"\nsubscribe = { in = \"ctx\" }\nconfig = { payload_bytes = 256 }\n";
    let reg = ambit_actors::registry();
    let checked = Manifest::parse("t.toml", text)
        .and_then(|m| m.check(&reg))
        .unwrap_or_else(|d| panic!("{d}"));
    let r = launcher::run(
        &checked,
        &reg,
        &RunOptions::default(),
        std::path::Path::new("/x"),
    )
    .unwrap();
    // Every release either ran or was counted as a miss (a late finish counts as both).
    for (a, n) in r.actors.iter().zip([50, 50, 1000, 1000]) {
        assert!(a.ticks <= n && a.ticks + a.deadline_misses >= n, "{a:?}");
    }
    assert_eq!(r.results["sink"]["lost"], 0);
    assert_eq!(r.results["sink"]["corrupt"], 0);
    assert_eq!(r.results["fast_sink"]["lost"], 0);
    assert_eq!(r.results["fast_sink"]["corrupt"], 0);
    let ctx = r.topics.iter().find(|t| t.name == "ctx").unwrap();
    assert_eq!(ctx.lost, 0);
    assert!(ctx.received + 64 >= ctx.published, "{ctx:?}");
}
