//! The errors of decoding, building and encoding a library, and (with `std`) loading one.
//! Each says what went wrong in its own part; a wrapped cause is its `source()`.

use crate::shortest::Shortest;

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
    /// The input does not start with [`MAGIC`](super::MAGIC): not a library file.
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
    /// Label byte `byte` of entry `index` is not a [`WakeLabel`](crate::label::WakeLabel).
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

#[cfg(any(test, feature = "std"))]
use std::path::PathBuf;

/// A library file could not be loaded.
#[cfg(any(test, feature = "std"))]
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

#[cfg(any(test, feature = "std"))]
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

#[cfg(any(test, feature = "std"))]
impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LoadError::Io { source, .. } => Some(source),
            LoadError::Library { source, .. } => Some(source),
        }
    }
}
