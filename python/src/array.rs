//! `classify_array`: windows of a lateral line (C channels of `WINDOW_LEN` samples each)
//! through classifier-core's `classify_array`, the function `classifier file --array` runs,
//! so the answers are its answers bit for bit.
//!
//! A window is `(channels, WINDOW_LEN)` or `(WINDOW_LEN, channels)` (the layout
//! `signal(channels=...)` gives), a batch adds a leading axis (`dataset(envelope="array")`'s
//! layout is `(n, WINDOW_LEN, channels)`): no library has `WINDOW_LEN` channels, so the axis
//! of length `WINDOW_LEN` says which layout it is. The columns are matched to the library's
//! channels by name (`channels=`, default: the library's order), as the CLI matches a CSV's
//! header. A batch runs without the GIL on rayon's pool, one scratch per thread.

use std::sync::Arc;

use classifier_core::array::{
    ArrayClassification, ArrayFeatureError, ArrayTable, Estimate, HostArrayScratch,
};
use classifier_core::config::{ARRAY_MAX_CHANNELS, WINDOW_LEN};
use numpy::ndarray::{ArrayViewD, Axis};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::args::chain;
use crate::library::Library;

/// One window's answer, or why it has no features (every channel faulty, no fit on the lead
/// channel): `classifier file --array` fails such a file with that line.
type Outcome = Result<ArrayClassification, String>;

/// The result of classifying one array window.
#[pyclass(frozen, module = "lateral_line")]
pub struct ArrayRecord {
    outcome: Outcome,
    /// The library's channel names, in its order (faults and lead are named by them).
    names: Arc<Vec<String>>,
}

impl ArrayRecord {
    fn answer(&self) -> Option<&ArrayClassification> {
        self.outcome.as_ref().ok()
    }

    fn estimate(&self, pick: fn(&ArrayClassification) -> Estimate) -> Option<Estimate> {
        self.answer().map(pick)
    }
}

