//! The benchmark protocol (conventions §7): seeded draws reproducible bit for bit, labels that
//! match the topology, parameters inside the conventions ranges, parallel generation equal to a serial
//! run, and a dataset file format that round-trips and rejects corrupt input.

use classifier_core::WakeLabel;
use sim_physics::dataset::{
    DATASET_MAGIC, Dataset, DatasetError, Envelope, FIELD_H_RANGE, FIELD_SNR_RANGE,
    draw_random_wake, envelope_draws, generate, label_rng, protocol_draws,
};
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_physics::wake::pair::{GAMMA_RATIO, IMPULSE_SET};
use sim_physics::wake::{StreetKind, WakeSpec};
use std::f64::consts::FRAC_PI_2;

#[test]
fn draws_are_reproducible_prefix_stable_and_inside_the_protocol() {
    let a = protocol_draws(4, 7);
    assert_eq!(a, protocol_draws(4, 7));
    assert_ne!(a, protocol_draws(4, 8));
    let b = protocol_draws(6, 7);
    for label in WakeLabel::ALL {
        let pa: Vec<_> = a
            .iter()
            .filter(|d| d.label == label)
            .map(|d| (d.spec, d.warmup))
            .collect();
        let pb: Vec<_> = b
            .iter()
            .filter(|d| d.label == label)
            .map(|d| (d.spec, d.warmup))
            .collect();
        assert_eq!(pa.len(), 4);
        assert_eq!(pb.len(), 6);
        assert_eq!(
            pa[..],
            pb[..4],
            "{label}: draws must not depend on per_regime"
        );
    }
    for (i, d) in b.iter().enumerate() {
        assert_eq!(d.id as usize, i);
        // The labels themselves are checked against an independent oracle in
        // physics_regime_oracle.rs (they come from rejection sampling with truth_label).
        match d.spec {
            WakeSpec::TwoS {
                kind,
                gamma_abs,
                phase,
            } => {
                assert_eq!(kind == StreetKind::Vk, d.label == WakeLabel::Vk);
                assert!((0.3..=0.5).contains(&gamma_abs) && (0.0..1.0).contains(&phase));
                assert_eq!(d.warmup, 0.0);
            }
            WakeSpec::TwoP {
                gamma,
                impulse_p,
                x0,
                y0,
                strength_s,
            } => {
                assert_eq!(gamma, GAMMA_RATIO);
                assert!(IMPULSE_SET.contains(&impulse_p));
                assert!(x0 > -FRAC_PI_2 && x0 <= FRAC_PI_2 && (-6.0..=6.0).contains(&y0));
                assert!((0.7..=0.9).contains(&strength_s) && (0.0..=20.0).contains(&d.warmup));
            }
        }
    }
}

#[test]
fn random_wakes_cover_every_label() {
    let mut rng = label_rng(99, WakeLabel::Vk);
    let mut counts = [0usize; 5];
    for _ in 0..100 {
        let (label, spec, warmup) = draw_random_wake(&mut rng);
        let is_street = matches!(label, WakeLabel::Vk | WakeLabel::Rvk);
        assert_eq!(
            matches!(spec, WakeSpec::TwoS { .. }),
            is_street,
            "{label}: {spec:?}"
        );
        assert!(warmup >= 0.0);
        counts[label.to_u8() as usize] += 1;
    }
    assert!(counts.iter().all(|&c| c >= 5), "{counts:?}");
}

