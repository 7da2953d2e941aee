//! The library table: labelled feature vectors, stored flat, encoded with postcard.
//!
//! # File layout (all little endian)
//! ```text
//! 0..4      magic b"LLWK"
//! 4         format version (FORMAT_VERSION)
//! 5..9      payload length P (u32)
//! 9..9+P    postcard(Payload { header: LibraryHeader, entries: u32,
//!                              features: bytes (entry-major: entry i, feature j at i*dim + j;
//!                                               f32 LE, or one i8 each for Storage::I8),
//!                              labels: bytes (WakeLabel discriminants) })
//! 9+P..+4   CRC-32/ISO-HDLC of bytes 0..9+P
//! ```
//! The fixed preamble lets a reader tell a truncated file ([`LibraryError::Truncated`]) from a
//! corrupted one ([`LibraryError::CrcMismatch`]) and a newer format
//! ([`LibraryError::UnsupportedVersion`]) before it parses anything. CRC-32 detects every
//! single-bit flip, so no flipped file reaches the parser.
//!
//! # Row order
//! Any order is valid and gives the same answers (ties go to the lower index). i8 rows stored in
//! ascending order of feature 0's code, as the library builder writes the field library, are
//! recognized by [`Table::decode`] ([`Table::first_ascending`]) and let the kNN search read only
//! the entries near the query.
//!
//! # Validate once, then infallible
//! [`Table::decode`] and [`Table::from_slices`] check everything (lengths, labels, finiteness,
//! scaling, and that the library was built for this crate's `N`, `dt` and `f_max`); afterwards the
//! accessors and the kNN search cannot fail. Decoding borrows the bytes: the feature array is
//! read in place (from flash on a microcontroller), nothing is copied or allocated.

use serde::ser::SerializeSeq;
use serde::{Deserialize, Serialize};

use crate::config::{DEFAULT_K, DT, DT_TOLERANCE, F_MAX, K_MAX, MAX_FEATURES, WINDOW_LEN};
use crate::features::{FeatureSet, FeatureVector};
use crate::label::{VoteClass, WakeLabel};
use crate::shortest::Shortest;

/// First four bytes of every library file.
pub const MAGIC: [u8; 4] = *b"LLWK";
/// The format version this crate reads and writes (2: the header records the sensor position,
/// the rejection distance, the 2S rule and the row storage; 3: also the per-class smallest
/// envelope variation).
pub const FORMAT_VERSION: u8 = 3;
/// Bytes before the postcard payload: magic, version, payload length.
pub const PREAMBLE_LEN: usize = 9;
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Per-feature standardization: the kNN distance is `sqrt(sum_j (scale_j (q_j - x_j))^2)`.
/// `center` (the library mean) cancels in distances; it is kept so a standardized vector
/// `(x - center) * scale` can be shown or used for rejection of unknown wakes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Per-feature centre (mean over the library for `standardize`, 0 for `identity`).
    pub center: heapless::Vec<f32, MAX_FEATURES>,
    /// Per-feature factor (1/std for `standardize`, 1 for `identity`).
    pub scale: heapless::Vec<f32, MAX_FEATURES>,
}

impl Scaling {
    /// No scaling: raw features (paper mode, conventions §9). `dim` is capped at `MAX_FEATURES`.
    pub fn identity(dim: usize) -> Self {
        let dim = dim.min(MAX_FEATURES);
        let mut center = heapless::Vec::new();
        let mut scale = heapless::Vec::new();
        for _ in 0..dim {
            let _ = center.push(0.0);
            let _ = scale.push(1.0);
        }
        Scaling { center, scale }
    }

    /// Z-score standardization from the entries of a flat, entry-major feature array: centre =
    /// mean, scale = 1/std (population). A feature with zero or non-finite spread gets scale 1.
    /// Returns identity when `dim` is 0, above `MAX_FEATURES`, or `features` is empty.
    pub fn standardize(dim: usize, features: &[f32]) -> Self {
        if dim == 0 || dim > MAX_FEATURES || features.len() < dim {
            return Self::identity(dim);
        }
        let n = features.len() / dim;
        let mut out = Scaling {
            center: heapless::Vec::new(),
            scale: heapless::Vec::new(),
        };
        for j in 0..dim {
            let col = features.chunks_exact(dim).map(|row| row[j] as f64);
            let mean = col.clone().sum::<f64>() / n as f64;
            let var = col.map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
            let std = libm::sqrt(var) as f32;
            let scale = if std.is_finite() && std > 0.0 {
                1.0 / std
            } else {
                1.0
            };
            let center = if mean.is_finite() { mean as f32 } else { 0.0 };
            let _ = out.center.push(center);
            let _ = out.scale.push(if scale.is_finite() { scale } else { 1.0 });
        }
        out
    }

