//! [`Table`]: a validated, borrowed library. Decoding checks everything once; afterwards the
//! accessors and the kNN search cannot fail, and the feature array is read in place.

use super::error::{LibraryError, TableError};
use super::frame::checked_frame;
use super::header::{LibraryHeader, Storage, check_header};
use super::payload::{PayloadRef, check_counts};
use crate::config::{DEFAULT_K, K_MAX, MAX_FEATURES};
use crate::features::{FeatureSet, FeatureVector};
use crate::label::WakeLabel;

#[derive(Clone, Copy, Debug)]
pub(crate) enum Rows<'a> {
    /// Native floats (in-memory tables).
    F32(&'a [f32]),
    /// Little-endian f32 bytes, possibly unaligned (decoded files).
    Le(&'a [u8]),
    /// One i8 per feature, `x = center_j + e * step_j` (decoded [`Storage::I8`] files). The
    /// steps travel with the codes, so no reader meets i8 rows without them.
    I8 {
        /// The stored codes, entry-major.
        codes: &'a [u8],
        /// The header's per-feature step (the first `dim` are used).
        step: I8Steps,
    },
}

/// The steps of i8 rows, copied out of the header (a `Copy` array, so [`Rows`] stays `Copy`).
pub(crate) type I8Steps = [f32; MAX_FEATURES];

/// `step` as an [`I8Steps`] (zeros past its end).
fn i8_steps_of(step: &[f32]) -> I8Steps {
    let mut out = [0.0; MAX_FEATURES];
    for (o, s) in out.iter_mut().zip(step) {
        *o = *s;
    }
    out
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Labels<'a> {
    Typed(&'a [WakeLabel]),
    /// Validated label bytes.
    Bytes(&'a [u8]),
}

/// A validated, borrowed library table. Cheap to clone (the header is ~150 bytes).
#[derive(Clone, Debug)]
pub struct Table<'a> {
    pub(super) header: LibraryHeader,
    pub(super) len: usize,
    pub(super) rows: Rows<'a>,
    pub(super) labels: Labels<'a>,
    /// i8 rows stored in ascending order of feature 0's code (see [`Table::first_ascending`]).
    pub(super) first_ascending: bool,
    /// The feature that best tells apart entries with close feature-0 codes (0: none).
    pub(super) gate_feature: u8,
}

/// For i8 rows: whether they ascend in feature 0's code ([`Table::first_ascending`]), and the
/// feature `j > 0` whose scaled differences between neighbouring rows,
/// `sum_i (w_j (e_{i+1,j} - e_{i,j}))^2` with `w_j = scale_j step_j`, are largest (0 if none).
/// In rows ordered by feature 0 that is the feature which varies most among entries with close
/// feature-0 codes: its term rejects most of the entries the ordered search visits (any choice
/// gives the same answer). Float rows: `(false, 0)`, their search does not use the order.
fn search_order(rows: Rows<'_>, header: &LibraryHeader) -> (bool, u8) {
    let Rows::I8 { codes, step } = rows else {
        return (false, 0);
    };
    // At least 1: `chunks_exact(0)` would be a panic path (the scaling was validated for the set).
    let dim = header.feature_set.dim().max(1);
    let mut spread = [0u32; MAX_FEATURES];
    let mut ascending = true;
    let mut rows = codes.chunks_exact(dim);
    let mut last = rows.next();
    for row in rows {
        if let Some(prev) = last {
            for (j, ((s, &a), &b)) in spread.iter_mut().zip(row).zip(prev).enumerate() {
                let d = i32::from(a as i8) - i32::from(b as i8);
                ascending &= j > 0 || d >= 0;
                *s = s.saturating_add((d * d) as u32);
            }
        }
        last = Some(row);
    }
    let mut gate = (0u8, 0.0f32);
    for (j, ((&s, &sc), &st)) in spread
        .iter()
        .zip(&header.scaling.scale)
        .zip(&step)
        .enumerate()
    {
        let w = sc * st;
        let score = w * w * s as f32;
        if j > 0 && score > gate.1 {
            gate = (j as u8, score);
        }
    }
    (ascending, gate.0)
}

/// The stored values as rows of `storage`, f32 values screened for non-finite ones.
fn screened_rows<'a>(features: &'a [u8], storage: &Storage) -> Result<Rows<'a>, LibraryError> {
    match storage {
        Storage::F32 => {
            if let Some(index) = features
                .as_chunks::<4>()
                .0
                .iter()
                .position(|c| !f32::from_le_bytes(*c).is_finite())
            {
                return Err(LibraryError::NonFiniteFeature { index });
            }
            Ok(Rows::Le(features))
        }
        // Every byte is a valid i8 and the steps were checked finite: nothing to screen.
        Storage::I8 { step } => Ok(Rows::I8 {
            codes: features,
            step: i8_steps_of(step),
        }),
    }
}

