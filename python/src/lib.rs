//! `lateral_line._native`: the simulator, the classifier and the live pipeline for Python.
//!
//! The Python package `lateral_line` (python/lateral_line/) re-exports everything defined here
//! and documents it (`_native.pyi`). Each part lives in its own module:
//!
//! - [`args`]: the command line's argument checks applied to keyword arguments, so a bad value
//!   raises the line `sim-publisher` or `classifier` prints for it;
//! - [`sim`]: `signal`, `regime`, `dataset` (sim-physics);
//! - [`library`]: `Library`, the embedded or a loaded classifier library (single-sensor or
//!   array);
//! - [`classify`]: `classify` over one window or a batch (classifier-core, rayon, no GIL);
//! - [`array`]: `classify_array` over the windows of a lateral line (classifier-core's array
//!   mode, as `classifier file --array`);
//! - [`live`]: `subscribe`, the results of a running pipeline (pipeline's message type).

use pyo3::prelude::*;

mod args;
mod array;
mod classify;
mod library;
mod live;
mod sim;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sim::signal, m)?)?;
    m.add_function(wrap_pyfunction!(sim::regime, m)?)?;
    m.add_function(wrap_pyfunction!(sim::dataset, m)?)?;
    m.add_function(wrap_pyfunction!(sim::channel_names, m)?)?;
    m.add_class::<library::Library>()?;
    m.add_class::<classify::Record>()?;
    m.add_function(wrap_pyfunction!(classify::classify, m)?)?;
    m.add_class::<array::ArrayRecord>()?;
    m.add_function(wrap_pyfunction!(array::classify_array, m)?)?;
    m.add_class::<live::Subscription>()?;
    m.add_class::<live::LiveResult>()?;
    m.add_function(wrap_pyfunction!(live::subscribe, m)?)?;
    m.add("WINDOW_LEN", classifier_core::config::WINDOW_LEN)?;
    m.add("DT", classifier_core::config::DT)?;
    m.add("K_MAX", classifier_core::config::K_MAX)?;
    Ok(())
}