#[pymethods]
impl ArrayRecord {
    /// "vK", "rvK", "E1", "O1", "O2" or "unknown".
    #[getter]
    fn label(&self) -> &'static str {
        self.answer()
            .map_or("unknown", ArrayClassification::answer_name)
    }

    /// The label the regime model (or the vote) chose, answered or not (None without features).
    #[getter]
    fn voted(&self) -> Option<&'static str> {
        self.answer().map(|c| c.voted.name())
    }

    /// Whether the window had features (False: label "unknown", no numbers, see `error`).
    #[getter]
    fn fitted(&self) -> bool {
        self.outcome.is_ok()
    }

    /// Why the window has no features (None when it has).
    #[getter]
    fn error(&self) -> Option<String> {
        self.outcome.as_ref().err().cloned()
    }

    /// How sure the classifier is of `voted`: the regime model's probability, or without a
    /// model the share of the neighbours that voted it (None without features).
    #[getter]
    fn confidence(&self) -> Option<f32> {
        self.answer().map(|c| c.confidence)
    }

    /// Neighbours that voted the label (0 without features).
    #[getter]
    fn votes(&self) -> u8 {
        self.answer().map_or(0, |c| c.votes)
    }

    /// Neighbours consulted (0 without features).
    #[getter]
    fn k(&self) -> u8 {
        self.answer().map_or(0, |c| c.k)
    }

    /// Distance to the nearest library entry (None without features).
    #[getter]
    fn dist(&self) -> Option<f32> {
        self.answer().map(|c| c.distance)
    }

    /// "below" or "above" the body (None without features).
    #[getter]
    fn side(&self) -> Option<&'static str> {
        self.answer().map(|c| c.side.name())
    }

    /// Distance h / L of the wake's centre line.
    #[getter]
    fn h(&self) -> Option<f32> {
        self.estimate(|c| c.h).map(|e| e.value)
    }

    /// Nominal 90% interval of h, (lo, hi).
    #[getter]
    fn h_interval(&self) -> Option<(f32, f32)> {
        self.estimate(|c| c.h).map(|e| (e.lo, e.hi))
    }

    /// Yaw of the wake, degrees.
    #[getter]
    fn yaw(&self) -> Option<f32> {
        self.estimate(|c| c.yaw).map(|e| e.value)
    }

    /// Nominal 90% interval of the yaw, (lo, hi).
    #[getter]
    fn yaw_interval(&self) -> Option<(f32, f32)> {
        self.estimate(|c| c.yaw).map(|e| (e.lo, e.hi))
    }

    /// |Gamma| of a 2S street, S of a 2P wake.
    #[getter]
    fn strength(&self) -> Option<f32> {
        self.estimate(|c| c.strength).map(|e| e.value)
    }

    /// Nominal 90% interval of the strength, (lo, hi).
    #[getter]
    fn strength_interval(&self) -> Option<(f32, f32)> {
        self.estimate(|c| c.strength).map(|e| (e.lo, e.hi))
    }

    /// The channels left out, by name: {"u:0.5:lower": "dead", ...} (dead, stuck, saturated).
    #[getter]
    fn faults<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(c) = self.answer() {
            for (name, fault) in self.names.iter().zip(&c.features.faults) {
                if let Some(f) = fault {
                    d.set_item(name, f.name())?;
                }
            }
        }
        Ok(d)
    }

    /// The channel the regime features were read from (None without features).
    #[getter]
    fn lead(&self) -> Option<String> {
        self.answer()
            .and_then(|c| self.names.get(c.features.lead).cloned())
    }

    /// The line `classifier file --array` prints for this window under the file name `name`
    /// (for a window without features, the line it prints on stderr).
    fn line(&self, name: &str) -> String {
        let c = match &self.outcome {
            Ok(c) => c,
            Err(why) => return format!("{name}: {why}"),
        };
        let mut line = format!(
            "{name} label={} votes={}/{} dist={:.4} side={} h={:.3} [{:.3},{:.3}] yaw={:.1} [{:.1},{:.1}] strength={:.3} [{:.3},{:.3}]",
            c.answer_name(),
            c.votes,
            c.k,
            c.distance,
            c.side.name(),
            c.h.value,
            c.h.lo,
            c.h.hi,
            c.yaw.value,
            c.yaw.lo,
            c.yaw.hi,
            c.strength.value,
            c.strength.lo,
            c.strength.hi
        );
        let faults: Vec<String> = self
            .names
            .iter()
            .zip(&c.features.faults)
            .filter_map(|(n, f)| f.map(|f| format!("{n}:{}", f.name())))
            .collect();
        if !faults.is_empty() {
            line.push_str(" faults=");
            line.push_str(&faults.join(","));
        }
        line
    }

    fn __repr__(&self) -> String {
        format!("ArrayRecord({})", self.line("").trim_start())
    }
}

/// Classifies array windows against `library` (default: `Library.lateral_line()`): an
/// `ArrayRecord` for one window, a list for a batch.
#[pyfunction]
#[pyo3(signature = (windows, *, library=None, channels=None))]
pub fn classify_array<'py>(
    py: Python<'py>,
    windows: &Bound<'py, PyAny>,
    library: Option<Bound<'py, Library>>,
    channels: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let library = match library {
        Some(l) => l,
        None => Bound::new(py, Library::lateral_line_library()?)?,
    };
    let table = library.get().array_table()?;
    let names: Arc<Vec<String>> = Arc::new(
        table
            .header()
            .channels
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
    );
    let given = match channels {
        Some(c) => Some(channel_names(c)?),
        None => None,
    };
    let (batch, one) = if let Ok(a) = windows.cast::<PyArrayDyn<f32>>() {
        let view = a.readonly();
        gather(view.as_array(), &names, given.as_deref())?
    } else if let Ok(a) = windows.cast::<PyArrayDyn<f64>>() {
        let view = a.readonly();
        gather(view.as_array(), &names, given.as_deref())?
    } else {
        return Err(PyTypeError::new_err(
            "windows must be a numpy array of float32 or float64",
        ));
    };
    let outcomes = py.detach(|| run(&table, &batch));
    let mut records = outcomes.into_iter().map(|outcome| {
        Bound::new(
            py,
            ArrayRecord {
                outcome,
                names: names.clone(),
            },
        )
    });
    if one {
        return match records.next() {
            Some(r) => Ok(r?.into_any()),
            None => Err(PyValueError::new_err("no window")),
        };
    }
    Ok(records
        .collect::<PyResult<Vec<_>>>()?
        .into_pyobject(py)?
        .into_any())
}

