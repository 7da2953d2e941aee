//! cargo-fuzz target `classify_window`: the property lives in
//! `classifier-core/tests/properties/classify_window.rs`, shared with the stable proptests.

#![no_main]

#[path = "../../classifier-core/tests/properties/classify_window.rs"]
mod property;

libfuzzer_sys::fuzz_target!(|data: &[u8]| property::check(data));
