//! Files and folders the commands write, made atomic: everything is written under a staging
//! name in the destination's own directory (same file system, so the last step is a rename) and
//! renamed into place only when complete. A failure (a full disk, an error of the computation)
//! leaves a previous file exactly as it was, and the staging name is removed on every path out,
//! including an unwinding panic; staging names left by a killed process are removed by the next
//! run that writes the same destination.
//!
//! Both are made before the computation that fills them: [`AtomicFile::create`] and
//! [`AtomicDir::create`] refuse an unusable path with a [`crate::cli::BadArgument`] (exit 2) while
//! nothing has been computed yet.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::cli::BadArgument;

/// A file being written to a staging name beside its destination.
#[derive(Debug)]
pub struct AtomicFile {
    destination: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Claims a staging file beside `path` (the value of `flag`, for the error), so a path that
    /// cannot be written is refused now: a directory, a missing parent directory, a directory
    /// without write permission.
    pub fn create(flag: &str, path: &Path) -> Result<Self, BadArgument> {
        let bad = |why: String| BadArgument(format!("{flag} {}: {why}", path.display()));
        let destination = resolve_link(path);
        if destination.is_dir() {
            return Err(bad("is a directory".into()));
        }
        let dir = parent_of(&destination);
        if !dir.is_dir() {
            return Err(bad(format!("directory {} does not exist", dir.display())));
        }
        let staging = staging_name(&destination);
        remove_stale(&staging);
        Self::claim_checked(destination, staging, bad)
    }

    /// [`Self::create`] without looking for a killed run's staging name: for many files in one
    /// folder, which the caller swept once with [`sweep_stale`].
    pub fn claim(flag: &str, path: &Path) -> Result<Self, BadArgument> {
        let bad = |why: String| BadArgument(format!("{flag} {}: {why}", path.display()));
        let staging = staging_name(path);
        Self::claim_checked(path.to_path_buf(), staging, bad)
    }

    fn claim_checked(
        destination: PathBuf,
        staging: PathBuf,
        bad: impl Fn(String) -> BadArgument,
    ) -> Result<Self, BadArgument> {
        let dir = parent_of(&destination);
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&staging)
            .map_err(|e| bad(format!("cannot create a file in {}: {e}", dir.display())))?;
        Ok(Self {
            destination,
            staging,
            committed: false,
        })
    }

    /// Where to write the content (e.g. for a writer that takes a path).
    pub fn staging_path(&self) -> &Path {
        &self.staging
    }

    /// Writes `bytes` as the whole content and renames the file into place.
    pub fn write_all(self, bytes: &[u8]) -> std::io::Result<()> {
        std::fs::write(&self.staging, bytes)?;
        self.commit()
    }

    /// Flushes the staging file to disk and renames it over the destination.
    pub fn commit(mut self) -> std::io::Result<()> {
        std::fs::File::open(&self.staging)?.sync_all()?;
        std::fs::rename(&self.staging, &self.destination)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.staging);
        }
    }
}

/// A folder of files being written to a staging folder and moved into its destination.
///
/// A destination that does not exist yet becomes the staging folder by one rename. An existing
/// destination keeps files of other names (it may hold the user's own): the staging folder is
/// then made inside it and each file is renamed over the file of the same name.
#[derive(Debug)]
pub struct AtomicDir {
    destination: PathBuf,
    staging: PathBuf,
    merge: bool,
    committed: bool,
}

impl AtomicDir {
    /// Claims a staging folder for `path` (the value of `flag`), creating missing parent
    /// folders; refuses a path that is an existing file or cannot be written.
    pub fn create(flag: &str, path: &Path) -> Result<Self, BadArgument> {
        let bad = |why: String| BadArgument(format!("{flag} {}: {why}", path.display()));
        let destination = resolve_link(path);
        if destination.exists() && !destination.is_dir() {
            return Err(bad("exists and is not a directory".into()));
        }
        let merge = destination.is_dir();
        let staging = if merge {
            destination.join(format!(".staging.partial-{}", std::process::id()))
        } else {
            let parent = parent_of(&destination);
            std::fs::create_dir_all(&parent)
                .map_err(|e| bad(format!("cannot create {}: {e}", parent.display())))?;
            staging_name(&destination)
        };
        remove_stale(&staging);
        std::fs::create_dir(&staging)
            .map_err(|e| bad(format!("cannot create a folder there: {e}")))?;
        Ok(Self {
            destination,
            staging,
            merge,
            committed: false,
        })
    }

    /// The folder to write the files into.
    pub fn staging_path(&self) -> &Path {
        &self.staging
    }

