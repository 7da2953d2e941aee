//! The array library file: the single-sensor frame (magic, version, length, CRC-32; see
//! [`crate::library`]) with format version [`ARRAY_FORMAT_VERSION`] around
//! `postcard(ArrayPayload { header: ArrayHeader, entries: u32,
//!                          codes: bytes (entry-major i8, `header.dim()` per entry),
//!                          targets: bytes (TARGET_BYTES per entry),
//!                          models: 3 x bytes (h, yaw, strength: empty or dim + 1 f32 LE),
//!                          label_models: 2 x bytes (h, strength: empty or, label by label,
//!                                        label_model_len f32 LE),
//!                          regime_model: bytes (empty or the trained regime model,
//!                                        [`super::model`], f32 LE) })`.
//! With a regime model the label and its confidence are the model's; the entries serve the
//! estimates.
//! The linear and per-label models are byte sections rather than header fields so that they
//! are read in place too: a header is deserialized onto the stack (and postcard copies it).
//! Decoding validates everything once and borrows the bytes (read in place from flash).
//!
//! The rows are i8 codes of the standardized features, `e_j = round((x_j - center_j) scale_j
//! / code_step)`, one step for every feature: a quarter of the f32 rows' flash, and the kNN's
//! distances are integer sums of squares (see [`super::knn`]). The step is chosen at encoding
//! so that at most [`SATURATED_FRACTION`] of the stored values saturate at +-127 (a few far
//! outliers would otherwise coarsen every feature's step).

use serde::Deserialize;
#[cfg(any(test, feature = "std"))]
use serde::Serialize;

use super::header::{
    ArrayHeader, ArrayTarget, TARGET_BYTES, label_model_len, label_model_value, linear_model_value,
};
use super::model::RegimeModel;
use crate::label::WakeLabel;
use crate::library::{LibraryError, checked_frame_of};

/// The format version of array libraries (single-sensor libraries are
/// [`crate::library::FORMAT_VERSION`]; 10: a trained regime model beside the entries of 9,
/// which had per-label estimate models and log-scale interval widths beside the i8 rows of
/// 8; 7 stored f32 rows).
pub const ARRAY_FORMAT_VERSION: u8 = 10;

/// Largest fraction of the stored values whose code saturates at +-127.
pub const SATURATED_FRACTION: f64 = 1e-4;

#[derive(Deserialize)]
struct PayloadRef<'a> {
    header: ArrayHeader,
    entries: u32,
    #[serde(borrow)]
    codes: &'a [u8],
    #[serde(borrow)]
    targets: &'a [u8],
    #[serde(borrow)]
    models: [&'a [u8]; 3],
    #[serde(borrow)]
    label_models: [&'a [u8]; 2],
    #[serde(borrow)]
    regime_model: &'a [u8],
}

/// A validated array library, borrowing its file's bytes.
#[derive(Clone, Debug)]
pub struct ArrayTable<'a> {
    header: ArrayHeader,
    len: usize,
    codes: &'a [u8],
    targets: &'a [u8],
    models: [&'a [u8]; 3],
    label_models: [&'a [u8]; 2],
    regime_model: Option<RegimeModel<'a>>,
}

/// Whether `m` is empty or `len` finite f32 LE.
fn finite_f32s(m: &[u8], len: usize) -> bool {
    (m.is_empty() || m.len() == 4 * len)
        && m.chunks_exact(4)
            .all(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]).is_finite())
}

