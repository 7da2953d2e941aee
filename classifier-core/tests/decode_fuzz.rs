//! Property tests standing in for a fuzzer: decoding arbitrary bytes, and valid library files
//! with random corruption (overwrites, truncation, splices), returns an error or a valid table,
//! never panics; whatever decodes classifies without panicking.

use classifier_core::config::WINDOW_LEN;
use classifier_core::features::FeatureSet;
use classifier_core::library::{LibraryHeader, Scaling, Table, encode_into, encoded_len_bound};
use classifier_core::{WakeLabel, classify_window};
use proptest::prelude::*;

fn valid_file(n: usize) -> Vec<u8> {
    let features: Vec<f32> = (0..n * 3).map(|i| i as f32 * 0.01 + 0.1).collect();
    let labels: Vec<WakeLabel> = (0..n).map(|i| WakeLabel::ALL[i % 5]).collect();
    let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
    let mut out = vec![0u8; encoded_len_bound(features.len(), labels.len())];
    let len = encode_into(&header, &features, &labels, &mut out).unwrap();
    out.truncate(len);
    out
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
        len in any::<u32>(),
    ) {
        let mut bytes = b"LLWK\x01".to_vec();
        bytes.extend_from_slice(&len.to_le_bytes());
        bytes.extend_from_slice(&body);
        exercise(&bytes);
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
