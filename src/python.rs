//! Python bindings (feature `python`): thin wrappers that validate numpy input, copy it in,
//! release the GIL for batch loops and return numpy arrays.
//!
//! Const-generic sizes are chosen at run time here: each class holds a boxed runtime of the
//! right `NX` behind a small object-safe trait, so the per-sample loop stays monomorphic.

use crate::{
    ActionReactionEstimator, ArsoObserver, Bounds, Dob, DobOrder, DobParams, DobState, EstimatorGains, EstimatorState,
    Form, LinearObserver, ObserverState, Rfob, RfobParams, RfobState, Status,
};
use nalgebra::{RealField, SMatrix, SVector};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::PyClass;

/// Largest observer size the bindings instantiate.
const MAX_STATES: usize = 16;
/// The generic observer's inputs and outputs are zero-padded to these sizes (exact: padded
/// entries multiply zeros and add zeros), so one instantiation per state count suffices.
const PAD_INPUTS: usize = 3;
const PAD_OUTPUTS: usize = 2;

/// The two scalar types the runtime is exposed in.
trait Scalar: RealField + Copy + numpy::Element + Send + Sync + 'static {
    fn of_f64(v: f64) -> Self;
}
impl Scalar for f64 {
    fn of_f64(v: f64) -> Self {
        v
    }
}
impl Scalar for f32 {
    fn of_f64(v: f64) -> Self {
        v as f32
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Precision {
    F64,
    F32,
}

fn precision(dtype: &str) -> PyResult<Precision> {
    match dtype {
        "float64" | "f64" | "double" => Ok(Precision::F64),
        "float32" | "f32" | "single" => Ok(Precision::F32),
        other => Err(PyValueError::new_err(format!(
            "dtype must be 'float64' or 'float32', got {other:?}"
        ))),
    }
}

fn dtype_name(p: Precision) -> &'static str {
    match p {
        Precision::F64 => "float64",
        Precision::F32 => "float32",
    }
}

fn to_py_err(e: crate::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

// ---------------------------------------------------------------- numpy input validation

/// A real-valued array converted to float64, with its shape; clear errors name the argument.
fn real_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| PyTypeError::new_err(format!("{name} must be array-like of real numbers")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{name} must hold real numbers, got dtype {dtype}"
        )));
    }
    let arr = arr.call_method1("astype", ("float64",))?;
    let arr = arr
        .cast_into::<numpy::PyArrayDyn<f64>>()
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    let shape = arr.shape().to_vec();
    let view = arr.readonly();
    let data: Vec<f64> = view.as_array().iter().copied().collect(); // row-major, any strides
    Ok((shape, data))
}

fn shape_str(shape: &[usize]) -> String {
    match shape.len() {
        0 => "() (a scalar)".to_string(),
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// A matrix of exactly `rows × cols` (a length-`n` vector is accepted where one dimension is 1).
fn matrix(obj: &Bound<'_, PyAny>, name: &str, rows: usize, cols: usize) -> PyResult<Vec<f64>> {
    let (shape, data) = real_array(obj, name)?;
    let fits = match shape.len() {
        2 => shape[0] == rows && shape[1] == cols,
        1 => (rows == 1 && shape[0] == cols) || (cols == 1 && shape[0] == rows),
        0 => rows == 1 && cols == 1,
        _ => false,
    };
    if !fits {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({rows}, {cols}), got {}",
            shape_str(&shape)
        )));
    }
    Ok(data)
}

/// A square matrix; returns its size.
fn square(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(usize, Vec<f64>)> {
    let (shape, data) = real_array(obj, name)?;
    if shape.len() != 2 || shape[0] != shape[1] || shape[0] == 0 {
        return Err(PyValueError::new_err(format!(
            "{name} must be a square 2-D array (n, n), got {}",
            shape_str(&shape)
        )));
    }
    Ok((shape[0], data))
}

/// A 1-D signal; its length is checked against `expected` when given.
fn signal(obj: &Bound<'_, PyAny>, name: &str, expected: Option<usize>) -> PyResult<Vec<f64>> {
    let (shape, data) = real_array(obj, name)?;
    if shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{name} must be 1-D with shape (n,), got {}",
            shape_str(&shape)
        )));
    }
    if let Some(n) = expected {
        if shape[0] != n {
            return Err(PyValueError::new_err(format!(
                "{name} must have the same length as the first signal ({n},), got ({},)",
                shape[0]
            )));
        }
    }
    Ok(data)
}

