//! The CSV that `build-library --csv` writes beside a library: one row per entry.

use std::io::Write as _;
use std::path::Path;

use classifier_core::features::FeatureSet;
use sim_physics::wake::WakeSpec;

use super::error::BuildError;
use super::sample::Sample;

/// Column names of the feature set, in feature order.
pub fn feature_names(set: FeatureSet) -> Vec<String> {
    match set {
        FeatureSet::Paper => vec!["mu".into(), "a".into(), "sigma".into()],
        FeatureSet::Enhanced => classifier_core::features::enhanced::NAMES
            .iter()
            .map(|n| n.to_string())
            .collect(),
        FeatureSet::Field => classifier_core::features::field::NAMES
            .iter()
            .map(|n| n.to_string())
            .collect(),
    }
}

/// Writes a CSV with one row per entry: parameters, Gaussian fit, sign statistic, features, label.
pub fn write_csv(path: &Path, samples: &[Sample], set: FeatureSet) -> Result<(), BuildError> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(
        out,
        "id,label,wake,gamma_abs,phase,impulse_p,x0,y0,strength_s,warmup,fit_mu,fit_a,fit_sigma,sign_statistic"
    )?;
    for name in feature_names(set) {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    for s in samples {
        let Ok(ex) = &s.extraction else { continue };
        let params = match s.spec {
            WakeSpec::TwoS {
                gamma_abs, phase, ..
            } => format!("2S,{gamma_abs},{phase},,,,"),
            WakeSpec::TwoP {
                impulse_p,
                x0,
                y0,
                strength_s,
                ..
            } => {
                format!("2P,,,{impulse_p},{x0},{y0},{strength_s}")
            }
        };
        write!(
            out,
            "{},{},{},{},{},{},{},{}",
            s.id, s.label, params, s.warmup, ex.fit.mu, ex.fit.a, ex.fit.sigma, ex.sign_statistic
        )?;
        for v in ex.features.as_slice() {
            write!(out, ",{v}")?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}
