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
    let (header0, feats, targets, all) = library_parts(k);
    (encode_array(&header0, &feats, &targets).unwrap(), all)
}

/// The header, entry-major features, truths and windows of [`library`].
#[allow(clippy::type_complexity)]
fn library_parts(
    k: u8,
) -> (
    ArrayHeader,
    Vec<f32>,
    Vec<ArrayTarget>,
    Vec<Vec<[f32; WINDOW_LEN]>>,
) {
    let cases = [
        (0.8, 0.1, [1.0, 0.5, 0.25, 0.1], 0.3),
        (1.3, 0.5, [0.2, 0.4, 0.8, 1.6], -0.5),
        (0.9, 0.3, [1.0, 1.0, 1.0, 1.0], 1.2),
        (1.1, 0.05, [0.5, 0.2, 0.5, 0.2], 0.0),
    ];
    let header0 = ArrayHeader::new(channels(4), k);
    let mut scratch = HostArrayScratch::new();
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
    (header0, feats, targets, all)
}

#[test]
fn a_library_window_finds_itself_even_with_a_dead_channel() {
    let (bytes, all) = library(1);
    let table = ArrayTable::decode(&bytes).unwrap();
    assert_eq!(table.len(), 4);
    let mut scratch = HostArrayScratch::new();
    // Its own entry is as far as the codes' rounding: half a step per feature, and the
    // query's 32nd.
    let dim = table.header().dim() as f32;
    let rounding = dim.sqrt() * (0.5 + 1.0 / 32.0) * table.header().code_step;
    for (i, w) in all.iter().enumerate() {
        let r = classify_array(&table, w, &mut scratch).unwrap();
        assert_eq!(r.label, Some(WakeLabel::ALL[i]));
        assert!(r.distance <= rounding, "{} > {rounding}", r.distance);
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
        // The dead channel's features are left out, the rest rescaled to the full dimension.
        assert!(r.distance <= rounding, "{} > {rounding}", r.distance);
    }
}

#[test]
fn estimates_are_medians_of_the_voters() {
    let (bytes, all) = library(3);
    let table = ArrayTable::decode(&bytes).unwrap();
    let r = classify_array(&table, &all[0], &mut HostArrayScratch::new()).unwrap();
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
    // A library of the f32-row format (7) is refused by its version, in one line.
    let mut old = bytes.clone();
    old[4] = 7;
    let err = ArrayTable::decode(&old).unwrap_err();
    assert_eq!(
        err,
        LibraryError::UnsupportedVersion {
            found: 7,
            supported: ARRAY_FORMAT_VERSION
        }
    );
    assert!(!err.to_string().contains('\n'), "{err}");
    // The feature count is the header's, and must be this build's for the channels.
    let mut header = ArrayHeader::new(channels(4), 1);
    let _ = header.center.pop();
    let _ = header.scale.pop();
    let dim = header.dim();
    assert_eq!(dim, array_dim(4) - 1);
    let f = vec![0.5f32; dim];
    assert!(matches!(
        encode_array(&header, &f, &[target(WakeLabel::Vk, 0.2)]),
        Err(LibraryError::Inconsistent(_))
    ));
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
    let mut scratch = HostArrayScratch::new();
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

/// One host scratch reused across windows (a faulty one among them, a refused one, another
/// channel count) answers each as a fresh scratch does, bit for bit: nothing of one window's
/// blocks, fault bits or partial sums reaches the next.
#[test]
fn a_reused_host_scratch_answers_as_a_fresh_one() {
    let (bytes, all) = library(3);
    let table = ArrayTable::decode(&bytes).unwrap();
    let mut stuck = all[2].clone();
    stuck[0][100..900].fill(f32::NAN);
    let mut dead = all[1].clone();
    dead[3] = [0.5; WINDOW_LEN];
    let sequence = [
        &all[0],
        &stuck,
        &all[3],
        &dead,
        &all[0][..2],
        &all[2],
        &all[1],
    ];
    let mut reused = HostArrayScratch::new();
    let bits = |f: &ArrayFeatures| f.values.map(f32::to_bits);
    for (i, w) in sequence.into_iter().enumerate() {
        let again = classify_array(&table, w, &mut reused);
        let fresh = classify_array(&table, w, &mut HostArrayScratch::new());
        assert_eq!(again, fresh, "window {i}");
        if let (Ok(a), Ok(f)) = (again, fresh) {
            assert_eq!(bits(&a.features), bits(&f.features), "window {i}");
        }
    }
    let two = channels(2);
    let short = &all[1][..2];
    let reused_features = array_features(&two, short, &mut reused).unwrap();
    let fresh_features = array_features(&two, short, &mut HostArrayScratch::new()).unwrap();
    assert_eq!(bits(&reused_features), bits(&fresh_features));
}

/// Interleaves channel-major windows into frames.
fn interleave(w: &[[f32; WINDOW_LEN]], frames: core::ops::Range<usize>) -> Vec<f32> {
    frames.flat_map(|n| w.iter().map(move |c| c[n])).collect()
}

/// A longer multi-channel record: `windows` extended in time by the same formula.
fn record(len: usize, channels: usize, seed: u64) -> Vec<Vec<f32>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let tau = 2.0 * core::f32::consts::PI;
    (0..channels)
        .map(|c| {
            (0..len)
                .map(|n| {
                    let t = n as f32 * DT;
                    let ph = tau * 0.93 * t - 0.4 * c as f32;
                    (1.0 + 0.2 * libm::sinf(0.17 * t))
                        * (libm::cosf(ph) + 0.2 * libm::cosf(2.0 * ph))
                        + 0.05 * (rng.random::<f32>() - 0.5)
                })
                .collect()
        })
        .collect()
}

