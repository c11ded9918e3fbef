//! Any bytes: the MCAP reader loads typed tracks or refuses, never panics.
//!
//! The `mcap` crate (0.26) panics on some corrupt chunks (a record length that overflows,
//! a chunk record longer than its chunk); `ambit_runtime::replay` catches those panics
//! and refuses the file. libFuzzer's panic hook aborts on any panic, caught or not, so
//! this target lets panics raised *inside the mcap crate* unwind to that catch, and
//! keeps the abort for every other panic, including one that escapes our catch.
#![no_main]

mod inputs;

use std::sync::Once;

static HOOK: Once = Once::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    HOOK.call_once(|| {
        let libfuzzer = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_mcap = info
                .location()
                .is_some_and(|l| l.file().contains("/mcap-0."));
            if !in_mcap {
                libfuzzer(info);
            }
        }));
    });
    inputs::mcap(data)
});