fn f32_at(bytes: &[u8], i: usize) -> Option<f32> {
    let b = bytes.get(4 * i..4 * i + 4)?;
    Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

impl<'a> ArrayTable<'a> {
    /// Checks and reads an array library file.
    pub fn decode(bytes: &'a [u8]) -> Result<Self, LibraryError> {
        let mut out = None;
        Self::decode_into(bytes, &mut out)?;
        out.ok_or(LibraryError::Malformed)
    }

    /// [`ArrayTable::decode`] into `out` (left as it was on an error): the table (1.4 KiB) is
    /// written where it will live, not returned through the stack, which a microcontroller
    /// keeps small.
    pub fn decode_into(bytes: &'a [u8], out: &mut Option<Self>) -> Result<(), LibraryError> {
        let payload = checked_frame_of(bytes, ARRAY_FORMAT_VERSION)?;
        let p: PayloadRef<'a> =
            postcard::from_bytes(payload).map_err(|_| LibraryError::Malformed)?;
        p.header.check()?;
        let len = p.entries as usize;
        let dim = p.header.dim();
        if len == 0 {
            return Err(LibraryError::Inconsistent("array library has no entries"));
        }
        if len.checked_mul(dim) != Some(p.codes.len()) {
            return Err(LibraryError::Inconsistent(
                "feature array length differs from entries x dim",
            ));
        }
        if len.checked_mul(TARGET_BYTES) != Some(p.targets.len()) {
            return Err(LibraryError::Inconsistent(
                "target array length differs from entries",
            ));
        }
        if let Some(index) = p
            .targets
            .chunks_exact(TARGET_BYTES)
            .position(|b| ArrayTarget::from_bytes(b).is_none())
        {
            return Err(LibraryError::InvalidLabel {
                index,
                byte: p.targets.get(index * TARGET_BYTES).copied().unwrap_or(0),
            });
        }
        let label_len = WakeLabel::ALL.len() * label_model_len(p.header.channels.len());
        let models_ok = p.models.iter().all(|m| finite_f32s(m, dim + 1))
            && p.label_models.iter().all(|m| finite_f32s(m, label_len));
        if !models_ok {
            return Err(LibraryError::Inconsistent(
                "array estimate models of the wrong length or not finite",
            ));
        }
        let dim_hidden = (dim, usize::from(p.header.model_hidden));
        let regime_model = RegimeModel::new(p.regime_model, dim_hidden.0, dim_hidden.1);
        if !p.regime_model.is_empty() && regime_model.is_none() {
            return Err(LibraryError::Inconsistent(
                "array regime model of the wrong length or not finite",
            ));
        }
        *out = Some(ArrayTable {
            header: p.header,
            len,
            codes: p.codes,
            targets: p.targets,
            models: p.models,
            label_models: p.label_models,
            regime_model,
        });
        Ok(())
    }

    /// Estimate `e` (0 h, 1 yaw, 2 strength) of `values` by the library's linear model
    /// ([`linear_model_value`]; the yaw in the mirror frame), read in place; `None` without
    /// one (then the neighbours' median stands) or with a feature missing.
    pub fn linear(&self, e: usize, values: &[f32], valid: &[bool]) -> Option<f32> {
        let model = *self.models.get(e)?;
        linear_model_value(|i| f32_at(model, i), self.header.dim(), values, valid)
    }

    /// Estimate `e` (0 h, 1 strength) of `values` by the library's per-label model of
    /// `label` ([`label_model_value`]), read in place; `None` without one or with a feature
    /// missing.
    pub fn label_estimate(
        &self,
        e: usize,
        label: WakeLabel,
        values: &[f32],
        valid: &[bool],
    ) -> Option<f32> {
        let models = *self.label_models.get(e)?;
        let c = self.header.channels.len();
        let start = label as usize * label_model_len(c);
        label_model_value(|i| f32_at(models, start + i), c, values, valid)
    }

    /// The trained regime model, when the library has one.
    pub fn regime_model(&self) -> Option<RegimeModel<'a>> {
        self.regime_model
    }

    /// The header.
    pub fn header(&self) -> &ArrayHeader {
        &self.header
    }

    /// Entries.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false (a decoded table has entries).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Every entry's codes, entry-major (`dim` bytes each, each an i8).
    pub(super) fn codes(&self) -> &'a [u8] {
        self.codes
    }

    /// The stored codes of entry `i` (`dim` bytes, each an i8).
    pub(super) fn row_codes(&self, i: usize) -> &'a [u8] {
        let n = self.header.dim();
        self.codes.get(i * n..(i + 1) * n).unwrap_or(&[])
    }

    /// Feature `j` of entry `i` as stored, `center_j + e_ij code_step / scale_j` (0 outside
    /// the table).
    pub fn feature(&self, i: usize, j: usize) -> f32 {
        let h = &self.header;
        match (self.row_codes(i).get(j), h.center.get(j), h.scale.get(j)) {
            (Some(&e), Some(&c), Some(&s)) => c + f32::from(e as i8) * (h.code_step / s),
            _ => 0.0,
        }
    }

    /// The truth of entry `i` (validated at decoding; `None` outside the table).
    pub fn target(&self, i: usize) -> Option<ArrayTarget> {
        self.targets
            .get(i * TARGET_BYTES..(i + 1) * TARGET_BYTES)
            .and_then(ArrayTarget::from_bytes)
    }
}

#[cfg(any(test, feature = "std"))]
#[derive(Serialize)]
struct PayloadOut<'a> {
    header: &'a ArrayHeader,
    entries: u32,
    codes: serde_bytes_like::Bytes<'a>,
    targets: serde_bytes_like::Bytes<'a>,
    models: [serde_bytes_like::Bytes<'a>; 3],
    label_models: [serde_bytes_like::Bytes<'a>; 2],
    regime_model: serde_bytes_like::Bytes<'a>,
}

#[cfg(any(test, feature = "std"))]
mod serde_bytes_like {
    use serde::ser::SerializeSeq;

    /// A byte sequence written as postcard `bytes` (varint length, raw bytes), the form
    /// `&[u8]` is read back in.
    pub(super) struct Bytes<'a>(pub(super) &'a [u8]);

    impl serde::Serialize for Bytes<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut seq = s.serialize_seq(Some(self.0.len()))?;
            for b in self.0 {
                seq.serialize_element(b)?;
            }
            seq.end()
        }
    }
}

