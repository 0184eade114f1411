//! `DisturbanceObserver`: the DOB alone, holding the current for the next sample.

use super::convert::*;
use super::{build_runtime, runtime_methods};
use crate::{Dob, DobOrder, DobParams, DobState, Status};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// Object-safe face of the DOB in either scalar type.
trait DobRuntime: Send + Sync {
    fn step(&mut self, x_a: f64, i_a: f64) -> (f64, f64);
    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: [Out<'py>; 2]) -> PyAnyResult<'py>;
    fn reset(&mut self);
    /// (filter gain, β, γ) as the runtime holds them.
    fn coefficients(&self) -> ([f64; 3], f64, f64);
    /// (status code, rejected count) of the state.
    fn health(&self) -> (u8, u32);
}

/// The DOB with its state and the current it holds for the next sample.
struct DobRunner<T: Scalar> {
    dob: Dob<T>,
    state: DobState<T>,
    previous_current: T,
}

/// The parameters in the runtime's type (validated by `Dob::new` after the cast, so a value
/// that overflows f32 is refused).
pub(crate) fn dob_in<T: Scalar>(p: &DobParams<f64>) -> Result<Dob<T>, crate::Error> {
    Dob::new(&DobParams::new(
        T::of_f64(p.mass),
        T::of_f64(p.force_constant),
        T::of_f64(p.bandwidth),
        T::of_f64(p.sample_time),
        p.order,
    ))
}

fn dob_runtime<T: Scalar>(p: &DobParams<f64>) -> Result<Box<dyn DobRuntime>, crate::Error> {
    Ok(Box::new(DobRunner::<T> {
        dob: dob_in(p)?,
        state: DobState::default(),
        previous_current: T::zero(),
    }))
}

impl<T: Scalar> DobRunner<T> {
    #[inline]
    fn advance(&mut self, x: T, i: T) -> (T, T) {
        // The sample is (x_a[k], i_a[k]); a rejected one never happened, so the current of
        // the last accepted sample stays the one the next step integrates (runtime contract).
        let out = if i.is_finite() {
            self.dob.step(&mut self.state, x, self.previous_current)
        } else {
            self.state.reject(Status::RejectedInput)
        };
        if self.state.status().is_accepted() {
            self.previous_current = i;
        }
        (out.velocity, out.disturbance)
    }
}

impl<T: Scalar> DobRuntime for DobRunner<T> {
    fn step(&mut self, x_a: f64, i_a: f64) -> (f64, f64) {
        let (v, d) = self.advance(T::of_f64(x_a), T::of_f64(i_a));
        (v.to_f64(), d.to_f64())
    }

    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: [Out<'py>; 2]) -> PyAnyResult<'py> {
        let n = signals[0].shape()[0];
        let inputs = inputs::<T, 2>(signals)?;
        let [mut velocity, mut disturbance] = out_arrays::<T, 2>(py, out, &[n])?;
        let (v_out, d_out) = (velocity.as_slice_mut()?, disturbance.as_slice_mut()?);
        inputs.each(py, |k, [x, i]| (v_out[k], d_out[k]) = self.advance(x, i))?;
        Ok(PyTuple::new(py, [velocity.as_any(), disturbance.as_any()])?.into_any())
    }

    fn reset(&mut self) {
        self.state = DobState::default();
        self.previous_current = T::zero();
    }

    fn coefficients(&self) -> ([f64; 3], f64, f64) {
        let d = &self.dob;
        (d.gain().map(T::to_f64), d.beta().to_f64(), d.gamma().to_f64())
    }

    fn health(&self) -> (u8, u32) {
        (self.state.status() as u8, self.state.rejected())
    }
}

/// Discrete disturbance observer (encoder position and current in; velocity and disturbance out).
#[pyclass(module = "arso._core")]
pub struct DisturbanceObserver {
    pub(crate) params: DobParams<f64>,
    pub(crate) precision: Precision,
    runtime: Box<dyn DobRuntime>,
    /// The filter gain Lc on the innovation (third entry zero for the second order), as the runtime holds it.
    #[pyo3(get)]
    gain: [f64; 3],
    /// Second order: innovation to disturbance estimate, d̂ = β e (N/m); zero for the third order.
    #[pyo3(get)]
    beta: f64,
    /// Second order: velocity correction, v̂ = v[k|k] + γ e (1/s); zero for the third order.
    #[pyo3(get)]
    gamma: f64,
    /// The observer's order, 2 or 3.
    #[pyo3(get)]
    order: u8,
}

runtime_methods! {
    DisturbanceObserver,
    reset = "Forgets the history (the next sample initialises the position estimate again).",
    health = (status, rejected),
    run = (
        "Runs over x_a and i_a (n,) with the GIL released; returns (velocity, disturbance) arrays \
         in the observer's dtype, written into ``out=(velocity, disturbance)`` when given (two \
         C-contiguous arrays of shape (n,) in that dtype). Ctrl-C stops it within a few thousand \
         samples with KeyboardInterrupt; the state is then the one after the last processed sample.",
        OutLayout::Tuple,
        ["velocity", "disturbance"],
        x_a,
        i_a
    );

    #[new]
    #[pyo3(signature = (mass, force_constant, bandwidth, sample_time, order = 2, dtype = "float64"))]
    fn new(
        #[pyo3(from_py_with = arg_mass)] mass: f64,
        #[pyo3(from_py_with = arg_force_constant)] force_constant: f64,
        #[pyo3(from_py_with = arg_bandwidth)] bandwidth: f64,
        #[pyo3(from_py_with = arg_sample_time)] sample_time: f64,
        #[pyo3(from_py_with = arg_order)] order: u8,
        dtype: &str,
    ) -> PyResult<Self> {
        let dob_order = if order == 3 { DobOrder::Third } else { DobOrder::Second };
        let params = DobParams::new(mass, force_constant, bandwidth, sample_time, dob_order);
        let precision = Precision::parse(dtype)?;
        let runtime = build_runtime!(precision, dob_runtime(&params));
        let (gain, beta, gamma) = runtime.coefficients();
        Ok(Self { params, precision, runtime, gain, beta, gamma, order })
    }

    /// One sample: encoder position and the current commanded now; returns (velocity, disturbance).
    fn step(
        &mut self,
        #[pyo3(from_py_with = arg_x_a)] x_a: f64,
        #[pyo3(from_py_with = arg_i_a)] i_a: f64,
    ) -> (f64, f64) {
        self.runtime.step(x_a, i_a)
    }

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "DisturbanceObserver(mass={}, force_constant={}, bandwidth={}, sample_time={}, order={}, dtype='{}')",
            p.mass, p.force_constant, p.bandwidth, p.sample_time, self.order, self.precision.name()
        )
    }
}
