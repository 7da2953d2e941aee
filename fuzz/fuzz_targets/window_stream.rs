//! cargo-fuzz target `window_stream`: the property lives in
//! `classifier-core/tests/properties/window_stream.rs`, shared with the stable proptests.

#![no_main]

#[path = "../../classifier-core/tests/properties/window_stream.rs"]
mod property;

libfuzzer_sys::fuzz_target!(|data: &[u8]| property::check(data));
