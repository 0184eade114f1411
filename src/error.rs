//! The one error type of every constructor.

use core::fmt;

/// Why a constructor refused its arguments.
///
/// Only constructors return it: once built, the estimator's `step` cannot fail (it rejects
/// bad samples and reports that through [`Status`](crate::Status) instead).
///
/// ```
/// use arso::{Dob, DobOrder, DobParams, Error};
/// let bad = DobParams { mass: -1.0, ..DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second) };
/// assert_eq!(Dob::<f64>::new(&bad).unwrap_err(), Error::NotPositive("mass"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// The named parameter (or an entry of the named matrix) is NaN or infinite.
    NonFinite(&'static str),
    /// The named parameter must be strictly positive.
    NotPositive(&'static str),
    /// The named parameter must not be negative.
    Negative(&'static str),
    /// A gain derived from the named parameters underflows to zero in the float type.
    Underflow(&'static str),
    /// The named bound has its lower end above its upper end.
    InvalidBounds(&'static str),
    /// The DOB and the RFOB were designed for different sample times (values in s attached).
    SampleTimeMismatch {
        /// The DOB's sample time.
        dob: f64,
        /// The RFOB's sample time.
        rfob: f64,
    },
    /// The discrete error matrix of the design has spectral radius ≥ 1 (value attached).
    Unstable {
        /// The spectral radius found.
        spectral_radius: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite(what) => write!(f, "{what} must be finite (got NaN or infinity)"),
            Error::NotPositive(what) => write!(f, "{what} must be > 0"),
            Error::Negative(what) => write!(f, "{what} must be >= 0"),
            Error::Underflow(what) => write!(
                f,
                "{what} underflows to zero: bandwidth x sample time is too small for this float type"
            ),
            Error::InvalidBounds(what) => write!(f, "{what}: lower bound must be <= upper bound"),
            Error::SampleTimeMismatch { dob, rfob } => write!(
                f,
                "the DOB sample time ({dob} s) differs from the RFOB sample time ({rfob} s); both blocks run at the same rate"
            ),
            Error::Unstable { spectral_radius } => write!(
                f,
                "design is unstable: spectral radius of the discrete error matrix is {spectral_radius} >= 1"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite.
pub(crate) fn finite<T: nalgebra::RealField + Copy>(value: T, what: &'static str) -> Result<T, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite(what))
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive<T: nalgebra::RealField + Copy>(value: T, what: &'static str) -> Result<T, Error> {
    if finite(value, what)? > T::zero() {
        Ok(value)
    } else {
        Err(Error::NotPositive(what))
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative<T: nalgebra::RealField + Copy>(value: T, what: &'static str) -> Result<T, Error> {
    if finite(value, what)? >= T::zero() {
        Ok(value)
    } else {
        Err(Error::Negative(what))
    }
}

/// Whether every entry of `values` is finite. Out of line, for the constructors' checks of
/// matrices and derived gains: one loop, where inlined checks are unrolled per value.
#[inline(never)]
pub(crate) fn finite_entries<T: nalgebra::RealField + Copy>(values: &[T]) -> bool {
    values.iter().all(|v| v.is_finite())
}