impl<'a> Table<'a> {
    /// Decodes and validates a library file (see the module docs for the checks). Borrows
    /// `bytes`; allocates nothing.
    pub fn decode(bytes: &'a [u8]) -> Result<Table<'a>, LibraryError> {
        let payload = checked_frame(bytes)?;
        let (p, rest): (PayloadRef<'a>, _) =
            postcard::take_from_bytes(payload).map_err(|_| LibraryError::Malformed)?;
        if !rest.is_empty() {
            return Err(LibraryError::Inconsistent("bytes after the payload"));
        }
        check_header(&p.header)?;
        check_counts(&p)?;
        let rows = screened_rows(p.features, &p.header.storage)?;
        let (first_ascending, gate_feature) = search_order(rows, &p.header);
        Ok(Table {
            len: p.entries as usize,
            rows,
            labels: Labels::Bytes(p.labels),
            first_ascending,
            gate_feature,
            header: p.header,
        })
    }

    /// An in-memory table over entry-major `features` (`labels.len() * dim` values) for
    /// evaluation: any subset of a larger set is just other slices, no encoding. The header's
    /// N/dt/f_max are not checked here (they are when a file is decoded).
    pub fn from_slices(
        header: &LibraryHeader,
        features: &'a [f32],
        labels: &'a [WakeLabel],
    ) -> Result<Table<'a>, TableError> {
        let dim = header.feature_set.dim();
        if !header.scaling.is_valid_for(dim) {
            return Err(TableError::BadScaling { dim });
        }
        if !header.is_valid() {
            return Err(TableError::BadHeader);
        }
        if labels.len().checked_mul(dim) != Some(features.len()) {
            return Err(TableError::LengthMismatch {
                features: features.len(),
                labels: labels.len(),
                dim,
            });
        }
        if u32::try_from(labels.len()).is_err() {
            return Err(TableError::TooManyEntries);
        }
        if let Some(index) = features.iter().position(|x| !x.is_finite()) {
            return Err(TableError::NonFinite { index });
        }
        Ok(Table {
            header: header.clone(),
            len: labels.len(),
            rows: Rows::F32(features),
            labels: Labels::Typed(labels),
            first_ascending: false,
            gate_feature: 0,
        })
    }

    /// The header.
    pub fn header(&self) -> &LibraryHeader {
        &self.header
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there are no entries.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Features per entry.
    pub fn dim(&self) -> usize {
        self.header.feature_set.dim()
    }

    /// The entries' feature set.
    pub fn feature_set(&self) -> FeatureSet {
        self.header.feature_set
    }

    /// The k to use when the caller passes 0: the header's, else [`DEFAULT_K`], at most `K_MAX`.
    pub fn default_k(&self) -> usize {
        let k = if self.header.default_k == 0 {
            DEFAULT_K
        } else {
            self.header.default_k as usize
        };
        k.min(K_MAX)
    }

    /// Label of entry `i`.
    pub fn label(&self, i: usize) -> Option<WakeLabel> {
        match self.labels {
            Labels::Typed(l) => l.get(i).copied(),
            Labels::Bytes(b) => b.get(i).and_then(|&b| WakeLabel::from_u8(b)),
        }
    }

    /// Feature `j` of entry `i`.
    pub fn feature(&self, i: usize, j: usize) -> Option<f32> {
        let dim = self.dim();
        if i >= self.len || j >= dim {
            return None;
        }
        let flat = i * dim + j;
        match self.rows {
            Rows::F32(f) => f.get(flat).copied(),
            Rows::Le(b) => b
                .get(4 * flat..4 * flat + 4)
                .and_then(|c| <[u8; 4]>::try_from(c).ok())
                .map(f32::from_le_bytes),
            Rows::I8 { codes, step } => {
                let e = *codes.get(flat)? as i8;
                Some(self.header.scaling.center.get(j)? + f32::from(e) * step.get(j)?)
            }
        }
    }

    /// Entry `i`'s features and label.
    pub fn entry(&self, i: usize) -> Option<(FeatureVector, WakeLabel)> {
        let label = self.label(i)?;
        let dim = self.dim();
        let mut v = [0.0f32; MAX_FEATURES];
        for (j, x) in v.iter_mut().enumerate().take(dim) {
            *x = self.feature(i, j)?;
        }
        Some((
            FeatureVector::from_slice(self.feature_set(), &v[..dim])?,
            label,
        ))
    }

    /// The first `n` entries (all of them if `n >= len`).
    pub fn prefix(&self, n: usize) -> Table<'a> {
        let n = n.min(self.len);
        let dim = self.dim();
        // `get` instead of slicing: the lengths were validated, the fallbacks are unreachable
        // and keep panic paths out of firmware.
        let rows = match self.rows {
            Rows::F32(f) => Rows::F32(f.get(..n * dim).unwrap_or(f)),
            Rows::Le(b) => Rows::Le(b.get(..4 * n * dim).unwrap_or(b)),
            Rows::I8 { codes, step } => Rows::I8 {
                codes: codes.get(..n * dim).unwrap_or(codes),
                step,
            },
        };
        let labels = match self.labels {
            Labels::Typed(l) => Labels::Typed(l.get(..n).unwrap_or(l)),
            Labels::Bytes(b) => Labels::Bytes(b.get(..n).unwrap_or(b)),
        };
        Table {
            header: self.header.clone(),
            len: n,
            rows,
            labels,
            // A prefix of ascending rows ascends; any gate gives the same answer.
            first_ascending: self.first_ascending,
            gate_feature: self.gate_feature,
        }
    }

    /// Raw rows for the kNN scan.
    pub(crate) fn rows(&self) -> Rows<'a> {
        self.rows
    }

    /// True for i8 rows stored in ascending order of feature 0's code, as the library builder
    /// writes them: the kNN search then starts at the query's place in that order and stops
    /// where feature 0 alone is further than the k-th neighbour (same answer, fewer entries
    /// read). Any other order is searched by a full scan.
    pub fn first_ascending(&self) -> bool {
        self.first_ascending
    }

    /// The feature whose term the ordered search checks before summing an entry's terms.
    pub(crate) fn gate_feature(&self) -> usize {
        usize::from(self.gate_feature)
    }
}
