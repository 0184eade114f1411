//! Python bindings (feature `python`), module `arso._core`: one class a file.
//!
//! Each class holds its runtime behind a small object-safe trait that takes and returns
//! f64 (or builds its own numpy arrays), implemented once, generically, for every scalar
//! type and state count; the per-sample loops stay monomorphic and run with the GIL released.

mod convert;
mod dob;
mod estimator;
mod feedback;
mod observer;
mod rfob;

use crate::Status;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Largest observer size the bindings instantiate.
const MAX_STATES: usize = 16;

/// Instantiates `$build::<T, N>` for the run-time size `$n` (1 to MAX_STATES).
macro_rules! by_size {
    ($n:expr, $build:ident :: <$t:ty>, $($arg:expr),*) => {
        match $n {
            1 => $build::<$t, 1>($($arg),*), 2 => $build::<$t, 2>($($arg),*), 3 => $build::<$t, 3>($($arg),*),
            4 => $build::<$t, 4>($($arg),*), 5 => $build::<$t, 5>($($arg),*), 6 => $build::<$t, 6>($($arg),*),
            7 => $build::<$t, 7>($($arg),*), 8 => $build::<$t, 8>($($arg),*), 9 => $build::<$t, 9>($($arg),*),
            10 => $build::<$t, 10>($($arg),*), 11 => $build::<$t, 11>($($arg),*), 12 => $build::<$t, 12>($($arg),*),
            13 => $build::<$t, 13>($($arg),*), 14 => $build::<$t, 14>($($arg),*), 15 => $build::<$t, 15>($($arg),*),
            16 => $build::<$t, 16>($($arg),*),
            _ => unreachable!("sizes are checked before dispatch"),
        }
    };
}
pub(crate) use by_size;

/// Status codes of `run(...)["status"]`, as a dict name -> code.
#[pyfunction]
fn status_codes(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for s in [
        Status::Idle,
        Status::Accepted,
        Status::Clamped,
        Status::RejectedInput,
        Status::RejectedState,
    ] {
        d.set_item(format!("{s:?}"), s as u8)?;
    }
    Ok(d)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<dob::DisturbanceObserver>()?;
    m.add_class::<rfob::ReactionForceObserver>()?;
    m.add_class::<observer::PyLinearObserver>()?;
    m.add_class::<estimator::PyActionReactionEstimator>()?;
    m.add_class::<feedback::PyStateFeedback>()?;
    estimator::add_signals_type(m)?;
    m.add_function(wrap_pyfunction!(status_codes, m)?)?;
    m.add("MAX_STATES", MAX_STATES)?;
    Ok(())
}
