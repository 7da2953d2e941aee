//! One N = 4096 window through the classifier: FFT, fit, kNN and total.
//!
//! `fft/classifier-core` (the crate's own transform, microfft's bits), `fft/microfft` and
//! `fft/realfft` transform the same mean-removed window in the same run, so their ratios are
//! meaningful on any machine. The window is a vK-like pulse train (sharp positive
//! peaks at f = 0.87 with harmonics, plus noise), which is what the fit sees in practice; the
//! library has 130 entries (the paper's largest) and 1000 (a larger study).
//!
//! The group `field window vs lateral-line window` times one array window of the default lateral
//! line (10 channels, the shipped array library) beside the shipped field library's window.
//!
//! Run: `cargo bench -p classifier-core --bench window`.

use std::hint::black_box;

use classifier_core::config::{DT, F_MAX, WINDOW_LEN};
use classifier_core::features::{FeatureSet, extract};
use classifier_core::fit::fit_gaussian;
use classifier_core::knn::nearest;
use classifier_core::library::{LibraryHeader, Scaling, Table, encode};
use classifier_core::spectrum::{Spectrum, Taper};
use classifier_core::{WakeLabel, classify_window};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn window() -> [f32; WINDOW_LEN] {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    core::array::from_fn(|n| {
        let ph = 2.0 * std::f32::consts::PI * 0.87 * n as f32 * DT;
        0.2 * (0.5 + 0.5 * ph.cos()).powi(6) - 0.05 * ph.cos()
            + 0.002 * rng.random_range(-1.0f32..1.0)
    })
}

fn library(n: usize) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let features: Vec<f32> = (0..n)
        .flat_map(|_| {
            [
                rng.random_range(0.3..2.0),
                rng.random_range(0.01..0.5),
                rng.random_range(0.005..0.3),
            ]
        })
        .collect();
    let labels: Vec<WakeLabel> = (0..n).map(|i| WakeLabel::ALL[i % 5]).collect();
    encode(
        &LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3)),
        &features,
        &labels,
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let w = window();
    let mean = w.iter().sum::<f32>() / WINDOW_LEN as f32;

    let mut g = c.benchmark_group("fft");
    g.bench_function("microfft", |b| {
        b.iter(|| {
            let mut buf: [f32; WINDOW_LEN] = core::array::from_fn(|i| w[i] - mean);
            let x = microfft::real::rfft_4096(black_box(&mut buf));
            black_box(x[1]);
        })
    });
    g.bench_function("classifier-core", |b| {
        b.iter(|| {
            let mut buf = [0.0f32; WINDOW_LEN];
            classifier_core::fft::load_bit_reversed(&mut buf, black_box(&w), |_, x| x - mean);
            classifier_core::fft::rfft_bit_reversed(&mut buf);
            black_box(buf[1]);
        })
    });
    let plan = realfft::RealFftPlanner::<f32>::new().plan_fft_forward(WINDOW_LEN);
    let mut out = plan.make_output_vec();
    let mut scratch = plan.make_scratch_vec();
    g.bench_function("realfft", |b| {
        b.iter(|| {
            let mut buf: [f32; WINDOW_LEN] = core::array::from_fn(|i| w[i] - mean);
            plan.process_with_scratch(black_box(&mut buf), &mut out, &mut scratch)
                .unwrap();
            black_box(out[1]);
        })
    });
    g.finish();

    c.bench_function("spectrum (mean, FFT, amplitudes)", |b| {
        b.iter(|| Spectrum::compute(black_box(&w), Taper::Rectangular).unwrap())
    });
    let spectrum = Spectrum::compute(&w, Taper::Rectangular).unwrap();
    c.bench_function("fit", |b| {
        b.iter(|| fit_gaussian(black_box(spectrum.amplitudes()), spectrum.df(), F_MAX).unwrap())
    });
    let e = extract(&w, FeatureSet::Paper).unwrap();
    for n in [130usize, 1000] {
        let bytes = library(n);
        let table = Table::decode(&bytes).unwrap();
        c.bench_function(&format!("knn k=5, {n} entries"), |b| {
            b.iter(|| nearest(&table, black_box(e.features.as_slice()), 5).unwrap())
        });
    }
    let bytes = library(130);
    let table = Table::decode(&bytes).unwrap();
    c.bench_function("total classify_window (paper, 130 entries, k=5)", |b| {
        b.iter(|| classify_window(&table, black_box(&w), 5).unwrap())
    });
    c.bench_function("extract enhanced", |b| {
        b.iter(|| extract(black_box(&w), FeatureSet::Enhanced).unwrap())
    });
    c.bench_function("extract field", |b| {
        b.iter(|| extract(black_box(&w), FeatureSet::Field).unwrap())
    });
    // The shipped libraries, as the binaries embed them.
    for set in [FeatureSet::Enhanced, FeatureSet::Field] {
        let table = classifier_core::default_library::for_set(set).unwrap();
        c.bench_function(
            &format!(
                "total classify_window ({set}, shipped {} entries, k=default)",
                table.len()
            ),
            |b| b.iter(|| classify_window(&table, black_box(&w), 0).unwrap()),
        );
    }
    // The cost goal: a lateral-line window (10 channels, the shipped array library)
    // against the single-sensor field window, side by side in one group.
    let mut g = c.benchmark_group("field window vs lateral-line window");
    let field = classifier_core::default_library::field().unwrap();
    g.bench_function("field (shipped library)", |b| {
        b.iter(|| classify_window(&field, black_box(&w), 0).unwrap())
    });
    let array = classifier_core::array::default::lateral_line().unwrap();
    let channels: Vec<[f32; WINDOW_LEN]> = (0..array.header().channels.len())
        .map(|c| {
            let shift = 7 * c;
            let gain = 1.0 / (1.0 + c as f32);
            core::array::from_fn(|i| gain * w[(i + shift) % WINDOW_LEN])
        })
        .collect();
    let mut scratch = classifier_core::array::HostArrayScratch::new();
    g.bench_function("lateral line (10 channels, shipped array library)", |b| {
        b.iter(|| {
            classifier_core::array::classify_array(&array, black_box(&channels), &mut scratch)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