fn window_of(rec: &[Vec<f32>], start: usize) -> Vec<[f32; WINDOW_LEN]> {
    rec.iter()
        .map(|c| core::array::from_fn(|n| c[start + n]))
        .collect()
}

/// The host form (channel-major windows) and interleaved frames in uneven chunks through an
/// `ArrayWindow` give the same bits.
#[test]
fn array_window_gives_the_host_forms_bits() {
    let (bytes, all) = library(3);
    let table = ArrayTable::decode(&bytes).unwrap();
    let mut scratch = ArrayScratch::new();
    let mut host_scratch = HostArrayScratch::new();
    for w in &all {
        let host = classify_array(&table, w, &mut host_scratch).unwrap();
        let frames = interleave(w, 0..WINDOW_LEN);
        let mut win = Box::new(ArrayWindow::new());
        win.reset(4).unwrap();
        let mut rest = &frames[..];
        for size in [4usize, 36, 4000, 12, 8192].into_iter().cycle() {
            if rest.is_empty() {
                break;
            }
            let (a, b) = rest.split_at(size.min(rest.len()));
            win.extend(a).unwrap();
            rest = b;
        }
        assert!(win.is_full());
        let r = classify_array_window(&table, &win, &mut scratch).unwrap();
        assert_eq!(r, host);
        let bits = |f: &ArrayFeatures| f.values.map(f32::to_bits);
        assert_eq!(bits(&r.features), bits(&host.features));
    }
}

/// After a hop of any multiple of `ARRAY_DECIMATION` frames, a sliding window's features are
/// bit for bit those of a fresh window of the last `WINDOW_LEN` frames.
#[test]
fn a_sliding_window_equals_a_fresh_one_after_every_hop() {
    let (bytes, _) = library(3);
    let table = ArrayTable::decode(&bytes).unwrap();
    let rec = record(WINDOW_LEN + 3000, 4, 7);
    let mut scratch = ArrayScratch::new();
    let mut host_scratch = HostArrayScratch::new();
    let mut sliding = Box::new(ArrayWindow::new());
    sliding.reset(4).unwrap();
    let all: Vec<[f32; WINDOW_LEN]> = rec
        .iter()
        .map(|c| {
            let mut w = [0.0; WINDOW_LEN];
            w.copy_from_slice(&c[..WINDOW_LEN]);
            w
        })
        .collect();
    sliding.extend(&interleave(&all, 0..WINDOW_LEN)).unwrap();
    let mut end = WINDOW_LEN;
    for hop in [8usize, 256, 1000, 8 * 77, 8] {
        let chunk: Vec<f32> = (end..end + hop)
            .flat_map(|n| rec.iter().map(move |c| c[n]))
            .collect();
        sliding.extend(&chunk).unwrap();
        end += hop;
        let fresh = classify_array(
            &table,
            &window_of(&rec, end - WINDOW_LEN),
            &mut host_scratch,
        );
        let slid = classify_array_window(&table, &sliding, &mut scratch);
        assert_eq!(slid, fresh, "hop {hop}, window ending at {end}");
    }
    // A hop that is not whole blocks leaves the last complete blocks in place.
    let before = classify_array_window(&table, &sliding, &mut scratch).unwrap();
    let chunk: Vec<f32> = (end..end + 5)
        .flat_map(|n| rec.iter().map(move |c| c[n]))
        .collect();
    sliding.extend(&chunk).unwrap();
    assert_eq!(
        classify_array_window(&table, &sliding, &mut scratch).unwrap(),
        before
    );
}

