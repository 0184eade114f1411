//! `LinearObserver`: the generic discrete observer, 1 to 16 states, 1 to 3 inputs, 1 or 2 outputs.

use super::convert::*;
use super::{build_runtime, runtime_methods, MAX_STATES};
use crate::{Form, LinearObserver, ObserverState};
use nalgebra::SVector;
use pyo3::prelude::*;

/// Inputs are zero-padded to this count (exact: padded entries multiply zeros and add zeros,
/// and the runtime skips columns of zeros), outputs to 2 unless there is one, so two
/// instantiations per state count and scalar type suffice.
const PAD_INPUTS: usize = 3;
const MAX_OUTPUTS: usize = 2;

/// An observer's matrices as given from Python (row-major float64), with its sizes.
#[derive(Clone)]
pub(crate) struct Matrices {
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) ny: usize,
    phi: Vec<f64>,
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    k: Vec<f64>,
    pub(crate) form: Form,
    pub(crate) initial: Vec<f64>,
    require_stable: bool,
}

/// The runtime observer of `m`, zero-padded to `NU` inputs and `NY` outputs.
pub(crate) fn linear_observer<T: Scalar, const NX: usize, const NU: usize, const NY: usize>(
    m: &Matrices,
) -> Result<LinearObserver<T, NX, NU, NY>, crate::Error> {
    let matrices = crate::ObserverMatrices {
        phi: padded(&m.phi, m.nx, m.nx),
        gamma0: padded(&m.gamma0, m.nx, m.nu),
        gamma1: padded(&m.gamma1, m.nx, m.nu),
        c: padded(&m.c, m.ny, m.nx),
        d: padded(&m.d, m.ny, m.nu),
        k: padded(&m.k, m.nx, m.ny),
    };
    let observer = LinearObserver::new(&matrices, m.form)?;
    if m.require_stable {
        observer.require_stable()
    } else {
        Ok(observer)
    }
}

/// Object-safe face of `LinearObserver<T, NX, PAD_INPUTS, NY>` for any T, NX and NY.
trait ObserverRuntime: Send + Sync {
    fn step<'py>(&mut self, py: Python<'py>, u: &[f64], y: &[f64]) -> Bound<'py, PyAny>;
    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: Out<'py>) -> PyAnyResult<'py>;
    fn reset(&mut self);
    fn error_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny>;
    fn spectral_radius(&self) -> f64;
    /// (status code, rejected count) of the state.
    fn health(&self) -> (u8, u32);
}

struct SizedObserver<T: Scalar, const NX: usize, const NY: usize> {
    observer: LinearObserver<T, NX, PAD_INPUTS, NY>,
    state: ObserverState<T, NX>,
    nu: usize,
}

/// `row` in the runtime's type (exact when `E` is it), zero-padded to `N`.
#[inline(always)]
fn padded_row<T: Scalar, E: Scalar, const N: usize>(row: &[E]) -> SVector<T, N> {
    SVector::from_fn(|r, _| row.get(r).map_or(T::zero(), |&v| T::of_f64(v.to_f64())))
}

/// The batch loop over whole rows of each buffer (out of line, so that a profiler can name it:
/// `benches/batch_instructions.sh` counts the instructions run inside it).
#[inline(never)]
fn observe_rows<T: Scalar, const NX: usize, const NY: usize>(
    runtime: &mut SizedObserver<T, NX, NY>,
    u: &[T],
    y: &[T],
    x_out: &mut [T],
) {
    let SizedObserver { observer, state, nu } = runtime;
    let rows = u
        .chunks_exact(*nu)
        .zip(y.chunks_exact(NY))
        .zip(x_out.chunks_exact_mut(NX));
    for ((uk, yk), xk) in rows {
        xk.copy_from_slice(observer.step(state, &padded_row(uk), &padded_row(yk)).as_slice());
    }
}

