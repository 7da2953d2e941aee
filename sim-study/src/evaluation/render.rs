//! The evaluation as text for people: `Display` of the model's parts, every proportion printed
//! through [`Pct`] and [`PctInterval`].

use std::fmt::{self, Display, Formatter};

use classifier_core::WakeLabel;
use classifier_core::features::FeatureSet;

use super::confusion::{ConfusionMatrix, ConfusionReport};
use super::envelope::{EnvelopeStudy, ParamBin};
use super::model::{Evaluation, PAPER_RANGE};
use super::rejection::RejectionStudy;
use super::separatrix::SeparatrixBin;
use super::table::{AccuracyTable, SignRuleStats};
use crate::samples::counts::FIELD_SHARES;
use crate::statistics::{Pct, PctInterval, ratio};

/// Text table: one row per `k`, one column per size, `acc% [lo, hi]`.
impl Display for AccuracyTable {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "{:>6}", "k\\size")?;
        for size in &self.sizes {
            write!(f, "{size:>21}")?;
        }
        writeln!(f)?;
        for (i, k) in self.ks.iter().enumerate() {
            write!(f, "{k:>6}")?;
            for j in 0..self.sizes.len() {
                let c = &self.cells[i * self.sizes.len() + j];
                let text = format!(
                    "{:5.1} [{:4.1},{:5.1}]",
                    Pct(c.accuracy),
                    Pct(c.ci95.lo),
                    Pct(c.ci95.hi)
                );
                write!(f, "{text:>21}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// A [`ConfusionMatrix`] as a text table with row and column headers and per-row recall.
pub struct ConfusionText<'a>(pub &'a ConfusionMatrix);

impl Display for ConfusionText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "{:>10}", "true\\pred")?;
        for p in WakeLabel::ALL {
            write!(f, "{:>7}", p.name())?;
        }
        writeln!(f, "{:>9}", "recall")?;
        for t in WakeLabel::ALL {
            write!(f, "{:>10}", t.name())?;
            for p in WakeLabel::ALL {
                write!(f, "{:>7}", self.0.get(t, p))?;
            }
            writeln!(f, "{:>8.1}%", Pct(self.0.recall(t)))?;
        }
        Ok(())
    }
}

/// `correct/total = acc% [lo, hi]` of a proportion.
struct Share<'a>(&'a SignRuleStats);

impl Display for Share<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let r = self.0;
        write!(
            f,
            "{}/{} = {:.1}% {:.1}",
            r.correct,
            r.total,
            Pct(r.accuracy),
            PctInterval(r.ci95)
        )
    }
}

/// Human-readable report: table, confusion matrix, sign rule, separatrix study, the field
/// envelope's and the rejection's studies, timings.
impl Display for Evaluation {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        self.fmt_accuracy(f)?;
        self.fmt_confusion(f)?;
        self.fmt_rules(f)?;
        fmt_separatrix(f, &self.separatrix)?;
        let rejected: usize = self.rejected.iter().sum();
        if rejected > 0 {
            writeln!(f, "test wakes answered unknown (counted wrong): {rejected}")?;
        }
        if let Some(e) = &self.envelope {
            write!(f, "{e}")?;
        }
        if let Some(r) = &self.rejection {
            write!(f, "{r}")?;
        }
        writeln!(
            f,
            "time: simulate + features {:.1} s, classify {:.2} s",
            self.timings.simulate, self.timings.classify
        )
    }
}

impl Evaluation {
    /// [`Display`] as a `String`.
    pub fn render_text(&self) -> String {
        self.to_string()
    }

    /// Set-up line, the accuracy table, its range and the default cell.
    fn fmt_accuracy(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let c = &self.config;
        let split = match c.set {
            FeatureSet::Field => {
                let shares = FIELD_SHARES.map(|n| n.to_string());
                format!("entries split {}", shares.join(":"))
            }
            FeatureSet::Paper | FeatureSet::Enhanced => "equal split".to_string(),
        };
        writeln!(
            f,
            "{} mode: {} {}-envelope test wakes (seed {}, equal split), libraries of {}-envelope \
             wakes from seed {}, {split} over vK rvK E1 O1 O2",
            c.set.name(),
            c.tests,
            c.test_envelope.name(),
            c.test_seed,
            c.envelope.name(),
            c.seed
        )?;
        writeln!(
            f,
            "\naccuracy % [Wilson 95% interval], rows k, columns library size:"
        )?;
        write!(f, "{}", self.table)?;
        let (lo, hi) = self.table.range();
        writeln!(
            f,
            "range {:.1}%..{:.1}% (paper, 50 tests: {:.0}%..{:.0}%)",
            Pct(lo),
            Pct(hi),
            Pct(PAPER_RANGE.0),
            Pct(PAPER_RANGE.1)
        )?;
        if let Some(cell) = self.default_cell() {
            writeln!(
                f,
                "\ndefault setting k = {}, size = {}: {:.1}% {:.1}",
                cell.k,
                cell.size,
                Pct(cell.accuracy),
                PctInterval(cell.ci95)
            )?;
        }
        Ok(())
    }

