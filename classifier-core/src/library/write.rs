//! Writing a library file into a caller's buffer (no allocation; the `Vec` encoder is
//! [`encode()`](super::encode()) with `std`).

use super::error::EncodeError;
use super::frame::{CRC, FORMAT_VERSION, MAGIC, PREAMBLE_LEN};
use super::header::{LibraryHeader, Storage};
use super::payload::{FeatureBytes, LabelBytes, PayloadOut};
use super::table::Table;
use crate::config::MAX_FEATURES;
use crate::label::WakeLabel;

/// Writes a library file for `header`, entry-major `features` and `labels` into `out`; returns
/// the number of bytes written. The result decodes with [`Table::decode`] bit for bit.
pub fn encode_into(
    header: &LibraryHeader,
    features: &[f32],
    labels: &[WakeLabel],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    // Same validation as an in-memory table.
    Table::from_slices(header, features, labels)?;
    let features = match &header.storage {
        Storage::F32 => FeatureBytes::F32(features),
        Storage::I8 { step } => FeatureBytes::I8 {
            features,
            center: &header.scaling.center,
            step,
        },
    };
    write_payload(header, features, labels, out)
}

/// Frames an already validated payload: preamble, postcard body, CRC.
pub(super) fn write_payload(
    header: &LibraryHeader,
    features: FeatureBytes<'_>,
    labels: &[WakeLabel],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if out.len() < PREAMBLE_LEN + 4 {
        return Err(EncodeError::BufferTooSmall);
    }
    let payload = PayloadOut {
        header,
        entries: labels.len() as u32,
        features,
        labels: LabelBytes(labels),
    };
    let body_end = out.len() - 4;
    let body = out
        .get_mut(PREAMBLE_LEN..body_end)
        .ok_or(EncodeError::BufferTooSmall)?;
    let written = postcard::to_slice(&payload, body)
        .map_err(|_| EncodeError::BufferTooSmall)?
        .len();
    let payload_len = u32::try_from(written).map_err(|_| EncodeError::BufferTooSmall)?;
    let end = PREAMBLE_LEN + written;
    let (content, rest) = out.split_at_mut(end.min(body_end));
    let mut preamble = [0u8; PREAMBLE_LEN];
    preamble[..4].copy_from_slice(&MAGIC);
    preamble[4] = FORMAT_VERSION;
    preamble[5..].copy_from_slice(&payload_len.to_le_bytes());
    content
        .get_mut(..PREAMBLE_LEN)
        .ok_or(EncodeError::BufferTooSmall)?
        .copy_from_slice(&preamble);
    let crc = CRC.checksum(content);
    rest.get_mut(..4)
        .ok_or(EncodeError::BufferTooSmall)?
        .copy_from_slice(&crc.to_le_bytes());
    Ok(end + 4)
}

/// An upper bound of the encoded size of a library with `values` feature values and `entries`
/// labels.
pub const fn encoded_len_bound(values: usize, entries: usize) -> usize {
    // preamble + CRC + header (<= 3 * (varint + 16 * 4) + small fields) + 3 varints + data
    PREAMBLE_LEN + 4 + 3 * (5 + 4 * MAX_FEATURES) + 32 + 15 + 4 * values + entries
}
