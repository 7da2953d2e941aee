//! `subscribe`: the results of a running pipeline (`classifier run`, `inspector demo`) as a
//! Python iterator, read with pipeline's own [`Receiver`] of the one
//! [`ClassificationResult`] type the inspector reads.
//!
//! iceoryx2 ports are bound to the thread that made them, so a background thread owns the
//! node and the subscriber and hands results over a channel; `__next__` waits on that channel
//! in short slices without the GIL and checks Python's signals between them, so Ctrl-C raises
//! `KeyboardInterrupt` at once. The node is made with iceoryx2's signal handling off: Python
//! keeps its own SIGINT handler (the binaries' nodes take SIGINT/SIGTERM over instead).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use classifier_core::WakeLabel;
use iceoryx2::prelude::*;
use pipeline::{ClassificationResult, IoxService, Receiver, ServiceNames, status};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::Flag;

/// How long one wait lasts before Python's signals are checked.
const SLICE: Duration = Duration::from_millis(100);
/// How long the background thread sleeps on the listener before it checks for a stop.
const LISTEN_SLICE: Duration = Duration::from_millis(50);
/// Longest wait for the background thread's node and subscriber.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// What the background thread hands over: a result with the monotonic ns it was taken, or why
/// it stopped.
type Delivery = Result<(ClassificationResult, u64), String>;

/// An iterator over the results of a running pipeline (see `subscribe`).
#[pyclass(module = "lateral_line")]
pub struct Subscription {
    state: Mutex<State>,
}

struct State {
    /// `None` only while a wait has it.
    results: Option<mpsc::Receiver<Delivery>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    timeout: Option<Duration>,
    left: Option<u64>,
    service: String,
}

impl State {
    fn close(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        self.left = Some(0);
    }
}

impl Drop for Subscription {
    fn drop(&mut self) {
        if let Ok(mut state) = self.state.lock() {
            state.close();
        }
    }
}

/// Subscribes to `namespace`'s results in the iceoryx2 domain `prefix` (default: the
/// environment's `LATERAL_LINE_IOX2_PREFIX`, else iceoryx2's): an iterator of `LiveResult`
/// that ends after `timeout` seconds without a result (None: never) or `max_results` results.
#[pyfunction]
#[pyo3(
    signature = (namespace=None, *, timeout=Some(10.0), max_results=None, prefix=None),
    text_signature = "(namespace=None, *, timeout=10.0, max_results=None, prefix=None)"
)]
pub fn subscribe(
    py: Python<'_>,
    namespace: Option<&str>,
    timeout: Option<f64>,
    max_results: Option<u64>,
    prefix: Option<String>,
) -> PyResult<Subscription> {
    let namespace = namespace.unwrap_or(pipeline::DEFAULT_NAMESPACE);
    let namespace = Flag::new("services", "SERVICES").parse(namespace, pipeline::cli::namespace)?;
    let timeout = match timeout {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            return Err(PyValueError::new_err(format!(
                "timeout {t}: must be a finite number of seconds >= 0, or None"
            )));
        }
        t => t.map(Duration::from_secs_f64),
    };
    let names = ServiceNames::new(&namespace);
    let service = names.results();
    let stop = Arc::new(AtomicBool::new(false));
    let (deliver, results) = mpsc::channel();
    let (ready, started) = mpsc::channel();
    let thread = {
        let stop = Arc::clone(&stop);
        std::thread::Builder::new()
            .name("lateral-line-subscribe".into())
            .spawn(move || listen(&names, prefix.as_deref(), &stop, &ready, &deliver))
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the subscriber: {e}")))?
    };
    let started = py.detach(move || started.recv_timeout(START_TIMEOUT));
    let failure = match started {
        Ok(Ok(())) => None,
        Ok(Err(why)) => Some(why),
        Err(_) => Some(format!("the subscriber on {service} did not start")),
    };
    let mut state = State {
        results: Some(results),
        stop,
        thread: Some(thread),
        timeout,
        left: max_results,
        service,
    };
    if let Some(why) = failure {
        state.close();
        return Err(PyRuntimeError::new_err(why));
    }
    Ok(Subscription {
        state: Mutex::new(state),
    })
}