    /// Number of features this scaling covers.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    fn is_valid_for(&self, dim: usize) -> bool {
        self.center.len() == dim
            && self.scale.len() == dim
            && self.center.iter().all(|c| c.is_finite())
            && self.scale.iter().all(|s| s.is_finite() && *s > 0.0)
    }
}

/// How a 2S vote is split into vK and rvK.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StreetRule {
    /// The sign of the skewness of U' (paper mode; see [`crate::classify::sign_rule`]): positive
    /// is vK for a sensor on the wake side away from the nose, negative at the nose
    /// (`positive_is_vk` false), where the tangential direction of the sheet turns round.
    Skewness {
        /// Whether positive skewness means vK at this library's sensor position.
        positive_is_vk: bool,
    },
    /// The passing frequency: a vK street drifts upstream and passes slower than the fluid,
    /// an rvK street faster, so the fitted `mu` below `street_frequency` (`U_inf / L`) is vK
    /// at any distance and sensor position.
    Frequency {
        /// `U_inf / L` of the library's wakes.
        street_frequency: f32,
    },
}

/// How entry rows are stored in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Storage {
    /// Four little-endian bytes per feature.
    F32,
    /// One signed byte `e` per feature: `x = center_j + e * step_j` (the scaling's centre).
    /// A quarter of the flash for a bounded rounding error (at most `step_j / 2`).
    I8 {
        /// Per-feature step, raw feature units.
        step: heapless::Vec<f32, MAX_FEATURES>,
    },
}

/// What a library was built from and for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LibraryHeader {
    /// Feature set of every entry.
    pub feature_set: FeatureSet,
    /// Window length `N` the features were computed with.
    pub window_len: u32,
    /// Sample interval the features were computed with.
    pub dt: f32,
    /// Upper end of the fit band.
    pub f_max: f32,
    /// Recommended k (0: use [`DEFAULT_K`]).
    pub default_k: u8,
    /// Distance scaling.
    pub scaling: Scaling,
    /// Sensor position x/c the entries were simulated at; a window from a sensor elsewhere
    /// sees a different signal (amplitude, and the skewness sign at the nose).
    pub sensor_x: f32,
    /// Nearest-neighbour distance above which a window is answered `unknown` (no wake of this
    /// library); infinity never rejects.
    pub reject_distance: f32,
    /// How a 2S vote becomes vK or rvK.
    pub street_rule: StreetRule,
    /// Row storage in the file.
    pub storage: Storage,
    /// Per vote class (indexed by `VoteClass as usize`): a window voted that class whose
    /// [`crate::features::Extraction::envelope_variation`] is below this is answered `unknown`
    /// (an amplitude steadier than any wake of the class the library holds); 0 never rejects.
    pub min_envelope_variation: [f32; VoteClass::COUNT],
}

impl LibraryHeader {
    /// A header for this crate's `WINDOW_LEN`, `DT`, `F_MAX`, with `default_k = 0`.
    pub fn new(feature_set: FeatureSet, scaling: Scaling) -> Self {
        LibraryHeader {
            feature_set,
            window_len: WINDOW_LEN as u32,
            dt: DT,
            f_max: F_MAX,
            default_k: 0,
            scaling,
            sensor_x: DEFAULT_SENSOR_X,
            reject_distance: f32::INFINITY,
            street_rule: StreetRule::Skewness {
                positive_is_vk: true,
            },
            storage: Storage::F32,
            min_envelope_variation: [0.0; VoteClass::COUNT],
        }
    }

    /// Bytes per stored feature value.
    pub fn value_bytes(&self) -> usize {
        match self.storage {
            Storage::F32 => 4,
            Storage::I8 { .. } => 1,
        }
    }

    fn is_valid(&self) -> bool {
        let dim = self.feature_set.dim();
        let storage_ok = match &self.storage {
            Storage::F32 => true,
            Storage::I8 { step } => {
                step.len() == dim && step.iter().all(|s| s.is_finite() && *s > 0.0)
            }
        };
        let rule_ok = match self.street_rule {
            StreetRule::Skewness { .. } => true,
            StreetRule::Frequency { street_frequency } => {
                street_frequency.is_finite() && street_frequency > 0.0
            }
        };
        self.scaling.is_valid_for(dim)
            && storage_ok
            && rule_ok
            && (0.0..=1.0).contains(&self.sensor_x)
            && self.reject_distance > 0.0
            && self
                .min_envelope_variation
                .iter()
                .all(|m| m.is_finite() && *m >= 0.0)
    }
}

