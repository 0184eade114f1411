//! Between numpy and the runtime: argument checks whose errors name the argument, the one
//! f64 → f32 conversion, input buffers read in place (results go out through `output`), and the
//! batch loop that releases the GIL and still answers Ctrl-C. The class files import all of it.

use nalgebra::{RealField, SMatrix};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::PyClass;

pub(crate) use super::output::{filled, one_per_name, out_array, out_arrays, split_out, Out, OutLayout};

/// A Python `ValueError`, or the exception type named first, with a `format!` message.
macro_rules! err {
    ($kind:ident, $($message:tt)+) => { pyo3::exceptions::$kind::new_err(format!($($message)+)) };
    ($($message:tt)+) => { pyo3::exceptions::PyValueError::new_err(format!($($message)+)) };
}
pub(crate) use err;

/// The two scalar types the runtime is exposed in (f64 and f32), also the element types read in place.
pub(crate) trait Scalar: RealField + Copy + numpy::Element + Send + Sync + 'static {
    /// The one conversion from Python's float (rounds to nearest in f32).
    fn of_f64(v: f64) -> Self {
        nalgebra::convert(v)
    }
    fn to_f64(self) -> f64 {
        nalgebra::convert_unchecked(self) // exact
    }
}
impl Scalar for f64 {}
impl Scalar for f32 {}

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
            other => Err(err!("dtype must be 'float64' or 'float32', got {other:?}")),
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::F64 => "float64",
            Self::F32 => "float32",
        }
    }
}

/// What a method returning a Python object returns.
pub(crate) type PyAnyResult<'py> = PyResult<Bound<'py, PyAny>>;

pub(crate) fn to_py_err(e: crate::Error) -> PyErr {
    err!("{e}")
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
        return Err(err!(
            PyTypeError,
            "{name} is a masked array, whose mask would be ignored; pass {name}.filled(np.nan) to \
             have the masked samples rejected"
        ));
    }
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| err!(PyTypeError, "{name} must be array-like of real numbers"))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(err!(PyTypeError, "{name} must hold real numbers, got dtype {dtype}"));
    }
    let array = arr
        .cast_into::<PyUntypedArray>()
        .map_err(|e| err!(PyTypeError, "{e}"))?;
    Ok(Array { array, name })
}

/// The array as aligned, C-contiguous float64 (numpy copies only when it must).
fn aligned_f64<'py>(array: &Bound<'py, PyUntypedArray>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = array.py().import("numpy")?;
    let wide = np.call_method1("require", (array, "float64", "CA"))?;
    Ok(wide.cast_into::<PyArrayDyn<f64>>()?)
}

pub(crate) fn busy(name: &str, e: impl std::fmt::Display) -> PyErr {
    err!("{name} cannot be read: {e}")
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
        return Err(err!(
            "{name} must have shape ({rows}, {cols}), got {}",
            shape_str(arr.shape())
        ));
    }
    arr.to_f64_vec()
}

/// `K` 1-D signals of one length, each named by its argument.
pub(crate) fn signals<'py, const K: usize>(args: [(&Bound<'py, PyAny>, &'static str); K]) -> PyResult<[Array<'py>; K]> {
    let mut length = None;
    let arrays = args.iter().map(|&(obj, name)| {
        let arr = real_array(obj, name)?;
        match (arr.shape(), length) {
            ([n], Some(want)) if *n != want => Err(err!(
                "{name} must have the same length as the first signal ({want},), got ({n},)"
            )),
            (&[n], _) => {
                length = Some(n);
                Ok(arr)
            }
            (shape, _) => Err(err!("{name} must be 1-D with shape (n,), got {}", shape_str(shape))),
        }
    });
    Ok(one_per_name(arrays.collect::<PyResult<Vec<_>>>()?))
}

/// A batch of row vectors of width `width`, shape (n, width); (n,) is accepted when width is 1.
/// Returns the array and n.
pub(crate) fn batch<'py>(obj: &Bound<'py, PyAny>, name: &'static str, width: usize) -> PyResult<(Array<'py>, usize)> {
    let arr = real_array(obj, name)?;
    match *arr.shape() {
        [n, w] if w == width => Ok((arr, n)),
        [n] if width == 1 => Ok((arr, n)),
        _ => Err(err!(
            "{name} must have shape (n, {width}), got {}",
            shape_str(arr.shape())
        )),
    }
}

