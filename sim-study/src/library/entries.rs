//! What a library's entries are, and the answer rules that follow from it.

use classifier_core::features::FeatureSet;
use sim_physics::dataset::Envelope;

/// What a library's entries are: the wakes as drawn, or entries learned on a larger pool
/// ([`super::prototypes`]). A field library's answer rules follow from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entries {
    /// The drawn wakes' features.
    Drawn,
    /// Features learned on the training wakes ([`super::prototypes::learned_entries`]).
    Learned,
}

impl Entries {
    /// The entries of a library of `set` drawn from `envelope`: learned for a field library of
    /// the field envelope. A field library of the protocol is the method's reference in the
    /// protocol alone and keeps its drawn entries.
    pub fn of(set: FeatureSet, envelope: Envelope) -> Self {
        if set == FeatureSet::Field && envelope == Envelope::Field {
            Entries::Learned
        } else {
            Entries::Drawn
        }
    }

    /// k of a field library. Learned entries are each a class's representative of a region,
    /// so the nearest one answers; drawn entries overlap where regimes meet, so a small
    /// majority answers. Chosen on the validation seeds (`studies/library_select.rs`;
    /// docs/results.md, Field mode, "Learned entries").
    pub const fn k(self) -> usize {
        match self {
            Entries::Drawn => 3,
            Entries::Learned => 1,
        }
    }

    /// Factor on the [`ENVELOPE_QUANTILE`](super::calibration::ENVELOPE_QUANTILE) envelope
    /// variation of a field library. Learned entries sit inside their class, so a looser
    /// gate loses fewer right answers for the non-wakes it lets through. Chosen on the
    /// validation seeds (`studies/library_select.rs learn --rejection` for learned entries,
    /// `studies/reject_calibrate.rs` for drawn ones; docs/results.md, Answering `unknown`).
    pub const fn envelope_margin(self) -> f32 {
        match self {
            Entries::Drawn => 0.8,
            Entries::Learned => 0.6,
        }
    }

    /// Wakes of the library's own draw that a library of `size` such entries is made from:
    /// learned entries learn on [`FIELD_POOL_FACTOR`] times as many.
    pub const fn pool_size(self, size: usize) -> usize {
        match self {
            Entries::Drawn => size,
            Entries::Learned => FIELD_POOL_FACTOR * size,
        }
    }
}

/// Wakes the learned entries of a field library learn on, per entry: the entries' own draw
/// continued in the same shares (the entries are its first wakes).
pub const FIELD_POOL_FACTOR: usize = 4;
