//! `ActionReactionEstimator`: DOB → RFOB → observer, the runtime firmware runs.

use super::by_size;
use super::convert::{
    arg_i_a, arg_reprime_after, arg_x_a, cast, empty, filled, inputs, run_chunked, runtime_arg, signal, to_py_err,
    with_inputs, Array, Precision, Scalar,
};
use super::dob::{dob_in, DisturbanceObserver};
use super::observer::{linear_observer, Matrices, PyLinearObserver};
use super::rfob::{rfob_in, ReactionForceObserver};
use crate::{ActionReactionEstimator, Bounds, DobParams, EstimatorGains, RecoveryPolicy, RfobParams};
use numpy::PyArrayMethods;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

/// The fields of `signals()`, a named tuple.
const SIGNAL_FIELDS: [&str; 6] = [
    "velocity",
    "disturbance",
    "reaction_force",
    "rejected",
    "clamped",
    "status",
];

/// Adds the `Signals` named tuple type to the module.
pub(crate) fn add_signals_type(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("module", "arso._core")?;
    let signals = py
        .import("collections")?
        .getattr("namedtuple")?
        .call(("Signals", SIGNAL_FIELDS), Some(&kwargs))?;
    signals.setattr(
        "__doc__",
        "What the last step produced: velocity (m/s), disturbance (N), reaction_force (N), the \
         rejected and clamped sample counters, and the status code (see status_codes()).",
    )?;
    m.add("Signals", signals)
}

/// The last step's intermediate signals and counters, in f64.
struct Signals {
    velocity: f64,
    disturbance: f64,
    reaction_force: f64,
    rejected: u32,
    clamped: u32,
    status: u8,
}

/// Object-safe face of `ActionReactionEstimator<T, NX>` for any T and NX.
trait EstimatorRuntime: Send + Sync {
    fn step(&mut self, x_a: f64, i_a: f64);
    fn run<'py>(&mut self, py: Python<'py>, x_a: &Array<'py>, i_a: &Array<'py>) -> PyResult<Bound<'py, PyDict>>;
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny>;
    fn signals(&self) -> Signals;
    fn recoveries(&self) -> u32;
    fn reset(&mut self);
}

impl<T: Scalar, const NX: usize> EstimatorRuntime for ActionReactionEstimator<T, NX> {
    fn step(&mut self, x_a: f64, i_a: f64) {
        ActionReactionEstimator::step(self, T::of_f64(x_a), T::of_f64(i_a));
    }

    fn run<'py>(&mut self, py: Python<'py>, x_a: &Array<'py>, i_a: &Array<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = x_a.shape()[0];
        let x_hat = empty::<T>(py, &[n, NX], T::DTYPE)?;
        let [v_a, d, f_reac] = [(); 3].map(|_| empty::<T>(py, &[n], T::DTYPE));
        let (v_a, d, f_reac) = (v_a?, d?, f_reac?);
        let status = empty::<u8>(py, &[n], "uint8")?;
        {
            let (mut x_w, mut v_w, mut d_w, mut f_w, mut s_w) = (
                x_hat.readwrite(),
                v_a.readwrite(),
                d.readwrite(),
                f_reac.readwrite(),
                status.readwrite(),
            );
            let (x_out, v_out, d_out) = (x_w.as_slice_mut()?, v_w.as_slice_mut()?, d_w.as_slice_mut()?);
            let (f_out, s_out) = (f_w.as_slice_mut()?, s_w.as_slice_mut()?);
            with_inputs!(inputs::<T>(&[x_a, i_a])?, |cols| run_chunked(py, n, |range| {
                for k in range {
                    let estimate = ActionReactionEstimator::step(self, cast(cols[0][k]), cast(cols[1][k]));
                    let s = self.state();
                    x_out[k * NX..(k + 1) * NX].copy_from_slice(estimate.as_slice());
                    (v_out[k], d_out[k], f_out[k]) = (s.velocity(), s.disturbance(), s.reaction_force());
                    s_out[k] = s.status() as u8;
                }
            }))?;
        }
        let out = PyDict::new(py);
        out.set_item("x_hat", x_hat)?;
        out.set_item("v_a", v_a)?;
        out.set_item("d", d)?;
        out.set_item("f_reac", f_reac)?;
        out.set_item("status", status)?;
        Ok(out)
    }

    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        filled(py, &[NX], self.state().estimate_slice().iter().copied())
    }

    fn signals(&self) -> Signals {
        let s = self.state();
        Signals {
            velocity: s.velocity().to_f64(),
            disturbance: s.disturbance().to_f64(),
            reaction_force: s.reaction_force().to_f64(),
            rejected: s.rejected(),
            clamped: s.clamped(),
            status: s.status() as u8,
        }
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
    let initial = super::convert::padded(&p.observer.initial, NX, 1);
    Ok(Box::new(ActionReactionEstimator::<T, NX>::with_initial(
        gains, initial,
    )?))
}