/// A batch of vectors of width `width`, shape (n, width); (n,) is accepted when width is 1.
fn batch(obj: &Bound<'_, PyAny>, name: &str, width: usize) -> PyResult<(usize, Vec<f64>)> {
    let (shape, data) = real_array(obj, name)?;
    match shape.as_slice() {
        [n, w] if *w == width => Ok((*n, data)),
        [n] if width == 1 => Ok((*n, data)),
        _ => Err(PyValueError::new_err(format!(
            "{name} must have shape (n, {width}), got {}",
            shape_str(&shape)
        ))),
    }
}

/// A real number; a wrong type gets a message naming the argument (pyo3's own only says
/// "must be real number" and puts the name in a note).
fn number(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    obj.extract::<f64>().map_err(|_| {
        let kind = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".to_string());
        PyTypeError::new_err(format!("{name} must be a real number, got {kind}"))
    })
}

/// `from_py_with` converters, one per scalar argument, so each error names its argument.
macro_rules! number_args {
    ($($f:ident => $name:literal),* $(,)?) => {
        $(fn $f(obj: &Bound<'_, PyAny>) -> PyResult<f64> { number(obj, $name) })*
    };
}
number_args!(
    arg_mass => "mass", arg_force_constant => "force_constant", arg_bandwidth => "bandwidth",
    arg_sample_time => "sample_time", arg_mass_error => "mass_error",
    arg_force_constant_error => "force_constant_error", arg_viscous => "viscous", arg_coulomb => "coulomb",
    arg_coulomb_velocity => "coulomb_velocity", arg_x_a => "x_a", arg_i_a => "i_a",
);

/// A runtime object argument of the expected class, with a message naming the argument.
fn runtime_arg<'py, T: PyClass>(obj: &Bound<'py, PyAny>, name: &str, class: &str) -> PyResult<PyRef<'py, T>> {
    obj.extract::<PyRef<'py, T>>().map_err(|_| {
        let kind = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".to_string());
        PyTypeError::new_err(format!("{name} must be an arso.{class}, got {kind}"))
    })
}

fn padded<T: Scalar, const R: usize, const C: usize>(data: &[f64], rows: usize, cols: usize) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|r, c| {
        if r < rows && c < cols {
            T::of_f64(data[r * cols + c])
        } else {
            T::zero()
        }
    })
}

fn out_2d<'py, T: Scalar>(py: Python<'py>, rows: usize, cols: usize, data: Vec<T>) -> Bound<'py, PyArray2<T>> {
    Array2::from_shape_vec((rows, cols), data)
        .expect("shape matches length by construction")
        .into_pyarray(py)
}

// ---------------------------------------------------------------- disturbance observer

#[derive(Clone, Copy)]
struct DobRunner<T: Scalar> {
    dob: Dob<T>,
    state: DobState<T>,
    previous_current: T,
}

impl<T: Scalar> DobRunner<T> {
    fn new(p: &DobParams<f64>) -> Result<Self, crate::Error> {
        let params = DobParams::new(
            T::of_f64(p.mass),
            T::of_f64(p.force_constant),
            T::of_f64(p.bandwidth),
            T::of_f64(p.sample_time),
            p.order,
        );
        Ok(Self {
            dob: Dob::new(&params)?,
            state: DobState::default(),
            previous_current: T::zero(),
        })
    }
    fn step(&mut self, x: T, i: T) -> (T, T) {
        let out = self.dob.step(&mut self.state, x, self.previous_current);
        self.previous_current = i;
        (out.velocity, out.disturbance)
    }
}

enum AnyDob {
    F64(DobRunner<f64>),
    F32(DobRunner<f32>),
}

/// Discrete disturbance observer (encoder position and current in; velocity and disturbance out).
#[pyclass(module = "arso._core")]
pub struct DisturbanceObserver {
    params: DobParams<f64>,
    precision: Precision,
    runner: AnyDob,
}