/// The sensor position x/c of the paper's default (mid-chord).
pub const DEFAULT_SENSOR_X: f32 = 0.5;

/// Largest difference between a library's sensor position and the caller's that still counts
/// as the same position (the panel collocation points are further apart than this).
pub const SENSOR_X_TOLERANCE: f32 = 1e-3;

/// A library file could not be decoded. Every variant is specific enough to act on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LibraryError {
    /// The input ends before the length its preamble announces (or before the preamble ends).
    Truncated {
        /// Bytes a complete file needs.
        needed: usize,
        /// Bytes present.
        got: usize,
    },
    /// The input does not start with [`MAGIC`]: not a library file.
    BadMagic,
    /// The file has a format version this crate does not read.
    UnsupportedVersion {
        /// Version in the file.
        found: u8,
        /// Version this crate reads.
        supported: u8,
    },
    /// Bytes follow the CRC.
    TrailingBytes {
        /// How many.
        extra: usize,
    },
    /// The content does not match its checksum (bit flip, partial overwrite).
    CrcMismatch {
        /// CRC stored in the file.
        stored: u32,
        /// CRC of the content.
        computed: u32,
    },
    /// The checksum matches but the postcard payload does not parse (a writer bug).
    Malformed,
    /// The payload parses but its parts disagree (lengths, scaling vs feature set).
    Inconsistent(&'static str),
    /// Label byte `byte` of entry `index` is not a [`WakeLabel`].
    InvalidLabel {
        /// Entry index.
        index: usize,
        /// The byte found.
        byte: u8,
    },
    /// Feature value `index` (flat index) is NaN or infinite.
    NonFiniteFeature {
        /// Flat index into the feature array.
        index: usize,
    },
    /// The library was built for another window length.
    WindowLenMismatch {
        /// This crate's `WINDOW_LEN`.
        expected: u32,
        /// The library's.
        found: u32,
    },
    /// The library was built for another sample interval.
    DtMismatch {
        /// This crate's `DT`.
        expected: f32,
        /// The library's.
        found: f32,
    },
    /// The library was built with another fit band.
    FMaxMismatch {
        /// This crate's `F_MAX`.
        expected: f32,
        /// The library's.
        found: f32,
    },
}

impl core::fmt::Display for LibraryError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use LibraryError::*;
        match self {
            Truncated { needed, got } => {
                write!(
                    f,
                    "library truncated: {got} bytes, a complete file has {needed}"
                )
            }
            BadMagic => f.write_str("not a library file (bad magic)"),
            UnsupportedVersion { found, supported } => {
                write!(
                    f,
                    "library format version {found}, this build reads {supported}"
                )
            }
            TrailingBytes { extra } => write!(f, "{extra} unexpected bytes after the library"),
            CrcMismatch { stored, computed } => write!(
                f,
                "library corrupt: CRC {computed:#010x} does not match stored {stored:#010x}"
            ),
            Malformed => f.write_str("library payload does not parse"),
            Inconsistent(what) => write!(f, "library inconsistent: {what}"),
            InvalidLabel { index, byte } => write!(f, "entry {index} has invalid label {byte}"),
            NonFiniteFeature { index } => write!(f, "feature value {index} is not finite"),
            WindowLenMismatch { expected, found } => {
                write!(
                    f,
                    "library built for N = {found}, this build uses N = {expected}"
                )
            }
            DtMismatch { expected, found } => {
                write!(
                    f,
                    "library built for dt = {}, this build uses dt = {}",
                    Shortest(*found),
                    Shortest(*expected)
                )
            }
            FMaxMismatch { expected, found } => {
                write!(
                    f,
                    "library built for f_max = {}, this build uses f_max = {}",
                    Shortest(*found),
                    Shortest(*expected)
                )
            }
        }
    }
}

impl core::error::Error for LibraryError {}

