//! One array window to an answer: features, the k nearest entries, the label (the trained
//! regime model's when the library has one, else a majority vote over the five labels, ties
//! to the nearest neighbour's label), `unknown` when the model is not confident enough (or
//! the vote is split), the window is far from every entry or its signal does not travel as a
//! wake's, and side, h, yaw and strength from the neighbours of the answer's label.

use super::estimate::{Estimate, estimate};
use super::features::{ArrayFeatureError, ArrayFeatures, ArrayScratch, window_features};
use super::header::WakeSide;
use super::knn::{ArrayNeighbour, nearest_masked};
use super::reject::is_no_wake;
use super::table::ArrayTable;
use super::window::ArrayWindow;
use crate::config::K_MAX;
use crate::label::WakeLabel;

/// The per-label model's share in a blended h or strength, the neighbours' median the rest:
/// on validation wakes (`studies/array_estimate_probe.rs`, answered and right) 0.6 / 0.8 / 1
/// gave h errors of 0.0214 / 0.0189 / 0.0194 L and strength errors of 10.2 / 9.3 / 9.9%.
pub const LABEL_MODEL_WEIGHT: f32 = 0.8;

/// What an array window is, where, and how sure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayClassification {
    /// The answer; `None`: unknown.
    pub label: Option<WakeLabel>,
    /// The label the model or the vote chose (answered or not).
    pub voted: WakeLabel,
    /// How sure: the model's probability of `voted`, or without a model the share of the
    /// neighbours that voted it.
    pub confidence: f32,
    /// Neighbours of the label `voted`.
    pub votes: u8,
    /// Neighbours consulted.
    pub k: u8,
    /// Distance to the nearest neighbour.
    pub distance: f32,
    /// The side most of the voters are on.
    pub side: WakeSide,
    /// h / L.
    pub h: Estimate,
    /// Yaw, degrees.
    pub yaw: Estimate,
    /// `|Gamma|` (2S) or `S` (2P).
    pub strength: Estimate,
    /// The window's features (lead channel, faults).
    pub features: ArrayFeatures,
    /// The no-wake rule ([`super::reject`]) answered `unknown`: the signal does not travel
    /// along the body as a wake's does.
    pub no_wake: bool,
}

impl ArrayClassification {
    /// The answer's name, `unknown` for none.
    pub fn answer_name(&self) -> &'static str {
        self.label.map_or("unknown", WakeLabel::name)
    }
}

/// Classifies a full array window whose channels are the table's, in order.
pub fn classify_array_window(
    table: &ArrayTable<'_>,
    window: &ArrayWindow,
    scratch: &mut ArrayScratch,
) -> Result<ArrayClassification, ArrayFeatureError> {
    let features = window_features(&table.header().channels, window, scratch)?;
    Ok(decide(table, features))
}