/// A NaN on one channel marks it stuck on ingest (not stored: the window stays finite), the
/// others keep their features; once the NaN has slid out, the channel is healthy again.
#[test]
fn health_faults_are_found_on_ingest_and_slide_out() {
    let (bytes, _) = library(1);
    let table = ArrayTable::decode(&bytes).unwrap();
    let rec = record(2 * WINDOW_LEN, 4, 11);
    let mut scratch = ArrayScratch::new();
    let mut win = Box::new(ArrayWindow::new());
    win.reset(4).unwrap();
    let mut frames: Vec<f32> = (0..WINDOW_LEN)
        .flat_map(|n| rec.iter().map(move |c| c[n]))
        .collect();
    frames[4 * 100 + 2] = f32::NAN;
    frames[4 * 2000 + 3] = 3.0; // saturated: 32 samples at the rail of channel 3
    for n in 3000..3032 {
        frames[4 * n + 3] = 9.0;
    }
    win.extend(&frames).unwrap();
    let r = classify_array_window(&table, &win, &mut scratch).unwrap();
    assert_eq!(r.features.faults[2], Some(Fault::Stuck));
    assert_eq!(r.features.faults[3], Some(Fault::Saturated));
    assert_eq!(r.features.faults[..2], [None, None]);
    assert!(r.features.values.iter().all(|x| x.is_finite()));
    let mut series = [0.0; crate::config::ARRAY_BLOCKS];
    let _ = win.channel(2, &mut series);
    assert!(series.iter().all(|x| x.is_finite()), "no NaN is stored");
    let rest: Vec<f32> = (WINDOW_LEN..2 * WINDOW_LEN)
        .flat_map(|n| rec.iter().map(move |c| c[n]))
        .collect();
    win.extend(&rest).unwrap();
    let r = classify_array_window(&table, &win, &mut scratch).unwrap();
    assert_eq!(r.features.faults[..4], [None; 4]);
}

#[test]
fn array_window_refuses_what_it_cannot_take() {
    let mut win = Box::new(ArrayWindow::new());
    assert_eq!(win.extend(&[0.0; 4]), Err(ArrayWindowError::NotReset));
    assert_eq!(win.reset(0), Err(ArrayWindowError::ChannelCount { got: 0 }));
    assert_eq!(
        win.reset(ARRAY_MAX_CHANNELS + 1),
        Err(ArrayWindowError::ChannelCount {
            got: ARRAY_MAX_CHANNELS + 1
        })
    );
    win.reset(4).unwrap();
    assert_eq!(win.channels(), 4);
    assert_eq!(
        win.extend(&[0.0; 6]),
        Err(ArrayWindowError::PartialFrame {
            len: 6,
            channels: 4
        })
    );
    win.extend(&[0.5; 4 * (WINDOW_LEN - 1)]).unwrap();
    assert!(!win.is_full());
    let (bytes, _) = library(1);
    let table = ArrayTable::decode(&bytes).unwrap();
    let mut scratch = ArrayScratch::new();
    assert_eq!(
        classify_array_window(&table, &win, &mut scratch).unwrap_err(),
        ArrayFeatureError::NotFull
    );
    win.reset(3).unwrap();
    win.extend(&[0.5; 3 * WINDOW_LEN]).unwrap();
    assert_eq!(
        classify_array_window(&table, &win, &mut scratch).unwrap_err(),
        ArrayFeatureError::ChannelCount {
            expected: 4,
            got: 3
        }
    );
}