fn dob_params(mass: f64, force_constant: f64, bandwidth: f64, sample_time: f64, order: u8) -> PyResult<DobParams<f64>> {
    let order = match order {
        2 => DobOrder::Second,
        3 => DobOrder::Third,
        other => return Err(PyValueError::new_err(format!("order must be 2 or 3, got {other}"))),
    };
    Ok(DobParams::new(mass, force_constant, bandwidth, sample_time, order))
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
        order: u8,
        dtype: &str,
    ) -> PyResult<Self> {
        let params = dob_params(mass, force_constant, bandwidth, sample_time, order)?;
        let precision = precision(dtype)?;
        // Validated in f64 first so the message does not depend on the precision.
        let checked = DobRunner::<f64>::new(&params).map_err(to_py_err)?;
        let runner = match precision {
            Precision::F64 => AnyDob::F64(checked),
            Precision::F32 => AnyDob::F32(DobRunner::new(&params).map_err(to_py_err)?),
        };
        Ok(Self {
            params,
            precision,
            runner,
        })
    }

    /// One sample: encoder position and the current commanded now; returns (velocity, disturbance).
    fn step(
        &mut self,
        #[pyo3(from_py_with = arg_x_a)] x_a: f64,
        #[pyo3(from_py_with = arg_i_a)] i_a: f64,
    ) -> (f64, f64) {
        match &mut self.runner {
            AnyDob::F64(r) => r.step(x_a, i_a),
            AnyDob::F32(r) => {
                let (v, d) = r.step(x_a as f32, i_a as f32);
                (v as f64, d as f64)
            }
        }
    }

    /// Runs over arrays; returns (velocity, disturbance) arrays in the observer's dtype.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Bound<'py, PyAny>,
        i_a: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let x = signal(x_a, "x_a", None)?;
        let i = signal(i_a, "i_a", Some(x.len()))?;
        fn go<'py, T: Scalar>(
            py: Python<'py>,
            r: &mut DobRunner<T>,
            x: &[f64],
            i: &[f64],
        ) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
            let (v, d) = py.detach(|| {
                let mut v = Vec::with_capacity(x.len());
                let mut d = Vec::with_capacity(x.len());
                for (&xk, &ik) in x.iter().zip(i) {
                    let (vk, dk) = r.step(T::of_f64(xk), T::of_f64(ik));
                    v.push(vk);
                    d.push(dk);
                }
                (v, d)
            });
            (
                PyArray1::from_vec(py, v).into_any(),
                PyArray1::from_vec(py, d).into_any(),
            )
        }
        Ok(match &mut self.runner {
            AnyDob::F64(r) => go(py, r, &x, &i),
            AnyDob::F32(r) => go(py, r, &x, &i),
        })
    }

    /// Forgets the history (the next sample initialises the position estimate again).
    fn reset(&mut self) -> PyResult<()> {
        *self = Self::new(
            self.params.mass,
            self.params.force_constant,
            self.params.bandwidth,
            self.params.sample_time,
            self.params.order as u8,
            dtype_name(self.precision),
        )?;
        Ok(())
    }

    /// The filter gain Lc on the innovation (third entry zero for the second order).
    #[getter]
    fn gain(&self) -> [f64; 3] {
        match &self.runner {
            AnyDob::F64(r) => r.dob.gain(),
            AnyDob::F32(r) => r.dob.gain().map(|g| g as f64),
        }
    }

    #[getter]
    fn dtype(&self) -> &'static str {
        dtype_name(self.precision)
    }

    #[getter]
    fn order(&self) -> u8 {
        self.params.order as u8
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
            dtype_name(self.precision)
        )
    }
}

// ---------------------------------------------------------------- reaction force observer

fn rfob_params<T: Scalar>(p: &RfobParams<f64>) -> RfobParams<T> {
    RfobParams {
        bandwidth: T::of_f64(p.bandwidth),
        sample_time: T::of_f64(p.sample_time),
        mass_error: T::of_f64(p.mass_error),
        force_constant_error: T::of_f64(p.force_constant_error),
        viscous: T::of_f64(p.viscous),
        coulomb: T::of_f64(p.coulomb),
        coulomb_velocity: T::of_f64(p.coulomb_velocity),
    }
}

enum AnyRfob {
    F64(Rfob<f64>, RfobState<f64>),
    F32(Rfob<f32>, RfobState<f32>),
}

