//! `Library`: the table `classify` compares windows with, embedded in the module (the same
//! bytes as the binaries') or loaded from a file (`sim-publisher build-library`).

use std::path::PathBuf;

use classifier_core::Table;
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use classifier_core::library::{LoadError, OwnedLibrary};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::args::chain;

enum Source {
    Embedded(FeatureSet, Table<'static>),
    File(PathBuf, OwnedLibrary),
}

/// A classifier library: feature vectors and labels of simulated wakes.
#[pyclass(frozen, module = "lateral_line")]
pub struct Library {
    source: Source,
}

impl Library {
    /// The table to query.
    pub fn table(&self) -> Table<'_> {
        match &self.source {
            Source::Embedded(_, table) => table.clone(),
            Source::File(_, owned) => owned.table(),
        }
    }

    fn embedded(set: FeatureSet) -> PyResult<Self> {
        let table = default_library::for_set(set)
            .map_err(|e| PyValueError::new_err(format!("embedded {set} library: {}", chain(&e))))?;
        Ok(Self {
            source: Source::Embedded(set, table),
        })
    }
}

#[pymethods]
impl Library {
    /// The library the binaries use when none is named (the field set).
    #[staticmethod]
    #[pyo3(name = "default")]
    pub fn default_library() -> PyResult<Self> {
        Self::embedded(default_library::DEFAULT)
    }

    /// The paper's (mu, a, sigma) library.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        Self::embedded(FeatureSet::Paper)
    }

    /// The enhanced-feature library.
    #[staticmethod]
    fn enhanced() -> PyResult<Self> {
        Self::embedded(FeatureSet::Enhanced)
    }

    /// The field-envelope library (the default).
    #[staticmethod]
    fn field() -> PyResult<Self> {
        Self::embedded(FeatureSet::Field)
    }

    /// A library file written by `sim-publisher build-library`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        match OwnedLibrary::load(&path) {
            Ok(owned) => Ok(Self {
                source: Source::File(path, owned),
            }),
            Err(e @ LoadError::Io { .. }) => Err(PyOSError::new_err(chain(&e))),
            Err(e) => Err(PyValueError::new_err(chain(&e))),
        }
    }

    /// Feature set of the entries: "paper", "enhanced" or "field".
    #[getter]
    fn feature_set(&self) -> &'static str {
        self.table().feature_set().name()
    }

    /// Features per entry.
    #[getter]
    fn dim(&self) -> usize {
        self.table().dim()
    }

    /// The k `classify` uses when given none.
    #[getter]
    fn default_k(&self) -> usize {
        self.table().default_k()
    }

    /// Sensor position x/c the entries were simulated at.
    #[getter]
    fn sensor_x(&self) -> f32 {
        self.table().header().sensor_x
    }

    /// Nearest-entry distance beyond which a window is answered "unknown" (inf: never).
    #[getter]
    fn reject_distance(&self) -> f32 {
        self.table().header().reject_distance
    }

    /// Labels of the entries, in table order.
    #[getter]
    fn labels(&self) -> Vec<&'static str> {
        let table = self.table();
        (0..table.len())
            .filter_map(|i| table.label(i).map(|l| l.name()))
            .collect()
    }

    fn __len__(&self) -> usize {
        self.table().len()
    }

    fn __repr__(&self) -> String {
        let table = self.table();
        let origin = match &self.source {
            Source::Embedded(set, _) => format!("embedded {set}"),
            Source::File(path, _) => path.display().to_string(),
        };
        format!(
            "Library({origin}, {} entries, {} features)",
            table.len(),
            table.dim()
        )
    }
}