/// Oracle: the masked kNN against a brute-force f64 scan of the scaled distances to the
/// stored entries. The query's own rounding (a 32nd of a step per feature) bounds how far
/// each distance may be off, so the ranks agree wherever brute force's gaps exceed that.
#[test]
fn masked_knn_matches_brute_force() {
    use super::knn::{ArrayNeighbour, nearest_masked};
    use crate::config::K_MAX;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut header = ArrayHeader::new(channels(4), 7);
    let dim = header.dim();
    for (s, c) in header.scale.iter_mut().zip(header.center.iter_mut()) {
        *s = rng.random_range(0.2..3.0);
        *c = rng.random_range(-0.5..0.5);
    }
    let n = 300;
    let feats: Vec<f32> = (0..n * dim).map(|_| rng.random_range(-2.0..2.0)).collect();
    let targets: Vec<ArrayTarget> = (0..n)
        .map(|i| target(WakeLabel::ALL[i % 5], 0.1 + 0.001 * i as f32))
        .collect();
    let bytes = encode_array(&header, &feats, &targets).unwrap();
    let table = ArrayTable::decode(&bytes).unwrap();
    let step = table.header().code_step as f64;
    let mut saturated = 0;
    for i in 0..n {
        for j in 0..dim {
            // Stored within half a step (in standardized units) of the value, or saturated.
            let s = header.scale[j] as f64;
            let err = s * (table.feature(i, j) as f64 - feats[i * dim + j] as f64).abs();
            if err > 0.5001 * step {
                let z = s * (feats[i * dim + j] as f64 - header.center[j] as f64);
                assert!(z.abs() > 127.0 * step, "entry {i} feature {j}: {err}");
                saturated += 1;
            }
        }
    }
    assert!(
        saturated as f64 <= 1e-4 * (n * dim) as f64 + 1.0,
        "{saturated}"
    );
    let tol = (dim as f64).sqrt() * step / 32.0 * 1.001;
    let mut ranks_checked = 0;
    for q in 0..40 {
        let mut query = ArrayFeatures {
            values: [0.0; crate::config::ARRAY_MAX_FEATURES],
            valid: [false; crate::config::ARRAY_MAX_FEATURES],
            dim,
            lead: 0,
            faults: [None; ARRAY_MAX_CHANNELS],
            channels: 4,
            fundamental: 1.0,
            side: None,
            phasors: [[[0.0; 2]; 2]; ARRAY_MAX_CHANNELS],
            stds: [0.0; ARRAY_MAX_CHANNELS],
        };
        for j in 0..dim {
            query.values[j] = rng.random_range(-2.0..2.0);
            query.valid[j] = q % 3 != 0 || rng.random::<f32>() < 0.7;
        }
        let k = 1 + q % 9;
        let mut out = [ArrayNeighbour {
            index: 0,
            distance: 0.0,
        }; K_MAX];
        let found = nearest_masked(&table, &query, k, &mut out);
        let used = query.valid[..dim].iter().filter(|v| **v).count().max(1);
        let mut brute: Vec<(f64, usize)> = (0..n)
            .map(|i| {
                let d2: f64 = (0..dim)
                    .filter(|&j| query.valid[j])
                    .map(|j| {
                        let s = header.scale[j] as f64;
                        let d = s * (query.values[j] as f64 - table.feature(i, j) as f64);
                        d * d
                    })
                    .sum();
                ((d2 * dim as f64 / used as f64).sqrt(), i)
            })
            .collect();
        brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        assert_eq!(found, k);
        for (r, (got, want)) in out[..k].iter().zip(&brute).enumerate() {
            assert!(
                (got.distance as f64 - want.0).abs() <= tol,
                "query {q} rank {r}: {} vs {}",
                got.distance,
                want.0
            );
            let isolated = (r == 0 || brute[r - 1].0 < want.0 - 2.0 * tol)
                && brute[r + 1].0 > want.0 + 2.0 * tol;
            if isolated {
                assert_eq!(got.index, want.1, "query {q} rank {r}");
                ranks_checked += 1;
            }
        }
    }
    // The index check is not vacuous: most ranks are that well separated.
    assert!(ranks_checked > 100, "{ranks_checked}");
}

