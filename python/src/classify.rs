//! `classify`: one window (1-D) or a batch (2-D, one window per row) of `WINDOW_LEN` samples
//! through classifier-core's `classify_window_with`, the function `classify file` and the
//! firmware run, so the results are theirs bit for bit.
//!
//! float32 rows are classified in place (no copy); float64 rows are rounded to f32 one window
//! at a time into a scratch buffer, which is what the f32 spectrum needs anyway. A batch runs
//! without the GIL on rayon's pool (all cores) or a pool of `threads`, in jobs of [`BLOCK`]
//! consecutive windows; `threads=1` classifies on the calling thread, the single-core rate
//! python/bench.py compares with (the same loop as one job's).

use classifier_core::classify::{
    Classification, ClassifyError, check_sensor_position, classify_window_with,
};
use classifier_core::config::{K_MAX, WINDOW_LEN};
use classifier_core::features::FeatureError;
use classifier_core::library::DEFAULT_SENSOR_X;
use classifier_core::spectrum::Spectrum;
use classifier_core::{Table, summary};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::args::{Flag, chain};
use crate::library::Library;

/// The classification of one window; `None`: its spectrum has no Gaussian fit (answered
/// "unknown", as `classifier file` does).
type Outcome = Option<Classification>;

/// The result of classifying one window.
#[pyclass(frozen, module = "lateral_line")]
pub struct Record {
    outcome: Outcome,
}

/// Names of the vote classes, indexed by `VoteClass as usize`.
const VOTE_CLASSES: [&str; 4] = ["2S", "E1", "O1", "O2"];

#[pymethods]
impl Record {
    /// "vK", "rvK", "E1", "O1", "O2" or "unknown".
    #[getter]
    fn label(&self) -> &'static str {
        self.outcome.as_ref().map_or(
            classifier_core::classify::UNKNOWN,
            Classification::answer_name,
        )
    }

    /// Neighbours that voted for the winning class (0 without a fit).
    #[getter]
    fn votes(&self) -> u8 {
        self.outcome.map_or(0, |c| c.votes)
    }

    /// Neighbours consulted (0 without a fit).
    #[getter]
    fn k(&self) -> u8 {
        self.outcome.map_or(0, |c| c.k)
    }

    /// Votes per class {"2S", "E1", "O1", "O2"} (empty without a fit).
    #[getter]
    fn class_votes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(c) = &self.outcome {
            for (name, count) in VOTE_CLASSES.iter().zip(c.counts) {
                d.set_item(name, count)?;
            }
        }
        Ok(d)
    }

    /// Distance to the nearest library entry, scaled features (None without a fit).
    #[getter]
    fn distance(&self) -> Option<f32> {
        self.outcome.map(|c| c.nearest_distance)
    }

    /// Index of the nearest library entry (None without a fit).
    #[getter]
    fn nearest_index(&self) -> Option<u32> {
        self.outcome.map(|c| c.nearest_index)
    }

    /// The nearest entry is beyond the library's rejection distance, or the amplitude is too
    /// steady for the voted class: the label is "unknown".
    #[getter]
    fn rejected(&self) -> bool {
        self.outcome.is_none_or(|c| c.rejected)
    }

    /// Whether the spectrum had a Gaussian fit (False: label "unknown", no numbers).
    #[getter]
    fn fitted(&self) -> bool {
        self.outcome.is_some()
    }

    /// Centre frequency of the Gaussian fitted to the spectrum.
    #[getter]
    fn mu(&self) -> Option<f32> {
        self.outcome.map(|c| c.extraction.fit.mu)
    }

    /// Amplitude of the fitted Gaussian.
    #[getter]
    fn a(&self) -> Option<f32> {
        self.outcome.map(|c| c.extraction.fit.a)
    }

    /// Width of the fitted Gaussian.
    #[getter]
    fn sigma(&self) -> Option<f32> {
        self.outcome.map(|c| c.extraction.fit.sigma)
    }

    /// Skewness of U' over the window (the vK/rvK sign rule's statistic).
    #[getter]
    fn sign_statistic(&self) -> Option<f32> {
        self.outcome.map(|c| c.extraction.sign_statistic)
    }

    /// The feature vector the kNN compared (the library's feature set), unscaled.
    #[getter]
    fn features(&self) -> Option<Vec<f32>> {
        self.outcome
            .map(|c| c.extraction.features.as_slice().to_vec())
    }

    /// The feature set of `features`.
    #[getter]
    fn feature_set(&self) -> Option<&'static str> {
        self.outcome.map(|c| c.extraction.features.set.name())
    }

    /// The line `classifier file` prints for this window under the file name `name`.
    fn line(&self, name: &str) -> String {
        let mut line = String::new();
        // Writing to a String cannot fail.
        let _ = match &self.outcome {
            Some(c) => summary::write_line(&mut line, &name, c),
            None => summary::write_no_fit_line(&mut line, &name),
        };
        line
    }

    fn __repr__(&self) -> String {
        format!("Record({})", self.line("").trim_start())
    }
}