/// Reaction force observer, eq. 10 of the paper with an exact discrete pole.
#[pyclass(module = "arso._core")]
pub struct ReactionForceObserver {
    params: RfobParams<f64>,
    precision: Precision,
    runner: AnyRfob,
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
        let precision = precision(dtype)?;
        // Validated in f64 first so the message does not depend on the precision.
        let checked = Rfob::new(&params).map_err(to_py_err)?;
        let runner = match precision {
            Precision::F64 => AnyRfob::F64(checked, RfobState::default()),
            Precision::F32 => AnyRfob::F32(
                Rfob::new(&rfob_params(&params)).map_err(to_py_err)?,
                RfobState::default(),
            ),
        };
        Ok(Self {
            params,
            precision,
            runner,
        })
    }

    /// One sample: disturbance, velocity and the current of the last interval; returns the reaction force.
    fn step(&mut self, disturbance: f64, velocity: f64, i_prev: f64) -> f64 {
        match &mut self.runner {
            AnyRfob::F64(r, s) => r.step(s, disturbance, velocity, i_prev),
            AnyRfob::F32(r, s) => r.step(s, disturbance as f32, velocity as f32, i_prev as f32) as f64,
        }
    }

    /// Runs over arrays (`i_prev[k]` is the current of the interval ending at sample k).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        disturbance: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        i_prev: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = signal(disturbance, "disturbance", None)?;
        let v = signal(velocity, "velocity", Some(d.len()))?;
        let i = signal(i_prev, "i_prev", Some(d.len()))?;
        fn go<'py, T: Scalar>(
            py: Python<'py>,
            r: &Rfob<T>,
            s: &mut RfobState<T>,
            d: &[f64],
            v: &[f64],
            i: &[f64],
        ) -> Bound<'py, PyAny> {
            let f = py.detach(|| {
                (0..d.len())
                    .map(|k| r.step(s, T::of_f64(d[k]), T::of_f64(v[k]), T::of_f64(i[k])))
                    .collect::<Vec<T>>()
            });
            PyArray1::from_vec(py, f).into_any()
        }
        Ok(match &mut self.runner {
            AnyRfob::F64(r, s) => go(py, r, s, &d, &v, &i),
            AnyRfob::F32(r, s) => go(py, r, s, &d, &v, &i),
        })
    }

    /// Resets the filter state to zero.
    fn reset(&mut self) {
        match &mut self.runner {
            AnyRfob::F64(_, s) => *s = RfobState::default(),
            AnyRfob::F32(_, s) => *s = RfobState::default(),
        }
    }

    #[getter]
    fn dtype(&self) -> &'static str {
        dtype_name(self.precision)
    }

    /// The discrete low-pass pole exp(-g Ts).
    #[getter]
    fn pole(&self) -> f64 {
        match &self.runner {
            AnyRfob::F64(r, _) => r.pole(),
            AnyRfob::F32(r, _) => r.pole() as f64,
        }
    }

    fn __repr__(&self) -> String {
        let p = &self.params;
        format!(
            "ReactionForceObserver(bandwidth={}, sample_time={}, mass_error={}, force_constant_error={}, viscous={}, coulomb={}, coulomb_velocity={}, dtype='{}')",
            p.bandwidth, p.sample_time, p.mass_error, p.force_constant_error, p.viscous, p.coulomb, p.coulomb_velocity,
            dtype_name(self.precision)
        )
    }
}

// ---------------------------------------------------------------- linear observer

/// The matrices of a linear observer as given from Python (row-major float64).
#[derive(Clone)]
struct ObserverMatrices {
    nx: usize,
    nu: usize,
    ny: usize,
    phi: Vec<f64>,
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    k: Vec<f64>,
    form: Form,
    initial: Vec<f64>,
    require_stable: bool,
}

/// Object-safe face of `LinearObserver<T, NX, PAD_INPUTS, PAD_OUTPUTS>` for any NX.
trait DynObserver<T: Scalar>: Send + Sync {
    fn step(&mut self, u: &[f64], y: &[f64], out: &mut [T]);
    /// Every sample of a batch in one call, so the loop is monomorphic (no call per sample).
    fn run(&mut self, u: &[f64], y: &[f64], widths: (usize, usize), out: &mut [T]);
    fn reset(&mut self);
    fn error_matrix(&self) -> Vec<T>;
    fn spectral_radius(&self) -> f64;
}

struct SizedObserver<T: Scalar, const NX: usize> {
    observer: LinearObserver<T, NX, PAD_INPUTS, PAD_OUTPUTS>,
    state: ObserverState<T, NX>,
}

impl<T: Scalar, const NX: usize> DynObserver<T> for SizedObserver<T, NX> {
    fn run(&mut self, u: &[f64], y: &[f64], (nu, ny): (usize, usize), out: &mut [T]) {
        for ((uk, yk), xk) in u.chunks_exact(nu).zip(y.chunks_exact(ny)).zip(out.chunks_exact_mut(NX)) {
            self.step(uk, yk, xk);
        }
    }
    #[inline]
    fn step(&mut self, u: &[f64], y: &[f64], out: &mut [T]) {
        let u = SVector::<T, PAD_INPUTS>::from_fn(|r, _| u.get(r).map_or(T::zero(), |v| T::of_f64(*v)));
        let y = SVector::<T, PAD_OUTPUTS>::from_fn(|r, _| y.get(r).map_or(T::zero(), |v| T::of_f64(*v)));
        let x = self.observer.step(&mut self.state, &u, &y);
        out.copy_from_slice(x.as_slice());
    }
    fn reset(&mut self) {
        self.state.reset();
    }
    fn error_matrix(&self) -> Vec<T> {
        self.observer.error_matrix().transpose().as_slice().to_vec()
    }
    fn spectral_radius(&self) -> f64 {
        self.observer.spectral_radius().to_subset().unwrap_or(f64::INFINITY)
    }
}

