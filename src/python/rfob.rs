//! `ReactionForceObserver`: the RFOB alone.

use super::convert::*;
use super::{build_runtime, runtime_methods};
use crate::{Rfob, RfobParams, RfobState};
use pyo3::prelude::*;

/// Object-safe face of the RFOB in either scalar type.
trait RfobRuntime: Send + Sync {
    fn step(&mut self, disturbance: f64, velocity: f64, i_prev: f64) -> f64;
    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 3], out: [Out<'py>; 1]) -> PyAnyResult<'py>;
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

fn rfob_runtime<T: Scalar>(p: &RfobParams<f64>) -> Result<Box<dyn RfobRuntime>, crate::Error> {
    Ok(Box::new(RfobRunner::<T> {
        rfob: rfob_in(p)?,
        state: RfobState::default(),
    }))
}

impl<T: Scalar> RfobRuntime for RfobRunner<T> {
    fn step(&mut self, disturbance: f64, velocity: f64, i_prev: f64) -> f64 {
        let [d, v, i] = [disturbance, velocity, i_prev].map(T::of_f64);
        self.rfob.step(&mut self.state, d, v, i).to_f64()
    }

    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 3], out: [Out<'py>; 1]) -> PyAnyResult<'py> {
        let n = signals[0].shape()[0];
        let inputs = inputs::<T, 3>(signals)?;
        let [mut force] = out_arrays::<T, 1>(py, out, &[n])?;
        let (f_out, Self { rfob, state }) = (force.as_slice_mut()?, self);
        inputs.each(py, |k, [d, v, i]| f_out[k] = rfob.step(state, d, v, i))?;
        Ok(force.as_any().clone())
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
    /// The discrete low-pass pole exp(-g Ts), as the runtime holds it.
    #[pyo3(get)]
    pole: f64,
    /// The pseudo-derivative gain G Δm with G = (1 − a)/(a Ts) (kg/s), as the runtime holds it.
    #[pyo3(get)]
    pseudo_derivative: f64,
}

runtime_methods! {
    ReactionForceObserver,
    reset = "Resets the filter state to zero.",
    run = (
        "Runs over arrays (`i_prev[k]` is the current of the interval ending at sample k) with \
         the GIL released; returns the reaction force (n,) in the observer's dtype, written into \
         ``out`` when given (a C-contiguous array of that shape and dtype). Ctrl-C stops it with \
         KeyboardInterrupt, leaving the state after the last processed sample.",
        OutLayout::Array,
        ["reaction_force"],
        disturbance,
        velocity,
        i_prev
    );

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
        let runtime = build_runtime!(precision, rfob_runtime(&params));
        let (pole, pseudo_derivative) = runtime.coefficients();
        Ok(Self { params, precision, runtime, pole, pseudo_derivative })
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

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "ReactionForceObserver(bandwidth={}, sample_time={}, mass_error={}, force_constant_error={}, viscous={}, coulomb={}, coulomb_velocity={}, dtype='{}')",
            p.bandwidth, p.sample_time, p.mass_error, p.force_constant_error, p.viscous, p.coulomb, p.coulomb_velocity,
            self.precision.name()
        )
    }
}
