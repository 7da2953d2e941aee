//! A library that owns its data (host side: loaded from a file), and the `Vec` encoder.

use std::path::Path;

use super::error::{EncodeError, LibraryError, LoadError};
use super::header::LibraryHeader;
use super::payload::FeatureBytes;
use super::table::{I8Steps, Labels, Rows, Table};
use super::write::{encode_into, encoded_len_bound, write_payload};
use crate::label::WakeLabel;

/// Encodes a library file into a new vector (see [`encode_into`]).
pub fn encode(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[WakeLabel],
) -> Result<Vec<u8>, EncodeError> {
    let mut out = vec![0u8; encoded_len_bound(features.len(), labels.len())];
    let n = encode_into(header, features, labels, &mut out)?;
    out.truncate(n);
    Ok(out)
}

/// A decoded library that owns its data (host side: loaded from a file).
#[derive(Clone, Debug)]
pub struct OwnedLibrary {
    header: LibraryHeader,
    rows: OwnedRows,
    labels: Vec<WakeLabel>,
    /// [`Table::first_ascending`], checked once.
    first_ascending: bool,
    /// [`Table::gate_feature`], chosen once.
    gate_feature: u8,
}

/// The feature rows in the storage the table was read in: an i8 table stays i8, so a library
/// loaded from a file classifies with the same arithmetic, bit for bit, as the same bytes
/// embedded or on the MCU.
#[derive(Clone, Debug)]
enum OwnedRows {
    F32(Vec<f32>),
    I8 { codes: Vec<u8>, step: I8Steps },
}

impl OwnedLibrary {
    /// Reads and validates a library file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, LoadError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes).map_err(|source| LoadError::Library {
            path: path.to_owned(),
            source,
        })
    }

    /// Validates and copies a library from bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, LibraryError> {
        Ok(Self::from_table(&Table::decode(bytes)?))
    }

    /// Copies any table.
    pub fn from_table(table: &Table<'_>) -> Self {
        let rows = match table.rows() {
            Rows::I8 { codes, step } => OwnedRows::I8 {
                codes: codes.to_vec(),
                step,
            },
            Rows::F32(_) | Rows::Le(_) => OwnedRows::F32(dequantized(table)),
        };
        let labels = (0..table.len())
            .map(|i| table.label(i).unwrap_or(WakeLabel::Vk))
            .collect();
        OwnedLibrary {
            header: table.header().clone(),
            rows,
            labels,
            first_ascending: table.first_ascending(),
            gate_feature: table.gate_feature,
        }
    }

    /// The header.
    pub fn header(&self) -> &LibraryHeader {
        &self.header
    }

    /// A table view (validated when this library was made).
    pub fn table(&self) -> Table<'_> {
        Table {
            header: self.header.clone(),
            len: self.labels.len(),
            rows: match &self.rows {
                OwnedRows::F32(f) => Rows::F32(f),
                OwnedRows::I8 { codes, step } => Rows::I8 { codes, step: *step },
            },
            labels: Labels::Typed(&self.labels),
            first_ascending: self.first_ascending,
            gate_feature: self.gate_feature,
        }
    }

    /// Entry-major feature values (an i8 table's as it decodes them).
    pub fn features(&self) -> Vec<f32> {
        match &self.rows {
            OwnedRows::F32(f) => f.clone(),
            OwnedRows::I8 { .. } => dequantized(&self.table()),
        }
    }

    /// Labels.
    pub fn labels(&self) -> &[WakeLabel] {
        &self.labels
    }

    /// Encodes this library again (bit-identical to the file it was read from).
    pub fn encode(&self) -> Vec<u8> {
        match &self.rows {
            OwnedRows::F32(f) => encode(&self.header, f, &self.labels).unwrap_or_default(),
            OwnedRows::I8 { codes, .. } => {
                let mut out = vec![0u8; encoded_len_bound(codes.len(), self.labels.len())];
                let written = write_payload(
                    &self.header,
                    FeatureBytes::StoredI8(codes),
                    &self.labels,
                    &mut out,
                );
                out.truncate(written.unwrap_or(0));
                out
            }
        }
    }
}

/// Every feature value of `table`, entry-major, as [`Table::feature`] reads it.
fn dequantized(table: &Table<'_>) -> Vec<f32> {
    let dim = table.dim();
    (0..table.len() * dim)
        .map(|flat| table.feature(flat / dim, flat % dim).unwrap_or(0.0))
        .collect()
}
