//! Screening of samples before they reach the state: physical bounds and the step status.

use crate::error::{finite, Error};
use nalgebra::RealField;

/// What the last step did with its sample.
///
/// ```
/// use arso::Status;
/// assert!(Status::Accepted.is_accepted());
/// assert!(Status::Clamped.is_accepted());
/// assert!(!Status::RejectedInput.is_accepted());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Status {
    /// No step has run yet.
    #[default]
    Idle = 0,
    /// The sample was used as given.
    Accepted = 1,
    /// The sample was outside the configured [`Bounds`] and was clamped, then used.
    Clamped = 2,
    /// The encoder or current sample was NaN or infinite: the state was left unchanged.
    RejectedInput = 3,
    /// The sample would have made the state non-finite: the state was left unchanged.
    RejectedState = 4,
}

impl Status {
    /// True when the sample entered the state (possibly clamped).
    ///
    /// ```
    /// use arso::Status;
    /// assert!(!Status::RejectedState.is_accepted());
    /// ```
    pub fn is_accepted(self) -> bool {
        matches!(self, Status::Accepted | Status::Clamped)
    }
}

/// Physical ranges of the encoder and the current; samples outside are clamped and counted.
///
/// ```
/// use arso::Bounds;
/// let b = Bounds::new((-0.1, 0.1), (-3.0, 3.0)).unwrap();
/// assert_eq!(b.clamp(0.5, -4.0), (0.1, -3.0, true));
/// assert!(Bounds::new((0.1, -0.1), (-3.0, 3.0)).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds<T> {
    position: (T, T),
    current: (T, T),
}

impl<T: RealField + Copy> Bounds<T> {
    /// Encoder range `(min, max)` in metres and current range `(min, max)` in amperes.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::InvalidBounds`] naming the range.
    ///
    /// ```
    /// use arso::{Bounds, Error};
    /// assert_eq!(Bounds::new((0.0, 1.0), (2.0, 1.0)).unwrap_err(), Error::InvalidBounds("current"));
    /// ```
    pub fn new(position: (T, T), current: (T, T)) -> Result<Self, Error> {
        for (range, what) in [(position, "position"), (current, "current")] {
            finite(range.0, what)?;
            finite(range.1, what)?;
            if range.0 > range.1 {
                return Err(Error::InvalidBounds(what));
            }
        }
        Ok(Self { position, current })
    }

    /// Clamps a sample into range; the flag says whether anything changed.
    ///
    /// ```
    /// use arso::Bounds;
    /// let b = Bounds::new((-1.0, 1.0), (-1.0, 1.0)).unwrap();
    /// assert_eq!(b.clamp(0.5, 0.5), (0.5, 0.5, false));
    /// ```
    pub fn clamp(&self, x_a: T, i_a: T) -> (T, T, bool) {
        let x = x_a.clamp(self.position.0, self.position.1);
        let i = i_a.clamp(self.current.0, self.current.1);
        (x, i, x != x_a || i != i_a)
    }
}