    /// Moves the staged files into the destination.
    pub fn commit(mut self) -> std::io::Result<()> {
        if self.merge {
            for entry in std::fs::read_dir(&self.staging)? {
                let entry = entry?;
                std::fs::rename(entry.path(), self.destination.join(entry.file_name()))?;
            }
            std::fs::remove_dir(&self.staging)?;
        } else {
            std::fs::rename(&self.staging, &self.destination)?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// The directory `path` is in (`.` for a bare file name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The file a symbolic link points at, so the rename replaces it and not the link.
fn resolve_link(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_symlink() => {
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

/// `DIR/.NAME.partial-PID`: hidden, beside the destination, this process's own.
fn staging_name(destination: &Path) -> PathBuf {
    let name = destination
        .file_name()
        .map_or("output".into(), |n| n.to_string_lossy().into_owned());
    parent_of(destination).join(format!(".{name}.partial-{}", std::process::id()))
}

/// Removes staging names of the same destination whose process no longer runs (it was killed
/// before it could clean up).
fn remove_stale(own: &Path) {
    let Some(own_name) = own.file_name().and_then(|n| n.to_str()) else {
        return;
    };
    if let Some((prefix, _)) = own_name.rsplit_once('-') {
        sweep(&parent_of(own), |name| name.strip_prefix(prefix));
    }
}

/// Removes every staging name (`.NAME.partial-PID`) in `dir` whose process no longer runs: once
/// before writing many files into one folder with [`AtomicFile::claim`].
pub fn sweep_stale(dir: &Path) {
    sweep(dir, |name| {
        let rest = name.strip_prefix('.')?;
        rest.rfind(".partial")
            .map(|i| &rest[i + ".partial".len()..])
    });
}

/// Removes the entries of `dir` for which `tail` gives `-PID` of a process that no longer runs.
fn sweep(dir: &Path, tail: impl Fn(&str) -> Option<&str>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(&tail)
            .and_then(|rest| rest.strip_prefix('-'))
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let path = entry.path();
            let _ = std::fs::remove_dir_all(&path).or_else(|_| std::fs::remove_file(&path));
        }
    }
}

/// A buffered writer on an [`AtomicFile`]'s staging file.
pub fn buffered(file: &AtomicFile) -> std::io::Result<std::io::BufWriter<std::fs::File>> {
    let f = std::fs::OpenOptions::new()
        .write(true)
        .truncate(true)
        .open(file.staging_path())?;
    Ok(std::io::BufWriter::new(f))
}

/// Flushes a writer from [`buffered`] and reports a deferred write error (e.g. a full disk).
pub fn finish(mut writer: std::io::BufWriter<std::fs::File>) -> std::io::Result<()> {
    writer.flush()?;
    writer.into_inner().map_err(|e| e.into_error())?.sync_all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_replaces_its_destination_only_when_committed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        std::fs::write(&path, b"old").unwrap();
        let staged = AtomicFile::create("--out", &path).unwrap();
        std::fs::write(staged.staging_path(), b"half").unwrap();
        drop(staged);
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        AtomicFile::create("--out", &path)
            .unwrap()
            .write_all(b"new")
            .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "staging leftovers: {names:?}");
    }

    #[test]
    fn unusable_paths_are_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let err = AtomicFile::create("--out", dir.path()).unwrap_err();
        assert!(err.0.ends_with("is a directory"), "{err}");
        let err = AtomicFile::create("--out", &dir.path().join("no/such/f")).unwrap_err();
        assert!(err.0.contains("does not exist"), "{err}");
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").unwrap();
        let err = AtomicDir::create("--out", &file).unwrap_err();
        assert!(err.0.ends_with("exists and is not a directory"), "{err}");
    }

    #[test]
    fn a_folder_is_moved_in_whole_or_merged_into_an_existing_one() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("report");
        let staged = AtomicDir::create("--out", &out).unwrap();
        std::fs::write(staged.staging_path().join("a.png"), b"1").unwrap();
        staged.commit().unwrap();
        std::fs::write(out.join("mine.txt"), b"user").unwrap();
        let staged = AtomicDir::create("--out", &out).unwrap();
        std::fs::write(staged.staging_path().join("a.png"), b"2").unwrap();
        drop(staged);
        assert_eq!(std::fs::read(out.join("a.png")).unwrap(), b"1");
        let staged = AtomicDir::create("--out", &out).unwrap();
        std::fs::write(staged.staging_path().join("a.png"), b"3").unwrap();
        staged.commit().unwrap();
        assert_eq!(std::fs::read(out.join("a.png")).unwrap(), b"3");
        assert_eq!(std::fs::read(out.join("mine.txt")).unwrap(), b"user");
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_sweep_removes_only_dead_processes_staging_names() {
        let dir = tempfile::tempdir().unwrap();
        let dead = dir.path().join(".wake-000001.csv.partial-4294967295");
        let alive = dir
            .path()
            .join(format!(".wake-000002.csv.partial-{}", std::process::id()));
        let plain = dir.path().join("wake-000003.csv");
        for path in [&dead, &alive, &plain] {
            std::fs::write(path, b"x").unwrap();
        }
        sweep_stale(dir.path());
        assert!(!dead.exists());
        assert!(alive.exists() && plain.exists());
        let claimed = AtomicFile::claim("--dump-dir", &dir.path().join("wake-000004.csv")).unwrap();
        claimed.write_all(b"t,u\n").unwrap();
        assert!(dir.path().join("wake-000004.csv").exists());
    }

    #[test]
    fn staging_names_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lib.bin");
        // Process ids stop far below u32::MAX (pid_max is at most 2^22).
        let stale = dir.path().join(".lib.bin.partial-4294967295");
        std::fs::write(&stale, b"left by a killed run").unwrap();
        let other = dir.path().join(".other.bin.partial-4294967295");
        std::fs::write(&other, b"not ours").unwrap();
        drop(AtomicFile::create("--out", &path).unwrap());
        assert!(!stale.exists());
        assert!(other.exists());
    }
}
