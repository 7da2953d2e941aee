use super::frame::CRC;
use super::*;
use crate::config::{DT, F_MAX};
use crate::features::FeatureSet;
use crate::label::WakeLabel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A library read from a file must classify exactly like the same bytes decoded in place
/// (embedded, or on the MCU): the i8 field library stays i8 in an `OwnedLibrary`.
#[test]
fn an_owned_i8_library_keeps_the_in_place_arithmetic() {
    let bytes = crate::default_library::FIELD;
    let in_place = Table::decode(bytes).unwrap();
    assert!(matches!(in_place.rows(), Rows::I8 { .. }));
    let owned = OwnedLibrary::from_bytes(bytes).unwrap();
    assert_eq!(owned.encode(), bytes);
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let dim = in_place.dim();
    for _ in 0..200 {
        let i = rng.random_range(0..in_place.len());
        // Queries near library entries, where the nearest distance is small and its last
        // bits are what a second arithmetic would change.
        let query: Vec<f32> = (0..dim)
            .map(|j| in_place.feature(i, j).unwrap() * (1.0 + rng.random_range(-0.05..0.05)))
            .collect();
        let a = crate::knn::nearest(&in_place, &query, 3).unwrap();
        let b = crate::knn::nearest(&owned.table(), &query, 3).unwrap();
        for (x, y) in a.iter().zip(b.iter()) {
            assert_eq!(
                (x.index, x.distance.to_bits()),
                (y.index, y.distance.to_bits())
            );
        }
    }
}

fn small() -> (LibraryHeader, Vec<f32>, Vec<WakeLabel>) {
    let labels: Vec<WakeLabel> = (0..5).map(|i| WakeLabel::ALL[i % 5]).collect();
    let features: Vec<f32> = (0..15).map(|i| 0.1 * i as f32 + 0.05).collect();
    let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
    (header, features, labels)
}

#[test]
fn round_trip_is_bit_exact() {
    let (h, f, l) = small();
    let bytes = encode(&h, &f, &l).unwrap();
    let t = Table::decode(&bytes).unwrap();
    assert_eq!(t.header(), &h);
    assert_eq!(t.len(), 5);
    for i in 0..5 {
        assert_eq!(t.label(i), Some(l[i]));
        for j in 0..3 {
            assert_eq!(t.feature(i, j).unwrap().to_bits(), f[i * 3 + j].to_bits());
        }
    }
    assert_eq!(t.label(5), None);
    assert_eq!(t.feature(0, 3), None);
    let owned = OwnedLibrary::from_bytes(&bytes).unwrap();
    assert_eq!(owned.encode(), bytes);
    assert_eq!(t.prefix(2).len(), 2);
    assert_eq!(t.prefix(2).entry(1).unwrap().1, l[1]);
    // Standardized enhanced header with odd values round-trips too.
    let dim = FeatureSet::Enhanced.dim();
    let fe: Vec<f32> = (0..dim * 3).map(|i| (i as f32).sin() * 1e3).collect();
    let le = [WakeLabel::O2, WakeLabel::E1, WakeLabel::Rvk];
    let he = LibraryHeader {
        default_k: 7,
        ..LibraryHeader::new(FeatureSet::Enhanced, Scaling::standardize(dim, &fe))
    };
    let b = encode(&he, &fe, &le).unwrap();
    let te = Table::decode(&b).unwrap();
    assert_eq!(te.header(), &he);
    assert_eq!(te.default_k(), 7);
    assert_eq!(OwnedLibrary::from_bytes(&b).unwrap().features(), fe);
}

