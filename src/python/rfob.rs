//! `ReactionForceObserver`: the RFOB alone.

use super::convert::{
    arg_bandwidth, arg_coulomb, arg_coulomb_velocity, arg_disturbance, arg_force_constant_error, arg_i_prev,
    arg_mass_error, arg_sample_time, arg_velocity, arg_viscous, cast, empty, inputs, run_chunked, signal, to_py_err,
    with_inputs, Array, Precision, Scalar,
};
use crate::{Rfob, RfobParams, RfobState};
use numpy::PyArrayMethods;
use pyo3::prelude::*;

/// Object-safe face of the RFOB in either scalar type.
trait RfobRuntime: Send + Sync {
    fn step(&mut self, disturbance: f64, velocity: f64, i_prev: f64) -> f64;
    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 3]) -> PyResult<Bound<'py, PyAny>>;
    fn reset(&mut self);
    /// (pole, pseudo-derivative gain) as the runtime holds them.
    fn coefficients(&self) -> (f64, f64);
}

/// The parameters in the runtime's type (validated by `Rfob::new` after the cast).
pub(crate) fn rfob_in<T: Scalar>(p: &RfobParams<f64>) -> Result<Rfob<T>, crate::Error> {
    Rfob::new(&RfobParams {
        bandwidth: T::of_f64(p.bandwidth),
        sample_time: T::of_f64(p.sample_time),
        mass_error: T::of_f64(p.mass_error),
        force_constant_error: T::of_f64(p.force_constant_error),
        viscous: T::of_f64(p.viscous),
        coulomb: T::of_f64(p.coulomb),
        coulomb_velocity: T::of_f64(p.coulomb_velocity),
    })
}

struct RfobRunner<T: Scalar> {
    rfob: Rfob<T>,
    state: RfobState<T>,
}

impl<T: Scalar> RfobRuntime for RfobRunner<T> {
    fn step(&mut self, disturbance: f64, velocity: f64, i_prev: f64) -> f64 {
        let f = self.rfob.step(
            &mut self.state,
            T::of_f64(disturbance),
            T::of_f64(velocity),
            T::of_f64(i_prev),
        );
        f.to_f64()
    }

    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 3]) -> PyResult<Bound<'py, PyAny>> {
        let n = signals[0].shape()[0];
        let force = empty::<T>(py, &[n], T::DTYPE)?;
        {
            let mut f_out = force.readwrite();
            let f_out = f_out.as_slice_mut()?;
            let Self { rfob, state } = self;
            with_inputs!(inputs::<T>(&signals)?, |cols| run_chunked(py, n, |range| {
                for k in range {
                    f_out[k] = rfob.step(state, cast(cols[0][k]), cast(cols[1][k]), cast(cols[2][k]));
                }
            }))?;
        }
        Ok(force.into_any())
    }

    fn reset(&mut self) {
        self.state = RfobState::default();
    }

    fn coefficients(&self) -> (f64, f64) {
        (self.rfob.pole().to_f64(), self.rfob.pseudo_derivative().to_f64())
    }
}

/// Reaction force observer, eq. 10 of the paper with an exact discrete pole.
#[pyclass(module = "arso._core")]
pub struct ReactionForceObserver {
    pub(crate) params: RfobParams<f64>,
    pub(crate) precision: Precision,
    runtime: Box<dyn RfobRuntime>,
}

#[pymethods]
impl ReactionForceObserver {
    #[new]
    #[pyo3(signature = (bandwidth, sample_time, mass_error = 0.0, force_constant_error = 0.0, viscous = 0.0, coulomb = 0.0, coulomb_velocity = 0.0, dtype = "float64"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = arg_bandwidth)] bandwidth: f64,
        #[pyo3(from_py_with = arg_sample_time)] sample_time: f64,
        #[pyo3(from_py_with = arg_mass_error)] mass_error: f64,
        #[pyo3(from_py_with = arg_force_constant_error)] force_constant_error: f64,
        #[pyo3(from_py_with = arg_viscous)] viscous: f64,
        #[pyo3(from_py_with = arg_coulomb)] coulomb: f64,
        #[pyo3(from_py_with = arg_coulomb_velocity)] coulomb_velocity: f64,
        dtype: &str,
    ) -> PyResult<Self> {
        let params = RfobParams {
            bandwidth,
            sample_time,
            mass_error,
            force_constant_error,
            viscous,
            coulomb,
            coulomb_velocity,
        };
        let precision = Precision::parse(dtype)?;
        // Validated in f64 first so the message does not depend on the precision.
        let checked = rfob_in::<f64>(&params).map_err(to_py_err)?;
        let runtime: Box<dyn RfobRuntime> = match precision {
            Precision::F64 => Box::new(RfobRunner {
                rfob: checked,
                state: RfobState::default(),
            }),
            Precision::F32 => Box::new(RfobRunner {
                rfob: rfob_in::<f32>(&params).map_err(to_py_err)?,
                state: RfobState::default(),
            }),
        };
        Ok(Self {
            params,
            precision,
            runtime,
        })
    }

    /// One sample: disturbance, velocity and the current of the last interval; returns the reaction force.
    fn step(
        &mut self,
        #[pyo3(from_py_with = arg_disturbance)] disturbance: f64,
        #[pyo3(from_py_with = arg_velocity)] velocity: f64,
        #[pyo3(from_py_with = arg_i_prev)] i_prev: f64,
    ) -> f64 {
        self.runtime.step(disturbance, velocity, i_prev)
    }

    /// Runs over arrays (`i_prev[k]` is the current of the interval ending at sample k) with
    /// the GIL released. Ctrl-C stops it with KeyboardInterrupt, leaving the state after the
    /// last processed sample.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        disturbance: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        i_prev: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = signal(disturbance, "disturbance", None)?;
        let n = Some(d.shape()[0]);
        let v = signal(velocity, "velocity", n)?;
        let i = signal(i_prev, "i_prev", n)?;
        self.runtime.run(py, [&d, &v, &i])
    }

    /// Resets the filter state to zero.
    fn reset(&mut self) {
        self.runtime.reset();
    }

    #[getter]
    fn dtype(&self) -> &'static str {
        self.precision.name()
    }

    /// The discrete low-pass pole exp(-g Ts), as the runtime holds it.
    #[getter]
    fn pole(&self) -> f64 {
        self.runtime.coefficients().0
    }

    /// The pseudo-derivative gain G Δm with G = (1 − a)/(a Ts) (kg/s), as the runtime holds it.
    #[getter]
    fn pseudo_derivative(&self) -> f64 {
        self.runtime.coefficients().1
    }

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "ReactionForceObserver(bandwidth={}, sample_time={}, mass_error={}, force_constant_error={}, viscous={}, coulomb={}, coulomb_velocity={}, dtype='{}')",
            p.bandwidth, p.sample_time, p.mass_error, p.force_constant_error, p.viscous, p.coulomb, p.coulomb_velocity,
            self.precision.name()
        )
    }
}
