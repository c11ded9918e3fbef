//! Any bytes: parsing FLL (and TOML) must return Ok or Err, never panic; an engine that
//! builds must evaluate without panicking.
#![no_main]

use ambit_actors::fuzzy::{FuzzyEngine, from_toml, parse_fll};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for def in [parse_fll(text), from_toml(text)].into_iter().flatten() {
        if let Ok(mut e) = FuzzyEngine::new(def) {
            let n = e.n_inputs();
            e.set_inputs(&vec![0.5; n]);
            e.process();
        }
    }
});
