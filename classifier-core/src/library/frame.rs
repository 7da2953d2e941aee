//! The frame around the postcard payload: magic, format version, payload length, and the
//! CRC-32 that guards all of it (see the layout in [`super`]).

use super::error::LibraryError;

/// First four bytes of every library file.
pub const MAGIC: [u8; 4] = *b"LLWK";
/// The format version this crate reads and writes (2: the header records the sensor position,
/// the rejection distance, the 2S rule and the row storage; 3: also the per-class smallest
/// envelope variation).
pub const FORMAT_VERSION: u8 = 3;
/// Bytes before the postcard payload: magic, version, payload length.
pub const PREAMBLE_LEN: usize = 9;
/// Bit by bit, without crc's 1 KiB lookup table: a library is checked once, when it is loaded,
/// so eight shift-and-xor steps a byte instead of one lookup cost only start-up time, while the
/// table would hold 1.5% of a 64 KiB flash for good. Same checksum.
pub(crate) const CRC: crc::Crc<u32, crc::NoTable> =
    crc::Crc::<u32, crc::NoTable>::new(&crc::CRC_32_ISO_HDLC);

/// The payload of a library file whose magic, version, length and CRC are right.
pub(super) fn checked_frame(bytes: &[u8]) -> Result<&[u8], LibraryError> {
    checked_frame_of(bytes, FORMAT_VERSION)
}

/// [`checked_frame`] for a file of format `version` (the array library's frame is the same;
/// see [`crate::array`]).
pub(crate) fn checked_frame_of(bytes: &[u8], version: u8) -> Result<&[u8], LibraryError> {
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
    if bytes[4] != version {
        return Err(LibraryError::UnsupportedVersion {
            found: bytes[4],
            supported: version,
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