/// The decision for features already extracted (the evaluation reuses them).
pub fn decide(table: &ArrayTable<'_>, features: ArrayFeatures) -> ArrayClassification {
    let header = table.header();
    let mut neighbours = [ArrayNeighbour {
        index: 0,
        distance: 0.0,
    }; K_MAX];
    let found = nearest_masked(table, &features, header.k as usize, &mut neighbours);
    let neighbours = neighbours.get(..found).unwrap_or(&[]);
    let mut counts = [0u8; WakeLabel::ALL.len()];
    let mut targets = [None; K_MAX];
    for (slot, n) in targets.iter_mut().zip(neighbours) {
        *slot = table.target(n.index);
        if let Some(count) = slot.and_then(|t| counts.get_mut(t.label as usize)) {
            *count += 1;
        }
    }
    let count_of = |label: WakeLabel| counts.get(label as usize).copied().unwrap_or(0);
    let nearest_label = targets
        .first()
        .copied()
        .flatten()
        .map_or(WakeLabel::Vk, |t| t.label);
    let mut voted = nearest_label;
    for label in WakeLabel::ALL {
        if count_of(label) > count_of(voted) {
            voted = label;
        }
    }
    let usable = features.valid.get(..features.dim).unwrap_or(&[]);
    let belief = table
        .regime_model()
        .map(|m| m.belief(features.as_slice(), usable));
    if let Some(b) = belief {
        voted = b.label;
    }
    let votes = count_of(voted);
    let confidence = belief.map_or(f32::from(votes) / found.max(1) as f32, |b| b.confidence);
    let distance = neighbours.first().map_or(f32::INFINITY, |n| n.distance);
    let no_wake = is_no_wake(&header.channels, &features);
    let sure = if belief.is_some() {
        confidence >= header.model_confidence
    } else {
        votes >= header.min_votes
    };
    let answered = sure && distance <= header.reject_distance && !no_wake;
    let mut h = [0.0f32; K_MAX];
    let mut yaw = [0.0f32; K_MAX];
    let mut strength = [0.0f32; K_MAX];
    // With a mirror-symmetric list the features are the wake's as seen from below: an entry
    // above is the mirror of one below whose yaw has the other sign, and the answer's yaw
    // takes the sign of the side the flanks tell.
    let canonical = features.side.is_some();
    let flip = |side: WakeSide| if side == WakeSide::Above { -1.0 } else { 1.0 };
    let (mut m, mut above) = (0usize, 0usize);
    // The model's label may have no neighbour: then every neighbour places the wake.
    let any = votes > 0;
    let voters = targets
        .iter()
        .flatten()
        .filter(|t| !any || t.label == voted);
    for (((t, h), yaw), strength) in voters.zip(&mut h).zip(&mut yaw).zip(&mut strength) {
        *h = t.h;
        *yaw = if canonical {
            flip(t.side) * t.yaw_deg
        } else {
            t.yaw_deg
        };
        *strength = t.strength;
        above += usize::from(t.side == WakeSide::Above);
        m += 1;
    }
    let side = features.side.unwrap_or(if 2 * above > m {
        WakeSide::Above
    } else {
        WakeSide::Below
    });
    let [wh, wy, ws] = header.widen;
    let values = features.as_slice();
    let valid = &features.valid[..];
    let linear = |e: usize| {
        let half = header.half_width.get(e).copied()?;
        table.linear(e, values, valid).map(|v| Estimate {
            value: v,
            lo: v - half,
            hi: v + half,
        })
    };
    let mut yaw = linear(1).unwrap_or_else(|| estimate(yaw.get(..m).unwrap_or(&[]), wy));
    if canonical && side == WakeSide::Above {
        yaw = Estimate {
            value: -yaw.value,
            lo: -yaw.hi,
            hi: -yaw.lo,
        };
    }
    let h = estimate(h.get(..m).unwrap_or(&[]), wh);
    let strength = estimate(strength.get(..m).unwrap_or(&[]), ws);
    // The per-label model of the voted label and the neighbours' median, blended: their
    // errors are only partly shared, so the blend is closer than either.
    let blended = |e: usize, median: Estimate| {
        let w = header.log_half_width.get(e).copied()?;
        let model = table.label_estimate(e, voted, values, valid)?;
        let v = LABEL_MODEL_WEIGHT * model + (1.0 - LABEL_MODEL_WEIGHT) * median.value;
        let spread = libm::expf(w.min(20.0));
        Some(Estimate {
            value: v,
            lo: v / spread,
            hi: v * spread,
        })
    };
    let h = blended(0, h).or_else(|| linear(0)).unwrap_or(h);
    let strength = blended(1, strength)
        .or_else(|| linear(2))
        .unwrap_or(strength);
    ArrayClassification {
        label: answered.then_some(voted),
        voted,
        confidence,
        votes,
        k: found as u8,
        distance,
        side,
        h,
        yaw,
        strength,
        features,
        no_wake,
    }
}
