//! The properties of the cargo-fuzz targets in `fuzz/fuzz_targets/` (which need a nightly
//! toolchain) as proptests on stable, so `cargo test` checks them on every run with a short
//! budget. Both run the same code, `tests/properties/*.rs`; here proptest makes the bytes:
//!
//! - `library_decode`: raw bytes, framed payloads, and the embedded libraries' payloads with a
//!   few bytes overwritten behind a valid frame (which reaches the checks the CRC hides).
//! - `classify_window`: windows made of arbitrary 32-bit patterns, with and without the
//!   property's periodic tamed copy.
//! - `window_stream`: operation streams (pushes, extends, resets, reads) against the model.

#[path = "properties/classify_window.rs"]
mod classify_window;
#[path = "properties/library_decode.rs"]
mod library_decode;
#[path = "properties/window_stream.rs"]
mod window_stream;

use classifier_core::default_library;
use classifier_core::library::{LibraryError, PREAMBLE_LEN, Table};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

/// `library_decode` input that the property frames with a valid CRC (odd first byte).
fn framed(payload: &[u8]) -> Vec<u8> {
    let mut data = vec![1u8];
    data.extend_from_slice(payload);
    data
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_decode_into_valid_tables_or_fail(
        data in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        library_decode::check(&data);
    }

    #[test]
    fn mutated_default_libraries_decode_into_valid_tables_or_fail(
        which in 0usize..3,
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
    ) {
        let bytes = [default_library::PAPER, default_library::ENHANCED, default_library::FIELD][which];
        let mut payload = bytes[PREAMBLE_LEN..bytes.len() - 4].to_vec();
        for (at, value) in flips {
            let i = at.index(payload.len());
            payload[i] = value;
        }
        library_decode::check(&framed(&payload));
    }

    #[test]
    fn any_window_classifies_or_fails_cleanly(
        bits in proptest::collection::vec(any::<u32>(), 1..64),
        periodic in any::<bool>(),
    ) {
        // The property reads the bytes as little-endian samples; a short input repeats with its
        // own period in the tamed copy when the first byte is odd.
        let mut data: Vec<u8> = bits.iter().flat_map(|b| b.to_le_bytes()).collect();
        data[0] = (data[0] & !1) | u8::from(periodic);
        classify_window::check(&data);
    }

    #[test]
    fn window_streams_agree_with_the_model(
        data in proptest::collection::vec(any::<u8>(), 0..2000),
    ) {
        window_stream::check(&data);
    }
}

/// The framed inputs reach past the version check and the header: over seeded cases like
/// `mutated_default_libraries_decode_into_valid_tables_or_fail`'s, no decode stops at the magic
/// or the version, and some get a table or a payload check's error, where a preamble with a
/// stale version would stop every one of them at `UnsupportedVersion`.
#[test]
fn framed_inputs_reach_past_the_version_and_the_header() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let (mut stopped_at_version, mut past_header) = (0, 0);
    for case in 0..256 {
        let bytes = [
            default_library::PAPER,
            default_library::ENHANCED,
            default_library::FIELD,
        ][case % 3];
        let mut payload = bytes[PREAMBLE_LEN..bytes.len() - 4].to_vec();
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..payload.len());
            payload[i] = rng.random();
        }
        let data = framed(&payload);
        match Table::decode(&library_decode::decoded_bytes(&data)) {
            Err(LibraryError::BadMagic | LibraryError::UnsupportedVersion { .. }) => {
                stopped_at_version += 1
            }
            Ok(_)
            | Err(
                LibraryError::Inconsistent(_)
                | LibraryError::InvalidLabel { .. }
                | LibraryError::NonFiniteFeature { .. },
            ) => past_header += 1,
            Err(_) => {}
        }
        library_decode::check(&data);
    }
    assert_eq!(stopped_at_version, 0);
    assert!(past_header > 0, "no framed case got past the header");
}

/// A mutated scale of about 1e7 (payload byte 20 of the field library set to 75) rounds entry
/// 0's read-back to its centre, so another entry is nearer than its own row: the decode check
/// must accept that within the read-back's rounding (found by the property above on CI).
#[test]
fn a_huge_mutated_scale_is_checked_within_its_rounding() {
    let bytes = default_library::FIELD;
    let mut payload = bytes[PREAMBLE_LEN..bytes.len() - 4].to_vec();
    payload[20] = 75;
    library_decode::check(&framed(&payload));
}
