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
//!
//! # Files
//! One concept each, every file importing only the ones listed before it: `error.rs` (what
//! can go wrong), `header.rs` (what a library was built from and for), `frame.rs` (magic,
//! version, length, CRC), `i8_storage.rs` (one byte per value), `payload.rs` (the postcard
//! body), `table.rs` (the validated view the kNN reads), `write.rs` (encoding into a buffer)
//! and, with `std`, `owned.rs` (a library loaded from a file). Everything public is
//! re-exported here.

mod error;
mod frame;
mod header;
mod i8_storage;
#[cfg(any(test, feature = "std"))]
mod owned;
mod payload;
mod table;
mod write;

#[cfg(any(test, feature = "std"))]
pub use error::LoadError;
pub use error::{EncodeError, LibraryError, TableError};
#[cfg(any(test, feature = "std"))]
pub(crate) use frame::CRC;
pub(crate) use frame::checked_frame_of;
pub use frame::{FORMAT_VERSION, MAGIC, PREAMBLE_LEN};
pub use header::{
    DEFAULT_SENSOR_X, LibraryHeader, SENSOR_X_TOLERANCE, Scaling, Storage, StreetRule,
};
pub use write::{encode_into, encoded_len_bound};
// `test` links std too, so the unit tests can use the encoder in a `--no-default-features` run.
pub use i8_storage::{i8_steps, quantize};
#[cfg(any(test, feature = "std"))]
pub use owned::{OwnedLibrary, encode};
pub(crate) use table::Rows;
pub use table::Table;

#[cfg(test)]
mod tests;