fn sized_observer<T: Scalar, const NX: usize>(m: &ObserverMatrices) -> Result<Box<dyn DynObserver<T>>, crate::Error> {
    let mut observer = LinearObserver::<T, NX, PAD_INPUTS, PAD_OUTPUTS>::new(
        &crate::ObserverMatrices {
            phi: padded(&m.phi, m.nx, m.nx),
            gamma0: padded(&m.gamma0, m.nx, m.nu),
            gamma1: padded(&m.gamma1, m.nx, m.nu),
            c: padded(&m.c, m.ny, m.nx),
            d: padded(&m.d, m.ny, m.nu),
            k: padded(&m.k, m.nx, m.ny),
        },
        m.form,
    )?;
    if m.require_stable {
        observer = observer.require_stable()?;
    }
    let state = ObserverState::new(padded(&m.initial, m.nx, 1));
    Ok(Box::new(SizedObserver { observer, state }))
}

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

enum AnyObserver {
    F64(Box<dyn DynObserver<f64>>),
    F32(Box<dyn DynObserver<f32>>),
}

fn parse_form(form: &str) -> PyResult<Form> {
    match form {
        "predictor" => Ok(Form::Predictor),
        "current" | "filter" => Ok(Form::Current),
        other => Err(PyValueError::new_err(format!(
            "form must be 'predictor' or 'current', got {other:?}"
        ))),
    }
}

fn form_name(form: Form) -> &'static str {
    match form {
        Form::Predictor => "predictor",
        Form::Current => "current",
    }
}

/// Generic discrete linear observer x̂[k+1] = Φx̂ + Γ₀u[k] + Γ₁u[k+1] + K(y − Cx̂ − Du).
#[pyclass(name = "LinearObserver", module = "arso._core")]
pub struct PyLinearObserver {
    matrices: ObserverMatrices,
    precision: Precision,
    runner: AnyObserver,
}

impl PyLinearObserver {
    fn build(matrices: ObserverMatrices, precision: Precision) -> PyResult<Self> {
        let runner = match precision {
            Precision::F64 => {
                AnyObserver::F64(by_size!(matrices.nx, sized_observer::<f64>, &matrices).map_err(to_py_err)?)
            }
            Precision::F32 => {
                AnyObserver::F32(by_size!(matrices.nx, sized_observer::<f32>, &matrices).map_err(to_py_err)?)
            }
        };
        Ok(Self {
            matrices,
            precision,
            runner,
        })
    }
}

