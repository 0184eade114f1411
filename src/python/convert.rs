//! Between numpy and the runtime: argument checks whose errors name the argument, the one
//! f64 → f32 conversion, input buffers read in place (results go out through `output`), and the
//! batch loop that releases the GIL and still answers Ctrl-C.

use nalgebra::{RealField, SMatrix};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::PyClass;

pub(crate) use super::output::{filled, one_per_name, out_array, out_arrays, split_out, Out, OutLayout};

/// The two scalar types the runtime is exposed in, and the element types read in place.
pub(crate) trait Scalar: RealField + Copy + numpy::Element + Send + Sync + 'static {
    /// numpy's name of the type.
    const DTYPE: &'static str;
    /// The one conversion from Python's float (rounds to nearest in f32).
    fn of_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

macro_rules! scalar {
    ($t:ty, $name:literal) => {
        impl Scalar for $t {
            const DTYPE: &'static str = $name;
            fn of_f64(v: f64) -> Self {
                v as $t
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    };
}
scalar!(f64, "float64");
scalar!(f32, "float32");

/// `value` (any element type read in place) in the runtime's type `T`.
#[inline(always)]
pub(crate) fn cast<T: Scalar, E: Scalar>(value: E) -> T {
    T::of_f64(value.to_f64()) // exact for f32 → f64 → f32, so one path serves every pair
}

/// The runtime's scalar type, chosen by the `dtype` argument.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Precision {
    F64,
    F32,
}

impl Precision {
    pub(crate) fn parse(dtype: &str) -> PyResult<Self> {
        match dtype {
            "float64" | "f64" | "double" => Ok(Self::F64),
            "float32" | "f32" | "single" => Ok(Self::F32),
            other => Err(PyValueError::new_err(format!(
                "dtype must be 'float64' or 'float32', got {other:?}"
            ))),
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::F64 => f64::DTYPE,
            Self::F32 => f32::DTYPE,
        }
    }
}

/// What a method returning a Python object returns.
pub(crate) type PyAnyResult<'py> = PyResult<Bound<'py, PyAny>>;

pub(crate) fn to_py_err(e: crate::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

// ---------------------------------------------------------------- arrays in

/// A real-valued numpy array (a view of the argument where possible) and its name.
pub(crate) struct Array<'py> {
    pub(crate) array: Bound<'py, PyUntypedArray>,
    pub(crate) name: &'static str,
}

impl<'py> Array<'py> {
    pub(crate) fn shape(&self) -> &[usize] {
        self.array.shape()
    }

    /// A copy of the entries in row-major order, as float64 (for matrices, not signals).
    pub(crate) fn to_f64_vec(&self) -> PyResult<Vec<f64>> {
        let wide = aligned_f64(&self.array)?;
        let view = wide.try_readonly().map_err(|e| busy(self.name, e))?;
        Ok(view.as_array().iter().copied().collect())
    }
}

/// `obj` as a numpy array of real numbers (no copy for an ndarray); a masked array is
/// refused because its mask would be dropped silently.
pub(crate) fn real_array<'py>(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<Array<'py>> {
    let np = obj.py().import("numpy")?;
    if obj.is_instance(&np.getattr("ma")?.getattr("MaskedArray")?)? {
        return Err(PyTypeError::new_err(format!(
            "{name} is a masked array, whose mask would be ignored; pass {name}.filled(np.nan) to \
             have the masked samples rejected"
        )));
    }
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
    let array = arr
        .cast_into::<PyUntypedArray>()
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    Ok(Array { array, name })
}

/// The array as aligned, C-contiguous float64 (numpy copies only when it must).
fn aligned_f64<'py>(array: &Bound<'py, PyUntypedArray>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = array.py().import("numpy")?;
    let wide = np.call_method1("require", (array, "float64", "CA"))?;
    Ok(wide.cast_into::<PyArrayDyn<f64>>()?)
}

pub(crate) fn busy(name: &str, e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name} cannot be read: {e}"))
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [] => "() (a scalar)".to_string(),
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// A matrix of exactly `rows × cols` (a length-`n` vector is accepted where one dimension is 1).
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, name: &'static str, rows: usize, cols: usize) -> PyResult<Vec<f64>> {
    let arr = real_array(obj, name)?;
    let fits = match arr.shape() {
        [r, c] => *r == rows && *c == cols,
        [n] => (rows == 1 && *n == cols) || (cols == 1 && *n == rows),
        [] => rows == 1 && cols == 1,
        _ => false,
    };
    if !fits {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({rows}, {cols}), got {}",
            shape_str(arr.shape())
        )));
    }
    arr.to_f64_vec()
}

