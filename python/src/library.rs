//! `Library`: the table `classify` (a single-sensor library) or `classify_array` (an array
//! library) compares windows with, embedded in the module (the same bytes as the binaries')
//! or loaded from a file (`sim-publisher build-library`, `--mode array`).

use std::path::{Path, PathBuf};

use classifier_core::Table;
use classifier_core::array::{ARRAY_FORMAT_VERSION, ArrayTable};
use classifier_core::default_library;
use classifier_core::features::FeatureSet;
use classifier_core::library::{LoadError, MAGIC, OwnedLibrary};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::args::chain;

enum Source {
    Embedded(FeatureSet, Table<'static>),
    File(PathBuf, OwnedLibrary),
    /// An array library's validated file (decoded again, in place, by each call).
    Array(Option<PathBuf>, Vec<u8>),
}

/// A classifier library: feature vectors and labels of simulated wakes.
#[pyclass(frozen, module = "lateral_line")]
pub struct Library {
    source: Source,
}

impl Library {
    /// The single-sensor table to query; an array library is refused in one line.
    pub fn table(&self) -> PyResult<Table<'_>> {
        match &self.source {
            Source::Embedded(_, table) => Ok(table.clone()),
            Source::File(_, owned) => Ok(owned.table()),
            Source::Array(..) => Err(PyValueError::new_err(format!(
                "{}: an array library; classify needs a single-sensor library \
                 (classify_array takes this one)",
                self.origin()
            ))),
        }
    }

    /// The array table to query; a single-sensor library is refused in one line, as
    /// `classifier file --array --library` refuses it.
    pub fn array_table(&self) -> PyResult<ArrayTable<'_>> {
        match &self.source {
            Source::Array(_, bytes) => ArrayTable::decode(bytes)
                .map_err(|e| PyValueError::new_err(format!("{}: {}", self.origin(), chain(&e)))),
            _ => Err(PyValueError::new_err(format!(
                "{}: a single-sensor library; classify_array needs an array library \
                 (build-library --mode array)",
                self.origin()
            ))),
        }
    }

    /// The embedded array library of the default lateral line.
    pub fn lateral_line_library() -> PyResult<Self> {
        let bytes = classifier_core::array::default::LATERAL_LINE.to_vec();
        ArrayTable::decode(&bytes)
            .map_err(|e| PyValueError::new_err(format!("embedded array library: {}", chain(&e))))?;
        Ok(Self {
            source: Source::Array(None, bytes),
        })
    }

    fn origin(&self) -> String {
        match &self.source {
            Source::Embedded(set, _) => format!("embedded {set} library"),
            Source::File(path, _) | Source::Array(Some(path), _) => path.display().to_string(),
            Source::Array(None, _) => "embedded array library".into(),
        }
    }

    /// An array library file (its format version is the array one), validated.
    fn load_array(path: &Path, bytes: Vec<u8>) -> PyResult<Self> {
        match ArrayTable::decode(&bytes) {
            Ok(_) => Ok(Self {
                source: Source::Array(Some(path.to_owned()), bytes),
            }),
            Err(source) => Err(PyValueError::new_err(chain(&LoadError::Library {
                path: path.to_owned(),
                source,
            }))),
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

    /// The array library of the default lateral line (the one `classifier file --array`
    /// uses when none is named).
    #[staticmethod]
    fn lateral_line() -> PyResult<Self> {
        Self::lateral_line_library()
    }

    /// A library file written by `sim-publisher build-library` (single-sensor or
    /// `--mode array`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let bytes = std::fs::read(&path).map_err(|source| {
            PyOSError::new_err(chain(&LoadError::Io {
                path: path.clone(),
                source,
            }))
        })?;
        if bytes.starts_with(&MAGIC) && bytes.get(4) == Some(&ARRAY_FORMAT_VERSION) {
            return Self::load_array(&path, bytes);
        }
        match OwnedLibrary::from_bytes(&bytes) {
            Ok(owned) => Ok(Self {
                source: Source::File(path, owned),
            }),
            Err(source) => Err(PyValueError::new_err(chain(&LoadError::Library {
                path,
                source,
            }))),
        }
    }

    /// Whether this is an array library (for `classify_array`) rather than a single-sensor
    /// one (for `classify`).
    #[getter]
    fn is_array(&self) -> bool {
        matches!(self.source, Source::Array(..))
    }

    /// The channels of an array library, in its column order (empty for a single sensor).
    #[getter]
    fn channels(&self) -> PyResult<Vec<String>> {
        if !self.is_array() {
            return Ok(Vec::new());
        }
        let table = self.array_table()?;
        Ok(table
            .header()
            .channels
            .iter()
            .map(|c| c.name.to_string())
            .collect())
    }

    /// Feature set of the entries: "paper", "enhanced", "field", or "array".
    #[getter]
    fn feature_set(&self) -> PyResult<&'static str> {
        if self.is_array() {
            return Ok("array");
        }
        Ok(self.table()?.feature_set().name())
    }

    /// Features per entry.
    #[getter]
    fn dim(&self) -> PyResult<usize> {
        if self.is_array() {
            return Ok(self.array_table()?.header().dim());
        }
        Ok(self.table()?.dim())
    }

    /// The k `classify` (or `classify_array`) uses when given none.
    #[getter]
    fn default_k(&self) -> PyResult<usize> {
        if self.is_array() {
            return Ok(self.array_table()?.header().k as usize);
        }
        Ok(self.table()?.default_k())
    }

    /// Sensor position x/c the entries were simulated at (a single-sensor library's only).
    #[getter]
    fn sensor_x(&self) -> PyResult<f32> {
        Ok(self.table()?.header().sensor_x)
    }

    /// Nearest-entry distance beyond which a window is answered "unknown" (inf: never).
    #[getter]
    fn reject_distance(&self) -> PyResult<f32> {
        if self.is_array() {
            return Ok(self.array_table()?.header().reject_distance);
        }
        Ok(self.table()?.header().reject_distance)
    }

    /// Labels of the entries, in table order.
    #[getter]
    fn labels(&self) -> PyResult<Vec<&'static str>> {
        if self.is_array() {
            let table = self.array_table()?;
            return Ok((0..table.len())
                .filter_map(|i| table.target(i).map(|t| t.label.name()))
                .collect());
        }
        let table = self.table()?;
        Ok((0..table.len())
            .filter_map(|i| table.label(i).map(|l| l.name()))
            .collect())
    }

    fn __len__(&self) -> PyResult<usize> {
        if self.is_array() {
            return Ok(self.array_table()?.len());
        }
        Ok(self.table()?.len())
    }

    fn __repr__(&self) -> PyResult<String> {
        let origin = match &self.source {
            Source::Embedded(set, _) => format!("embedded {set}"),
            _ => self.origin(),
        };
        Ok(format!(
            "Library({origin}, {} entries, {} features)",
            self.__len__()?,
            self.dim()?
        ))
    }
}
