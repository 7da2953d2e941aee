//! Property tests standing in for a fuzzer: decoding arbitrary bytes, and valid library files
//! with random corruption (overwrites, truncation, splices), returns an error or a valid table,
//! never panics; whatever decodes classifies without panicking.

use classifier_core::config::WINDOW_LEN;
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use classifier_core::library::{
    FORMAT_VERSION, LibraryError, LibraryHeader, MAGIC, PREAMBLE_LEN, Scaling, Table, encode_into,
    encoded_len_bound,
};
use classifier_core::{WakeLabel, classify_window};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn valid_file(n: usize) -> Vec<u8> {
    let features: Vec<f32> = (0..n * 3).map(|i| i as f32 * 0.01 + 0.1).collect();
    let labels: Vec<WakeLabel> = (0..n).map(|i| WakeLabel::ALL[i % 5]).collect();
    let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
    let mut out = vec![0u8; encoded_len_bound(features.len(), labels.len())];
    let len = encode_into(&header, &features, &labels, &mut out).unwrap();
    out.truncate(len);
    out
}

/// The header of embedded library `which` (0..3), as the current format writes it.
fn current_header(which: usize) -> Vec<u8> {
    let bytes = [
        default_library::PAPER,
        default_library::ENHANCED,
        default_library::FIELD,
    ][which % 3];
    let header = Table::decode(bytes).unwrap().header().clone();
    let mut buf = [0u8; 512];
    postcard::to_slice(&header, &mut buf).unwrap().to_vec()
}

/// A file whose preamble is this build's (magic, [`FORMAT_VERSION`], the true payload length)
/// and whose payload starts with a current header followed by `body`, sealed with its CRC: the
/// decoder gets past the framing and the header and meets `body` where the entries are.
fn behind_a_valid_preamble(header: &[u8], body: &[u8]) -> Vec<u8> {
    let mut bytes = MAGIC.to_vec();
    bytes.push(FORMAT_VERSION);
    bytes.extend_from_slice(&((header.len() + body.len()) as u32).to_le_bytes());
    bytes.extend_from_slice(header);
    bytes.extend_from_slice(body);
    let crc = CRC.checksum(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    assert_eq!(bytes.len(), PREAMBLE_LEN + header.len() + body.len() + 4);
    bytes
}

/// How far the decoder got with `bytes`.
#[derive(Debug, PartialEq)]
enum Reached {
    /// Stopped at the magic or the version.
    Version,
    /// Stopped at the length or the CRC.
    Frame,
    /// Parsed the payload (or failed in its postcard parse, behind the header).
    Payload,
}

fn reached(bytes: &[u8]) -> Reached {
    match Table::decode(bytes) {
        Err(LibraryError::BadMagic | LibraryError::UnsupportedVersion { .. }) => Reached::Version,
        Err(
            LibraryError::Truncated { .. }
            | LibraryError::TrailingBytes { .. }
            | LibraryError::CrcMismatch { .. },
        ) => Reached::Frame,
        _ => Reached::Payload,
    }
}

fn exercise(bytes: &[u8]) {
    if let Ok(table) = Table::decode(bytes) {
        for i in 0..table.len().min(4) {
            let _ = table.entry(i);
        }
        let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| (n as f32 * 0.05).sin());
        let _ = classify_window(&table, &w, 3);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        exercise(&bytes);
    }

    #[test]
    fn arbitrary_bytes_behind_a_valid_preamble_never_panic(
        body in proptest::collection::vec(any::<u8>(), 0..300),
        which in 0usize..3,
    ) {
        exercise(&behind_a_valid_preamble(&current_header(which), &body));
    }

    #[test]
    fn corrupted_files_are_rejected(
        n in 1usize..20,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let good = valid_file(n);
        let mut bad = good.clone();
        for (at, byte) in &edits {
            let i = at.index(bad.len());
            bad[i] = *byte;
        }
        let cut = cut.index(good.len() + 1);
        for candidate in [&bad[..], &good[..cut]] {
            exercise(candidate);
            if candidate != &good[..] {
                // CRC-32 lets a random corruption through with probability 2^-32 per case.
                prop_assert!(Table::decode(candidate).is_err());
            }
        }
    }
}

/// The property above would test nothing if its inputs stopped at the version check (as they
/// did when the preamble said version 1): over seeded cases like its own, every decode gets past
/// the framing into the payload, and some get far enough to decode or fail a payload check.
#[test]
fn the_preamble_property_reaches_past_the_header() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let headers: Vec<Vec<u8>> = (0..3).map(current_header).collect();
    let (mut past_frame, mut checked) = (0, 0);
    for case in 0..512 {
        let body: Vec<u8> = (0..rng.random_range(0..300))
            .map(|_| rng.random())
            .collect();
        let bytes = behind_a_valid_preamble(&headers[case % 3], &body);
        past_frame += usize::from(reached(&bytes) == Reached::Payload);
        checked += usize::from(matches!(
            Table::decode(&bytes),
            Ok(_)
                | Err(LibraryError::Inconsistent(_)
                    | LibraryError::InvalidLabel { .. }
                    | LibraryError::NonFiniteFeature { .. })
        ));
    }
    eprintln!("past the frame: {past_frame}/512, payload checks reached: {checked}/512");
    assert_eq!(
        past_frame, 512,
        "every case passes magic, version, length and CRC"
    );
    assert!(checked > 0, "no case reached the checks behind the header");
    // The old literal preamble (version 1, arbitrary length) never got past the version.
    let mut old = b"LLWK\x01".to_vec();
    old.extend_from_slice(&[0; 8]);
    assert_eq!(reached(&old), Reached::Version);
}