/// The background thread: a node and a subscriber, then results into `deliver` until `stop`
/// or until nobody listens.
fn listen(
    names: &ServiceNames,
    prefix: Option<&str>,
    stop: &AtomicBool,
    ready: &mpsc::Sender<Result<(), String>>,
    deliver: &mpsc::Sender<Delivery>,
) {
    let opened = node(prefix).and_then(|node| {
        let receiver =
            Receiver::<ClassificationResult>::open(&node, names).map_err(|e| e.to_string())?;
        Ok((node, receiver))
    });
    let (node, receiver) = match opened {
        Ok(opened) => {
            let _ = ready.send(Ok(()));
            opened
        }
        Err(why) => {
            let _ = ready.send(Err(why));
            return;
        }
    };
    let mut sweep = pipeline::DeadNodeSweep::default();
    while !stop.load(Ordering::Relaxed) {
        sweep.tick(&node);
        // Woken by the publisher's notification or the slice's end; either way the drain below
        // reads the subscriber, so nothing waits for a later notification.
        let _ = receiver.listener().timed_wait(|_| {}, LISTEN_SLICE);
        let mut gone = false;
        let drained = receiver.drain(|result| {
            gone |= deliver
                .send(Ok((*result, pipeline::monotonic_ns())))
                .is_err();
        });
        if let Err(e) = drained {
            let _ = deliver.send(Err(e.to_string()));
            return;
        }
        if gone {
            return;
        }
    }
}

/// A node in the pipeline's iceoryx2 domain (or `prefix`'s) that leaves signals to Python.
fn node(prefix: Option<&str>) -> Result<Node<IoxService>, String> {
    let mut config = pipeline::iox2_config();
    if let Some(prefix) = prefix {
        config.global.prefix = FileName::new(prefix.as_bytes())
            .map_err(|e| format!("prefix {prefix:?} is no iceoryx2 file prefix: {e:?}"))?;
    }
    let name = NodeName::new("ll-python").map_err(|e| format!("{e:?}"))?;
    let node = pipeline::service::build_node(&name, &config).map_err(|e| e.to_string())?;
    let _ = node.try_cleanup_dead_nodes();
    Ok(node)
}

#[pymethods]
impl Subscription {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__(&self, py: Python<'_>) -> PyResult<Option<LiveResult>> {
        let mut state = self
            .state
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the subscription is in use by another thread"))?;
        if state.left == Some(0) {
            return Ok(None);
        }
        let deadline = state.timeout.map(|t| Instant::now() + t);
        loop {
            let slice = deadline.map_or(SLICE, |d| {
                d.saturating_duration_since(Instant::now()).min(SLICE)
            });
            let Some(results) = state.results.take() else {
                return Ok(None);
            };
            // The channel's receiver goes into the GIL-free wait and comes back with it.
            let (results, got) = py.detach(move || {
                let got = results.recv_timeout(slice);
                (results, got)
            });
            state.results = Some(results);
            match got {
                Ok(Ok((result, received_ns))) => {
                    if let Some(left) = state.left.as_mut() {
                        *left -= 1;
                    }
                    return Ok(Some(LiveResult {
                        result,
                        received_ns,
                    }));
                }
                Ok(Err(why)) => {
                    state.close();
                    return Err(PyRuntimeError::new_err(format!("{}: {why}", state.service)));
                }
                Err(RecvTimeoutError::Disconnected) => {
                    state.close();
                    return Ok(None);
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            // Ctrl-C: KeyboardInterrupt now, whatever the timeout.
            py.check_signals()?;
            if deadline.is_some_and(|d| Instant::now() >= d) {
                state.close();
                return Ok(None);
            }
        }
    }

    /// Stops the subscriber and frees its iceoryx2 resources (also on `with` exit and when
    /// garbage collected). Iteration ends.
    fn close(&self) {
        if let Ok(mut state) = self.state.lock() {
            state.close();
        }
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, _exc: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.close();
        false
    }

    /// The iceoryx2 service read, `NAMESPACE/results`.
    #[getter]
    fn service(&self) -> PyResult<String> {
        Ok(self
            .state
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the subscription is in use"))?
            .service
            .clone())
    }
}

/// One window's result from `classifier run`.
#[pyclass(frozen, module = "lateral_line")]
pub struct LiveResult {
    result: ClassificationResult,
    received_ns: u64,
}

fn label_name(byte: u8) -> Option<&'static str> {
    WakeLabel::from_u8(byte).map(WakeLabel::name)
}

#[pymethods]
impl LiveResult {
    /// The predicted label; "unknown" for a window no library wake is near; None for a window
    /// that was not classified (gap, non-finite samples, no fit: see `status`).
    #[getter]
    fn label(&self) -> Option<&'static str> {
        label_name(self.result.label).or((self.result.status & status::UNKNOWN != 0)
            .then_some(classifier_core::classify::UNKNOWN))
    }

