//! `report` end to end on a small study: every figure is written as a PNG, the README embeds
//! each, and the evaluation JSON files parse.

use classifier_core::features::FeatureSet;
use sim_physics::dataset::Envelope;
use sim_study::evaluation::config::EvaluationConfig;
use sim_study::progress::Progress;
use sim_study::report::{ReportOptions, write_report};
use sim_study::seeds::test_seed;

fn small(set: FeatureSet, sizes: Vec<usize>) -> EvaluationConfig {
    let default_size = *sizes.iter().max().unwrap_or(&0);
    EvaluationConfig {
        set,
        envelope: Envelope::Paper,
        test_envelope: Envelope::Paper,
        sensor_x: 0.5,
        snr_sweep: Vec::new(),
        non_wakes_per_kind: 0,
        tests: 50,
        ks: vec![1, 5],
        sizes,
        seed: 3,
        test_seed: test_seed(3),
        default_k: 5,
        default_size,
    }
}

#[test]
fn report_writes_every_figure_and_embeds_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let options = ReportOptions {
        paper: small(FeatureSet::Paper, vec![25, 50]),
        enhanced: small(FeatureSet::Enhanced, vec![50, 100]),
        field: Some(EvaluationConfig {
            envelope: Envelope::Field,
            test_envelope: Envelope::Field,
            snr_sweep: vec![10.0],
            non_wakes_per_kind: 2,
            default_k: 3,
            ks: vec![3],
            ..small(FeatureSet::Field, vec![50])
        }),
        progress: Progress::HIDDEN,
    };
    let figures = write_report(dir.path(), &options).expect("report");
    assert!(figures.len() >= 12, "only {} figures", figures.len());
    let readme = std::fs::read_to_string(dir.path().join("README.md")).expect("README");
    for f in &figures {
        let bytes = std::fs::read(dir.path().join(&f.file)).expect("figure file");
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} is not a PNG",
            f.file
        );
        assert!(
            bytes.len() > 10_000,
            "{} is suspiciously small ({} bytes)",
            f.file,
            bytes.len()
        );
        assert!(
            readme.contains(&format!("]({})", f.file)),
            "README does not embed {}",
            f.file
        );
        assert!(!f.caption.is_empty());
    }
    for file in [
        "field_accuracy.png",
        "field_snr_sweep.png",
        "unknown_roc.png",
    ] {
        assert!(figures.iter().any(|f| f.file == file), "{file} missing");
    }
    for name in ["paper", "enhanced", "field"] {
        let text = std::fs::read_to_string(dir.path().join(format!("evaluation_{name}.json")))
            .expect("evaluation JSON");
        let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        assert_eq!(json["config"]["tests"], 50);
    }
}
