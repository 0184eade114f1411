//! `StateFeedback`: the runtime's state-feedback law, 1 to 16 observer states.

use super::convert::*;
use super::{build_runtime, runtime_methods, MAX_STATES};
use crate::StateFeedback;
use pyo3::prelude::*;

/// Object-safe face of `StateFeedback<T, NX>` for any T and NX (f64 in and out).
trait FeedbackRuntime: Send + Sync {
    fn update(&self, x_a: f64, v_a: f64, x_hat: &[f64], pending: f64, reference: f64, integral: f64) -> (f64, f64);
}

impl<T: Scalar, const NX: usize> FeedbackRuntime for StateFeedback<T, NX> {
    fn update(&self, x_a: f64, v_a: f64, x_hat: &[f64], pending: f64, reference: f64, integral: f64) -> (f64, f64) {
        let [x_a, v_a, pending, reference, integral] = [x_a, v_a, pending, reference, integral].map(T::of_f64);
        let x_hat = padded(x_hat, NX, 1);
        let (command, next) = StateFeedback::update(self, x_a, v_a, &x_hat, pending, reference, integral);
        (command.to_f64(), next.to_f64())
    }
}

/// The gains as given from Python, in f64.
#[derive(Clone)]
struct Gains {
    actuator_gain: [f64; 2],
    gain: Vec<f64>,
    reference_gain: f64,
    delay_gain: f64,
    current_limit: Option<f64>,
    /// `(integral_output, sample_time, integral_limit)` with `integral_gain`, when given.
    integral: Option<(Vec<f64>, f64, Option<f64>)>,
    integral_gain: f64,
}

fn sized_feedback<T: Scalar, const NX: usize>(g: &Gains) -> Result<Box<dyn FeedbackRuntime>, crate::Error> {
    let law = StateFeedback::<T, NX>::new(
        padded(&g.actuator_gain, 2, 1),
        padded(&g.gain, NX, 1),
        T::of_f64(g.reference_gain),
    )?
    .with_delay_gain(T::of_f64(g.delay_gain))?;
    let law = match g.current_limit {
        Some(limit) => law.with_current_limit(T::of_f64(limit))?,
        None => law,
    };
    let law = match &g.integral {
        Some((output, sample_time, limit)) => law.with_integral(
            padded(output, NX, 1),
            T::of_f64(g.integral_gain),
            T::of_f64(*sample_time),
            limit.map(T::of_f64),
        )?,
        None => law,
    };
    Ok(Box::new(law))
}

#[pyclass(name = "StateFeedback", module = "arso._core")]
pub struct PyStateFeedback {
    gains: Gains,
    precision: Precision,
    runtime: Box<dyn FeedbackRuntime>,
}

