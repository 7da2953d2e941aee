//! Property `library_decode`: `Table::decode` on arbitrary bytes, then every accessor, kNN and `classify` on what decodes.
//!
//! The decoder's contract (docs/api-core.md, "library"): any byte string either decodes into a
//! table whose accessors are infallible, or returns a `LibraryError`; nothing panics.
//!
//! Two input modes, chosen by bit 0 of the first byte:
//! - even (this includes every real library file: its magic starts with `b'L'` = 0x4C): the
//!   bytes are decoded as they are. Random mutations almost never keep the CRC valid, so this
//!   mode mostly exercises the framing checks.
//! - odd: the rest of the input is a *payload*; the target frames it (magic, version, length,
//!   CRC-32) so the postcard parse and the consistency checks behind the CRC are reached too.
//!
//! Shared by the cargo-fuzz target `fuzz/fuzz_targets/library_decode.rs` and the stable proptests
//! in `classifier-core/tests/fuzz_properties.rs`. Seed corpus: `fuzz/seeds/library_decode/` holds
//! both default libraries in both modes.

use classifier_core::config::{K_MAX, MAX_FEATURES, WINDOW_LEN};
use classifier_core::features::{Extraction, FeatureSet, FeatureVector};
use classifier_core::fit::GaussianFit;
use classifier_core::knn::{KnnError, nearest, vote};
use classifier_core::library::{FORMAT_VERSION, MAGIC, PREAMBLE_LEN, Storage, Table};
use classifier_core::{ClassifyError, classify};

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn frame(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(PREAMBLE_LEN + payload.len() + 4);
    out.extend_from_slice(&MAGIC);
    out.push(FORMAT_VERSION);
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = CRC.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The bytes the property decodes for fuzz input `data` (see the module documentation).
pub fn decoded_bytes(data: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    match data.first() {
        Some(b) if b & 1 == 1 => frame(&data[1..]).into(),
        _ => data.into(),
    }
}

/// The property: see the module documentation.
pub fn check(data: &[u8]) {
    let bytes = decoded_bytes(data);
    let Ok(table) = Table::decode(&bytes) else {
        return;
    };
    check_table(&table);
    // Every prefix view is a valid table too.
    let len = table.len();
    for n in [
        0,
        1,
        len / 2,
        len.saturating_sub(1),
        len,
        len + 1,
        usize::MAX,
    ] {
        let p = table.prefix(n);
        assert_eq!(p.len(), n.min(len));
        assert_eq!(p.header(), table.header());
        for i in 0..p.len().min(64) {
            assert_eq!(p.entry(i), table.entry(i));
        }
        check_table(&p);
    }
}

fn check_table(table: &Table<'_>) {
    let header = table.header();
    let len = table.len();
    let dim = table.dim();
    let set = table.feature_set();
    assert_eq!(table.is_empty(), len == 0);
    assert_eq!(dim, set.dim());
    assert!(dim > 0 && dim <= MAX_FEATURES);
    assert_eq!(header.feature_set, set);
    assert_eq!(header.window_len as usize, WINDOW_LEN);
    assert!(header.dt.is_finite() && header.f_max.is_finite());
    assert_eq!(header.scaling.center.len(), dim);
    assert_eq!(header.scaling.scale.len(), dim);
    let k_default = table.default_k();
    assert!((1..=K_MAX).contains(&k_default));

    for i in 0..len {
        let label = table.label(i).expect("label of an entry");
        let (fv, l) = table.entry(i).expect("entry in range");
        assert_eq!(l, label);
        assert_eq!(fv.set, set);
        assert_eq!(fv.as_slice().len(), dim);
        for j in 0..dim {
            let x = table.feature(i, j).expect("feature in range");
            assert!(x.is_finite(), "decoded feature ({i}, {j}) = {x}");
            assert_eq!(x.to_bits(), fv.as_slice()[j].to_bits());
        }
        assert_eq!(table.feature(i, dim), None);
    }
    assert_eq!(table.label(len), None);
    assert_eq!(table.entry(len), None);
    assert_eq!(table.feature(len, 0), None);
    assert_eq!(table.feature(usize::MAX, usize::MAX), None);
    assert_eq!(table.label(usize::MAX), None);

    // Invalid k and a wrong query length are errors, never panics.
    let zeros = [0.0f32; MAX_FEATURES];
    for k in [0, K_MAX + 1, usize::MAX] {
        assert!(matches!(
            nearest(table, &zeros[..dim], k),
            Err(KnnError::InvalidK { .. })
        ));
    }
    // An empty table is reported before the query length is looked at.
    if dim < MAX_FEATURES {
        let res = nearest(table, &zeros[..dim + 1], 1);
        if len == 0 {
            assert!(matches!(res, Err(KnnError::EmptyTable)), "{res:?}");
        } else {
            assert!(
                matches!(res, Err(KnnError::DimensionMismatch { .. })),
                "{res:?}"
            );
        }
    }
    let _ = nearest(table, &[], 1);

    // Finite queries: entry 0 itself (nearest must be entry 0 at distance 0), zeros, and the
    // largest finite values (distances may overflow to +inf, but never NaN, never a panic).
    let mut queries: Vec<[f32; MAX_FEATURES]> = vec![zeros, [f32::MAX; MAX_FEATURES]];
    let mut neg = [f32::MIN; MAX_FEATURES];
    neg[0] = f32::MIN_POSITIVE;
    queries.push(neg);
    if let Some((fv, _)) = table.entry(0) {
        let mut q = zeros;
        q[..dim].copy_from_slice(fv.as_slice());
        queries.insert(0, q);
    }
    for (qi, q) in queries.iter().enumerate() {
        let q = &q[..dim];
        for k in [1, k_default, K_MAX] {
            let res = nearest(table, q, k);
            if len == 0 {
                assert!(matches!(res, Err(KnnError::EmptyTable)), "{res:?}");
                continue;
            }
            let ns = res.expect("kNN on a non-empty table with valid k and dimension");
            assert_eq!(ns.len(), k.min(len));
            // Ordered by distance. Not checked: index order among equal *reported* distances:
            // `nearest` orders by (squared distance, index) and two different squared distances
            // can round to the same f32 square root (artifacts-found/README.md, finding 2).
            for (a, b) in ns.iter().zip(ns.iter().skip(1)) {
                assert!(
                    a.distance <= b.distance && a.index != b.index,
                    "neighbours out of order: {a:?} then {b:?}"
                );
            }
            for n in &ns {
                assert!(!n.distance.is_nan() && n.distance >= 0.0, "{n:?}");
                assert!((n.index as usize) < len);
                assert_eq!(Some(n.label), table.label(n.index as usize));
            }
            if qi == 0 {
                // An i8 row read back through `feature` (dequantized) and standardized again by
                // the query path is exact only to rounding: a few ulps of `(x - c) s` per
                // feature, which a header with a large centre or scale makes large; an f32 row
                // is exact. Within that rounding another entry may be nearer than entry 0's
                // read-back (a mutated scale of 1e7 on a centre near 1 rounds the read-back to
                // the centre), so only an exact row must find itself; either way the nearest is
                // no farther than entry 0's bound.
                let tolerance = match table.header().storage {
                    Storage::F32 => 0.0,
                    Storage::I8 { .. } => i8_readback_tolerance(table, q),
                };
                if tolerance == 0.0 {
                    assert_eq!(ns[0].index, 0, "{:?}", ns[0]);
                }
                assert!(ns[0].distance <= tolerance, "{:?}", ns[0]);
            }
            let v = vote(&ns).expect("vote over a non-empty list");
            assert_eq!(
                v.counts.iter().map(|&c| c as usize).sum::<usize>(),
                ns.len()
            );
            assert_eq!(v.count, v.counts[v.class as usize]);
            assert!(v.counts.iter().all(|&c| c <= v.count));
        }

        // classify() with a hand-made extraction of the table's set.
        let fv = FeatureVector::from_slice(set, q).expect("query of the table's dimension");
        for sign in [1.0, -1.0, 0.0, f32::NAN] {
            let ex = Extraction {
                features: fv,
                fit: GaussianFit {
                    mu: 1.0,
                    a: 1.0,
                    sigma: 0.1,
                    rms_residual: 0.0,
                    iterations: 1,
                },
                sign_statistic: sign,
                fundamental: sign,
                // Steady, varying, no envelope and NaN: the envelope gate must not misbehave.
                envelope_variation: sign,
                harmonics: Default::default(),
            };
            for k in [0, 1, K_MAX] {
                match classify(table, &ex, k) {
                    Ok(c) => {
                        assert!(len > 0);
                        let k_used = if k == 0 { k_default } else { k };
                        assert_eq!(c.k as usize, k_used.min(len));
                        assert_eq!(c.label.vote_class(), c.class);
                        assert!((c.nearest_index as usize) < len);
                        assert!(!c.nearest_distance.is_nan());
                        assert_eq!(c.votes, c.counts[c.class as usize]);
                    }
                    Err(ClassifyError::Knn(KnnError::EmptyTable)) => assert_eq!(len, 0),
                    Err(e) => panic!("classify failed on a valid query: {e:?}"),
                }
            }
            // The other feature set is rejected, not misread.
            let other = match set {
                FeatureSet::Paper => FeatureSet::Enhanced,
                FeatureSet::Enhanced | FeatureSet::Field => FeatureSet::Paper,
            };
            if let Some(ofv) = FeatureVector::from_slice(other, &zeros[..other.dim()]) {
                let ex = Extraction {
                    features: ofv,
                    ..ex
                };
                assert!(matches!(
                    classify(table, &ex, 0),
                    Err(ClassifyError::FeatureSetMismatch { .. })
                ));
            }
        }
    }
}

/// How far an i8 row read back as a query may sit from its own entry: 4 ulps of `|x| + |c|`
/// per feature in standardized units (`s` the factor), over the dimension, and at least 1e-5.
fn i8_readback_tolerance(table: &Table<'_>, q: &[f32]) -> f32 {
    let scaling = &table.header().scaling;
    let sum: f64 = q
        .iter()
        .zip(scaling.center.iter().zip(&scaling.scale))
        .map(|(&x, (&c, &s))| {
            let e = 4.0 * f64::from(f32::EPSILON) * (f64::from(x).abs() + f64::from(c).abs());
            (e * f64::from(s).abs()).powi(2)
        })
        .sum();
    (sum.sqrt() as f32).max(1e-5)
}