/// A 1-D signal; its length is checked against `expected` when given.
pub(crate) fn signal<'py>(
    obj: &Bound<'py, PyAny>,
    name: &'static str,
    expected: Option<usize>,
) -> PyResult<Array<'py>> {
    let arr = real_array(obj, name)?;
    match (arr.shape(), expected) {
        ([n], Some(want)) if *n != want => Err(PyValueError::new_err(format!(
            "{name} must have the same length as the first signal ({want},), got ({n},)"
        ))),
        ([_], _) => Ok(arr),
        (shape, _) => Err(PyValueError::new_err(format!(
            "{name} must be 1-D with shape (n,), got {}",
            shape_str(shape)
        ))),
    }
}

/// `K` 1-D signals of one length, each named by its argument.
pub(crate) fn signals<'py, const K: usize>(args: [(&Bound<'py, PyAny>, &'static str); K]) -> PyResult<[Array<'py>; K]> {
    let mut length = None;
    let arrays = args
        .iter()
        .map(|(obj, name)| {
            let arr = signal(obj, name, length)?;
            length = Some(arr.shape()[0]);
            Ok(arr)
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(one_per_name(arrays))
}

/// A batch of row vectors of width `width`, shape (n, width); (n,) is accepted when width is 1.
/// Returns the array and n.
pub(crate) fn batch<'py>(obj: &Bound<'py, PyAny>, name: &'static str, width: usize) -> PyResult<(Array<'py>, usize)> {
    let arr = real_array(obj, name)?;
    match *arr.shape() {
        [n, w] if w == width => Ok((arr, n)),
        [n] if width == 1 => Ok((arr, n)),
        _ => Err(PyValueError::new_err(format!(
            "{name} must have shape (n, {width}), got {}",
            shape_str(arr.shape())
        ))),
    }
}

/// Input buffers borrowed for a batch: in the runtime's own type when every array already is
/// aligned and C-contiguous in it (no copy), otherwise all as float64 (numpy copies those
/// that need it, once).
pub(crate) enum Inputs<'py, T: Scalar> {
    Native(Vec<PyReadonlyArrayDyn<'py, T>>),
    Wide(Vec<PyReadonlyArrayDyn<'py, f64>>),
}

fn in_place<'py, T: Scalar>(arr: &Array<'py>) -> Option<PyReadonlyArrayDyn<'py, T>> {
    let typed = arr.array.cast::<PyArrayDyn<T>>().ok()?;
    if !typed.is_c_contiguous() {
        return None;
    }
    let view = typed.try_readonly().ok()?;
    view.as_slice().is_ok().then_some(view) // as_slice also checks the alignment
}

pub(crate) fn inputs<'py, T: Scalar>(arrays: &[&Array<'py>]) -> PyResult<Inputs<'py, T>> {
    if let Some(native) = arrays.iter().map(|a| in_place::<T>(a)).collect::<Option<Vec<_>>>() {
        return Ok(Inputs::Native(native));
    }
    let wide = arrays
        .iter()
        .map(|a| aligned_f64(&a.array)?.try_readonly().map_err(|e| busy(a.name, e)))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Inputs::Wide(wide))
}

/// The borrowed buffers as slices (contiguous and aligned by construction).
pub(crate) fn slices<'a, E: Scalar>(arrays: &'a [PyReadonlyArrayDyn<'_, E>]) -> PyResult<Vec<&'a [E]>> {
    arrays
        .iter()
        .map(|a| a.as_slice().map_err(|e| PyValueError::new_err(e.to_string())))
        .collect()
}

/// Runs `$body` with `$cols: Vec<&[E]>` bound to the slices of `$inputs` (a `&Inputs`), for
/// whichever element type [`inputs`] chose (the body is compiled once per element type).
macro_rules! with_inputs {
    ($inputs:expr, |$cols:ident| $body:expr) => {
        match $inputs {
            $crate::python::convert::Inputs::Native(arrays) => {
                let $cols = $crate::python::convert::slices(arrays)?;
                $body
            }
            $crate::python::convert::Inputs::Wide(arrays) => {
                let $cols = $crate::python::convert::slices(arrays)?;
                $body
            }
        }
    };
}
pub(crate) use with_inputs;

impl<T: Scalar> Inputs<'_, T> {
    /// Calls `sample(k, [signal[k] of each signal])` for every sample, cast to `T`, with the
    /// GIL released between signal checks (see [`run_chunked`]).
    pub(crate) fn each<const K: usize>(
        &self,
        py: Python<'_>,
        n: usize,
        mut sample: impl FnMut(usize, [T; K]) + Send,
    ) -> PyResult<()> {
        with_inputs!(self, |cols| run_chunked(py, n, |range| {
            for k in range {
                sample(k, std::array::from_fn(|j| cast(cols[j][k])));
            }
        }))
    }
}