impl<T: Scalar, const NX: usize, const NY: usize> ObserverRuntime for SizedObserver<T, NX, NY> {
    fn step<'py>(&mut self, py: Python<'py>, u: &[f64], y: &[f64]) -> Bound<'py, PyAny> {
        let x = self.observer.step(&mut self.state, &padded_row(u), &padded_row(y));
        filled(py, &[NX], x.iter().copied())
    }

    fn run<'py>(&mut self, py: Python<'py>, signals: [&Array<'py>; 2], out: Out<'py>) -> PyAnyResult<'py> {
        let n = signals[0].shape()[0];
        let inputs = inputs::<T, 2>(signals)?;
        let [u, y] = inputs.slices()?;
        let mut estimates = out_array::<T>(py, out, &[n, NX])?;
        let x_out = estimates.as_slice_mut()?;
        let nu = self.nu;
        run_chunked(py, n, |chunk| {
            let (u, y) = (
                &u[chunk.start * nu..chunk.end * nu],
                &y[chunk.start * NY..chunk.end * NY],
            );
            observe_rows(self, u, y, &mut x_out[chunk.start * NX..chunk.end * NX]);
        })?;
        Ok(estimates.as_any().clone())
    }

    fn reset(&mut self) {
        self.state.reset();
    }

    fn error_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let row_major = self.observer.error_matrix().transpose();
        filled(py, &[NX, NX], row_major.iter().map(|v| v.to_f64()))
    }

    fn health(&self) -> (u8, u32) {
        (self.state.status() as u8, self.state.rejected())
    }

    fn spectral_radius(&self) -> f64 {
        self.observer.spectral_radius().to_f64()
    }
}

/// The runtime of `m`, with exactly one output when it has one (the padded second output
/// would cost a row of `C` and a column of `K` every sample).
fn sized_observer<T: Scalar, const NX: usize>(m: &Matrices) -> Result<Box<dyn ObserverRuntime>, crate::Error> {
    fn boxed<T: Scalar, const NX: usize, const NY: usize>(
        m: &Matrices,
    ) -> Result<Box<dyn ObserverRuntime>, crate::Error> {
        let state = ObserverState::new(padded(&m.initial, m.nx, 1));
        Ok(Box::new(SizedObserver::<T, NX, NY> {
            observer: linear_observer(m)?,
            state,
            nu: m.nu,
        }))
    }
    if m.ny == 1 {
        boxed::<T, NX, 1>(m)
    } else {
        boxed::<T, NX, MAX_OUTPUTS>(m)
    }
}

/// The forms by name ("filter" is another name of the current form).
const FORMS: [(&str, Form); 3] = [
    ("predictor", Form::Predictor),
    ("current", Form::Current),
    ("filter", Form::Current),
];

fn parse_form(form: &str) -> PyResult<Form> {
    FORMS
        .iter()
        .find(|(name, _)| *name == form)
        .map(|(_, f)| *f)
        .ok_or_else(|| err!("form must be 'predictor' or 'current', got {form:?}"))
}

/// The entries of `name`, of shape `rows × cols` (see [`matrix`]), each finite once cast to
/// the runtime's type.
fn finite_matrix(
    obj: &Bound<'_, PyAny>,
    name: &'static str,
    (rows, cols): (usize, usize),
    precision: Precision,
) -> PyResult<Vec<f64>> {
    let values = matrix(obj, name, rows, cols)?;
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(err!("{name} must be finite, got {v}"));
    }
    match values.iter().find(|v| !(**v as f32).is_finite()) {
        Some(v) if precision == Precision::F32 => Err(err!(
            "{name} must fit in float32 (|value| <= {:e}), got {v:e}",
            f32::MAX
        )),
        _ => Ok(values),
    }
}

/// The size of `name` along `axis` (1: gamma0's inputs, 0: c's outputs), 1 to `max`, given that
/// its other dimension must be `nx` (a 1-D array of length nx is one column or one row).
fn size_along(obj: &Bound<'_, PyAny>, name: &'static str, axis: usize, nx: usize, max: usize) -> PyResult<usize> {
    let (want, what) = if axis == 1 {
        (format!("({nx}, nu)"), "inputs")
    } else {
        (format!("(ny, {nx})"), "outputs")
    };
    let size = match *real_array(obj, name)?.shape() {
        [r, c] if [r, c][1 - axis] == nx => [r, c][axis],
        [n] if n == nx => 1,
        ref shape => {
            let got = shape_str(shape);
            return Err(err!("{name} must have shape {want} to match phi, got {got}"));
        }
    };
    if size == 0 || size > max {
        return Err(err!("{name}: 1 to {max} {what} are supported, got {size}"));
    }
    Ok(size)
}