/// Oracle: the kNN's scan (early abandoning; the full array's unrolled rows, whole or with
/// features masked; the gathered and the generic paths) against a brute-force scan of the
/// same integer distances: every distance computed whole, a stable sort. Indices and distance
/// bits must be equal, ties included (half the rows are copies of the other half, and some
/// queries sit on entries).
#[test]
fn knn_is_exactly_the_integer_brute_force() {
    use super::knn::{ArrayNeighbour, QUERY_FINE_BITS, nearest_masked};
    use crate::config::{ARRAY_MAX_FEATURES, K_MAX};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let mut paths = [0usize; 4];
    // (channels, entries): the full array (48 features), a small one, one smaller than k.
    for (c, n) in [(10usize, 400usize), (4, 300), (3, 5)] {
        let mut header = ArrayHeader::new(channels(c), 7);
        let dim = header.dim();
        for (s, m) in header.scale.iter_mut().zip(header.center.iter_mut()) {
            *s = rng.random_range(0.2..3.0);
            *m = rng.random_range(-0.5..0.5);
        }
        let half = n.div_ceil(2);
        let mut feats: Vec<f32> = (0..half * dim)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        feats.extend_from_within(..(n - half) * dim);
        let targets: Vec<ArrayTarget> = (0..n)
            .map(|i| target(WakeLabel::ALL[i % 5], 0.1 + 0.001 * i as f32))
            .collect();
        let bytes = encode_array(&header, &feats, &targets).unwrap();
        let table = ArrayTable::decode(&bytes).unwrap();
        let h = table.header();
        let fine = (1u32 << QUERY_FINE_BITS) as f32 / h.code_step;
        for q in 0..60 {
            let mut query = ArrayFeatures {
                values: [0.0; ARRAY_MAX_FEATURES],
                valid: [false; ARRAY_MAX_FEATURES],
                dim: if q % 7 == 6 { dim - 2 } else { dim },
                lead: 0,
                faults: [None; ARRAY_MAX_CHANNELS],
                channels: c,
                fundamental: 1.0,
                side: None,
                phasors: [[[0.0; 2]; 2]; ARRAY_MAX_CHANNELS],
                stds: [0.0; ARRAY_MAX_CHANNELS],
            };
            let on = rng.random_range(0..n);
            for j in 0..dim {
                query.values[j] = match q % 5 {
                    // On a stored entry (a distance-0 tie with its copy).
                    0 => table.feature(on, j),
                    // Far out (clamped codes), and a NaN feature.
                    1 if j == 0 => f32::NAN,
                    1 => rng.random_range(-1e4..1e4),
                    _ => rng.random_range(-2.0..2.0),
                };
                query.valid[j] = q % 3 != 0 || rng.random::<f32>() < 0.7;
            }
            let k = 1 + q % K_MAX;
            let mut out = [ArrayNeighbour {
                index: 0,
                distance: 0.0,
            }; K_MAX];
            let found = nearest_masked(&table, &query, k, &mut out);
            let used: Vec<usize> = (0..query.dim).filter(|&j| query.valid[j]).collect();
            let code = |j: usize| {
                let z = libm::roundf((query.values[j] - h.center[j]) * h.scale[j] * fine);
                i64::from(z.clamp(-8192.0, 8192.0) as i32)
            };
            let mut brute: Vec<(i64, usize)> = (0..n)
                .map(|i| {
                    let d2 = used
                        .iter()
                        .map(|&j| {
                            let e = i64::from(table.codes()[i * dim + j] as i8);
                            (code(j) - (e << QUERY_FINE_BITS)).pow(2)
                        })
                        .sum();
                    (d2, i)
                })
                .collect();
            brute.sort_by_key(|&(d2, _)| d2);
            let stretch = dim as f32 / used.len().max(1) as f32;
            let unit = h.code_step / (1u32 << QUERY_FINE_BITS) as f32;
            assert_eq!(found, k.min(n), "{c} channels, query {q}");
            for (r, (got, &(d2, i))) in out[..found].iter().zip(&brute).enumerate() {
                let want = unit * crate::math::sqrtf(d2 as f32 * stretch);
                assert_eq!(
                    (got.index, got.distance.to_bits()),
                    (i, want.to_bits()),
                    "{c} channels, query {q}, rank {r}"
                );
            }
            // 0 gathered, 1 every feature, 2 the full array's rows with some masked, 3 whole.
            let path = match (used.len() == query.dim, dim == ARRAY_MAX_FEATURES) {
                (false, false) => 0,
                (true, false) => 1,
                (false, true) => 2,
                (true, true) => 2 + usize::from(query.dim == dim),
            };
            paths[path] += 1;
        }
    }
    // Every path was taken.
    assert!(paths.iter().all(|&p| p > 10), "{paths:?}");
}

/// A wake above reads on a mirror-symmetric list as its mirror image below reads on the
/// mirrors: the same features, bit for bit, with the side told by the louder flank.
#[test]
fn a_wake_above_gets_the_features_of_its_mirror_below() {
    let list: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS> =
        ["u:0.5:lower", "u:0.2:lower", "u:0.5:upper", "u:0.2:upper"]
            .iter()
            .map(|n| ArrayChannel {
                name: heapless::String::try_from(*n).unwrap(),
                velocity: true,
                scale: 1.0,
            })
            .collect();
    assert_eq!(mirror_map(&list).unwrap()[..4], [2, 3, 0, 1]);
    assert!(mirror_map(&list[..3]).is_none());
    let near = windows(1.1, 0.3, &[1.0, 0.7], 0.4);
    let far = windows(1.1, 0.1, &[0.3, 0.2], 0.9);
    let below: Vec<_> = near.iter().chain(&far).copied().collect();
    let above: Vec<_> = far.iter().chain(&near).copied().collect();
    let mut scratch = HostArrayScratch::new();
    let fb = array_features(&list, &below, &mut scratch).unwrap();
    let fa = array_features(&list, &above, &mut scratch).unwrap();
    assert_eq!(fb.side, Some(WakeSide::Below));
    assert_eq!(fa.side, Some(WakeSide::Above));
    assert_eq!((fb.lead, fa.lead), (0, 2));
    assert_eq!(fa.values.map(f32::to_bits), fb.values.map(f32::to_bits));
    // An entry above is stored with its own yaw; the answer for the mirrored query takes
    // the other sign and the side the flanks tell.
    let mut t = target(WakeLabel::Vk, 0.3);
    t.side = WakeSide::Above;
    t.yaw_deg = 7.0;
    let header = ArrayHeader::new(list.clone(), 1);
    let bytes = encode_array(&header, fa.as_slice(), &[t]).unwrap();
    let table = ArrayTable::decode(&bytes).unwrap();
    let rb = classify_array(&table, &below, &mut scratch).unwrap();
    assert_eq!((rb.side, rb.yaw.value), (WakeSide::Below, -7.0));
    let ra = classify_array(&table, &above, &mut scratch).unwrap();
    assert_eq!((ra.side, ra.yaw.value), (WakeSide::Above, 7.0));
}