#[test]
fn every_truncation_is_an_error() {
    let (h, f, l) = small();
    let bytes = encode(&h, &f, &l).unwrap();
    for n in 0..bytes.len() {
        let err = Table::decode(&bytes[..n]).unwrap_err();
        assert!(
            matches!(err, LibraryError::Truncated { .. }),
            "len {n}: {err:?}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(
        Table::decode(&longer).unwrap_err(),
        LibraryError::TrailingBytes { extra: 1 }
    );
}

#[test]
fn every_single_bit_flip_is_an_error() {
    let (h, f, l) = small();
    let bytes = encode(&h, &f, &l).unwrap();
    let mut flipped = bytes.clone();
    for i in 0..bytes.len() * 8 {
        flipped[i / 8] ^= 1 << (i % 8);
        assert!(Table::decode(&flipped).is_err(), "bit {i}");
        flipped[i / 8] ^= 1 << (i % 8);
    }
    assert!(Table::decode(&flipped).is_ok());
}

/// Re-seals modified content with a valid CRC, to reach the checks behind the CRC.
fn reseal(mut content: Vec<u8>) -> Vec<u8> {
    let len = (content.len() - PREAMBLE_LEN) as u32;
    content[5..9].copy_from_slice(&len.to_le_bytes());
    let crc = CRC.checksum(&content);
    content.extend_from_slice(&crc.to_le_bytes());
    content
}

#[test]
fn i8_storage_round_trips_within_half_a_step_and_headers_are_checked() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let dim = FeatureSet::Field.dim();
    let f: Vec<f32> = (0..40 * dim).map(|_| rng.random_range(-3.0..5.0)).collect();
    let l: Vec<WakeLabel> = (0..40).map(|i| WakeLabel::ALL[i % 5]).collect();
    let mut h = LibraryHeader::new(FeatureSet::Field, Scaling::standardize(dim, &f));
    h.storage = Storage::I8 {
        step: i8_steps(&f, &h.scaling.center),
    };
    h.sensor_x = 0.2;
    h.reject_distance = 3.5;
    let bytes = encode(&h, &f, &l).unwrap();
    let t = Table::decode(&bytes).unwrap();
    assert_eq!(t.header(), &h);
    // One byte per value: 40 x dim bytes of rows instead of 4 x that.
    let f32_len = {
        let mut h32 = h.clone();
        h32.storage = Storage::F32;
        encode(&h32, &f, &l).unwrap().len()
    };
    // 3 bytes saved per value, less the steps in the header.
    assert!(f32_len - bytes.len() >= 3 * 40 * dim - 4 * dim - 4);
    let Storage::I8 { step } = &h.storage else {
        unreachable!()
    };
    for i in 0..40 {
        for j in 0..dim {
            let err = (t.feature(i, j).unwrap() - f[i * dim + j]).abs();
            assert!(
                err <= 0.5 * step[j] * 1.0001,
                "entry {i} feature {j}: {err}"
            );
        }
    }
    // Out-of-range header fields are refused at encode time, by their own error.
    for bad in [
        LibraryHeader {
            sensor_x: 1.5,
            ..h.clone()
        },
        LibraryHeader {
            reject_distance: 0.0,
            ..h.clone()
        },
        LibraryHeader {
            reject_distance: f32::NAN,
            ..h.clone()
        },
        LibraryHeader {
            street_rule: StreetRule::Frequency {
                street_frequency: -1.0,
            },
            ..h.clone()
        },
        LibraryHeader {
            storage: Storage::I8 {
                step: heapless::Vec::new(),
            },
            ..h.clone()
        },
        LibraryHeader {
            min_envelope_variation: [0.0, f32::NAN, 0.0, 0.0],
            ..h.clone()
        },
        LibraryHeader {
            min_envelope_variation: [0.0, 0.0, -0.01, 0.0],
            ..h.clone()
        },
    ] {
        assert_eq!(
            encode(&bad, &f, &l).unwrap_err(),
            EncodeError::Table(TableError::BadHeader),
            "{bad:?}"
        );
    }
}

