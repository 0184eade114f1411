//! Where a batch writes its results: the caller's arrays from `out=` (checked before any
//! sample is processed) or new ones allocated by numpy.

use numpy::{
    IxDyn, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadwriteArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{busy, err, shape_str, type_name, Scalar};

// ---------------------------------------------------------------- arrays out

/// How a batch method takes `out=`: one array, a tuple in the order of its results, or a
/// dict by result name (numpy's `out=` for one and for several results, and the dict
/// `ActionReactionEstimator.run` returns).
#[derive(Clone, Copy)]
pub(crate) enum OutLayout {
    Array,
    Tuple,
    Dict,
}

/// Where one result of a batch goes: the caller's array from `out=` and the name errors give
/// it, or None for a new array.
pub(crate) type Out<'py> = Option<(Bound<'py, PyAny>, String)>;

/// Splits `out=` into one [`Out`] per result in `names`, refusing a container of the wrong kind.
pub(crate) fn split_out<'py, const K: usize>(
    out: Option<&Bound<'py, PyAny>>,
    layout: OutLayout,
    names: [&str; K],
) -> PyResult<[Out<'py>; K]> {
    let Some(out) = out else {
        return Ok([(); K].map(|_| None));
    };
    let wrong = |want: String| {
        let got = match out.cast::<PyDict>() {
            Ok(d) => format!("a dict with the keys {}", d.keys().repr()?),
            Err(_) => format!(
                "{} of length {}",
                type_name(out),
                out.len().map_or("?".into(), |n| n.to_string())
            ),
        };
        Ok::<_, PyErr>(err!(PyTypeError, "out must be {want}, got {got}"))
    };
    let given: Vec<_> = match layout {
        OutLayout::Array => vec![(out.clone(), "out".to_string())],
        OutLayout::Tuple => match out.cast::<PyTuple>() {
            Ok(t) if t.len() == K => t.iter().enumerate().map(|(i, a)| (a, format!("out[{i}]"))).collect(),
            _ => return Err(wrong(format!("a tuple of {K} arrays ({})", names.join(", ")))?),
        },
        OutLayout::Dict => match out.cast::<PyDict>() {
            Ok(d) if d.len() == K && names.iter().all(|n| d.contains(n).unwrap_or(false)) => names
                .iter()
                .map(|n| Ok((d.as_any().get_item(n)?, format!("out['{n}']"))))
                .collect::<PyResult<_>>()?,
            _ => {
                let keys = names.map(|n| format!("'{n}'")).join(", ");
                return Err(wrong(format!("a dict with exactly the keys {keys}"))?);
            }
        },
    };
    Ok(one_per_name(given.into_iter().map(Some).collect()))
}

/// The result's array of `shape`, borrowed for writing: the caller's after checking its type,
/// dtype, shape, layout and that it shares no memory with an input or another result; else a
/// new uninitialised one (allocated by numpy, so running out of memory raises `MemoryError`
/// instead of aborting the process). Inputs must be borrowed first.
pub(crate) fn out_array<'py, E: numpy::Element>(
    py: Python<'py>,
    out: Out<'py>,
    shape: &[usize],
) -> PyResult<PyReadwriteArrayDyn<'py, E>> {
    let dtype = numpy::dtype::<E>(py);
    let Some((given, label)) = out else {
        let array = py.import("numpy")?.call_method1("empty", (shape.to_vec(), dtype))?;
        return array
            .cast_into::<PyArrayDyn<E>>()?
            .try_readwrite()
            .map_err(|e| busy("a new array", e));
    };
    let array = given.cast::<PyUntypedArray>().map_err(|_| {
        err!(
            PyTypeError,
            "{label} must be a numpy.ndarray, got {}",
            type_name(&given)
        )
    })?;
    if !array.dtype().is_equiv_to(&dtype) {
        return Err(err!(
            PyTypeError,
            "{label} must have dtype {}, got {}",
            dtype.str()?,
            array.dtype().str()?
        ));
    }
    if array.shape() != shape {
        return Err(err!(
            "{label} must have shape {}, got {}",
            shape_str(shape),
            shape_str(array.shape())
        ));
    }
    let flags = array.getattr("flags")?;
    for (flag, what) in [
        ("c_contiguous", "a C-contiguous"),
        ("aligned", "an aligned"),
        ("writeable", "a writeable"),
    ] {
        if !flags.getattr(flag)?.extract::<bool>()? {
            return Err(err!(
                "{label} must be {what} array (as np.empty(shape, dtype) makes), got one that is not"
            ));
        }
    }
    array
        .cast::<PyArrayDyn<E>>()?
        .try_readwrite()
        .map_err(|_| err!("{label} shares memory with an input or another output; pass a separate array"))
}

/// The results of one shape and element type (see [`out_array`]).
pub(crate) fn out_arrays<'py, E: numpy::Element, const K: usize>(
    py: Python<'py>,
    outs: [Out<'py>; K],
    shape: &[usize],
) -> PyResult<[PyReadwriteArrayDyn<'py, E>; K]> {
    let arrays = outs
        .into_iter()
        .map(|o| out_array(py, o, shape))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(one_per_name(arrays))
}

/// The `K` items made one for each of `K` names.
pub(crate) fn one_per_name<X, const K: usize>(items: Vec<X>) -> [X; K] {
    items
        .try_into()
        .unwrap_or_else(|_| unreachable!("one item per name by construction"))
}

/// A small output array filled from `values`.
pub(crate) fn filled<'py, T: Scalar>(
    py: Python<'py>,
    shape: &[usize],
    values: impl IntoIterator<Item = T>,
) -> Bound<'py, PyAny> {
    let data: Vec<T> = values.into_iter().collect();
    numpy::ndarray::ArrayD::from_shape_vec(IxDyn(shape), data)
        .map(|a| numpy::IntoPyArray::into_pyarray(a, py).into_any())
        .expect("shape matches the number of values by construction")
}
