//! `transfemoral_knee._native`: the library's knee model and readers for
//! Python, behind the pure-Python face of `python/transfemoral_knee/`
//! (which takes DataFrames apart into columns and puts the results back in
//! the caller's kind). The same engine as the CLI and the FMU: evaluation
//! is `Coefficients::evaluate`, row by row, exactly as `knee evaluate`.
//!
//! Columns come in as numpy arrays and are read where they lie (a
//! contiguous float64 array is not copied); the evaluation runs with the
//! GIL released; the outputs are new arrays handed to numpy without a
//! copy. Errors are `KneeError` (a `ValueError`) with the library's
//! message: the file, the column or the row, the value and what to pass.
//! No `unsafe` here: pyo3 and rust-numpy own the boundary.

#![forbid(unsafe_code)]

mod analyze;
mod closed_loop;
mod error;
mod evaluate;
mod params;
mod readers;
mod swing;

use error::KneeError;
use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<params::Params>()?;
    m.add("KneeError", m.py().get_type::<KneeError>())?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_columns, m)?)?;
    m.add_function(wrap_pyfunction!(readers::read_trc, m)?)?;
    m.add_function(wrap_pyfunction!(readers::read_storage, m)?)?;
    m.add_function(wrap_pyfunction!(readers::read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(readers::read_osim_segments, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::names, m)?)?;
    m.add_function(wrap_pyfunction!(swing::simulate_swing, m)?)?;
    m.add_function(wrap_pyfunction!(analyze::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::batch_floor_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop::tune_loop, m)?)?;
    Ok(())
}