/// `arr`'s buffer if it already is aligned and C-contiguous in `E` (read in place, no copy).
fn in_place<'py, E: Scalar>(arr: &Bound<'py, PyAny>) -> Option<PyReadonlyArrayDyn<'py, E>> {
    let typed = arr.cast::<PyArrayDyn<E>>().ok()?;
    let view = typed.try_readonly().ok()?;
    (typed.is_c_contiguous() && view.as_slice().is_ok()).then_some(view) // as_slice also checks the alignment
}

/// Each signal's samples in the runtime's type `T`, borrowed for a batch: read in place when
/// the buffer already is aligned and C-contiguous in `T`; otherwise numpy makes it float64
/// (a copy only when needed), and for an f32 runtime one pass casts that into a new float32
/// array (rounding to nearest, as every f64 → f32 conversion here does), so the batch loop
/// runs on one element type only. The buffers read stay borrowed until the batch ends.
pub(crate) struct Inputs<'py, T: Scalar, const K: usize> {
    columns: [PyReadonlyArrayDyn<'py, T>; K],
    _converted_from: Vec<PyReadonlyArrayDyn<'py, f64>>,
}

pub(crate) fn inputs<'py, T: Scalar, const K: usize>(arrays: [&Array<'py>; K]) -> PyResult<Inputs<'py, T, K>> {
    let mut converted_from = Vec::new();
    let mut column = |arr: &Array<'py>| {
        if let Some(view) = in_place::<T>(arr.array.as_any()) {
            return Ok(view);
        }
        let wide = aligned_f64(&arr.array)?;
        if let Some(view) = in_place::<T>(wide.as_any()) {
            return Ok(view); // an f64 runtime reads numpy's copy
        }
        let wide = wide.try_readonly().map_err(|e| busy(arr.name, e))?;
        let mut narrow = out_array::<T>(arr.array.py(), None, &[wide.len()])?;
        let pairs = narrow.as_slice_mut()?.iter_mut().zip(wide.as_slice()?);
        pairs.for_each(|(to, from)| *to = T::of_f64(*from));
        converted_from.push(wide);
        Ok(narrow.make_nonwriteable())
    };
    let columns = arrays.into_iter().map(&mut column).collect::<PyResult<Vec<_>>>()?;
    Ok(Inputs {
        columns: one_per_name(columns),
        _converted_from: converted_from,
    })
}

impl<T: Scalar, const K: usize> Inputs<'_, T, K> {
    /// The samples as slices (aligned and C-contiguous by construction).
    pub(crate) fn slices(&self) -> PyResult<[&[T]; K]> {
        let slices = self
            .columns
            .iter()
            .map(|a| a.as_slice())
            .collect::<Result<Vec<_>, _>>()?;
        Ok(one_per_name(slices))
    }

    /// Calls `sample(k, [signal[k] of each input])` for every sample, with the GIL released
    /// between signal checks (see [`run_chunked`]).
    pub(crate) fn each(&self, py: Python<'_>, mut sample: impl FnMut(usize, [T; K]) + Send) -> PyResult<()> {
        let columns = self.slices()?;
        run_chunked(py, columns[0].len(), |range| {
            for k in range {
                sample(k, columns.map(|c| c[k]));
            }
        })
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
        .map_err(|_| err!(PyTypeError, "{name} must be a real number, got {}", type_name(obj)))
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
        Ok(other) => Err(err!("order must be 2 or 3, got {other}")),
        Err(_) => Err(err!(
            PyTypeError,
            "order must be the integer 2 or 3, got {}",
            type_name(obj)
        )),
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
        _ => Err(err!(
            "reprime_after must be a positive integer (consecutive rejected samples) or None, got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        )),
    }
}

/// A runtime object argument of the expected class, with a message naming the argument.
pub(crate) fn runtime_arg<'py, T: PyClass>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyRef<'py, T>> {
    let class = T::NAME;
    obj.extract::<PyRef<'py, T>>()
        .map_err(|_| err!(PyTypeError, "{name} must be an arso.{class}, got {}", type_name(obj)))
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