/// Classifies `windows` against `library` (default: `Library.default()`) with `k` neighbours
/// (None: the library's k): a `Record` for a 1-D window, a list for a 2-D batch.
#[pyfunction]
#[pyo3(signature = (windows, *, library=None, k=None, sensor_x=None, threads=None))]
pub fn classify<'py>(
    py: Python<'py>,
    windows: &Bound<'py, PyAny>,
    library: Option<Bound<'py, Library>>,
    k: Option<i64>,
    sensor_x: Option<f32>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let k = match k {
        Some(k) => Flag::new("k", "K").parse(k, pipeline::cli::range::int_in(0, K_MAX))?,
        None => 0,
    };
    let library = match library {
        Some(l) => l,
        None => Bound::new(py, Library::default_library()?)?,
    };
    let table = library.get().table()?;
    check_sensor_position(&table, sensor_x.unwrap_or(DEFAULT_SENSOR_X))
        .map_err(|e| PyValueError::new_err(chain(&e)))?;
    let pool = match threads {
        Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) if n > 1 => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        ),
        _ => None,
    };
    let threads = Threads {
        pool,
        serial: threads == Some(1),
    };
    let (outcomes, one) = if let Ok(array) = windows.cast::<PyArrayDyn<f32>>() {
        let view = array.readonly();
        let (rows, one) = rows_of(view.as_slice(), view.shape(), view.is_c_contiguous())?;
        (py.detach(|| threads.run(&table, rows, k)), one)
    } else if let Ok(array) = windows.cast::<PyArrayDyn<f64>>() {
        let view = array.readonly();
        let (rows, one) = rows_of(view.as_slice(), view.shape(), view.is_c_contiguous())?;
        (py.detach(|| threads.run(&table, rows, k)), one)
    } else {
        return Err(PyTypeError::new_err(
            "windows must be a numpy array of float32 or float64",
        ));
    };
    let outcomes =
        outcomes.map_err(|(i, e)| PyValueError::new_err(format!("window {i}: {}", chain(&e))))?;
    if one {
        return Ok(Bound::new(
            py,
            Record {
                outcome: outcomes[0],
            },
        )?
        .into_any());
    }
    let records = outcomes
        .into_iter()
        .map(|outcome| Bound::new(py, Record { outcome }))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(records.into_pyobject(py)?.into_any())
}

/// The samples of a C-contiguous 1-D window or 2-D batch of `WINDOW_LEN`-sample rows, and
/// whether it was one window. (`as_slice` also takes a Fortran-ordered array, whose rows are
/// not consecutive: hence the flag.)
fn rows_of<'a, T, E>(
    slice: Result<&'a [T], E>,
    shape: &[usize],
    c_contiguous: bool,
) -> PyResult<(&'a [T], bool)> {
    let one = match shape {
        [n] if *n == WINDOW_LEN => true,
        [_, n] if *n == WINDOW_LEN => false,
        _ => {
            return Err(PyValueError::new_err(format!(
                "windows must have shape ({WINDOW_LEN},) or (n, {WINDOW_LEN}), not {shape:?}"
            )));
        }
    };
    let not_c = || PyValueError::new_err("windows must be C-contiguous (numpy.ascontiguousarray)");
    let slice = slice.ok().filter(|_| c_contiguous).ok_or_else(not_c)?;
    Ok((slice, one))
}

