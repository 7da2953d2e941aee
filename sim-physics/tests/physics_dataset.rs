//! The benchmark protocol (conventions §7): seeded draws reproducible bit for bit, labels that
//! match the topology, parameters inside the conventions ranges, parallel generation equal to a serial
//! run, and a dataset file format that round-trips and rejects corrupt input.

use classifier_core::WakeLabel;
use sim_physics::dataset::{
    DATASET_MAGIC, Dataset, DatasetError, draw_random_wake, generate, label_rng, protocol_draws,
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
        seed: 3,
        per_regime: 2,
        realizations: set,
    };
    let bytes = dataset.to_bytes().unwrap();
    assert_eq!(&bytes[..8], &DATASET_MAGIC);
    assert_eq!(Dataset::from_bytes(&bytes).unwrap(), dataset);
    // Dataset::build makes the same set from (config, per_regime, seed).
    assert_eq!(Dataset::build(&config, 2, 3, false).unwrap(), dataset);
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