/// Generic discrete linear observer x̂[k+1] = Φx̂ + Γ₀u[k] + Γ₁u[k+1] + K(y − Cx̂ − Du).
#[pyclass(name = "LinearObserver", module = "arso._core")]
pub struct PyLinearObserver {
    pub(crate) matrices: Matrices,
    pub(crate) precision: Precision,
    runtime: Box<dyn ObserverRuntime>,
    /// Number of states.
    #[pyo3(get)]
    nx: usize,
    /// Number of inputs.
    #[pyo3(get)]
    nu: usize,
    /// Number of outputs.
    #[pyo3(get)]
    ny: usize,
    /// 'predictor' or 'current'.
    #[pyo3(get)]
    form: &'static str,
}

runtime_methods! {
    PyLinearObserver,
    reset = "Forgets the history: the next step starts again from x0.",
    health = (status, rejected);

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
        let precision = Precision::parse(dtype)?;
        let nx = match real_array(phi, "phi")?.shape() {
            [r, c] if r == c && *r > 0 => *r,
            shape => return Err(err!("phi must be a square 2-D array (n, n), got {}", shape_str(shape))),
        };
        if nx > MAX_STATES {
            return Err(err!("phi: at most {MAX_STATES} states are supported, got {nx}"));
        }
        let nu = size_along(gamma0, "gamma0", 1, nx, PAD_INPUTS)?;
        let ny = size_along(c, "c", 0, nx, MAX_OUTPUTS)?;
        let initial = match x0.map(|x0| signals([(x0, "x0")])).transpose()? {
            Some([x0]) if x0.shape() != [nx] => {
                let got = shape_str(x0.shape());
                return Err(err!("x0 must have shape ({nx},) to match phi, got {got}"));
            }
            Some([x0]) => finite_matrix(x0.array.as_any(), "x0", (nx, 1), precision)?,
            None => vec![0.0; nx],
        };
        let matrices = Matrices {
            nx,
            nu,
            ny,
            phi: finite_matrix(phi, "phi", (nx, nx), precision)?,
            gamma0: finite_matrix(gamma0, "gamma0", (nx, nu), precision)?,
            gamma1: finite_matrix(gamma1, "gamma1", (nx, nu), precision)?,
            c: finite_matrix(c, "c", (ny, nx), precision)?,
            d: finite_matrix(d, "d", (ny, nu), precision)?,
            k: finite_matrix(k, "k", (nx, ny), precision)?,
            form: parse_form(form)?,
            initial,
            require_stable,
        };
        let runtime = build_runtime!(precision, nx => sized_observer(&matrices));
        let form = FORMS.iter().find(|(_, f)| *f == matrices.form).map_or("predictor", |(name, _)| name);
        Ok(Self { matrices, precision, runtime, nx, nu, ny, form })
    }

    /// One sample: u[k] (nu,) and y[k] (ny,); returns the estimate of x[k] (nx,).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyAnyResult<'py> {
        let u = matrix(u, "u", self.nu, 1)?;
        let y = matrix(y, "y", self.ny, 1)?;
        Ok(self.runtime.step(py, &u, &y))
    }

    /// Runs over u (n, nu) and y (n, ny) with the GIL released; returns the estimates (n, nx)
    /// in the observer's dtype, written into ``out`` when given (a C-contiguous array of that
    /// shape and dtype). Ctrl-C stops it with KeyboardInterrupt, leaving the state after the
    /// last processed sample.
    #[pyo3(signature = (u, y, *, out = None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyAnyResult<'py> {
        let (u, n) = batch(u, "u", self.nu)?;
        let (y, ny_rows) = batch(y, "y", self.ny)?;
        if ny_rows != n {
            return Err(err!("y must have {n} rows like u, got {ny_rows}"));
        }
        let [out] = split_out(out, OutLayout::Array, ["x_hat"])?;
        self.runtime.run(py, [&u, &y], out)
    }

    /// Φ − KC (predictor) or Φ(I − KC) (current), computed by the runtime in its dtype.
    fn error_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.runtime.error_matrix(py)
    }

    /// Spectral radius of the error matrix (Gelfand's formula, computed by the runtime).
    fn spectral_radius(&self) -> f64 {
        self.runtime.spectral_radius()
    }

    fn __repr__(&self) -> String {
        format!(
            "LinearObserver(nx={}, nu={}, ny={}, form='{}', dtype='{}')",
            self.nx, self.nu, self.ny, self.form, self.precision.name()
        )
    }
}