/// Column names from a comma-separated string (or "lateral-line") or a sequence of str.
fn channel_names(channels: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let text = match channels.extract::<String>() {
        Ok(s) => s,
        Err(_) => channels
            .extract::<Vec<String>>()
            .map_err(|_| PyTypeError::new_err("channels must be a str or a sequence of str"))?
            .join(","),
    };
    sim_physics::array::ChannelList::parse(&text)
        .map(|l| l.names)
        .map_err(|e| PyValueError::new_err(format!("channels: {}", chain(&e))))
}

/// Windows as the library's channels in its order, each channel rounded to f32 as the CLI
/// parses a sample; and whether it was one window.
fn gather<T: Copy + Into<f64>>(
    view: ArrayViewD<'_, T>,
    names: &[String],
    given: Option<&[String]>,
) -> PyResult<(Vec<Vec<[f32; WINDOW_LEN]>>, bool)> {
    let shape = view.shape().to_vec();
    let shape_error = || {
        PyValueError::new_err(format!(
            "windows must have shape (channels, {WINDOW_LEN}) or ({WINDOW_LEN}, channels), \
             or a leading batch axis, not {shape:?}"
        ))
    };
    let (one, view) = match shape.len() {
        2 => (true, view.insert_axis(Axis(0))),
        3 => (false, view),
        _ => return Err(shape_error()),
    };
    let (c_axis, s_axis) = match (view.shape()[1], view.shape()[2]) {
        (c, WINDOW_LEN) if c != WINDOW_LEN => (1, 2),
        (WINDOW_LEN, c) if c != WINDOW_LEN => (2, 1),
        _ => return Err(shape_error()),
    };
    let have = view.shape()[c_axis];
    let column = columns(names, given, have)?;
    let mut batch = Vec::with_capacity(view.shape()[0]);
    for window in view.axis_iter(Axis(0)) {
        let mut out = vec![[0.0f32; WINDOW_LEN]; names.len()];
        for (dst, &col) in out.iter_mut().zip(&column) {
            let lane = window.index_axis(Axis(c_axis - 1), col);
            debug_assert_eq!(lane.len(), WINDOW_LEN, "sample axis {s_axis}");
            for (d, &x) in dst.iter_mut().zip(lane.iter()) {
                *d = x.into() as f32;
            }
        }
        batch.push(out);
    }
    Ok((batch, one))
}

/// For each library channel, the column of the input that holds it.
fn columns(names: &[String], given: Option<&[String]>, have: usize) -> PyResult<Vec<usize>> {
    let wanted = names.join(",");
    let Some(given) = given else {
        if have != names.len() {
            return Err(PyValueError::new_err(format!(
                "windows have {have} channels, the library's are {wanted} (name them with \
                 channels=)"
            )));
        }
        return Ok((0..have).collect());
    };
    if given.len() != have {
        return Err(PyValueError::new_err(format!(
            "channels names {} columns, the windows have {have}",
            given.len()
        )));
    }
    let mut sorted_given = given.to_vec();
    let mut sorted_wanted = names.to_vec();
    sorted_given.sort_unstable();
    sorted_wanted.sort_unstable();
    if sorted_given != sorted_wanted || have > ARRAY_MAX_CHANNELS {
        return Err(PyValueError::new_err(format!(
            "channels {}: the library's channels are {wanted}",
            given.join(",")
        )));
    }
    Ok(names
        .iter()
        .map(|n| given.iter().position(|g| g == n).unwrap_or(0))
        .collect())
}

/// Classifies every window in parallel, one scratch per thread.
fn run(table: &ArrayTable<'_>, batch: &[Vec<[f32; WINDOW_LEN]>]) -> Vec<Outcome> {
    batch
        .par_iter()
        .map_init(HostArrayScratch::new, |scratch, windows| {
            classifier_core::array::classify_array(table, windows, scratch)
                .map_err(|e: ArrayFeatureError| chain(&e))
        })
        .collect()
}
