use super::*;
use crate::config::{ARRAY_MAX_CHANNELS, DT, WINDOW_LEN};
use crate::label::WakeLabel;
use crate::library::LibraryError;

fn channels(n: usize) -> heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS> {
    (0..n)
        .map(|i| ArrayChannel {
            name: heapless::String::try_from(if i % 2 == 0 {
                "u:0.5:lower"
            } else {
                "p:0.2:0.5:lower"
            })
            .unwrap(),
            velocity: i % 2 == 0,
            scale: 1.0,
        })
        .collect()
}

/// A wake-like window: a street's fundamental f0 and its harmonics with a Gaussian envelope
/// wobble, amplitude `gain[c]` and phase lag `lag * c` per channel.
fn windows(f0: f32, harmonic: f32, gain: &[f32], lag: f32) -> Vec<[f32; WINDOW_LEN]> {
    let tau = 2.0 * core::f32::consts::PI;
    gain.iter()
        .enumerate()
        .map(|(c, g)| {
            core::array::from_fn(|n| {
                let t = n as f32 * DT;
                let ph = tau * f0 * t - lag * c as f32;
                let env = 1.0 + 0.3 * libm::sinf(0.21 * t);
                g * env * (libm::cosf(ph) + harmonic * libm::cosf(2.0 * ph + 0.4))
            })
        })
        .collect()
}

fn target(label: WakeLabel, h: f32) -> ArrayTarget {
    ArrayTarget {
        label,
        side: WakeSide::Below,
        h,
        yaw_deg: 3.0,
        strength: 0.5,
    }
}

/// A small library of four synthetic wakes, as the builder makes one.
fn library(k: u8) -> (Vec<u8>, Vec<Vec<[f32; WINDOW_LEN]>>) {
    let cases = [
        (0.8, 0.1, [1.0, 0.5, 0.25, 0.1], 0.3),
        (1.3, 0.5, [0.2, 0.4, 0.8, 1.6], -0.5),
        (0.9, 0.3, [1.0, 1.0, 1.0, 1.0], 1.2),
        (1.1, 0.05, [0.5, 0.2, 0.5, 0.2], 0.0),
    ];
    let header0 = ArrayHeader::new(channels(4), k);
    let mut scratch = ArrayScratch::new();
    let mut feats = Vec::new();
    let mut targets = Vec::new();
    let mut all = Vec::new();
    for (i, (f0, harm, gain, lag)) in cases.into_iter().enumerate() {
        let w = windows(f0, harm, &gain, lag);
        let f = array_features(&header0.channels, &w, &mut scratch).unwrap();
        assert!(f.valid[..f.dim].iter().all(|v| *v));
        feats.extend_from_slice(f.as_slice());
        targets.push(target(WakeLabel::ALL[i], 0.1 * (i + 1) as f32));
        all.push(w);
    }
    (encode_array(&header0, &feats, &targets).unwrap(), all)
}

#[test]
fn a_library_window_finds_itself_even_with_a_dead_channel() {
    let (bytes, all) = library(1);
    let table = ArrayTable::decode(&bytes).unwrap();
    assert_eq!(table.len(), 4);
    let mut scratch = ArrayScratch::new();
    for (i, w) in all.iter().enumerate() {
        let r = classify_array(&table, w, &mut scratch).unwrap();
        assert_eq!(r.label, Some(WakeLabel::ALL[i]));
        assert_eq!(r.distance, 0.0);
        assert_eq!(r.h.value, 0.1 * (i + 1) as f32);
        let mut dead = w.clone();
        // A pressure channel: never the lead, so the rest of the features are unchanged.
        dead[1] = [0.125; WINDOW_LEN];
        let r = classify_array(&table, &dead, &mut scratch).unwrap();
        assert_eq!(r.features.faults[1], Some(Fault::Dead));
        assert_eq!(
            r.label,
            Some(WakeLabel::ALL[i]),
            "case {i} with channel 1 dead"
        );
        assert_eq!(r.distance, 0.0, "the dead channel's features are left out");
    }
}

#[test]
fn estimates_are_medians_of_the_voters() {
    let (bytes, all) = library(3);
    let table = ArrayTable::decode(&bytes).unwrap();
    let r = classify_array(&table, &all[0], &mut ArrayScratch::new()).unwrap();
    // k = 3, four distinct labels: one vote each; the tie goes to the nearest (itself).
    assert_eq!((r.voted, r.votes, r.k), (WakeLabel::Vk, 1, 3));
    assert_eq!((r.h.value, r.h.lo, r.h.hi), (0.1, 0.1, 0.1));
}

#[test]
fn refuses_other_files_and_windows() {
    let (bytes, all) = library(1);
    let single = crate::default_library::FIELD;
    assert_eq!(
        ArrayTable::decode(single).unwrap_err(),
        LibraryError::UnsupportedVersion {
            found: crate::library::FORMAT_VERSION,
            supported: ARRAY_FORMAT_VERSION
        }
    );
    assert!(crate::library::Table::decode(&bytes).is_err());
    let mut flipped = bytes.clone();
    flipped[40] ^= 1;
    assert!(matches!(
        ArrayTable::decode(&flipped),
        Err(LibraryError::CrcMismatch { .. })
    ));
    assert!(matches!(
        ArrayTable::decode(&bytes[..bytes.len() - 1]),
        Err(LibraryError::Truncated { .. })
    ));
    let table = ArrayTable::decode(&bytes).unwrap();
    let mut scratch = ArrayScratch::new();
    assert_eq!(
        classify_array(&table, &all[0][..3], &mut scratch).unwrap_err(),
        ArrayFeatureError::ChannelCount {
            expected: 4,
            got: 3
        }
    );
    let nan = vec![[f32::NAN; WINDOW_LEN]; 4];
    assert_eq!(
        classify_array(&table, &nan, &mut scratch).unwrap_err(),
        ArrayFeatureError::NoHealthyChannel
    );
}