#[pymethods]
impl PyLinearObserver {
    #[new]
    #[pyo3(signature = (phi, gamma0, gamma1, c, d, k, form = "predictor", x0 = None, dtype = "float64", require_stable = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        phi: &Bound<'_, PyAny>,
        gamma0: &Bound<'_, PyAny>,
        gamma1: &Bound<'_, PyAny>,
        c: &Bound<'_, PyAny>,
        d: &Bound<'_, PyAny>,
        k: &Bound<'_, PyAny>,
        form: &str,
        x0: Option<&Bound<'_, PyAny>>,
        dtype: &str,
        require_stable: bool,
    ) -> PyResult<Self> {
        let (nx, phi) = square(phi, "phi")?;
        if nx > MAX_STATES {
            return Err(PyValueError::new_err(format!(
                "phi: at most {MAX_STATES} states are supported, got {nx}"
            )));
        }
        let (g_shape, _) = real_array(gamma0, "gamma0")?;
        let nu = match g_shape.as_slice() {
            [r, cols] if *r == nx => *cols,
            [r] if *r == nx => 1,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "gamma0 must have shape ({nx}, nu) to match phi, got {}",
                    shape_str(&g_shape)
                )))
            }
        };
        if nu == 0 || nu > PAD_INPUTS {
            return Err(PyValueError::new_err(format!(
                "gamma0: 1 to {PAD_INPUTS} inputs are supported, got {nu}"
            )));
        }
        let (c_shape, _) = real_array(c, "c")?;
        let ny = match c_shape.as_slice() {
            [r, cols] if *cols == nx => *r,
            [cols] if *cols == nx => 1,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "c must have shape (ny, {nx}) to match phi, got {}",
                    shape_str(&c_shape)
                )))
            }
        };
        if ny == 0 || ny > PAD_OUTPUTS {
            return Err(PyValueError::new_err(format!(
                "c: 1 to {PAD_OUTPUTS} outputs are supported, got {ny}"
            )));
        }
        let initial = match x0 {
            Some(x0) => signal(x0, "x0", None).and_then(|v| {
                if v.len() == nx {
                    Ok(v)
                } else {
                    Err(PyValueError::new_err(format!(
                        "x0 must have shape ({nx},) to match phi, got ({},)",
                        v.len()
                    )))
                }
            })?,
            None => vec![0.0; nx],
        };
        if initial.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err("x0 must be finite (got NaN or infinity)"));
        }
        let matrices = ObserverMatrices {
            nx,
            nu,
            ny,
            phi,
            gamma0: matrix(gamma0, "gamma0", nx, nu)?,
            gamma1: matrix(gamma1, "gamma1", nx, nu)?,
            c: matrix(c, "c", ny, nx)?,
            d: matrix(d, "d", ny, nu)?,
            k: matrix(k, "k", nx, ny)?,
            form: parse_form(form)?,
            initial,
            require_stable,
        };
        Self::build(matrices, precision(dtype)?)
    }

    /// One sample: u[k] (nu,) and y[k] (ny,); returns the estimate of x[k] (nx,).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.matrices;
        let u = matrix(u, "u", m.nu, 1)?;
        let y = matrix(y, "y", m.ny, 1)?;
        let nx = m.nx;
        Ok(match &mut self.runner {
            AnyObserver::F64(o) => {
                let mut out = vec![0.0; nx];
                o.step(&u, &y, &mut out);
                PyArray1::from_vec(py, out).into_any()
            }
            AnyObserver::F32(o) => {
                let mut out = vec![0.0f32; nx];
                o.step(&u, &y, &mut out);
                PyArray1::from_vec(py, out).into_any()
            }
        })
    }

    /// Runs over u (n, nu) and y (n, ny); returns the estimates (n, nx) in the observer's dtype.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nu, ny, nx) = (self.matrices.nu, self.matrices.ny, self.matrices.nx);
        let (n, u) = batch(u, "u", nu)?;
        let (ny_rows, y) = batch(y, "y", ny)?;
        if ny_rows != n {
            return Err(PyValueError::new_err(format!(
                "y must have {n} rows like u, got {ny_rows}"
            )));
        }
        fn go<'py, T: Scalar>(
            py: Python<'py>,
            o: &mut Box<dyn DynObserver<T>>,
            (n, nx, nu, ny): (usize, usize, usize, usize),
            u: &[f64],
            y: &[f64],
        ) -> Bound<'py, PyAny> {
            let out = py.detach(|| {
                let mut out = vec![T::zero(); n * nx];
                o.run(u, y, (nu, ny), &mut out);
                out
            });
            out_2d(py, n, nx, out).into_any()
        }
        Ok(match &mut self.runner {
            AnyObserver::F64(o) => go(py, o, (n, nx, nu, ny), &u, &y),
            AnyObserver::F32(o) => go(py, o, (n, nx, nu, ny), &u, &y),
        })
    }

    /// Forgets the history: the next step starts again from x0.
    fn reset(&mut self) {
        match &mut self.runner {
            AnyObserver::F64(o) => o.reset(),
            AnyObserver::F32(o) => o.reset(),
        }
    }

    /// Φ − KC (predictor) or Φ(I − KC) (current), computed by the runtime in its dtype.
    fn error_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let nx = self.matrices.nx;
        let crop = |full: Vec<f64>| -> Vec<f64> { (0..nx * nx).map(|i| full[(i / nx) * nx + i % nx]).collect() };
        let full: Vec<f64> = match &self.runner {
            AnyObserver::F64(o) => o.error_matrix(),
            AnyObserver::F32(o) => o.error_matrix().into_iter().map(|v| v as f64).collect(),
        };
        out_2d(py, nx, nx, crop(full)).into_any()
    }

    /// Spectral radius of the error matrix (Gelfand's formula, computed by the runtime).
    fn spectral_radius(&self) -> f64 {
        match &self.runner {
            AnyObserver::F64(o) => o.spectral_radius(),
            AnyObserver::F32(o) => o.spectral_radius(),
        }
    }

    #[getter]
    fn nx(&self) -> usize {
        self.matrices.nx
    }
    #[getter]
    fn nu(&self) -> usize {
        self.matrices.nu
    }
    #[getter]
    fn ny(&self) -> usize {
        self.matrices.ny
    }
    #[getter]
    fn form(&self) -> &'static str {
        form_name(self.matrices.form)
    }
    #[getter]
    fn dtype(&self) -> &'static str {
        dtype_name(self.precision)
    }

    fn __repr__(&self) -> String {
        let m = &self.matrices;
        format!(
            "LinearObserver(nx={}, nu={}, ny={}, form='{}', dtype='{}')",
            m.nx,
            m.nu,
            m.ny,
            form_name(m.form),
            dtype_name(self.precision)
        )
    }
}

// ---------------------------------------------------------------- the estimator

