//! `ActionReactionEstimator`: DOB → RFOB → observer, the runtime firmware runs.

use super::convert::*;
use super::dob::{dob_in, DisturbanceObserver};
use super::observer::{linear_observer, Matrices, PyLinearObserver};
use super::rfob::{rfob_in, ReactionForceObserver};
use super::{build_runtime, runtime_methods};
use crate::{ActionReactionEstimator, Bounds, DobParams, EstimatorGains, RecoveryPolicy, RfobParams};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{IntoPyDict, PyType};

/// The results of `run`, the keys of its dict.
const RUN_RESULTS: [&str; 5] = ["x_hat", "v_a", "d", "f_reac", "status"];

/// Adds the `Signals` named tuple type to the module.
pub(crate) fn add_signals_type(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let namedtuple = py.import("collections")?.getattr("namedtuple")?;
    let fields = "velocity disturbance reaction_force rejected clamped status";
    let kwargs = [("module", "arso._core")].into_py_dict(py)?;
    let signals = namedtuple.call(("Signals", fields), Some(&kwargs))?;
    signals.setattr(
        "__doc__",
        "What the last step produced: velocity (m/s), disturbance (N), reaction_force (N), the \
         rejected and clamped sample counters, and the status code (see status_codes()).",
    )?;
    m.add("Signals", signals)
}

/// Object-safe face of `ActionReactionEstimator<T, NX>` for any T and NX.
trait EstimatorRuntime: Send + Sync {
    fn step(&mut self, x_a: f64, i_a: f64);
    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: [Out<'py>; 5]) -> PyAnyResult<'py>;
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny>;
    /// The last step's `Signals` (the named tuple type given).
    fn signals<'py>(&self, signals: &Bound<'py, PyType>) -> PyAnyResult<'py>;
    fn recoveries(&self) -> u32;
    fn reset(&mut self);
}

impl<T: Scalar, const NX: usize> EstimatorRuntime for ActionReactionEstimator<T, NX> {
    fn step(&mut self, x_a: f64, i_a: f64) {
        ActionReactionEstimator::step(self, T::of_f64(x_a), T::of_f64(i_a));
    }

    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: [Out<'py>; 5]) -> PyAnyResult<'py> {
        let n = signals[0].shape()[0];
        let inputs = inputs::<T, 2>(signals)?;
        let [x_hat, v_a, d, f_reac, status] = out;
        let mut x_hat = out_array::<T>(py, x_hat, &[n, NX])?;
        let [mut v_a, mut d, mut f_reac] = out_arrays::<T, 3>(py, [v_a, d, f_reac], &[n])?;
        let mut status = out_array::<u8>(py, status, &[n])?;
        let (x_out, v_out, d_out) = (x_hat.as_slice_mut()?, v_a.as_slice_mut()?, d.as_slice_mut()?);
        let (f_out, s_out) = (f_reac.as_slice_mut()?, status.as_slice_mut()?);
        let mut x_rows = x_out.chunks_exact_mut(NX);
        inputs.each(py, |k, [x, i]| {
            let estimate = ActionReactionEstimator::step(self, x, i);
            if let Some(row) = x_rows.next() {
                row.copy_from_slice(estimate.as_slice());
            }
            let s = self.state();
            (v_out[k], d_out[k], f_out[k]) = (s.velocity(), s.disturbance(), s.reaction_force());
            s_out[k] = s.status() as u8;
        })?;
        let arrays = [
            x_hat.as_any(),
            v_a.as_any(),
            d.as_any(),
            f_reac.as_any(),
            status.as_any(),
        ];
        Ok(RUN_RESULTS.into_iter().zip(arrays).into_py_dict(py)?.into_any())
    }

    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        filled(py, &[NX], self.state().estimate_slice().iter().copied())
    }

    fn signals<'py>(&self, signals: &Bound<'py, PyType>) -> PyAnyResult<'py> {
        let s = self.state();
        let [v, d, f] = [s.velocity(), s.disturbance(), s.reaction_force()].map(T::to_f64);
        signals.call1((v, d, f, s.rejected(), s.clamped(), s.status() as u8))
    }

    fn recoveries(&self) -> u32 {
        self.state().recoveries()
    }

    fn reset(&mut self) {
        ActionReactionEstimator::reset(self);
    }
}

/// What the estimator is built from, in f64 (cast to the runtime's type when built).
struct EstimatorParts {
    dob: DobParams<f64>,
    rfob: RfobParams<f64>,
    observer: Matrices,
    bounds: Option<((f64, f64), (f64, f64))>,
    recovery: RecoveryPolicy,
}