/// The code step of `features` (entry-major, `header.dim()` per entry) standardized by
/// `header`: the [`SATURATED_FRACTION`] upper quantile of `|x_j - center_j| scale_j` over
/// every stored value, over 127 (1 for an empty or constant table).
#[cfg(any(test, feature = "std"))]
pub fn code_step(header: &ArrayHeader, features: &[f32]) -> f32 {
    let dim = header.dim().max(1);
    let mut z: Vec<f32> = features
        .chunks_exact(dim)
        .flat_map(|row| {
            row.iter()
                .zip(header.center.iter().zip(&header.scale))
                .map(|(&x, (&c, &s))| ((x - c) * s).abs())
        })
        .collect();
    z.sort_by(f32::total_cmp);
    let at = ((z.len().saturating_sub(1)) as f64 * (1.0 - SATURATED_FRACTION)).ceil() as usize;
    let step = z.get(at).copied().unwrap_or(0.0) / 127.0;
    if step.is_finite() && step > 0.0 {
        step
    } else {
        1.0
    }
}

/// Encodes an array library: `features` entry-major (`header.dim()` per entry), one target
/// per entry, as i8 codes with the step [`code_step`] chooses (`header.code_step` is not
/// read: the file's is). The result is checked by decoding it, so what is written is what
/// is read.
#[cfg(any(test, feature = "std"))]
pub fn encode_array(
    header: &ArrayHeader,
    features: &[f32],
    targets: &[ArrayTarget],
) -> Result<Vec<u8>, LibraryError> {
    encode_array_with_models(header, features, targets, [&[]; 3], [&[]; 2])
}

/// [`encode_array`] with linear models of h, yaw and strength (each empty, or `dim + 1`
/// coefficients, [`linear_model_value`]) and per-label models of h and of the strength (each
/// empty, or label by label [`label_model_len`] coefficients).
#[cfg(any(test, feature = "std"))]
pub fn encode_array_with_models(
    header: &ArrayHeader,
    features: &[f32],
    targets: &[ArrayTarget],
    models: [&[f32]; 3],
    label_models: [&[f32]; 2],
) -> Result<Vec<u8>, LibraryError> {
    encode_array_full(header, features, targets, models, label_models, &[])
}

/// [`encode_array_with_models`] with a trained regime model (empty, or
/// [`super::model::model_len`] f32s for `header.dim()` and `header.model_hidden`).
#[cfg(any(test, feature = "std"))]
pub fn encode_array_full(
    header: &ArrayHeader,
    features: &[f32],
    targets: &[ArrayTarget],
    models: [&[f32]; 3],
    label_models: [&[f32]; 2],
    regime_model: &[f32],
) -> Result<Vec<u8>, LibraryError> {
    if let Some(index) = features.iter().position(|x| !x.is_finite()) {
        return Err(LibraryError::NonFiniteFeature { index });
    }
    let mut header = header.clone();
    header.code_step = code_step(&header, features);
    let dim = header.dim().max(1);
    let codes: Vec<u8> = features
        .chunks_exact(dim)
        .flat_map(|row| {
            row.iter()
                .zip(header.center.iter().zip(&header.scale))
                .map(|(&x, (&c, &s))| {
                    crate::library::quantize((x - c) * s, 0.0, header.code_step) as u8
                })
                .collect::<Vec<u8>>()
        })
        .collect();
    if codes.len() != features.len() {
        return Err(LibraryError::Inconsistent(
            "feature array length differs from entries x dim",
        ));
    }
    let le = |m: &[f32]| -> Vec<u8> { m.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let linear_bytes: [Vec<u8>; 3] = models.map(le);
    let model_bytes: [Vec<u8>; 2] = label_models.map(le);
    let regime_bytes = le(regime_model);
    let target_bytes: Vec<u8> = targets.iter().flat_map(|t| t.to_bytes()).collect();
    let payload = PayloadOut {
        header: &header,
        entries: u32::try_from(targets.len())
            .map_err(|_| LibraryError::Inconsistent("too many entries"))?,
        codes: serde_bytes_like::Bytes(&codes),
        targets: serde_bytes_like::Bytes(&target_bytes),
        models: [
            serde_bytes_like::Bytes(&linear_bytes[0]),
            serde_bytes_like::Bytes(&linear_bytes[1]),
            serde_bytes_like::Bytes(&linear_bytes[2]),
        ],
        label_models: [
            serde_bytes_like::Bytes(&model_bytes[0]),
            serde_bytes_like::Bytes(&model_bytes[1]),
        ],
        regime_model: serde_bytes_like::Bytes(&regime_bytes),
    };
    // Header (< 2 KiB: 10 names, 2 x 49 floats), varints and the byte arrays.
    let arrays = codes.len()
        + target_bytes.len()
        + linear_bytes
            .iter()
            .chain(&model_bytes)
            .chain([&regime_bytes])
            .map(Vec::len)
            .sum::<usize>();
    let mut buf = vec![0u8; arrays + 4096];
    let body = postcard::to_slice(&payload, &mut buf).map_err(|_| LibraryError::Malformed)?;
    let len = u32::try_from(body.len()).map_err(|_| LibraryError::Malformed)?;
    let mut out = Vec::with_capacity(body.len() + 13);
    out.extend_from_slice(&crate::library::MAGIC);
    out.push(ARRAY_FORMAT_VERSION);
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(body);
    let crc = crate::library::CRC.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    ArrayTable::decode(&out)?;
    Ok(out)
}
