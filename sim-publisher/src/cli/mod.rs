//! One module per subcommand. Each exposes `Args` (clap) and `run(Args) -> anyhow::Result<()>`.

pub mod array_library;
pub mod body;
pub mod build_library;
pub mod dataset;
pub mod evaluate;
pub mod limits;
pub mod regime;
pub mod report;
pub mod signal;
pub mod stream;

/// Fails with a [`pipeline::cli::BadArgument`] unless a file can be created at `path` (the
/// value of `flag`): checked before the simulation that fills it, so a mistyped path does not
/// cost the work. Probes with a file of its own beside `path`, which it removes.
pub fn check_writable(
    flag: &str,
    path: &std::path::Path,
) -> Result<(), pipeline::cli::BadArgument> {
    let bad = |why: String| pipeline::cli::BadArgument(format!("{flag} {}: {why}", path.display()));
    if path.is_dir() {
        return Err(bad("is a directory".into()));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    if !dir.is_dir() {
        return Err(bad(format!("directory {} does not exist", dir.display())));
    }
    let probe = dir.join(format!(".sim-publisher-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(bad(format!(
            "cannot create a file in {}: {e}",
            dir.display()
        ))),
    }
}
