//! cargo-fuzz target `library_decode`: the property lives in
//! `classifier-core/tests/properties/library_decode.rs`, shared with the stable proptests.

#![no_main]

#[path = "../../classifier-core/tests/properties/library_decode.rs"]
mod property;

libfuzzer_sys::fuzz_target!(|data: &[u8]| property::check(data));
