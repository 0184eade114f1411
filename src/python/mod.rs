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
mod output;
mod rfob;

use crate::Status;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Largest observer size the bindings instantiate.
const MAX_STATES: usize = 16;

/// A runtime built by `$build::<T>(args)`, or by `$build::<T, N>(args)` for `$n` states (1 to
/// MAX_STATES), in the chosen precision; built in f64 first, so that a refusal's message does
/// not depend on it.
macro_rules! build_runtime {
    ($precision:expr, $build:ident $args:tt) => {
        $crate::python::build_runtime!(@pick $precision, $build::<f64> $args, $build::<f32> $args)
    };
    ($precision:expr, $n:expr => $build:ident $args:tt) => {
        $crate::python::build_runtime!(@pick $precision,
            $crate::python::build_runtime!(@size $n, $build::<f64> $args, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
            $crate::python::build_runtime!(@size $n, $build::<f32> $args, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16))
    };
    (@size $n:expr, $build:ident::<$t:ty> $args:tt, $($size:literal)+) => {
        match $n {
            $($size => $build::<$t, $size> $args,)+
            _ => unreachable!("sizes are checked before dispatch"),
        }
    };
    (@pick $precision:expr, $wide:expr, $narrow:expr) => {{
        let wide = $wide.map_err($crate::python::convert::to_py_err)?;
        match $precision {
            $crate::python::convert::Precision::F64 => wide,
            $crate::python::convert::Precision::F32 => $narrow.map_err($crate::python::convert::to_py_err)?,
        }
    }};
}
pub(crate) use build_runtime;

/// A class's whole `#[pymethods]` block: its own methods, passed in as tokens, and the ones
/// the runtime classes share, written once here. (`#[pymethods]` cannot expand a macro inside
/// its block, but it sees this one's expansion.) Each class holds `precision: Precision` and
/// `runtime: Box<dyn …>`. `reset = "doc"` adds `reset()` for a runtime with `reset(&mut self)`;
/// `health = (status, rejected)` the two getters of a runtime with `health() -> (u8, u32)`;
/// `run = ("doc", layout, names, signal, …)` the `run(signal, …, *, out=None)` of a runtime
/// whose `run` takes the 1-D signals and the results' [`convert::Out`]s.
macro_rules! runtime_methods {
    (
        $class:ident
        $(, reset = $reset_doc:literal)?
        $(, health = ($status:ident, $rejected:ident))?
        $(, run = ($run_doc:literal, $layout:expr, $names:expr, $($signal:ident),+))?;
        $($own:tt)*
    ) => {
        #[pyo3::pymethods]
        impl $class {
            $($own)*

            /// The runtime's scalar type, 'float64' or 'float32'.
            #[getter]
            fn dtype(&self) -> &'static str {
                self.precision.name()
            }

            $(
                #[doc = $reset_doc]
                fn reset(&mut self) {
                    self.runtime.reset();
                }
            )?

            $(
                /// Status code of the last step (see status_codes()): a NaN or infinite sample, or one
                /// that would make the state non-finite, is rejected and the previous output held.
                #[getter]
                fn $status(&self) -> u8 {
                    self.runtime.health().0
                }

                /// How many samples were rejected since construction or the last reset.
                #[getter]
                fn $rejected(&self) -> u32 {
                    self.runtime.health().1
                }
            )?

            $(
                #[doc = $run_doc]
                #[pyo3(signature = ($($signal),+, *, out = None))]
                fn run<'py>(
                    &mut self,
                    py: pyo3::Python<'py>,
                    $($signal: &pyo3::Bound<'py, pyo3::PyAny>,)+
                    out: Option<&pyo3::Bound<'py, pyo3::PyAny>>,
                ) -> $crate::python::convert::PyAnyResult<'py> {
                    let signals = $crate::python::convert::signals([$(($signal, stringify!($signal))),+])?;
                    let out = $crate::python::convert::split_out(out, $layout, $names)?;
                    self.runtime.run(py, signals.each_ref(), out)
                }
            )?
        }
    };
}
pub(crate) use runtime_methods;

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