/// An in-memory table is not usable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableError {
    /// The scaling does not have `dim` finite entries with positive scale.
    BadScaling {
        /// The feature set's dimension.
        dim: usize,
    },
    /// `features.len()` is not `labels.len() * dim`.
    LengthMismatch {
        /// Feature values given.
        features: usize,
        /// Labels given.
        labels: usize,
        /// The feature set's dimension.
        dim: usize,
    },
    /// Feature value `index` is NaN or infinite.
    NonFinite {
        /// Flat index.
        index: usize,
    },
    /// More than `u32::MAX` entries.
    TooManyEntries,
    /// The sensor position is outside [0, 1], the rejection distance not positive, the 2S
    /// rule's frequency not finite and positive, the i8 steps do not fit the feature set, or an
    /// envelope threshold is negative or not finite.
    BadHeader,
}

impl core::fmt::Display for TableError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TableError::BadScaling { dim } => {
                write!(
                    f,
                    "scaling must have {dim} finite entries with positive scale"
                )
            }
            TableError::LengthMismatch {
                features,
                labels,
                dim,
            } => write!(
                f,
                "{features} feature values do not fit {labels} entries of dimension {dim}"
            ),
            TableError::NonFinite { index } => write!(f, "feature value {index} is not finite"),
            TableError::TooManyEntries => f.write_str("more than 2^32 - 1 entries"),
            TableError::BadHeader => {
                f.write_str("sensor position, rejection rule, 2S rule or i8 steps out of range")
            }
        }
    }
}

impl core::error::Error for TableError {}

/// A library could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The table itself is invalid.
    Table(TableError),
    /// The output buffer is too small.
    BufferTooSmall,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EncodeError::Table(_) => f.write_str("cannot encode library"),
            EncodeError::BufferTooSmall => f.write_str("output buffer too small for the library"),
        }
    }
}

impl core::error::Error for EncodeError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            EncodeError::Table(e) => Some(e),
            EncodeError::BufferTooSmall => None,
        }
    }
}