/// Object-safe face of `ActionReactionEstimator<T, NX>` for any NX.
/// What `run` records per sample.
struct Trace<T> {
    x_hat: Vec<T>,
    v: Vec<T>,
    d: Vec<T>,
    f: Vec<T>,
    status: Vec<u8>,
}

trait DynEstimator<T: Scalar>: Send + Sync {
    fn step(&mut self, x_a: T, i_a: T) -> Status;
    /// Every sample of a batch in one call, so the loop is monomorphic (no call per sample).
    fn run(&mut self, x: &[f64], i: &[f64]) -> Trace<T>;
    fn state_view(&self) -> (&[T], T, T, T, u32, u32, Status);
    fn reset(&mut self);
}

impl<T: Scalar, const NX: usize> DynEstimator<T> for ActionReactionEstimator<T, NX> {
    fn run(&mut self, x: &[f64], i: &[f64]) -> Trace<T> {
        let n = x.len();
        let mut t = Trace {
            x_hat: Vec::with_capacity(n * NX),
            v: Vec::with_capacity(n),
            d: Vec::with_capacity(n),
            f: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
        };
        for (&xk, &ik) in x.iter().zip(i) {
            let estimate = ActionReactionEstimator::step(self, T::of_f64(xk), T::of_f64(ik));
            let s = self.state();
            t.x_hat.extend_from_slice(estimate.as_slice());
            t.v.push(s.velocity());
            t.d.push(s.disturbance());
            t.f.push(s.reaction_force());
            t.status.push(status_code(s.status()));
        }
        t
    }
    fn step(&mut self, x_a: T, i_a: T) -> Status {
        ActionReactionEstimator::step(self, x_a, i_a);
        self.state().status()
    }
    fn state_view(&self) -> (&[T], T, T, T, u32, u32, Status) {
        let s: &EstimatorState<T, NX> = self.state();
        (
            s.estimate_slice(),
            s.velocity(),
            s.disturbance(),
            s.reaction_force(),
            s.rejected(),
            s.clamped(),
            s.status(),
        )
    }
    fn reset(&mut self) {
        ActionReactionEstimator::reset(self);
    }
}

struct EstimatorParts {
    dob: DobParams<f64>,
    rfob: RfobParams<f64>,
    observer: ObserverMatrices,
    bounds: Option<((f64, f64), (f64, f64))>,
}

fn sized_estimator<T: Scalar, const NX: usize>(p: &EstimatorParts) -> Result<Box<dyn DynEstimator<T>>, crate::Error> {
    let m = &p.observer;
    let dob = DobRunner::<T>::new(&p.dob)?.dob;
    let rfob = Rfob::new(&rfob_params::<T>(&p.rfob))?;
    let observer = ArsoObserver::<T, NX>::new(
        &crate::ObserverMatrices {
            phi: padded(&m.phi, m.nx, m.nx),
            gamma0: padded(&m.gamma0, m.nx, m.nu),
            gamma1: padded(&m.gamma1, m.nx, m.nu),
            c: padded(&m.c, 1, m.nx),
            d: padded(&m.d, 1, m.nu),
            k: padded(&m.k, m.nx, 1),
        },
        m.form,
    )?;
    let mut gains = EstimatorGains::new(dob, rfob, observer)?;
    if let Some((x, i)) = p.bounds {
        gains = gains.with_bounds(Bounds::new(
            (T::of_f64(x.0), T::of_f64(x.1)),
            (T::of_f64(i.0), T::of_f64(i.1)),
        )?);
    }
    Ok(Box::new(ActionReactionEstimator::with_initial(
        gains,
        padded(&m.initial, m.nx, 1),
    )?))
}

enum AnyEstimator {
    F64(Box<dyn DynEstimator<f64>>),
    F32(Box<dyn DynEstimator<f32>>),
}

/// DOB → RFOB → linear observer with u = [x_a, v̂_a, i_a] and y = f̂_reac.
#[pyclass(name = "ActionReactionEstimator", module = "arso._core")]
pub struct PyActionReactionEstimator {
    precision: Precision,
    nx: usize,
    runner: AnyEstimator,
}

fn status_code(s: Status) -> u8 {
    s as u8
}

