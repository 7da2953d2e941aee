//! What limits the accuracy of 2P wakes: the distance of a wake's H from the separatrix level,
//! and the misclassified test wakes.

use classifier_core::WakeLabel;
use classifier_core::classify::Classification;
use serde::Serialize;
use sim_physics::wake::WakeSpec;
use sim_physics::wake::regime::{CriticalKind, RegimeClassifier, reduced_hamiltonian};

use super::outcomes::is_correct;
use crate::samples::sample::Sample;
use crate::statistics::{Interval, wilson_interval};

/// One test wake at the default setting.
#[derive(Clone, Debug, Serialize)]
pub struct TestOutcome {
    /// Draw id in the test set.
    pub id: u32,
    /// True label.
    pub truth: WakeLabel,
    /// Predicted label; `None` when the features could not be extracted.
    pub predicted: Option<WakeLabel>,
    /// Wake parameters.
    pub spec: WakeSpec,
    /// 2P: reduced Hamiltonian H(X0, Y0) (S = L = 1).
    pub h: Option<f64>,
    /// 2P: distance |H - H_saddle| to the nearest separatrix level.
    pub separatrix_distance: Option<f64>,
    /// Closest-vortex distance h / L (`None`: the protocol's).
    pub h_over_l: Option<f64>,
    /// SNR of the window, dB (`None`: clean).
    pub snr_db: Option<f64>,
}

/// Accuracy of 2P test wakes grouped by distance of H from the nearest separatrix level.
#[derive(Clone, Debug, Serialize)]
pub struct SeparatrixBin {
    /// Lower edge of |H - H_sep| (inclusive).
    pub from: f64,
    /// Upper edge (exclusive); infinity for the last bin.
    pub to: f64,
    /// Correct test wakes in the bin.
    pub correct: usize,
    /// Test wakes in the bin.
    pub total: usize,
    /// Wilson 95% interval.
    pub ci95: Interval,
}

/// Distance of a 2P wake's H from the nearest saddle level of its phase portrait.
pub fn separatrix_distance(spec: &WakeSpec) -> Option<(f64, f64)> {
    let WakeSpec::TwoP {
        gamma,
        impulse_p,
        x0,
        y0,
        ..
    } = *spec
    else {
        return None;
    };
    let h = reduced_hamiltonian(x0, y0, gamma, impulse_p);
    let classifier = RegimeClassifier::new(gamma, impulse_p).ok()?;
    let d = classifier
        .critical_points()
        .iter()
        .filter(|c| matches!(c.kind, CriticalKind::Saddle))
        .map(|c| (h - c.h).abs())
        .fold(f64::INFINITY, f64::min);
    Some((h, d))
}

/// Bin edges of [`Evaluation::separatrix`].
pub const SEPARATRIX_EDGES: [f64; 6] = [0.0, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1];

/// 2P accuracy by separatrix distance, and the misclassified wakes.
pub(crate) fn separatrix_study(
    outcomes: &[(&Sample, Option<Classification>)],
) -> (Vec<SeparatrixBin>, Vec<TestOutcome>) {
    let mut bins: Vec<SeparatrixBin> = SEPARATRIX_EDGES
        .iter()
        .enumerate()
        .map(|(b, &from)| SeparatrixBin {
            from,
            to: SEPARATRIX_EDGES
                .get(b + 1)
                .copied()
                .unwrap_or(f64::INFINITY),
            correct: 0,
            total: 0,
            ci95: Interval::default(),
        })
        .collect();
    let mut misclassified = Vec::new();
    for (test, c) in outcomes {
        let right = is_correct(test, c.as_ref());
        let sep = separatrix_distance(&test.spec);
        if let Some((_, d)) = sep
            && let Some(bin) = bins.iter_mut().rev().find(|b| d >= b.from)
        {
            bin.total += 1;
            bin.correct += usize::from(right);
        }
        if !right {
            misclassified.push(TestOutcome {
                id: test.id,
                truth: test.label,
                predicted: c.as_ref().and_then(Classification::answer),
                spec: test.spec,
                h: sep.map(|s| s.0),
                separatrix_distance: sep.map(|s| s.1),
                h_over_l: test.h_over_l,
                snr_db: test.noise.map(|n| n.snr_db),
            });
        }
    }
    for b in &mut bins {
        b.ci95 = wilson_interval(b.correct, b.total);
    }
    (bins, misclassified)
}