/// A library's linear estimate replaces the neighbours' median when every feature is usable:
/// the yaw in the mirror frame, its sign then the side's, its interval the half width about it.
#[test]
fn linear_estimates_take_the_sides_sign_and_their_half_width() {
    let list: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS> = ["u:0.5:lower", "u:0.5:upper"]
        .iter()
        .map(|n| ArrayChannel {
            name: heapless::String::try_from(*n).unwrap(),
            velocity: true,
            scale: 1.0,
        })
        .collect();
    let near = windows(1.1, 0.3, &[1.0], 0.4);
    let far = windows(1.1, 0.1, &[0.3], 0.9);
    let below: Vec<_> = near.iter().chain(&far).copied().collect();
    let above: Vec<_> = far.iter().chain(&near).copied().collect();
    let mut scratch = HostArrayScratch::new();
    let f = array_features(&list, &below, &mut scratch).unwrap();
    let mut header = ArrayHeader::new(list.clone(), 1);
    let dim = header.dim();
    // yaw = 2 x_0 + 3: the first feature (the lead's fine envelope) weighted, an intercept.
    let mut model = vec![0.0f32; dim + 1];
    model[0] = 2.0;
    model[dim] = 3.0;
    header.half_width[1] = 0.5;
    let entry = [target(WakeLabel::O1, 0.4)];
    let encode = |models: [&[f32]; 3]| {
        encode_array_with_models(&header, f.as_slice(), &entry, models, [&[]; 2])
    };
    let bytes = encode([&[], &model, &[]]).unwrap();
    let table = ArrayTable::decode(&bytes).unwrap();
    let want = 2.0 * f.values[0] + 3.0;
    let rb = classify_array(&table, &below, &mut scratch).unwrap();
    assert_eq!(
        (rb.yaw.value, rb.yaw.lo, rb.yaw.hi),
        (want, want - 0.5, want + 0.5)
    );
    let ra = classify_array(&table, &above, &mut scratch).unwrap();
    assert_eq!(ra.side, WakeSide::Above);
    assert_eq!(
        (ra.yaw.value, ra.yaw.lo, ra.yaw.hi),
        (-want, -want - 0.5, -want + 0.5)
    );
    // h has no model: the neighbour's value.
    assert_eq!(rb.h.value, 0.4);
    // A model of the wrong length, or not finite, is refused.
    assert!(encode([&model[..dim], &[], &[]]).is_err());
    let mut nan = model.clone();
    nan[1] = f32::NAN;
    assert!(encode([&[], &[], &nan]).is_err());
}

/// Oracle: one frame at a time (the sample-by-sample path) for the whole-block paths of
/// `extend` (ten channels: the full array's, read at constant offsets; three: any count),
/// over blocks that are flat, stuck, overflowing, of mixed zeros, or ordinary; and a window
/// that slid (its ring turned) against a fresh one of the same frames. Every block's value
/// and both bits agree.
#[test]
fn whole_blocks_and_a_turned_ring_read_as_frame_by_frame() {
    use crate::config::ARRAY_BLOCKS;
    for c in [ARRAY_MAX_CHANNELS, 3] {
        let n = WINDOW_LEN + 8 * 37;
        let mut frames: Vec<f32> = (0..n * c)
            .map(|k| libm::sinf(0.37 * k as f32) * (1.0 + (k % 7) as f32))
            .collect();
        let mut set = |frame: usize, ch: usize, x: f32| frames[frame * c + ch] = x;
        for f in 800..816 {
            set(f, 1, 2.5); // two flat blocks
        }
        set(1203, 2, f32::NAN);
        set(2047, 0, f32::INFINITY);
        for f in 3000..3008 {
            set(f, 2, f32::MAX); // finite samples whose sum overflows
            set(f + 8, 0, if f % 2 == 0 { 0.0 } else { -0.0 }); // not bitwise flat
        }
        let read = |w: &ArrayWindow| {
            (0..c)
                .map(|ch| {
                    let mut s = [0.0; ARRAY_BLOCKS];
                    let (flat, stuck) = w.channel(ch, &mut s);
                    (s.map(f32::to_bits).to_vec(), flat, stuck)
                })
                .collect::<Vec<_>>()
        };
        let mut blocks = Box::new(ArrayWindow::new());
        let mut single = Box::new(ArrayWindow::new());
        blocks.reset(c).unwrap();
        single.reset(c).unwrap();
        blocks.extend(&frames).unwrap();
        for frame in frames.chunks_exact(c) {
            single.extend(frame).unwrap();
        }
        let slid = read(&blocks);
        assert_eq!(slid, read(&single), "{c} channels");
        let mut fresh = Box::new(ArrayWindow::new());
        fresh.reset(c).unwrap();
        fresh.extend(&frames[(n - WINDOW_LEN) * c..]).unwrap();
        assert_eq!(slid, read(&fresh), "{c} channels, turned ring");
        // The faults were seen: a flat pair, a stuck block, an overflow stored as is.
        let bit = |bits: &[u32; 16], t: usize| bits[t / 32] & (1 << (t % 32)) != 0;
        let t = |frame: usize| (frame - (n - WINDOW_LEN)) / 8;
        assert!(bit(&slid[1].1, t(800)) && bit(&slid[1].1, t(808)));
        assert!(bit(&slid[2].2, t(1203)) && bit(&slid[0].2, t(2047)));
        assert!(f32::from_bits(slid[2].0[t(3000)]).is_infinite());
        assert!(!bit(&slid[0].1, t(3008)));
    }
}