#[pymethods]
impl PyActionReactionEstimator {
    #[new]
    #[pyo3(signature = (dob, rfob, observer, position_bounds = None, current_bounds = None))]
    fn new(
        dob: &Bound<'_, PyAny>,
        rfob: &Bound<'_, PyAny>,
        observer: &Bound<'_, PyAny>,
        position_bounds: Option<(f64, f64)>,
        current_bounds: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let dob = runtime_arg::<DisturbanceObserver>(dob, "dob", "DisturbanceObserver")?;
        let rfob = runtime_arg::<ReactionForceObserver>(rfob, "rfob", "ReactionForceObserver")?;
        let observer = runtime_arg::<PyLinearObserver>(observer, "observer", "LinearObserver")?;
        let precision = dob.precision;
        if rfob.precision != precision || observer.precision != precision {
            return Err(PyValueError::new_err(format!(
                "dob, rfob and observer must share one dtype, got {}, {}, {}",
                dtype_name(dob.precision),
                dtype_name(rfob.precision),
                dtype_name(observer.precision)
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
        };
        let nx = m.nx;
        let runner = match precision {
            Precision::F64 => AnyEstimator::F64(by_size!(nx, sized_estimator::<f64>, &parts).map_err(to_py_err)?),
            Precision::F32 => AnyEstimator::F32(by_size!(nx, sized_estimator::<f32>, &parts).map_err(to_py_err)?),
        };
        Ok(Self { precision, nx, runner })
    }

    /// One sample (timing contract: x_a[k] read at t_k, i_a[k] commanded at t_k); returns the estimate (nx,).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = arg_x_a)] x_a: f64,
        #[pyo3(from_py_with = arg_i_a)] i_a: f64,
    ) -> Bound<'py, PyAny> {
        match &mut self.runner {
            AnyEstimator::F64(e) => {
                e.step(x_a, i_a);
                PyArray1::from_vec(py, e.state_view().0.to_vec()).into_any()
            }
            AnyEstimator::F32(e) => {
                e.step(x_a as f32, i_a as f32);
                PyArray1::from_vec(py, e.state_view().0.to_vec()).into_any()
            }
        }
    }

    /// Runs over x_a and i_a (n,); returns a dict of arrays: x_hat (n, nx), v_a, d, f_reac, status.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Bound<'py, PyAny>,
        i_a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = signal(x_a, "x_a", None)?;
        let i = signal(i_a, "i_a", Some(x.len()))?;
        let nx = self.nx;
        fn go<'py, T: Scalar>(
            py: Python<'py>,
            e: &mut Box<dyn DynEstimator<T>>,
            nx: usize,
            x: &[f64],
            i: &[f64],
        ) -> PyResult<Bound<'py, PyDict>> {
            let n = x.len();
            let Trace { x_hat, v, d, f, status } = py.detach(|| e.run(x, i));
            let out = PyDict::new(py);
            out.set_item("x_hat", out_2d(py, n, nx, x_hat))?;
            out.set_item("v_a", PyArray1::from_vec(py, v))?;
            out.set_item("d", PyArray1::from_vec(py, d))?;
            out.set_item("f_reac", PyArray1::from_vec(py, f))?;
            out.set_item("status", PyArray1::from_vec(py, status))?;
            Ok(out)
        }
        match &mut self.runner {
            AnyEstimator::F64(e) => go(py, e, nx, &x, &i),
            AnyEstimator::F32(e) => go(py, e, nx, &x, &i),
        }
    }

    /// Starts over from x0 (counters restart).
    fn reset(&mut self) {
        match &mut self.runner {
            AnyEstimator::F64(e) => e.reset(),
            AnyEstimator::F32(e) => e.reset(),
        }
    }

    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        match &self.runner {
            AnyEstimator::F64(e) => PyArray1::from_vec(py, e.state_view().0.to_vec()).into_any(),
            AnyEstimator::F32(e) => PyArray1::from_vec(py, e.state_view().0.to_vec()).into_any(),
        }
    }

    /// (velocity, disturbance, reaction_force, rejected, clamped, status) of the last step.
    fn signals(&self) -> (f64, f64, f64, u32, u32, u8) {
        match &self.runner {
            AnyEstimator::F64(e) => {
                let (_, v, d, f, r, c, s) = e.state_view();
                (v, d, f, r, c, status_code(s))
            }
            AnyEstimator::F32(e) => {
                let (_, v, d, f, r, c, s) = e.state_view();
                (v as f64, d as f64, f as f64, r, c, status_code(s))
            }
        }
    }

    #[getter]
    fn nx(&self) -> usize {
        self.nx
    }
    #[getter]
    fn dtype(&self) -> &'static str {
        dtype_name(self.precision)
    }

    fn __repr__(&self) -> String {
        format!(
            "ActionReactionEstimator(nx={}, dtype='{}')",
            self.nx,
            dtype_name(self.precision)
        )
    }
}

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
    m.add_class::<DisturbanceObserver>()?;
    m.add_class::<ReactionForceObserver>()?;
    m.add_class::<PyLinearObserver>()?;
    m.add_class::<PyActionReactionEstimator>()?;
    m.add_function(wrap_pyfunction!(status_codes, m)?)?;
    m.add("MAX_STATES", MAX_STATES)?;
    Ok(())
}