    /// The true label the stream sent with the samples (None if unknown).
    #[getter]
    fn truth(&self) -> Option<&'static str> {
        label_name(self.result.truth)
    }

    /// The names of the status bits set ("gap", "mixed-wakes", "unknown", ...).
    #[getter]
    fn status(&self) -> Vec<&'static str> {
        status::names(self.result.status).collect()
    }

    /// Results the classifier published before this one.
    #[getter]
    fn result_seq(&self) -> u64 {
        self.result.result_seq
    }

    /// Index of the window in its stream.
    #[getter]
    fn window_index(&self) -> u64 {
        self.result.window_index
    }

    /// The wake of the window's last sample (0, 1, 2, ... per stream run).
    #[getter]
    fn wake_id(&self) -> u64 {
        self.result.wake_id
    }

    /// Random per stream run (changes when the publisher restarts).
    #[getter]
    fn stream_id(&self) -> u64 {
        self.result.stream_id
    }

    /// Distance to the nearest library entry (NaN without a label).
    #[getter]
    fn distance(&self) -> f32 {
        self.result.nearest_distance
    }

    /// The Gaussian fitted to the spectrum, (mu, a, sigma).
    #[getter]
    fn fit(&self) -> (f32, f32, f32) {
        let [mu, a, sigma] = self.result.fit;
        (mu, a, sigma)
    }

    /// The feature vector of the window.
    #[getter]
    fn features(&self) -> Vec<f32> {
        let n = usize::from(self.result.feature_count).min(self.result.features.len());
        self.result.features[..n].to_vec()
    }

    /// kNN votes per class {"2S", "E1", "O1", "O2"}.
    #[getter]
    fn votes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, count) in ["2S", "E1", "O1", "O2"].iter().zip(self.result.votes) {
            d.set_item(name, count)?;
        }
        Ok(d)
    }

    /// Single-sided amplitude spectrum over the fit band (bins 1, 2, ...).
    #[getter]
    fn spectrum(&self) -> Vec<f32> {
        self.result.spectrum.to_vec()
    }

    /// Nanoseconds from the publisher sending the window's last sample to this process
    /// taking the result (CLOCK_MONOTONIC, one machine).
    #[getter]
    fn latency_ns(&self) -> u64 {
        self.received_ns
            .saturating_sub(self.result.last_sample_sent_ns)
    }

    fn __repr__(&self) -> String {
        format!(
            "LiveResult(window {}, label={}, truth={}, distance={})",
            self.result.window_index,
            self.label().unwrap_or("-"),
            self.truth().unwrap_or("-"),
            self.result.nearest_distance
        )
    }
}
