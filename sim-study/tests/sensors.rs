//! The sensor study's parts against what they must be: the candidate grid holds the default
//! lateral line; a configuration's noise is the sensor floor it names (its standard deviation
//! within 3% of `scale 10^(-SNR/20)`, independent across channels) and one sensor hears the
//! same noise in every configuration; the placement search returns the best of every pair by
//! brute force; and the table prints no NaN. Seconds: a pool of a few wakes on four channels.

use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::progress::Progress;
use sim_study::sensors::pool::{Floor, Pool, Splits, noisy_windows};
use sim_study::sensors::score::{Score, evaluate_subset};
use sim_study::sensors::study::{Row, Study, candidates, line_configs, render, search_placements};

fn small_pool() -> Pool {
    let list = ChannelList::parse("u:0.2:lower,u:0.5:lower,u:0.5:upper,p:0.2:0.5:upper")
        .expect("channels");
    let splits = Splits {
        library: (4, 11),
        validation: (2, 12),
        test: (1, 13),
    };
    Pool::simulate(&SensorConfig::default(), list, splits, &Progress::HIDDEN).expect("pool")
}

#[test]
fn the_candidates_hold_the_lateral_line_and_every_configuration() {
    let list = candidates();
    assert_eq!(list.len(), 30);
    let mut names = list.names.clone();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 30, "no candidate twice");
    for name in ChannelList::lateral_line().names {
        assert!(list.names.contains(&name), "{name}");
    }
    let (count, kind) = line_configs();
    let sizes: Vec<usize> = count.iter().map(|c| c.channels.len()).collect();
    assert_eq!(sizes, [1, 2, 4, 8, 10]);
    for c in count.iter().chain(&kind) {
        assert!(
            c.channels.iter().all(|n| list.names.contains(n)),
            "{}",
            c.name
        );
    }
}

#[test]
fn floors_map_the_envelopes_snr_onto_their_range() {
    assert_eq!(Floor::POOR.snr_db(10.0), 0.0);
    assert_eq!(Floor::POOR.snr_db(40.0), 10.0);
    assert_eq!(Floor::POOR.snr_db(25.0), 5.0);
    assert_eq!(Floor::ENVELOPE.snr_db(17.5), 17.5);
}

fn std(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn the_noise_is_the_floor_and_each_sensor_keeps_its_own() {
    let pool = small_pool();
    for wake in pool.test.iter().take(3) {
        let noise_of = |subset: &[usize], floor: Floor| -> Vec<Vec<f64>> {
            noisy_windows(&pool, wake, subset, floor)
                .iter()
                .zip(subset)
                .map(|(w, &c)| {
                    w.iter()
                        .zip(&wake.clean[c])
                        .map(|(n, s)| *n as f64 - *s as f64)
                        .collect()
                })
                .collect()
        };
        let snr = wake.draw.draw.noise.expect("noise").snr_db;
        for floor in [Floor::ENVELOPE, Floor::POOR] {
            let all = noise_of(&[0, 1, 2, 3], floor);
            for (c, n) in all.iter().enumerate() {
                let sigma = pool.channels[c].scale as f64 * 10f64.powf(-floor.snr_db(snr) / 20.0);
                let ratio = std(n) / sigma;
                assert!(
                    (ratio - 1.0).abs() < 0.03,
                    "channel {c}: std / sigma = {ratio}"
                );
            }
            // Independent channels: correlation of 4096 samples below 0.06 (4 sigma).
            let (a, b) = (&all[1], &all[2]);
            let r = a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>()
                / (a.len() as f64 * std(a) * std(b));
            assert!(r.abs() < 0.06, "correlation {r}");
            // The same sensor, alone or in another subset, hears the same noise.
            let alone = noise_of(&[2], floor);
            let other = noise_of(&[3, 2], floor);
            assert_eq!(alone[0], all[2]);
            assert_eq!(other[1], all[2]);
        }
    }
}

#[test]
fn the_best_pair_is_the_best_of_every_pair() {
    let pool = small_pool();
    let steps = search_placements(&pool, 3, &Progress::HIDDEN).expect("search");
    assert_eq!(
        steps.iter().map(|s| s.subset.len()).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    let mut best: Option<(usize, f64, Vec<usize>)> = None;
    for a in 0..4 {
        for b in a + 1..4 {
            let s =
                evaluate_subset(&pool, &[a, b], Floor::ENVELOPE, &pool.validation).expect("score");
            let better = best
                .as_ref()
                .is_none_or(|(r, h, _)| (s.right, -s.h_error.0) > (*r, -*h));
            if better {
                best = Some((s.right, s.h_error.0, vec![a, b]));
            }
        }
    }
    let (right, _, pair) = best.expect("pairs");
    assert_eq!(steps[1].subset, pair);
    assert_eq!(steps[1].validation.right, right);
    assert_eq!(steps[2].subset[..2], pair[..]);
    assert!(steps[1].validation.wakes == pool.validation.len());
}

#[test]
fn the_table_prints_a_dash_for_what_was_not_measured() {
    let pool = small_pool();
    let (count, _) = line_configs();
    let nothing = Score {
        wakes: 5,
        h_error: (f64::NAN, f64::NAN),
        yaw_error: f64::NAN,
        strength_error: f64::NAN,
        ..Score::default()
    };
    let study = Study {
        steps: Vec::new(),
        rows: vec![Row {
            group: "number",
            config: count[0].clone(),
            test: [nothing.clone(), nothing],
        }],
        sizes: [20, 10, 5],
    };
    let text = render(&study, &pool);
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    assert!(
        text.contains(
            "| 1: u:0.5:lower (number) | 0-10 dB | 0.0 [0.0, 43.4] | - | - / - | - | - |"
        ),
        "{text}"
    );
}
