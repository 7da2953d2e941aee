//! Bit-exact regression test of the classification numbers, with and without the `std` feature.
//!
//! Strategy: seeded synthetic windows (wave packets with harmonics, offsets and noise, a vK-like
//! and an rvK-like pulse train, and invalid ones) go through `extract` and `classify`; every
//! output is written as exact f32 bit patterns (errors as their full `source()` chain) and
//! compared with the committed golden files `tests/golden/parity-paper.txt` and
//! `tests/golden/parity-enhanced.txt`. CI runs this test twice:
//! `cargo test -p classifier-core --test golden_bits` (std) and
//! `cargo test -p classifier-core --no-default-features --test golden_bits` (the crate built
//! without `std`, as the firmware uses it, though still for the host's x86 code). A change that
//! moves a single bit of a feature, a fit or a label fails here. This is not the host-vs-MCU
//! parity check: that one runs the firmware under QEMU.
//! `UPDATE_GOLDEN=1` rewrites the files (only after a deliberate numerical change).

use classifier_core::config::{DT, WINDOW_LEN};
use classifier_core::features::{FeatureSet, extract};
use classifier_core::library::{LibraryHeader, Scaling, Table, encode_into, encoded_len_bound};
use classifier_core::{WakeLabel, classify};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;

fn windows() -> Vec<[f32; WINDOW_LEN]> {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut out = Vec::new();
    for i in 0..24 {
        let f0: f32 = rng.random_range(0.4..3.0);
        let width: f32 = rng.random_range(2.0..12.0);
        let amp: f32 = rng.random_range(0.05..1.0);
        let offset: f32 = rng.random_range(-0.5..0.5);
        let noise: f32 = rng.random_range(0.0..0.05);
        let h2: f32 = rng.random_range(0.0..0.5);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let w = core::array::from_fn(|n| {
            let t = n as f32 * DT - 20.48;
            // libm, not std's exp/cos/powi: the inputs must be the same bits on every CI
            // machine (std's float functions come from the platform's C library).
            let tw = t / width;
            let env = libm::expf(-0.5 * tw * tw);
            let ph = 2.0 * core::f32::consts::PI * f0 * t;
            let c = libm::cosf(ph).max(0.0);
            let c4 = c * c * c * c;
            offset
                + amp * env * (libm::cosf(ph) + h2 * libm::cosf(2.0 * ph))
                + sign * amp * 0.3 * c4 * c4
                + noise * rng.random_range(-1.0f32..1.0)
        });
        out.push(w);
    }
    out.push([0.0; WINDOW_LEN]);
    let mut nan = out[0];
    nan[100] = f32::NAN;
    out.push(nan);
    out
}

fn bits(xs: &[f32]) -> String {
    xs.iter()
        .map(|x| format!("{:08x}", x.to_bits()))
        .collect::<Vec<_>>()
        .join(" ")
}

fn report(set: FeatureSet) -> String {
    let ws = windows();
    let mut s = String::new();
    {
        // Library: the features of the first 16 windows, labelled round-robin.
        let mut feats = Vec::new();
        let mut labels = Vec::new();
        for (i, w) in ws.iter().take(16).enumerate() {
            if let Ok(e) = extract(w, set) {
                feats.extend_from_slice(e.features.as_slice());
                labels.push(WakeLabel::ALL[i % 5]);
            }
        }
        let scaling = match set {
            FeatureSet::Paper => Scaling::identity(set.dim()),
            FeatureSet::Enhanced | FeatureSet::Field => Scaling::standardize(set.dim(), &feats),
        };
        let header = LibraryHeader::new(set, scaling);
        let mut buf = vec![0u8; encoded_len_bound(feats.len(), labels.len())];
        let n = encode_into(&header, &feats, &labels, &mut buf).unwrap();
        let table = Table::decode(&buf[..n]).unwrap();
        writeln!(
            s,
            "{set} library crc-bytes {}",
            bits(&[f32::from_bits(u32::from_le_bytes(
                buf[n - 4..n].try_into().unwrap()
            ))])
        )
        .unwrap();
        for (i, w) in ws.iter().enumerate() {
            match extract(w, set) {
                Ok(e) => {
                    let c = classify(&table, &e, 3).unwrap();
                    // The harmonics only where they are measured (zeros elsewhere).
                    let h = e.harmonics;
                    let harmonics = match set {
                        FeatureSet::Field => format!(
                            " harmonics={}",
                            bits(&[
                                h.line_fraction,
                                h.fundamental_fraction,
                                h.snr[0],
                                h.snr[1],
                                h.phase[0][0],
                                h.phase[0][1],
                                h.phase[1][0],
                                h.phase[1][1],
                            ])
                        ),
                        FeatureSet::Paper | FeatureSet::Enhanced => String::new(),
                    };
                    writeln!(
                        s,
                        "{set} {i} label={} votes={} nearest={} dist={} fit={} sign={} features={} \
                         envelope={}{harmonics} rejected={}",
                        c.label,
                        c.votes,
                        c.nearest_index,
                        bits(&[c.nearest_distance]),
                        bits(&[e.fit.mu, e.fit.a, e.fit.sigma, e.fit.rms_residual]),
                        bits(&[e.sign_statistic]),
                        bits(e.features.as_slice()),
                        bits(&[e.envelope_variation]),
                        c.rejected
                    )
                    .unwrap();
                }
                Err(err) => {
                    write!(s, "{set} {i} error={err}").unwrap();
                    let mut cause = core::error::Error::source(&err);
                    while let Some(inner) = cause {
                        write!(s, ": {inner}").unwrap();
                        cause = inner.source();
                    }
                    writeln!(s).unwrap();
                }
            }
        }
    }
    s
}

fn check(set: FeatureSet) {
    let path = format!(
        "{}/tests/golden/parity-{set}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    let got = report(set);
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|_| panic!("{path} missing: run with UPDATE_GOLDEN=1"));
    for (g, w) in got.lines().zip(want.lines()) {
        assert_eq!(
            g, w,
            "{path} differs; if {set} features changed on purpose, regenerate it"
        );
    }
    assert_eq!(got.lines().count(), want.lines().count());
}

#[test]
fn paper_classification_matches_the_golden_bits() {
    check(FeatureSet::Paper);
}

#[test]
fn enhanced_classification_matches_the_golden_bits() {
    check(FeatureSet::Enhanced);
}

#[test]
fn field_classification_matches_the_golden_bits() {
    check(FeatureSet::Field);
}