#[test]
fn specific_errors() {
    let (h, f, l) = small();
    let bytes = encode(&h, &f, &l).unwrap();
    let mut v = bytes.clone();
    // Version-1 and version-2 files (no sensor position, no envelope thresholds in their
    // headers) are refused with the versions named, not misread.
    for old in [1u8, 2] {
        v[4] = old;
        let e = Table::decode(&v).unwrap_err();
        assert_eq!(
            e,
            LibraryError::UnsupportedVersion {
                found: old,
                supported: 3
            }
        );
        assert_eq!(
            e.to_string(),
            format!("library format version {old}, this build reads 3")
        );
    }
    v = bytes.clone();
    v[0] = b'X';
    assert_eq!(Table::decode(&v).unwrap_err(), LibraryError::BadMagic);
    v = bytes.clone();
    v[20] ^= 0x10;
    assert!(matches!(
        Table::decode(&v).unwrap_err(),
        LibraryError::CrcMismatch { .. }
    ));

    let other = |h: LibraryHeader| encode(&h, &f, &l).unwrap();
    let e = Table::decode(&other(LibraryHeader {
        window_len: 2048,
        ..h.clone()
    }))
    .unwrap_err();
    assert_eq!(
        e,
        LibraryError::WindowLenMismatch {
            expected: 4096,
            found: 2048
        }
    );
    let e = Table::decode(&other(LibraryHeader {
        dt: 0.02,
        ..h.clone()
    }))
    .unwrap_err();
    assert_eq!(
        e,
        LibraryError::DtMismatch {
            expected: DT,
            found: 0.02
        }
    );
    let e = Table::decode(&other(LibraryHeader {
        f_max: 4.0,
        ..h.clone()
    }))
    .unwrap_err();
    assert_eq!(
        e,
        LibraryError::FMaxMismatch {
            expected: F_MAX,
            found: 4.0
        }
    );

    // Behind the CRC: a bad label byte and a NaN feature.
    let content = bytes[..bytes.len() - 4].to_vec();
    let mut bad_label = content.clone();
    let last = bad_label.len() - 1;
    bad_label[last] = 9;
    assert_eq!(
        Table::decode(&reseal(bad_label)).unwrap_err(),
        LibraryError::InvalidLabel { index: 4, byte: 9 }
    );
    let mut bad_float = content.clone();
    let start = bad_float.len() - 5 - 1 - 60;
    bad_float[start..start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(
        Table::decode(&reseal(bad_float)).unwrap_err(),
        LibraryError::NonFiniteFeature { index: 0 }
    );
    let mut junk = content.clone();
    junk.push(0);
    assert!(matches!(
        Table::decode(&reseal(junk)).unwrap_err(),
        LibraryError::Inconsistent(_)
    ));
    let mut garbage = content[..PREAMBLE_LEN].to_vec();
    garbage.extend_from_slice(&[0xff; 8]);
    assert_eq!(
        Table::decode(&reseal(garbage)).unwrap_err(),
        LibraryError::Malformed
    );
}

#[test]
fn invalid_tables_are_rejected() {
    let (h, f, l) = small();
    assert_eq!(
        Table::from_slices(&h, &f[..14], &l).unwrap_err(),
        TableError::LengthMismatch {
            features: 14,
            labels: 5,
            dim: 3
        }
    );
    let mut nan = f.clone();
    nan[7] = f32::INFINITY;
    assert_eq!(
        Table::from_slices(&h, &nan, &l).unwrap_err(),
        TableError::NonFinite { index: 7 }
    );
    let bad = LibraryHeader::new(FeatureSet::Enhanced, Scaling::identity(3));
    assert_eq!(
        Table::from_slices(&bad, &f, &l).unwrap_err(),
        TableError::BadScaling {
            dim: FeatureSet::Enhanced.dim()
        }
    );
    let mut small_buf = [0u8; 20];
    assert_eq!(
        encode_into(&h, &f, &l, &mut small_buf),
        Err(EncodeError::BufferTooSmall)
    );
    let empty = encode(&h, &[], &[]).unwrap();
    assert!(Table::decode(&empty).unwrap().is_empty());
}

#[test]
fn standardize_gives_zero_mean_unit_spread() {
    let f = [1.0f32, 10.0, 3.0, 10.0, 5.0, 10.0];
    let s = Scaling::standardize(2, &f);
    assert_eq!(s.center.as_slice(), &[3.0, 10.0]);
    assert!((s.scale[0] - 1.0 / (8.0f32 / 3.0).sqrt()).abs() < 1e-6);
    assert_eq!(s.scale[1], 1.0, "zero spread keeps scale 1");
}