fn sized_estimator<T: Scalar, const NX: usize>(p: &EstimatorParts) -> Result<Box<dyn EstimatorRuntime>, crate::Error> {
    let mut gains = EstimatorGains::new(
        dob_in::<T>(&p.dob)?,
        rfob_in::<T>(&p.rfob)?,
        linear_observer(&p.observer)?,
    )?;
    gains = gains.with_recovery(p.recovery);
    if let Some((x, i)) = p.bounds {
        let bounds = Bounds::new((T::of_f64(x.0), T::of_f64(x.1)), (T::of_f64(i.0), T::of_f64(i.1)))?;
        gains = gains.with_bounds(bounds);
    }
    let initial = padded(&p.observer.initial, NX, 1);
    Ok(Box::new(ActionReactionEstimator::<T, NX>::with_initial(
        gains, initial,
    )?))
}

/// DOB → RFOB → linear observer with u = [x_a, v̂_a, i_a] and y = f̂_reac.
#[pyclass(name = "ActionReactionEstimator", module = "arso._core")]
pub struct PyActionReactionEstimator {
    precision: Precision,
    runtime: Box<dyn EstimatorRuntime>,
    /// Number of observer states.
    #[pyo3(get)]
    nx: usize,
}

static SIGNALS_TYPE: PyOnceLock<Py<PyType>> = PyOnceLock::new();

runtime_methods! {
    PyActionReactionEstimator,
    reset = "Starts over from x0 (counters restart).",
    run = (
        "Runs over x_a and i_a (n,) with the GIL released; returns a dict of arrays: x_hat \
         (n, nx), v_a, d, f_reac (n,) in the estimator's dtype and status (n,) uint8, written \
         into ``out`` when given (a dict with those five keys and C-contiguous arrays of those \
         shapes and dtypes). Ctrl-C stops it within a few thousand samples with \
         KeyboardInterrupt; the state (estimate, signals, counters) is then the one after the \
         last processed sample, and the results are discarded.",
        OutLayout::Dict,
        RUN_RESULTS,
        x_a,
        i_a
    );

    #[new]
    #[pyo3(signature = (dob, rfob, observer, position_bounds = None, current_bounds = None, reprime_after = 10))]
    fn new(
        dob: &Bound<'_, PyAny>,
        rfob: &Bound<'_, PyAny>,
        observer: &Bound<'_, PyAny>,
        position_bounds: Option<(f64, f64)>,
        current_bounds: Option<(f64, f64)>,
        #[pyo3(from_py_with = arg_reprime_after)] reprime_after: u32,
    ) -> PyResult<Self> {
        let dob = runtime_arg::<DisturbanceObserver>(dob, "dob")?;
        let rfob = runtime_arg::<ReactionForceObserver>(rfob, "rfob")?;
        let observer = runtime_arg::<PyLinearObserver>(observer, "observer")?;
        let precision = dob.precision;
        if rfob.precision != precision || observer.precision != precision {
            let names = [dob.precision, rfob.precision, observer.precision].map(Precision::name);
            return Err(err!("dob, rfob and observer must share one dtype, got {}", names.join(", ")));
        }
        let m = &observer.matrices;
        if m.nu != 3 || m.ny != 1 {
            let (nu, ny) = (m.nu, m.ny);
            return Err(err!("observer must have nu = 3 inputs [x_a, v_a, i_a] and ny = 1 output f_reac, \
                             got nu = {nu}, ny = {ny}"));
        }
        let bounds = match (position_bounds, current_bounds) {
            (None, None) => None,
            (Some(x), Some(i)) => Some((x, i)),
            _ => return Err(err!("position_bounds and current_bounds must be given together")),
        };
        let parts = EstimatorParts {
            dob: dob.params,
            rfob: rfob.params,
            observer: m.clone(),
            bounds,
            recovery: if reprime_after == 0 {
                RecoveryPolicy::never()
            } else {
                RecoveryPolicy::reprime_after(reprime_after).map_err(to_py_err)?
            },
        };
        let nx = m.nx;
        let runtime = build_runtime!(precision, nx => sized_estimator(&parts));
        Ok(Self { precision, runtime, nx })
    }

    /// One sample (timing contract: x_a[k] read at t_k, i_a[k] commanded at t_k); returns the estimate (nx,).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = arg_x_a)] x_a: f64,
        #[pyo3(from_py_with = arg_i_a)] i_a: f64,
    ) -> Bound<'py, PyAny> {
        self.runtime.step(x_a, i_a);
        self.runtime.estimate(py)
    }

    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.runtime.estimate(py)
    }

    /// Signals(velocity, disturbance, reaction_force, rejected, clamped, status) of the last step.
    fn signals<'py>(&self, py: Python<'py>) -> PyAnyResult<'py> {
        self.runtime.signals(SIGNALS_TYPE.import(py, "arso._core", "Signals")?)
    }

    /// How many times the estimator re-primed itself after `reprime_after` consecutive
    /// samples that would have made its state non-finite.
    #[getter]
    fn recoveries(&self) -> u32 {
        self.runtime.recoveries()
    }

    fn __repr__(&self) -> String {
        format!("ActionReactionEstimator(nx={}, dtype='{}')", self.nx, self.precision.name())
    }
}
