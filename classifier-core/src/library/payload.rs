//! The postcard payload of a library file: the header, the entry count, the stored feature
//! bytes and the label bytes, read borrowed and written from typed slices.

use serde::ser::SerializeSeq;
use serde::{Deserialize, Serialize};

use super::error::LibraryError;
use super::header::LibraryHeader;
use super::i8_storage::quantize;
use crate::label::WakeLabel;

#[derive(Deserialize)]
pub(super) struct PayloadRef<'a> {
    pub(super) header: LibraryHeader,
    pub(super) entries: u32,
    #[serde(borrow)]
    pub(super) features: &'a [u8],
    #[serde(borrow)]
    pub(super) labels: &'a [u8],
}

/// Field order and encoding must match `PayloadRef`: byte sequences as postcard `bytes`
/// (varint length, raw bytes).
#[derive(Serialize)]
pub(super) struct PayloadOut<'a> {
    pub(super) header: &'a LibraryHeader,
    pub(super) entries: u32,
    pub(super) features: FeatureBytes<'a>,
    pub(super) labels: LabelBytes<'a>,
}

/// The features as the header's storage writes them.
pub(super) enum FeatureBytes<'a> {
    F32(&'a [f32]),
    /// Bytes already stored as i8 (a decoded [`Storage::I8`] table written again unchanged).
    #[cfg(any(test, feature = "std"))]
    StoredI8(&'a [u8]),
    I8 {
        features: &'a [f32],
        center: &'a [f32],
        step: &'a [f32],
    },
}

pub(super) struct LabelBytes<'a>(pub(super) &'a [WakeLabel]);

impl Serialize for FeatureBytes<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            FeatureBytes::F32(values) => {
                let mut seq = s.serialize_seq(Some(values.len() * 4))?;
                for x in values {
                    for b in x.to_le_bytes() {
                        seq.serialize_element(&b)?;
                    }
                }
                seq.end()
            }
            #[cfg(any(test, feature = "std"))]
            FeatureBytes::StoredI8(bytes) => {
                let mut seq = s.serialize_seq(Some(bytes.len()))?;
                for b in bytes {
                    seq.serialize_element(b)?;
                }
                seq.end()
            }
            FeatureBytes::I8 {
                features,
                center,
                step,
            } => {
                let mut seq = s.serialize_seq(Some(features.len()))?;
                let dim = center.len().max(1);
                for (i, &x) in features.iter().enumerate() {
                    let j = i % dim;
                    let (c, st) = (
                        center.get(j).copied().unwrap_or(0.0),
                        step.get(j).copied().unwrap_or(1.0),
                    );
                    seq.serialize_element(&(quantize(x, c, st) as u8))?;
                }
                seq.end()
            }
        }
    }
}

impl Serialize for LabelBytes<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for l in self.0 {
            seq.serialize_element(&l.to_u8())?;
        }
        seq.end()
    }
}

/// As many labels as entries, `entries x dim` stored values, and every label a known one.
pub(super) fn check_counts(p: &PayloadRef<'_>) -> Result<(), LibraryError> {
    let entries = p.entries as usize;
    if p.labels.len() != entries {
        return Err(LibraryError::Inconsistent(
            "label count differs from entry count",
        ));
    }
    if entries
        .checked_mul(p.header.feature_set.dim())
        .and_then(|n| n.checked_mul(p.header.value_bytes()))
        != Some(p.features.len())
    {
        return Err(LibraryError::Inconsistent(
            "feature array length differs from entries x dim",
        ));
    }
    if let Some((index, &byte)) = p
        .labels
        .iter()
        .enumerate()
        .find(|(_, b)| WakeLabel::from_u8(**b).is_none())
    {
        return Err(LibraryError::InvalidLabel { index, byte });
    }
    Ok(())
}
