//! Any bytes: the WebSocket ingress decoders refuse or accept only valid numbers.
#![no_main]

mod inputs;

libfuzzer_sys::fuzz_target!(|data: &[u8]| inputs::ingress_json(data));