// ---------------------------------------------------------------- the batch loop

/// Samples processed between two checks for a pending signal (Ctrl-C): well under a
/// millisecond of work, while the cost of re-taking the GIL stays negligible.
pub(crate) const SIGNAL_CHECK_SAMPLES: usize = 1 << 14;

/// Calls `chunk(range)` over `0..n` in consecutive ranges with the GIL released, and checks
/// for signals between ranges. On a signal (KeyboardInterrupt) the samples before the
/// range that was next have been processed, and the error says how many.
pub(crate) fn run_chunked<F>(py: Python<'_>, n: usize, mut chunk: F) -> PyResult<()>
where
    F: FnMut(std::ops::Range<usize>) + Send,
{
    let mut start = 0;
    while start < n {
        let end = (start + SIGNAL_CHECK_SAMPLES).min(n);
        py.detach(|| chunk(start..end));
        start = end;
        if start < n {
            if let Err(e) = py.check_signals() {
                let note = format!(
                    "arso: run stopped after {start} of {n} samples; the runtime's state is the one after \
                     sample {start} (the next call continues from there), the results are discarded \
                     (arrays given as out= hold the first {start} samples)"
                );
                e.value(py).call_method1("add_note", (note,))?;
                return Err(e);
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- scalars and objects in

/// A real number; a wrong type gets a message naming the argument (pyo3's own only says
/// "must be real number" and puts the name in a note).
pub(crate) fn number(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    obj.extract::<f64>()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be a real number, got {}", type_name(obj))))
}

pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".to_string())
}

/// `from_py_with` converters, one per scalar argument, so each error names its argument.
macro_rules! number_args {
    ($($f:ident => $name:literal),* $(,)?) => {
        $(pub(crate) fn $f(obj: &Bound<'_, PyAny>) -> PyResult<f64> { number(obj, $name) })*
    };
}
number_args!(
    arg_mass => "mass", arg_force_constant => "force_constant", arg_bandwidth => "bandwidth",
    arg_sample_time => "sample_time", arg_mass_error => "mass_error",
    arg_force_constant_error => "force_constant_error", arg_viscous => "viscous", arg_coulomb => "coulomb",
    arg_coulomb_velocity => "coulomb_velocity", arg_x_a => "x_a", arg_i_a => "i_a",
    arg_disturbance => "disturbance", arg_velocity => "velocity", arg_i_prev => "i_prev",
    arg_delay_gain => "delay_gain", arg_pending => "pending", arg_reference => "reference",
    arg_integral => "integral", arg_integral_gain => "integral_gain",
);

/// The DOB order, 2 or 3; any other integer (258, -1, 2**70) gets an error naming the argument.
pub(crate) fn arg_order(obj: &Bound<'_, PyAny>) -> PyResult<u8> {
    match obj.extract::<i128>() {
        Ok(order @ (2 | 3)) => Ok(order as u8),
        Ok(other) => Err(PyValueError::new_err(format!("order must be 2 or 3, got {other}"))),
        Err(_) => Err(PyTypeError::new_err(format!(
            "order must be the integer 2 or 3, got {}",
            type_name(obj)
        ))),
    }
}

/// The recovery policy: a positive count of consecutive state rejections after which the
/// estimator re-primes, or None for never (returned as 0).
pub(crate) fn arg_reprime_after(obj: &Bound<'_, PyAny>) -> PyResult<u32> {
    if obj.is_none() {
        return Ok(0);
    }
    match obj.extract::<i128>() {
        Ok(n) if n >= 1 && n <= u32::MAX as i128 => Ok(n as u32),
        _ => Err(PyValueError::new_err(format!(
            "reprime_after must be a positive integer (consecutive rejected samples) or None, got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))),
    }
}

/// A runtime object argument of the expected class, with a message naming the argument.
pub(crate) fn runtime_arg<'py, T: PyClass>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    class: &str,
) -> PyResult<PyRef<'py, T>> {
    obj.extract::<PyRef<'py, T>>()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be an arso.{class}, got {}", type_name(obj))))
}

/// The row-major `rows × cols` entries of `data` in the top-left corner of an `R × C` matrix
/// of zeros (exact: the padded entries multiply zeros and add zeros).
pub(crate) fn padded<T: Scalar, const R: usize, const C: usize>(
    data: &[f64],
    rows: usize,
    cols: usize,
) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|r, c| {
        if r < rows && c < cols {
            T::of_f64(data[r * cols + c])
        } else {
            T::zero()
        }
    })
}