/// A per-label model blends with the neighbours' median for the voted label only, with the
/// squares of the regime and amplitude features, and a multiplicative interval.
#[test]
fn per_label_models_blend_with_the_median() {
    use crate::array::classify::LABEL_MODEL_WEIGHT;
    use crate::array::header::{label_model_len, squared_features};
    let list: heapless::Vec<ArrayChannel, ARRAY_MAX_CHANNELS> = ["u:0.5:lower", "u:0.5:upper"]
        .iter()
        .map(|n| ArrayChannel {
            name: heapless::String::try_from(*n).unwrap(),
            velocity: true,
            scale: 1.0,
        })
        .collect();
    let near = windows(1.1, 0.3, &[1.0], 0.4);
    let far = windows(1.1, 0.1, &[0.3], 0.9);
    let below: Vec<_> = near.iter().chain(&far).copied().collect();
    let mut scratch = HostArrayScratch::new();
    let f = array_features(&list, &below, &mut scratch).unwrap();
    let mut header = ArrayHeader::new(list.clone(), 1);
    let dim = header.dim();
    let len = label_model_len(2);
    assert_eq!(len, dim + squared_features(2) + 1);
    // ln h = 0.1 x_1 + 0.2 x_1^2 - 1 for O1; zero (h = 1) for every other label.
    let mut model = vec![0.0f32; 5 * len];
    let o1 = WakeLabel::O1 as usize * len;
    model[o1 + 1] = 0.1;
    model[o1 + dim + 1] = 0.2;
    model[o1 + len - 1] = -1.0;
    header.log_half_width[0] = 0.25;
    let models: [&[f32]; 2] = [&model, &[]];
    let none: [&[f32]; 3] = [&[]; 3];
    let o1_entry = [target(WakeLabel::O1, 0.4)];
    let bytes = encode_array_with_models(&header, f.as_slice(), &o1_entry, none, models).unwrap();
    let table = ArrayTable::decode(&bytes).unwrap();
    let x = f.values[1];
    let fitted = libm::expf(0.1 * x + 0.2 * x * x - 1.0);
    let want = LABEL_MODEL_WEIGHT * fitted + (1.0 - LABEL_MODEL_WEIGHT) * 0.4;
    let r = classify_array(&table, &below, &mut scratch).unwrap();
    assert!(
        (r.h.value - want).abs() <= 1e-6 * want,
        "{} vs {want}",
        r.h.value
    );
    assert!((r.h.lo - want / libm::expf(0.25)).abs() <= 1e-6);
    assert!((r.h.hi - want * libm::expf(0.25)).abs() <= 1e-6);
    // The strength has no model: the neighbour's value.
    assert_eq!(r.strength.value, 0.5);
    // Another label's model is not read: an entry voted vK gets h = 1 blended.
    let vk_entry = [target(WakeLabel::Vk, 0.4)];
    let bytes = encode_array_with_models(&header, f.as_slice(), &vk_entry, none, models).unwrap();
    let table = ArrayTable::decode(&bytes).unwrap();
    let r = classify_array(&table, &below, &mut scratch).unwrap();
    let want = LABEL_MODEL_WEIGHT + (1.0 - LABEL_MODEL_WEIGHT) * 0.4;
    assert!((r.h.value - want).abs() <= 1e-6, "{}", r.h.value);
    // Models of the wrong length, or not finite, are refused.
    let short = vec![0.0f32; len];
    let refused = |m: [&[f32]; 2]| {
        encode_array_with_models(&header, f.as_slice(), &o1_entry, none, m).is_err()
    };
    assert!(refused([&model, &short]));
    let mut nan = model.clone();
    nan[3] = f32::NAN;
    assert!(refused([&nan, &[]]));
}

