//! The committed array library for the default lateral line, embedded (built by
//! `sim-publisher build-library --mode array`, see docs/results.md).

use super::table::ArrayTable;
use crate::library::LibraryError;

/// The lateral line's array library file.
pub static LATERAL_LINE: &[u8] = include_bytes!("../../data/array/lateral_line.lib");

/// The lateral line's array library, decoded.
pub fn lateral_line() -> Result<ArrayTable<'static>, LibraryError> {
    ArrayTable::decode(LATERAL_LINE)
}
