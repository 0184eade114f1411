//! `DisturbanceObserver`: the DOB alone, holding the current for the next sample.

use super::convert::{
    arg_bandwidth, arg_force_constant, arg_i_a, arg_mass, arg_order, arg_sample_time, arg_x_a, cast, empty, inputs,
    run_chunked, signal, to_py_err, with_inputs, Array, Precision, Scalar,
};
use crate::{Dob, DobOrder, DobParams, DobState, Status};
use numpy::PyArrayMethods;
use pyo3::prelude::*;

/// The coefficients a runtime reports, in f64.
struct DobCoefficients {
    gain: [f64; 3],
    beta: f64,
    gamma: f64,
}

/// Object-safe face of the DOB in either scalar type.
trait DobRuntime: Send + Sync {
    fn step(&mut self, x_a: f64, i_a: f64) -> (f64, f64);
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Array<'py>,
        i_a: &Array<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)>;
    fn reset(&mut self);
    fn coefficients(&self) -> DobCoefficients;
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

impl<T: Scalar> DobRunner<T> {
    fn new(p: &DobParams<f64>) -> Result<Self, crate::Error> {
        Ok(Self {
            dob: dob_in(p)?,
            state: DobState::default(),
            previous_current: T::zero(),
        })
    }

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

    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Array<'py>,
        i_a: &Array<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let n = x_a.shape()[0];
        let velocity = empty::<T>(py, &[n], T::DTYPE)?;
        let disturbance = empty::<T>(py, &[n], T::DTYPE)?;
        {
            let (mut v_out, mut d_out) = (velocity.readwrite(), disturbance.readwrite());
            let (v_out, d_out) = (v_out.as_slice_mut()?, d_out.as_slice_mut()?);
            with_inputs!(inputs::<T>(&[x_a, i_a])?, |cols| run_chunked(py, n, |range| {
                for k in range {
                    (v_out[k], d_out[k]) = self.advance(cast(cols[0][k]), cast(cols[1][k]));
                }
            }))?;
        }
        Ok((velocity.into_any(), disturbance.into_any()))
    }

    fn reset(&mut self) {
        self.state = DobState::default();
        self.previous_current = T::zero();
    }

    fn health(&self) -> (u8, u32) {
        (self.state.status() as u8, self.state.rejected())
    }

    fn coefficients(&self) -> DobCoefficients {
        DobCoefficients {
            gain: self.dob.gain().map(T::to_f64),
            beta: self.dob.beta().to_f64(),
            gamma: self.dob.gamma().to_f64(),
        }
    }
}

/// Discrete disturbance observer (encoder position and current in; velocity and disturbance out).
#[pyclass(module = "arso._core")]
pub struct DisturbanceObserver {
    pub(crate) params: DobParams<f64>,
    pub(crate) precision: Precision,
    runtime: Box<dyn DobRuntime>,
}

#[pymethods]
impl DisturbanceObserver {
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
        let order = if order == 3 { DobOrder::Third } else { DobOrder::Second };
        let params = DobParams::new(mass, force_constant, bandwidth, sample_time, order);
        let precision = Precision::parse(dtype)?;
        // Validated in f64 first so the message does not depend on the precision.
        let checked = DobRunner::<f64>::new(&params).map_err(to_py_err)?;
        let runtime: Box<dyn DobRuntime> = match precision {
            Precision::F64 => Box::new(checked),
            Precision::F32 => Box::new(DobRunner::<f32>::new(&params).map_err(to_py_err)?),
        };
        Ok(Self {
            params,
            precision,
            runtime,
        })
    }

    /// One sample: encoder position and the current commanded now; returns (velocity, disturbance).
    fn step(
        &mut self,
        #[pyo3(from_py_with = arg_x_a)] x_a: f64,
        #[pyo3(from_py_with = arg_i_a)] i_a: f64,
    ) -> (f64, f64) {
        self.runtime.step(x_a, i_a)
    }

    /// Runs over arrays with the GIL released; returns (velocity, disturbance) arrays in the
    /// observer's dtype. Ctrl-C stops it within a few thousand samples with KeyboardInterrupt;
    /// the state is then the one after the last processed sample.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Bound<'py, PyAny>,
        i_a: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let x = signal(x_a, "x_a", None)?;
        let i = signal(i_a, "i_a", Some(x.shape()[0]))?;
        self.runtime.run(py, &x, &i)
    }

    /// Forgets the history (the next sample initialises the position estimate again).
    fn reset(&mut self) {
        self.runtime.reset();
    }

    /// The filter gain Lc on the innovation (third entry zero for the second order), as the runtime holds it.
    #[getter]
    fn gain(&self) -> [f64; 3] {
        self.runtime.coefficients().gain
    }

    /// Second order: innovation to disturbance estimate, d̂ = β e (N/m); zero for the third order.
    #[getter]
    fn beta(&self) -> f64 {
        self.runtime.coefficients().beta
    }

    /// Second order: velocity correction, v̂ = v[k|k] + γ e (1/s); zero for the third order.
    #[getter]
    fn gamma(&self) -> f64 {
        self.runtime.coefficients().gamma
    }

    #[getter]
    fn dtype(&self) -> &'static str {
        self.precision.name()
    }

    #[getter]
    fn order(&self) -> u8 {
        self.params.order as u8
    }

    /// Status code of the last step (see status_codes()): a NaN or infinite sample, or one
    /// that would make the state non-finite, is rejected and the previous output held.
    #[getter]
    fn status(&self) -> u8 {
        self.runtime.health().0
    }

    /// How many samples were rejected since construction or the last reset.
    #[getter]
    fn rejected(&self) -> u32 {
        self.runtime.health().1
    }

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "DisturbanceObserver(mass={}, force_constant={}, bandwidth={}, sample_time={}, order={}, dtype='{}')",
            p.mass,
            p.force_constant,
            p.bandwidth,
            p.sample_time,
            p.order as u8,
            self.precision.name()
        )
    }
}