/// DOB → RFOB → linear observer with u = [x_a, v̂_a, i_a] and y = f̂_reac.
#[pyclass(name = "ActionReactionEstimator", module = "arso._core")]
pub struct PyActionReactionEstimator {
    precision: Precision,
    nx: usize,
    runtime: Box<dyn EstimatorRuntime>,
}

static SIGNALS_TYPE: PyOnceLock<Py<PyType>> = PyOnceLock::new();

#[pymethods]
impl PyActionReactionEstimator {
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
        let dob = runtime_arg::<DisturbanceObserver>(dob, "dob", "DisturbanceObserver")?;
        let rfob = runtime_arg::<ReactionForceObserver>(rfob, "rfob", "ReactionForceObserver")?;
        let observer = runtime_arg::<PyLinearObserver>(observer, "observer", "LinearObserver")?;
        let precision = dob.precision;
        if rfob.precision != precision || observer.precision != precision {
            return Err(PyValueError::new_err(format!(
                "dob, rfob and observer must share one dtype, got {}, {}, {}",
                dob.precision.name(),
                rfob.precision.name(),
                observer.precision.name()
            )));
        }
        let m = &observer.matrices;
        if m.nu != 3 || m.ny != 1 {
            return Err(PyValueError::new_err(format!(
                "observer must have nu = 3 inputs [x_a, v_a, i_a] and ny = 1 output f_reac, got nu = {}, ny = {}",
                m.nu, m.ny
            )));
        }
        let bounds = match (position_bounds, current_bounds) {
            (None, None) => None,
            (Some(x), Some(i)) => Some((x, i)),
            _ => {
                return Err(PyValueError::new_err(
                    "position_bounds and current_bounds must be given together",
                ))
            }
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
        let runtime = match precision {
            Precision::F64 => by_size!(nx, sized_estimator::<f64>, &parts),
            Precision::F32 => by_size!(nx, sized_estimator::<f32>, &parts),
        }
        .map_err(to_py_err)?;
        Ok(Self { precision, nx, runtime })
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

    /// Runs over x_a and i_a (n,) with the GIL released; returns a dict of arrays: x_hat
    /// (n, nx), v_a, d, f_reac, status. Ctrl-C stops it within a few thousand samples with
    /// KeyboardInterrupt; the state (estimate, signals, counters) is then the one after the
    /// last processed sample, and the outputs are discarded.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Bound<'py, PyAny>,
        i_a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = signal(x_a, "x_a", None)?;
        let i = signal(i_a, "i_a", Some(x.shape()[0]))?;
        self.runtime.run(py, &x, &i)
    }

    /// Starts over from x0 (counters restart).
    fn reset(&mut self) {
        self.runtime.reset();
    }

    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.runtime.estimate(py)
    }

    /// Signals(velocity, disturbance, reaction_force, rejected, clamped, status) of the last step.
    fn signals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.runtime.signals();
        let signals = SIGNALS_TYPE.import(py, "arso._core", "Signals")?;
        signals.call1((
            s.velocity,
            s.disturbance,
            s.reaction_force,
            s.rejected,
            s.clamped,
            s.status,
        ))
    }

    /// How many times the estimator re-primed itself after `reprime_after` consecutive
    /// samples that would have made its state non-finite.
    #[getter]
    fn recoveries(&self) -> u32 {
        self.runtime.recoveries()
    }

    #[getter]
    fn nx(&self) -> usize {
        self.nx
    }

    #[getter]
    fn dtype(&self) -> &'static str {
        self.precision.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "ActionReactionEstimator(nx={}, dtype='{}')",
            self.nx,
            self.precision.name()
        )
    }
}