    /// The confusion matrix, unclassified wakes and the largest confusions.
    fn fmt_confusion(&self, f: &mut Formatter<'_>) -> fmt::Result {
        writeln!(f, "confusion matrix (rows true, columns predicted):")?;
        write!(f, "{}", ConfusionText(&self.confusion))?;
        let unclassified: usize = self.unclassified.iter().sum();
        if unclassified > 0 {
            writeln!(
                f,
                "unclassified (no simulation or spectrum fit; counted wrong): {unclassified}"
            )?;
        }
        let top: Vec<String> = self
            .confusion
            .confusions()
            .iter()
            .take(4)
            .map(|(t, p, n)| format!("{t}->{p} x{n}"))
            .collect();
        if !top.is_empty() {
            writeln!(f, "largest confusions: {}", top.join(", "))?;
        }
        Ok(())
    }

    /// The four-class vote and the library's 2S rule.
    fn fmt_rules(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let v = &self.vote_accuracy;
        writeln!(
            f,
            "four-class vote (2S pooled): {:.1}% {:.1}",
            Pct(v.accuracy),
            PctInterval(v.ci95)
        )?;
        writeln!(
            f,
            "2S rule of the library (skewness sign, or passing frequency for field) on 2S tests: {}",
            Share(&self.sign_rule)
        )
    }
}

/// 2P accuracy by distance of H from the separatrix level.
fn fmt_separatrix(f: &mut Formatter<'_>, bins: &[SeparatrixBin]) -> fmt::Result {
    writeln!(f, "2P accuracy by |H - H_separatrix|:")?;
    for b in bins.iter().filter(|b| b.total > 0) {
        writeln!(
            f,
            "  [{:7.0e}, {:7.0e}): {:4}/{:4} = {:5.1}% {:.1}",
            b.from,
            b.to,
            b.correct,
            b.total,
            // Not `Pct(ratio(..))`: 100 c / t rounds differently from 100 (c / t) at a tie of
            // the last digit, and the printed tables stay the bytes they were.
            100.0 * b.correct as f64 / b.total as f64,
            PctInterval(b.ci95)
        )?;
    }
    Ok(())
}

fn fmt_bins(f: &mut Formatter<'_>, title: &str, bins: &[ParamBin]) -> fmt::Result {
    writeln!(f, "{title}:")?;
    for b in bins.iter().filter(|b| b.total > 0) {
        writeln!(
            f,
            "  [{:5.2}, {:5.2}): {:4}/{:4} = {:5.1}% {:.1}",
            b.from,
            b.to,
            b.correct,
            b.total,
            Pct(b.accuracy),
            PctInterval(b.ci95)
        )?;
    }
    Ok(())
}

/// Accuracy by distance, strength and SNR, and at fixed SNR.
impl Display for EnvelopeStudy {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        fmt_bins(f, "accuracy by closest-vortex distance h / L", &self.by_h)?;
        fmt_bins(f, "2S accuracy by |Gamma|", &self.by_gamma)?;
        fmt_bins(f, "2P accuracy by S", &self.by_strength)?;
        fmt_bins(f, "accuracy by SNR (dB)", &self.by_snr)?;
        if !self.snr_sweep.is_empty() {
            writeln!(f, "accuracy at fixed SNR (every test wake re-noised):")?;
        }
        for p in &self.snr_sweep {
            writeln!(
                f,
                "  {:5.1} dB: {:4}/{:4} = {:5.1}% {:.1} ({} unknown)",
                p.snr_db,
                p.correct,
                p.total,
                Pct(p.accuracy),
                PctInterval(p.ci95),
                p.rejected
            )?;
        }
        Ok(())
    }
}

/// The rejection rule and what it rejected, per kind of input.
impl Display for RejectionStudy {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        // Indexed by `VoteClass as usize`.
        let gates: Vec<String> = ["2S", "E1", "O1", "O2"]
            .iter()
            .zip(self.min_envelope_variation)
            .filter(|(_, m)| *m > 0.0)
            .map(|(c, m)| format!("{c} {m:.4}"))
            .collect();
        let gate = if gates.is_empty() {
            String::new()
        } else {
            format!(
                ", or envelope variation below {} for the class voted",
                gates.join(", ")
            )
        };
        writeln!(
            f,
            "unknown (nearest distance > {:.3}{gate}, or periodic but no street): test wakes {}/{} = {:.1}%; non-wake inputs {}/{} = {:.1}%",
            self.reject_distance,
            self.wakes_rejected,
            self.wakes,
            Pct(ratio(self.wakes_rejected, self.wakes)),
            self.non_wakes_rejected,
            self.non_wakes,
            Pct(ratio(self.non_wakes_rejected, self.non_wakes))
        )?;
        for k in &self.kinds {
            writeln!(
                f,
                "  {:<12} {:4}/{:4} = {:5.1}% {:.1}",
                k.kind.name(),
                k.rejected,
                k.total,
                Pct(ratio(k.rejected, k.total)),
                PctInterval(k.ci95)
            )?;
        }
        Ok(())
    }
}
