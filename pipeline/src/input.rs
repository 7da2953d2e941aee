//! Files the commands read, bounded before they are read: a CSV window, a library, any file a
//! command is given. A regular file is measured on its metadata first, so a 1 GB (even sparse)
//! file is refused without reading a byte; anything else (`/dev/zero`, a pipe) is read only up to
//! the bound and refused past it. Memory therefore stays near the bound whatever path is given.

use std::io::Read as _;
use std::path::Path;

/// Largest CSV window a command reads, bytes: a window is 4096 rows `t,u`, about 40 bytes each
/// as `sim-publisher signal` writes them; this leaves 256 bytes per row.
pub const MAX_CSV_WINDOW_BYTES: u64 = 1 << 20;

/// Largest library file a command reads, bytes: the largest library `build-library` makes
/// (5 x 10^4 entries of at most 16 f32 features) is about 3.3 MB.
pub const MAX_LIBRARY_BYTES: u64 = 8 << 20;

/// Why a file was not read. The Display names this part only; the I/O cause is the `source()`.
#[derive(Debug)]
pub enum InputError {
    /// Opening or reading failed.
    Io(std::io::Error),
    /// The path is a directory.
    Directory,
    /// The file holds more than `max` bytes (`size` when known from its metadata).
    TooLarge {
        /// What the file was meant to be, e.g. "CSV window".
        what: &'static str,
        /// The documented bound, bytes.
        max: u64,
        /// The file's size from its metadata; `None` when it was found while reading.
        size: Option<u64>,
    },
}

impl core::fmt::Display for InputError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            InputError::Io(_) => f.write_str("cannot read"),
            InputError::Directory => f.write_str("is a directory"),
            InputError::TooLarge {
                what,
                max,
                size: Some(size),
            } => write!(f, "{size} bytes, more than the {max} a {what} may have"),
            InputError::TooLarge {
                what,
                max,
                size: None,
            } => write!(f, "more than the {max} bytes a {what} may have"),
        }
    }
}

impl std::error::Error for InputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            InputError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl InputError {
    /// Whether the caller gave a file that is not one (a directory, an oversized or endless
    /// file): an argument error (exit 2), unlike a failing read.
    pub fn is_usage_error(&self) -> bool {
        !matches!(self, InputError::Io(_))
    }
}

/// Reads all of `path` if it holds at most `max` bytes; `what` names the kind of file in the
/// error. Regular files are refused on their metadata; other files (devices, pipes) are read
/// until `max + 1` bytes. A FIFO without a writer reads as empty instead of blocking the open.
pub fn read_bounded(path: &Path, max: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let file = open_without_blocking(path).map_err(InputError::Io)?;
    let meta = file.metadata().map_err(InputError::Io)?;
    if meta.is_dir() {
        return Err(InputError::Directory);
    }
    let too_large = |size| InputError::TooLarge { what, max, size };
    let capacity = if meta.is_file() {
        if meta.len() > max {
            return Err(too_large(Some(meta.len())));
        }
        meta.len()
    } else {
        0
    };
    let mut bytes = Vec::with_capacity(usize::try_from(capacity).unwrap_or(0));
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(InputError::Io)?;
    if bytes.len() as u64 > max {
        return Err(too_large(None));
    }
    Ok(bytes)
}

/// [`read_bounded`] of text: bytes that are not UTF-8 fail like `std::fs::read_to_string`.
pub fn read_bounded_text(path: &Path, max: u64, what: &'static str) -> Result<String, InputError> {
    String::from_utf8(read_bounded(path, max, what)?).map_err(|_| {
        InputError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
    })
}

/// `OwnedLibrary::load` with the file bounded before it is read (at most [`MAX_LIBRARY_BYTES`];
/// a device or pipe is read only that far), so no file can take more memory than a library may.
/// Read and decode errors read as `OwnedLibrary::load`'s; a refused file is an [`InputError`]
/// under the context `--library PATH` (a usage error).
pub fn load_library(path: &Path) -> anyhow::Result<classifier_core::library::OwnedLibrary> {
    use classifier_core::library::{LoadError, OwnedLibrary};
    let bytes = match read_bounded(path, MAX_LIBRARY_BYTES, "library") {
        Ok(bytes) => bytes,
        Err(InputError::Io(source)) => Err(LoadError::Io {
            path: path.to_path_buf(),
            source,
        })?,
        Err(refused) => {
            Err(anyhow::Error::new(refused).context(format!("--library {}", path.display())))?
        }
    };
    Ok(
        OwnedLibrary::from_bytes(&bytes).map_err(|source| LoadError::Library {
            path: path.to_path_buf(),
            source,
        })?,
    )
}

/// Opens `path` for reading with `O_NONBLOCK` (a FIFO's open then does not wait for a writer)
/// and clears the flag again, so reads of a pipe wait for data as usual.
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt as _;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
        .open(path)?;
    let flags = rustix::fs::fcntl_getfl(&file)?;
    rustix::fs::fcntl_setfl(&file, flags - rustix::fs::OFlags::NONBLOCK)?;
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_at_the_bound_is_read_and_one_byte_more_is_refused_on_its_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, [7u8; 100]).unwrap();
        assert_eq!(read_bounded(&path, 100, "test file").unwrap(), [7u8; 100]);
        let err = read_bounded(&path, 99, "test file").unwrap_err();
        assert!(matches!(
            err,
            InputError::TooLarge {
                size: Some(100),
                ..
            }
        ));
        assert_eq!(
            err.to_string(),
            "100 bytes, more than the 99 a test file may have"
        );
        assert!(err.is_usage_error());
    }

    #[test]
    fn an_endless_device_is_read_only_up_to_the_bound() {
        let err = read_bounded(Path::new("/dev/zero"), 1000, "test file").unwrap_err();
        assert!(matches!(err, InputError::TooLarge { size: None, .. }));
        assert_eq!(
            err.to_string(),
            "more than the 1000 bytes a test file may have"
        );
    }

    #[test]
    fn directories_missing_files_and_non_utf8_text_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(
            read_bounded(dir.path(), 10, "x"),
            Err(InputError::Directory)
        ));
        let missing = read_bounded(&dir.path().join("none"), 10, "x").unwrap_err();
        assert!(matches!(&missing, InputError::Io(e) if e.kind() == std::io::ErrorKind::NotFound));
        assert!(!missing.is_usage_error());
        let path = dir.path().join("latin1");
        std::fs::write(&path, [0xe9u8]).unwrap();
        assert!(read_bounded_text(&path, 10, "x").is_err());
    }
}