/// Where a batch runs: a pool of its own, rayon's global pool, or the calling thread.
struct Threads {
    pool: Option<rayon::ThreadPool>,
    serial: bool,
}

type Outcomes = Result<Vec<Outcome>, (usize, ClassifyError)>;

/// Windows per parallel job: each job classifies its windows in a row with one scratch, so a
/// batch costs one scratch per job and the pool schedules jobs, not windows (with one job per
/// window a short classification paid a measurable share for both); small enough that the
/// jobs still balance two cores when another process takes one of them for a while.
const BLOCK: usize = 32;

impl Threads {
    /// Classifies `rows` (consecutive windows), each with its index on failure.
    fn run<T: Sample>(&self, table: &Table<'_>, rows: &[T], k: usize) -> Outcomes {
        let one = |scratch: &mut Scratch, (i, w): (usize, &[T])| {
            let window = T::window(w, &mut scratch.window);
            outcome(classify_window_with(
                table,
                window,
                &mut scratch.spectrum,
                k,
            ))
            .map_err(|e| (i, e))
        };
        // Windows `first..` of `block`, in order, on one thread.
        let serial = |scratch: &mut Scratch, first: usize, block: &[T], out: &mut [Outcome]| {
            for (j, (w, slot)) in block.chunks_exact(WINDOW_LEN).zip(out).enumerate() {
                *slot = one(scratch, (first + j, w))?;
            }
            Ok(())
        };
        let mut outcomes = vec![None; rows.len() / WINDOW_LEN];
        if self.serial {
            serial(&mut Scratch::new(), 0, rows, &mut outcomes)?;
            return Ok(outcomes);
        }
        let parallel = |outcomes: &mut [Outcome]| {
            rows.par_chunks(BLOCK * WINDOW_LEN)
                .zip(outcomes.par_chunks_mut(BLOCK))
                .enumerate()
                .try_for_each_init(Scratch::new, |scratch, (b, (block, out))| {
                    serial(scratch, b * BLOCK, block, out)
                })
        };
        match &self.pool {
            Some(pool) => pool.install(|| parallel(&mut outcomes)),
            None => parallel(&mut outcomes),
        }?;
        Ok(outcomes)
    }
}

/// A sample type `classify` takes: how a row becomes the f32 window the classifier reads.
trait Sample: Copy + Sync {
    /// `row` (exactly `WINDOW_LEN` samples) as a window, using `buffer` if it must convert.
    fn window<'a>(row: &'a [Self], buffer: &'a mut [f32; WINDOW_LEN]) -> &'a [f32; WINDOW_LEN];
}

impl Sample for f32 {
    /// In place: no copy.
    fn window<'a>(row: &'a [f32], buffer: &'a mut [f32; WINDOW_LEN]) -> &'a [f32; WINDOW_LEN] {
        // `chunks_exact(WINDOW_LEN)` hands out exactly WINDOW_LEN samples.
        row.try_into().unwrap_or(buffer)
    }
}

impl Sample for f64 {
    /// Rounded to f32, as `classifier file` parses a sample.
    fn window<'a>(row: &'a [f64], buffer: &'a mut [f32; WINDOW_LEN]) -> &'a [f32; WINDOW_LEN] {
        for (to, &from) in buffer.iter_mut().zip(row) {
            *to = from as f32;
        }
        buffer
    }
}

/// Per-thread buffers: the spectrum scratch and, for float64 input, the f32 window.
struct Scratch {
    spectrum: Box<Spectrum>,
    window: Box<[f32; WINDOW_LEN]>,
}

impl Scratch {
    fn new() -> Self {
        Self {
            spectrum: Box::new(Spectrum::new()),
            window: Box::new([0.0; WINDOW_LEN]),
        }
    }
}

/// A window without a Gaussian fit is an answer ("unknown"), as in `classifier file`.
fn outcome(result: Result<Classification, ClassifyError>) -> Result<Outcome, ClassifyError> {
    match result {
        Ok(c) => Ok(Some(c)),
        Err(ClassifyError::Features(FeatureError::Fit(_))) => Ok(None),
        Err(e) => Err(e),
    }
}