impl From<TableError> for EncodeError {
    fn from(e: TableError) -> Self {
        EncodeError::Table(e)
    }
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Rows<'a> {
    /// Native floats (in-memory tables).
    F32(&'a [f32]),
    /// Little-endian f32 bytes, possibly unaligned (decoded files).
    Le(&'a [u8]),
    /// One i8 per feature, `x = center + e * step` (decoded [`Storage::I8`] files).
    I8(&'a [u8]),
}

#[derive(Clone, Copy, Debug)]
enum Labels<'a> {
    Typed(&'a [WakeLabel]),
    /// Validated label bytes.
    Bytes(&'a [u8]),
}

/// A validated, borrowed library table. Cheap to clone (the header is ~150 bytes).
#[derive(Clone, Debug)]
pub struct Table<'a> {
    header: LibraryHeader,
    len: usize,
    rows: Rows<'a>,
    labels: Labels<'a>,
    /// i8 rows stored in ascending order of feature 0's code (see [`Table::first_ascending`]).
    first_ascending: bool,
    /// The feature that best tells apart entries with close feature-0 codes (0: none).
    gate_feature: u8,
}

/// For i8 rows: whether they ascend in feature 0's code ([`Table::first_ascending`]), and the
/// feature `j > 0` whose scaled differences between neighbouring rows,
/// `sum_i (w_j (e_{i+1,j} - e_{i,j}))^2` with `w_j = scale_j step_j`, are largest (0 if none).
/// In rows ordered by feature 0 that is the feature which varies most among entries with close
/// feature-0 codes: its term rejects most of the entries the ordered search visits (any choice
/// gives the same answer). Float rows: `(false, 0)`, their search does not use the order.
fn search_order(rows: Rows<'_>, header: &LibraryHeader) -> (bool, u8) {
    let (Rows::I8(codes), Storage::I8 { step }) = (rows, &header.storage) else {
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
        .zip(step)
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

#[derive(Deserialize)]
struct PayloadRef<'a> {
    header: LibraryHeader,
    entries: u32,
    #[serde(borrow)]
    features: &'a [u8],
    #[serde(borrow)]
    labels: &'a [u8],
}

/// Field order and encoding must match `PayloadRef`: byte sequences as postcard `bytes`
/// (varint length, raw bytes).
#[derive(Serialize)]
struct PayloadOut<'a> {
    header: &'a LibraryHeader,
    entries: u32,
    features: FeatureBytes<'a>,
    labels: LabelBytes<'a>,
}

/// The features as the header's storage writes them.
enum FeatureBytes<'a> {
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

/// The stored byte of `x` for a feature with `center` and `step`: `round((x - center) / step)`
/// saturated to [-127, 127].
pub fn quantize(x: f32, center: f32, step: f32) -> i8 {
    let e = libm::roundf((x - center) / step);
    if e.is_nan() {
        0
    } else {
        e.clamp(-127.0, 127.0) as i8
    }
}

/// Steps of an [`Storage::I8`] table over entry-major `features`: the largest deviation of each
/// feature from `center`, over 127, so no entry saturates.
pub fn i8_steps(features: &[f32], center: &[f32]) -> heapless::Vec<f32, MAX_FEATURES> {
    let dim = center.len();
    let mut step: heapless::Vec<f32, MAX_FEATURES> = heapless::Vec::new();
    for (j, &c) in center.iter().enumerate().take(MAX_FEATURES) {
        let spread = features
            .chunks_exact(dim.max(1))
            .map(|row| libm::fabsf(row.get(j).copied().unwrap_or(c) - c))
            .fold(0.0f32, f32::max);
        let s = spread / 127.0;
        let _ = step.push(if s.is_finite() && s > 0.0 { s } else { 1.0 });
    }
    step
}
struct LabelBytes<'a>(&'a [WakeLabel]);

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

fn check_window(header: &LibraryHeader) -> Result<(), LibraryError> {
    if header.window_len != WINDOW_LEN as u32 {
        return Err(LibraryError::WindowLenMismatch {
            expected: WINDOW_LEN as u32,
            found: header.window_len,
        });
    }
    if header.dt.is_nan() || (header.dt - DT).abs() > DT_TOLERANCE * DT {
        return Err(LibraryError::DtMismatch {
            expected: DT,
            found: header.dt,
        });
    }
    if header.f_max.is_nan() || (header.f_max - F_MAX).abs() > 1e-6 * F_MAX {
        return Err(LibraryError::FMaxMismatch {
            expected: F_MAX,
            found: header.f_max,
        });
    }
    Ok(())
}

/// The payload of a library file whose magic, version, length and CRC are right.
fn checked_frame(bytes: &[u8]) -> Result<&[u8], LibraryError> {
    let got = bytes.len();
    let magic_len = got.min(MAGIC.len());
    if bytes[..magic_len] != MAGIC[..magic_len] {
        return Err(LibraryError::BadMagic);
    }
    if got < PREAMBLE_LEN {
        return Err(LibraryError::Truncated {
            needed: PREAMBLE_LEN,
            got,
        });
    }
    if bytes[4] != FORMAT_VERSION {
        return Err(LibraryError::UnsupportedVersion {
            found: bytes[4],
            supported: FORMAT_VERSION,
        });
    }
    let payload_len = u32::from_le_bytes([bytes[5], bytes[6], bytes[7], bytes[8]]) as usize;
    let needed = PREAMBLE_LEN.saturating_add(payload_len).saturating_add(4);
    if got < needed {
        return Err(LibraryError::Truncated { needed, got });
    }
    if got > needed {
        return Err(LibraryError::TrailingBytes {
            extra: got - needed,
        });
    }
    let (content, crc_bytes) = bytes.split_at(needed - 4);
    let stored = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
    let computed = CRC.checksum(content);
    if stored != computed {
        return Err(LibraryError::CrcMismatch { stored, computed });
    }
    Ok(&content[PREAMBLE_LEN..])
}

/// The header fits this build's window and its own feature set, and its rules are in range.
fn check_header(header: &LibraryHeader) -> Result<(), LibraryError> {
    check_window(header)?;
    if !header.scaling.is_valid_for(header.feature_set.dim()) {
        return Err(LibraryError::Inconsistent(
            "scaling does not match the feature set",
        ));
    }
    if !header.is_valid() {
        return Err(LibraryError::Inconsistent(
            "sensor position, rejection rule, 2S rule or storage out of range",
        ));
    }
    Ok(())
}

/// As many labels as entries, `entries x dim` stored values, and every label a known one.
fn check_counts(p: &PayloadRef<'_>) -> Result<(), LibraryError> {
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
        Storage::I8 { .. } => Ok(Rows::I8(features)),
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
            Rows::I8(b) => {
                let Storage::I8 { step } = &self.header.storage else {
                    return None;
                };
                let e = *b.get(flat)? as i8;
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
            Rows::I8(b) => Rows::I8(b.get(..n * dim).unwrap_or(b)),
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
fn write_payload(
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

#[cfg(any(test, feature = "std"))]
pub use owned::{LoadError, OwnedLibrary, encode};

// `test` links std too, so the unit tests can use the encoder in a `--no-default-features` run.
#[cfg(any(test, feature = "std"))]
mod owned {
    use super::*;
    use std::path::{Path, PathBuf};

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

    /// A library file could not be loaded.
    #[derive(Debug)]
    pub enum LoadError {
        /// Reading the file failed.
        Io {
            /// The file.
            path: PathBuf,
            /// The cause.
            source: std::io::Error,
        },
        /// The bytes are not a valid library.
        Library {
            /// The file.
            path: PathBuf,
            /// The cause.
            source: LibraryError,
        },
    }

    impl core::fmt::Display for LoadError {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            match self {
                LoadError::Io { path, .. } => write!(f, "cannot read {}", path.display()),
                LoadError::Library { path, .. } => {
                    write!(f, "{} is not a usable library", path.display())
                }
            }
        }
    }

    impl std::error::Error for LoadError {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            match self {
                LoadError::Io { source, .. } => Some(source),
                LoadError::Library { source, .. } => Some(source),
            }
        }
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
        I8(Vec<u8>),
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
                Rows::I8(bytes) => OwnedRows::I8(bytes.to_vec()),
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
                    OwnedRows::I8(b) => Rows::I8(b),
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
                OwnedRows::I8(_) => dequantized(&self.table()),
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
                OwnedRows::I8(b) => {
                    let mut out = vec![0u8; encoded_len_bound(b.len(), self.labels.len())];
                    let written = write_payload(
                        &self.header,
                        FeatureBytes::StoredI8(b),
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A library read from a file must classify exactly like the same bytes decoded in place
    /// (embedded, or on the MCU): the i8 field library stays i8 in an `OwnedLibrary`.
    #[test]
    fn an_owned_i8_library_keeps_the_in_place_arithmetic() {
        let bytes = crate::default_library::FIELD;
        let in_place = Table::decode(bytes).unwrap();
        assert!(matches!(in_place.rows(), Rows::I8(_)));
        let owned = OwnedLibrary::from_bytes(bytes).unwrap();
        assert_eq!(owned.encode(), bytes);
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let dim = in_place.dim();
        for _ in 0..200 {
            let i = rng.random_range(0..in_place.len());
            // Queries near library entries, where the nearest distance is small and its last
            // bits are what a second arithmetic would change.
            let query: Vec<f32> = (0..dim)
                .map(|j| in_place.feature(i, j).unwrap() * (1.0 + rng.random_range(-0.05..0.05)))
                .collect();
            let a = crate::knn::nearest(&in_place, &query, 3).unwrap();
            let b = crate::knn::nearest(&owned.table(), &query, 3).unwrap();
            for (x, y) in a.iter().zip(b.iter()) {
                assert_eq!(
                    (x.index, x.distance.to_bits()),
                    (y.index, y.distance.to_bits())
                );
            }
        }
    }

    fn small() -> (LibraryHeader, Vec<f32>, Vec<WakeLabel>) {
        let labels: Vec<WakeLabel> = (0..5).map(|i| WakeLabel::ALL[i % 5]).collect();
        let features: Vec<f32> = (0..15).map(|i| 0.1 * i as f32 + 0.05).collect();
        let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
        (header, features, labels)
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let (h, f, l) = small();
        let bytes = encode(&h, &f, &l).unwrap();
        let t = Table::decode(&bytes).unwrap();
        assert_eq!(t.header(), &h);
        assert_eq!(t.len(), 5);
        for i in 0..5 {
            assert_eq!(t.label(i), Some(l[i]));
            for j in 0..3 {
                assert_eq!(t.feature(i, j).unwrap().to_bits(), f[i * 3 + j].to_bits());
            }
        }
        assert_eq!(t.label(5), None);
        assert_eq!(t.feature(0, 3), None);
        let owned = OwnedLibrary::from_bytes(&bytes).unwrap();
        assert_eq!(owned.encode(), bytes);
        assert_eq!(t.prefix(2).len(), 2);
        assert_eq!(t.prefix(2).entry(1).unwrap().1, l[1]);
        // Standardized enhanced header with odd values round-trips too.
        let dim = FeatureSet::Enhanced.dim();
        let fe: Vec<f32> = (0..dim * 3).map(|i| (i as f32).sin() * 1e3).collect();
        let le = [WakeLabel::O2, WakeLabel::E1, WakeLabel::Rvk];
        let he = LibraryHeader {
            default_k: 7,
            ..LibraryHeader::new(FeatureSet::Enhanced, Scaling::standardize(dim, &fe))
        };
        let b = encode(&he, &fe, &le).unwrap();
        let te = Table::decode(&b).unwrap();
        assert_eq!(te.header(), &he);
        assert_eq!(te.default_k(), 7);
        assert_eq!(OwnedLibrary::from_bytes(&b).unwrap().features(), fe);
    }

    #[test]
    fn every_truncation_is_an_error() {
        let (h, f, l) = small();
        let bytes = encode(&h, &f, &l).unwrap();
        for n in 0..bytes.len() {
            let err = Table::decode(&bytes[..n]).unwrap_err();
            assert!(
                matches!(err, LibraryError::Truncated { .. }),
                "len {n}: {err:?}"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(
            Table::decode(&longer).unwrap_err(),
            LibraryError::TrailingBytes { extra: 1 }
        );
    }

    #[test]
    fn every_single_bit_flip_is_an_error() {
        let (h, f, l) = small();
        let bytes = encode(&h, &f, &l).unwrap();
        let mut flipped = bytes.clone();
        for i in 0..bytes.len() * 8 {
            flipped[i / 8] ^= 1 << (i % 8);
            assert!(Table::decode(&flipped).is_err(), "bit {i}");
            flipped[i / 8] ^= 1 << (i % 8);
        }
        assert!(Table::decode(&flipped).is_ok());
    }

    /// Re-seals modified content with a valid CRC, to reach the checks behind the CRC.
    fn reseal(mut content: Vec<u8>) -> Vec<u8> {
        let len = (content.len() - PREAMBLE_LEN) as u32;
        content[5..9].copy_from_slice(&len.to_le_bytes());
        let crc = CRC.checksum(&content);
        content.extend_from_slice(&crc.to_le_bytes());
        content
    }

    #[test]
    fn i8_storage_round_trips_within_half_a_step_and_headers_are_checked() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let dim = FeatureSet::Field.dim();
        let f: Vec<f32> = (0..40 * dim).map(|_| rng.random_range(-3.0..5.0)).collect();
        let l: Vec<WakeLabel> = (0..40).map(|i| WakeLabel::ALL[i % 5]).collect();
        let mut h = LibraryHeader::new(FeatureSet::Field, Scaling::standardize(dim, &f));
        h.storage = Storage::I8 {
            step: i8_steps(&f, &h.scaling.center),
        };
        h.sensor_x = 0.2;
        h.reject_distance = 3.5;
        let bytes = encode(&h, &f, &l).unwrap();
        let t = Table::decode(&bytes).unwrap();
        assert_eq!(t.header(), &h);
        // One byte per value: 40 x dim bytes of rows instead of 4 x that.
        let f32_len = {
            let mut h32 = h.clone();
            h32.storage = Storage::F32;
            encode(&h32, &f, &l).unwrap().len()
        };
        // 3 bytes saved per value, less the steps in the header.
        assert!(f32_len - bytes.len() >= 3 * 40 * dim - 4 * dim - 4);
        let Storage::I8 { step } = &h.storage else {
            unreachable!()
        };
        for i in 0..40 {
            for j in 0..dim {
                let err = (t.feature(i, j).unwrap() - f[i * dim + j]).abs();
                assert!(
                    err <= 0.5 * step[j] * 1.0001,
                    "entry {i} feature {j}: {err}"
                );
            }
        }
        // Out-of-range header fields are refused at encode time, by their own error.
        for bad in [
            LibraryHeader {
                sensor_x: 1.5,
                ..h.clone()
            },
            LibraryHeader {
                reject_distance: 0.0,
                ..h.clone()
            },
            LibraryHeader {
                reject_distance: f32::NAN,
                ..h.clone()
            },
            LibraryHeader {
                street_rule: StreetRule::Frequency {
                    street_frequency: -1.0,
                },
                ..h.clone()
            },
            LibraryHeader {
                storage: Storage::I8 {
                    step: heapless::Vec::new(),
                },
                ..h.clone()
            },
            LibraryHeader {
                min_envelope_variation: [0.0, f32::NAN, 0.0, 0.0],
                ..h.clone()
            },
            LibraryHeader {
                min_envelope_variation: [0.0, 0.0, -0.01, 0.0],
                ..h.clone()
            },
        ] {
            assert_eq!(
                encode(&bad, &f, &l).unwrap_err(),
                EncodeError::Table(TableError::BadHeader),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn specific_errors() {
        let (h, f, l) = small();
        let bytes = encode(&h, &f, &l).unwrap();
        let mut v = bytes.clone();
        // Version-1 and version-2 files (no sensor position, no envelope thresholds in their
        // headers) are refused with the versions named, not misread.
        for old in [1u8, 2] {
            v[4] = old;
            let e = Table::decode(&v).unwrap_err();
            assert_eq!(
                e,
                LibraryError::UnsupportedVersion {
                    found: old,
                    supported: 3
                }
            );
            assert_eq!(
                e.to_string(),
                format!("library format version {old}, this build reads 3")
            );
        }
        v = bytes.clone();
        v[0] = b'X';
        assert_eq!(Table::decode(&v).unwrap_err(), LibraryError::BadMagic);
        v = bytes.clone();
        v[20] ^= 0x10;
        assert!(matches!(
            Table::decode(&v).unwrap_err(),
            LibraryError::CrcMismatch { .. }
        ));

        let other = |h: LibraryHeader| encode(&h, &f, &l).unwrap();
        let e = Table::decode(&other(LibraryHeader {
            window_len: 2048,
            ..h.clone()
        }))
        .unwrap_err();
        assert_eq!(
            e,
            LibraryError::WindowLenMismatch {
                expected: 4096,
                found: 2048
            }
        );
        let e = Table::decode(&other(LibraryHeader {
            dt: 0.02,
            ..h.clone()
        }))
        .unwrap_err();
        assert_eq!(
            e,
            LibraryError::DtMismatch {
                expected: DT,
                found: 0.02
            }
        );
        let e = Table::decode(&other(LibraryHeader {
            f_max: 4.0,
            ..h.clone()
        }))
        .unwrap_err();
        assert_eq!(
            e,
            LibraryError::FMaxMismatch {
                expected: F_MAX,
                found: 4.0
            }
        );

        // Behind the CRC: a bad label byte and a NaN feature.
        let content = bytes[..bytes.len() - 4].to_vec();
        let mut bad_label = content.clone();
        let last = bad_label.len() - 1;
        bad_label[last] = 9;
        assert_eq!(
            Table::decode(&reseal(bad_label)).unwrap_err(),
            LibraryError::InvalidLabel { index: 4, byte: 9 }
        );
        let mut bad_float = content.clone();
        let start = bad_float.len() - 5 - 1 - 60;
        bad_float[start..start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(
            Table::decode(&reseal(bad_float)).unwrap_err(),
            LibraryError::NonFiniteFeature { index: 0 }
        );
        let mut junk = content.clone();
        junk.push(0);
        assert!(matches!(
            Table::decode(&reseal(junk)).unwrap_err(),
            LibraryError::Inconsistent(_)
        ));
        let mut garbage = content[..PREAMBLE_LEN].to_vec();
        garbage.extend_from_slice(&[0xff; 8]);
        assert_eq!(
            Table::decode(&reseal(garbage)).unwrap_err(),
            LibraryError::Malformed
        );
    }

    #[test]
    fn invalid_tables_are_rejected() {
        let (h, f, l) = small();
        assert_eq!(
            Table::from_slices(&h, &f[..14], &l).unwrap_err(),
            TableError::LengthMismatch {
                features: 14,
                labels: 5,
                dim: 3
            }
        );
        let mut nan = f.clone();
        nan[7] = f32::INFINITY;
        assert_eq!(
            Table::from_slices(&h, &nan, &l).unwrap_err(),
            TableError::NonFinite { index: 7 }
        );
        let bad = LibraryHeader::new(FeatureSet::Enhanced, Scaling::identity(3));
        assert_eq!(
            Table::from_slices(&bad, &f, &l).unwrap_err(),
            TableError::BadScaling {
                dim: FeatureSet::Enhanced.dim()
            }
        );
        let mut small_buf = [0u8; 20];
        assert_eq!(
            encode_into(&h, &f, &l, &mut small_buf),
            Err(EncodeError::BufferTooSmall)
        );
        let empty = encode(&h, &[], &[]).unwrap();
        assert!(Table::decode(&empty).unwrap().is_empty());
    }

    #[test]
    fn standardize_gives_zero_mean_unit_spread() {
        let f = [1.0f32, 10.0, 3.0, 10.0, 5.0, 10.0];
        let s = Scaling::standardize(2, &f);
        assert_eq!(s.center.as_slice(), &[3.0, 10.0]);
        assert!((s.scale[0] - 1.0 / (8.0f32 / 3.0).sqrt()).abs() < 1e-6);
        assert_eq!(s.scale[1], 1.0, "zero spread keeps scale 1");
    }
}