/// A softmax-regression section for `dim` features whose output biases are `bias` (unit
/// scales, zero weights): the same belief for every window.
fn constant_model(dim: usize, bias: [f32; 5]) -> Vec<f32> {
    let mut m = vec![0.0f32; model::model_len(dim, 0)];
    for s in &mut m[dim..2 * dim] {
        *s = 1.0;
    }
    let n = m.len();
    m[n - 5..].copy_from_slice(&bias);
    m
}

/// With a regime model the label and its confidence are the model's, its threshold the
/// `unknown` rule, and a label no neighbour has is placed by every neighbour.
#[test]
fn a_regime_model_decides_the_label() {
    let (mut header, feats, targets, all) = library_parts(1);
    let dim = header.dim();
    // O2 (no entry has it) at e^2 / (e^2 + 4) = 0.649 against 0.088 for each other label.
    let section = constant_model(dim, [0.0, 0.0, 0.0, 0.0, 2.0]);
    let p = libm::expf(2.0) / (libm::expf(2.0) + 4.0);
    let mut scratch = HostArrayScratch::new();
    for (threshold, answered) in [(0.6, true), (0.7, false)] {
        header.model_confidence = threshold;
        let bytes =
            encode_array_full(&header, &feats, &targets, [&[]; 3], [&[]; 2], &section).unwrap();
        let table = ArrayTable::decode(&bytes).unwrap();
        assert!(table.regime_model().is_some());
        for (i, w) in all.iter().enumerate() {
            let r = classify_array(&table, w, &mut scratch).unwrap();
            assert_eq!(r.voted, WakeLabel::O2);
            assert!((r.confidence - p).abs() < 1e-6, "{}", r.confidence);
            assert_eq!(r.label.is_some(), answered, "threshold {threshold}");
            // No neighbour is O2: the nearest (itself) places the wake.
            assert_eq!((r.votes, r.h.value), (0, 0.1 * (i + 1) as f32));
        }
    }
    // Without a model: the vote, its share as the confidence.
    let (bytes, _) = library(1);
    let table = ArrayTable::decode(&bytes).unwrap();
    assert!(table.regime_model().is_none());
    let r = classify_array(&table, &all[2], &mut scratch).unwrap();
    assert_eq!((r.voted, r.confidence), (WakeLabel::ALL[2], 1.0));
}

#[test]
fn corrupt_regime_models_are_refused() {
    let (mut header, feats, targets, _) = library_parts(1);
    let dim = header.dim();
    let section = constant_model(dim, [0.0; 5]);
    let encode =
        |h: &ArrayHeader, m: &[f32]| encode_array_full(h, &feats, &targets, [&[]; 3], [&[]; 2], m);
    let good = encode(&header, &section).unwrap();
    // Short, or sized for a hidden layer the header does not have.
    assert!(encode(&header, &section[..section.len() - 1]).is_err());
    header.model_hidden = 3;
    assert!(encode(&header, &section).is_err());
    header.model_hidden = (crate::config::ARRAY_MODEL_MAX_HIDDEN + 1) as u8;
    let big = vec![0.5f32; model::model_len(dim, usize::from(header.model_hidden))];
    assert!(encode(&header, &big).is_err());
    header.model_hidden = 0;
    let mut nan = section.clone();
    nan[2 * dim + 1] = f32::NAN;
    assert!(encode(&header, &nan).is_err());
    header.model_confidence = 1.5;
    assert!(encode(&header, &section).is_err());
    // A byte flipped in the stored section fails the CRC; version 9 is refused in one line.
    let mut flipped = good.clone();
    let at = good.len() - 40;
    flipped[at] ^= 0x10;
    assert!(ArrayTable::decode(&flipped).is_err());
    let mut old = good.clone();
    old[4] = 9;
    let err = ArrayTable::decode(&old).unwrap_err();
    assert_eq!(
        err,
        LibraryError::UnsupportedVersion {
            found: 9,
            supported: ARRAY_FORMAT_VERSION
        }
    );
    assert!(!err.to_string().contains('\n'));
    // Every truncation of the file is refused, none panics.
    for len in (0..good.len()).step_by(97) {
        assert!(ArrayTable::decode(&good[..len]).is_err());
    }
}
