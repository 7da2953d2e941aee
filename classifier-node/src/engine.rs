//! The library both subcommands classify against: `--library L`, else the library embedded in the
//! binary for `--feature-set`. Classification itself is classifier-core's, unchanged.

use std::path::{Path, PathBuf};

use anyhow::Context;
use classifier_core::classify::{Classification, ClassifyError, classify_window_with};
use classifier_core::config::WINDOW_LEN;
use classifier_core::features::FeatureSet;
use classifier_core::library::OwnedLibrary;
use classifier_core::spectrum::Spectrum;
use classifier_core::{Table, default_library};

/// `--feature-set` values.
pub fn parse_set(s: &str) -> Result<FeatureSet, String> {
    FeatureSet::parse(s)
        .ok_or_else(|| format!("unknown feature set {s:?} (paper, enhanced or field)"))
}

/// The loaded library.
pub enum Engine {
    /// The library embedded in the binary for a feature set.
    Embedded(FeatureSet, Table<'static>),
    /// A library file.
    File(PathBuf, OwnedLibrary),
}

impl Engine {
    /// `--library L`, else the embedded library of `set`.
    pub fn load(path: Option<&Path>, set: FeatureSet) -> anyhow::Result<Self> {
        Ok(match path {
            Some(path) => Engine::File(path.to_path_buf(), pipeline::input::load_library(path)?),
            None => Engine::Embedded(
                set,
                default_library::for_set(set).with_context(|| format!("embedded {set} library"))?,
            ),
        })
    }

    /// The table to query.
    pub fn table(&self) -> Table<'_> {
        match self {
            Engine::Embedded(_, table) => table.clone(),
            Engine::File(_, owned) => owned.table(),
        }
    }

    /// Where the library came from and its size, for the start line.
    pub fn describe(&self) -> String {
        let table = self.table();
        let origin = match self {
            Engine::Embedded(set, _) => format!("embedded {set}"),
            Engine::File(path, _) => path.display().to_string(),
        };
        format!(
            "{origin}, {} entries, {} features",
            table.len(),
            table.dim()
        )
    }

    /// Classifies `window` with `k` neighbours (0: the library's default), computing the
    /// spectrum in `scratch`, where it stays for the caller to read.
    pub fn classify(
        &self,
        window: &[f32; WINDOW_LEN],
        scratch: &mut Spectrum,
        k: usize,
    ) -> Result<Classification, ClassifyError> {
        classify_window_with(&self.table(), window, scratch, k)
    }
}