#[test]
fn parallel_generation_equals_serial_and_the_file_round_trips() {
    let config = SensorConfig {
        samples: 256,
        ..SensorConfig::default()
    };
    let model = SensorModel::new(&config).unwrap();
    let draws = protocol_draws(2, 3);
    let set = generate(&model, &draws, false).unwrap();
    assert_eq!(set.len(), 10);
    for (d, r) in draws.iter().zip(&set) {
        let serial = model.simulate(&d.spec, d.warmup).unwrap();
        assert_eq!(
            (r.id, r.label, r.spec, r.warmup),
            (d.id, d.label, d.spec, d.warmup)
        );
        let bits = |v: &[f64]| v.iter().map(|u| u.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r.samples), bits(&serial.samples));
    }
    let dataset = Dataset {
        config,
        envelope: Envelope::Paper,
        seed: 3,
        per_regime: 2,
        realizations: set,
    };
    let bytes = dataset.to_bytes().unwrap();
    assert_eq!(&bytes[..8], &DATASET_MAGIC);
    assert_eq!(Dataset::from_bytes(&bytes).unwrap(), dataset);
    // Dataset::build makes the same set from (config, per_regime, seed).
    assert_eq!(
        Dataset::build(&config, Envelope::Paper, 2, 3, false).unwrap(),
        dataset
    );
    assert!(matches!(
        Dataset::from_bytes(&bytes[..bytes.len() - 7]),
        Err(DatasetError::Decode(_))
    ));
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(matches!(
        Dataset::from_bytes(&bad),
        Err(DatasetError::Magic)
    ));
    let mut extra = bytes;
    extra.push(0);
    assert!(Dataset::from_bytes(&extra).is_err());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("set.lldset");
    dataset.write(&path).unwrap();
    assert_eq!(Dataset::read(&path).unwrap(), dataset);
    assert!(matches!(
        Dataset::read(&dir.path().join("missing")),
        Err(DatasetError::Io(_))
    ));
}

#[test]
fn field_draws_cover_the_envelope_and_the_noise_has_its_snr() {
    let draws = envelope_draws(Envelope::Field, 40, 11);
    assert_eq!(draws, envelope_draws(Envelope::Field, 40, 11));
    // Prefix property per label, as in the protocol.
    let fewer = envelope_draws(Envelope::Field, 10, 11);
    for label in WakeLabel::ALL {
        let a: Vec<_> = fewer.iter().filter(|d| d.label == label).collect();
        let b: Vec<_> = draws.iter().filter(|d| d.label == label).take(10).collect();
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| (x.spec, x.h_over_l, x.noise) == (y.spec, y.h_over_l, y.noise))
        );
    }
    let (mut h_lo, mut h_hi) = (f64::INFINITY, 0.0f64);
    for d in &draws {
        assert_eq!(d.spec.truth_label(), Some(d.label), "{d:?}");
        let h = d.h_over_l.unwrap();
        assert!((FIELD_H_RANGE.0..FIELD_H_RANGE.1).contains(&h));
        (h_lo, h_hi) = (h_lo.min(h), h_hi.max(h));
        let snr = d.noise.unwrap().snr_db;
        assert!((FIELD_SNR_RANGE.0..FIELD_SNR_RANGE.1).contains(&snr));
        let s = d.strength();
        match d.spec {
            WakeSpec::TwoS { .. } => assert!((0.15..0.9).contains(&s)),
            WakeSpec::TwoP { .. } => assert!((0.5..1.1).contains(&s)),
        }
    }
    // 200 uniform draws reach both ends of [0.1, 0.5) to within 0.05.
    assert!(h_lo < 0.15 && h_hi > 0.45, "{h_lo} {h_hi}");

    // The noise: the noisy window minus the clean one is white noise of the requested std.
    let model = SensorModel::new(&SensorConfig::default()).unwrap();
    let d = draws[0];
    let noisy = d.simulate(&model).unwrap().samples;
    let clean = model
        .simulate_placed(&d.spec, d.warmup, Some(d.label), d.h_over_l.unwrap())
        .unwrap()
        .samples;
    let std = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let diff: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a - b).collect();
    let measured_db = 20.0 * (std(&clean) / std(&diff)).log10();
    // 4096 samples: the std of a Gaussian sample is within ~2.2% (2 sigma), i.e. 0.2 dB.
    assert!(
        (measured_db - d.noise.unwrap().snr_db).abs() < 0.2,
        "{measured_db} vs {:?}",
        d.noise
    );
    // Closer wakes give stronger signals: h = 0.1 against h = 0.5 for the same wake.
    let near = model
        .simulate_placed(&d.spec, d.warmup, Some(d.label), 0.1)
        .unwrap();
    let far = model
        .simulate_placed(&d.spec, d.warmup, Some(d.label), 0.5)
        .unwrap();
    assert!(std(&near.samples) > 3.0 * std(&far.samples));
    // The paper draw through simulate_placed at the config's h is the old signal, bit for bit.
    let p = protocol_draws(1, 3)[0];
    let old = model.simulate(&p.spec, p.warmup).unwrap().samples;
    let new = p.simulate(&model).unwrap().samples;
    assert!(
        old.iter()
            .zip(&new)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}