/// `command` and `update` read the same sample: `law_methods!(arg: type [=> parser], …)` writes
/// its arguments once, for both (a `#[pymethods]` block cannot expand a macro itself).
macro_rules! law_methods {
    ($($arg:ident: $ty:ty $(=> $parse:ident)?),+) => {
        law_methods!(@block ($($arg),+) $($(#[pyo3(from_py_with = $parse)])? $arg: $ty,)+);
    };
    (@block ($($arg:ident),+) $($sample:tt)*) => {
        runtime_methods! {
            PyStateFeedback;

            #[new]
            #[pyo3(signature = (actuator_gain, gain, reference_gain, delay_gain = 0.0, current_limit = None, dtype = "float64",
                                *, integral_output = None, integral_gain = 0.0, sample_time = None, integral_limit = None))]
            #[allow(clippy::too_many_arguments)]
            fn new(
                actuator_gain: &Bound<'_, PyAny>,
                gain: &Bound<'_, PyAny>,
                reference_gain: &Bound<'_, PyAny>,
                #[pyo3(from_py_with = arg_delay_gain)] delay_gain: f64,
                current_limit: Option<&Bound<'_, PyAny>>,
                dtype: &str,
                integral_output: Option<&Bound<'_, PyAny>>,
                #[pyo3(from_py_with = arg_integral_gain)] integral_gain: f64,
                sample_time: Option<&Bound<'_, PyAny>>,
                integral_limit: Option<&Bound<'_, PyAny>>,
            ) -> PyResult<Self> {
                let precision = Precision::parse(dtype)?;
                let nx = match real_array(gain, "gain")?.shape() {
                    [n] if *n > 0 && *n <= MAX_STATES => *n,
                    shape => {
                        let got = shape_str(shape);
                        let want = format!("a 1-D array of 1 to {MAX_STATES} gains on the observer's states");
                        return Err(err!("gain must be {want}, got shape {got}"));
                    }
                };
                let actuator = matrix(actuator_gain, "actuator_gain", 2, 1)?;
                let gains = Gains {
                    actuator_gain: [actuator[0], actuator[1]],
                    gain: matrix(gain, "gain", nx, 1)?,
                    reference_gain: number(reference_gain, "reference_gain")?,
                    delay_gain,
                    current_limit: current_limit.map(|c| number(c, "current_limit")).transpose()?,
                    integral: match (integral_output, sample_time) {
                        (Some(output), Some(ts)) => Some((
                            matrix(output, "integral_output", nx, 1)?,
                            number(ts, "sample_time")?,
                            integral_limit.map(|l| number(l, "integral_limit")).transpose()?,
                        )),
                        (None, None) if integral_gain == 0.0 && integral_limit.is_none() => None,
                        _ => {
                            let need = "integral_output, integral_gain and sample_time together";
                            return Err(err!("integral action needs {need}"));
                        }
                    },
                    integral_gain,
                };
                let runtime = build_runtime!(precision, nx => sized_feedback(&gains));
                Ok(Self {
                    gains,
                    precision,
                    runtime,
                })
            }

            /// The command −(k_a·[x_a, v_a] + K x̂) − k_p pending + N reference at zero integral,
            /// clipped; the pending command when the result is not finite.
            #[pyo3(signature = (x_a, v_a, x_hat, pending = 0.0, reference = 0.0))]
            fn command(&self, $($sample)*) -> PyResult<f64> {
                Ok(self.law_update($($arg),+, 0.0)?.0)
            }

            /// One sample of the law with the integral: (command, next integral), with
            /// conditional integration and the clamp; a non-finite sample holds both.
            #[pyo3(signature = (x_a, v_a, x_hat, pending = 0.0, reference = 0.0, integral = 0.0))]
            fn update(&self, $($sample)* #[pyo3(from_py_with = arg_integral)] integral: f64) -> PyResult<(f64, f64)> {
                self.law_update($($arg),+, integral)
            }

            /// The gain on the integral in A/(m s); 0 without integral action.
            #[getter]
            fn integral_gain(&self) -> f64 {
                self.gains.integral_gain
            }

            /// Number of observer states the gain multiplies.
            #[getter]
            fn nstates(&self) -> usize {
                self.gains.gain.len()
            }

            /// The current limit in A, or None.
            #[getter]
            fn current_limit(&self) -> Option<f64> {
                self.gains.current_limit
            }

            fn __repr__(&self) -> String {
                format!(
                    "StateFeedback(nstates={}, reference_gain={}, delay_gain={}, current_limit={:?}, integral_gain={}, dtype='{}')",
                    self.gains.gain.len(),
                    self.gains.reference_gain,
                    self.gains.delay_gain,
                    self.gains.current_limit,
                    self.gains.integral_gain,
                    self.precision.name()
                )
            }
        }
    };
}
law_methods!(
    x_a: &Bound<'_, PyAny>,
    v_a: &Bound<'_, PyAny>,
    x_hat: &Bound<'_, PyAny>,
    pending: f64 => arg_pending,
    reference: f64 => arg_reference
);

impl PyStateFeedback {
    fn law_update(
        &self,
        x_a: &Bound<'_, PyAny>,
        v_a: &Bound<'_, PyAny>,
        x_hat: &Bound<'_, PyAny>,
        pending: f64,
        reference: f64,
        integral: f64,
    ) -> PyResult<(f64, f64)> {
        let x_hat = matrix(x_hat, "x_hat", self.gains.gain.len(), 1)?;
        let (x_a, v_a) = (number(x_a, "x_a")?, number(v_a, "v_a")?);
        Ok(self.runtime.update(x_a, v_a, &x_hat, pending, reference, integral))
    }
}
