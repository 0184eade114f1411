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
    /// The sample would have made the state non-finite: the state was left unchanged (or,
    /// in the estimator, re-primed as its [`RecoveryPolicy`] says).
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

/// What the estimator does when it keeps rejecting samples that are finite but would make
/// its state non-finite ([`Status::RejectedState`]).
///
/// A state that has absorbed absurd but finite samples (an `f32` encoder ramping to `3e34` m)
/// can refuse every later sample, the sane ones included: left alone it would stay stuck.
/// With [`reprime_after`](Self::reprime_after)`(n)`, the `n`-th consecutive state rejection
/// re-primes the estimator: from the next sample on, its DOB, RFOB and observer run as if
/// freshly built (the observer from its initial estimate, the DOB from that sample; the
/// last estimates are held until then), the counters are kept and
/// [`EstimatorState::recoveries`](crate::EstimatorState::recoveries) counts the event.
/// Accepted samples end a run of rejections; [`Status::RejectedInput`] samples (NaN or
/// infinite) neither extend nor end it, because they never reach the state.
///
/// The default re-primes after [`DEFAULT_REPRIME_AFTER`](Self::DEFAULT_REPRIME_AFTER) = 10
/// consecutive state rejections (10 ms at 1 kHz): one absurd sample is rejected and the
/// state kept; only a state that refuses ten in a row is given up.
///
/// ```
/// use arso::RecoveryPolicy;
/// assert_eq!(RecoveryPolicy::default().limit(), Some(10));
/// assert_eq!(RecoveryPolicy::never().limit(), None);
/// assert!(RecoveryPolicy::reprime_after(0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecoveryPolicy {
    /// Consecutive state rejections before re-priming; zero means never.
    limit: u32,
}

impl RecoveryPolicy {
    /// The default number of consecutive state rejections before the estimator re-primes.
    pub const DEFAULT_REPRIME_AFTER: u32 = 10;

    /// Re-prime on the `n`-th consecutive state rejection (`n ≥ 1`).
    ///
    /// # Errors
    /// [`Error::NotPositive`] for `n = 0` (use [`never`](Self::never) to disable).
    ///
    /// ```
    /// use arso::RecoveryPolicy;
    /// assert_eq!(RecoveryPolicy::reprime_after(3).unwrap().limit(), Some(3));
    /// ```
    pub const fn reprime_after(n: u32) -> Result<Self, Error> {
        if n == 0 {
            Err(Error::NotPositive("reprime_after"))
        } else {
            Ok(Self { limit: n })
        }
    }

    /// Never re-prime: a stuck state stays stuck until the caller resets it.
    ///
    /// ```
    /// use arso::RecoveryPolicy;
    /// assert_ne!(RecoveryPolicy::never(), RecoveryPolicy::default());
    /// ```
    pub const fn never() -> Self {
        Self { limit: 0 }
    }

    /// The number of consecutive state rejections that triggers a re-prime, if any.
    ///
    /// ```
    /// use arso::RecoveryPolicy;
    /// assert_eq!(RecoveryPolicy::reprime_after(5).unwrap().limit(), Some(5));
    /// ```
    pub const fn limit(&self) -> Option<u32> {
        if self.limit == 0 {
            None
        } else {
            Some(self.limit)
        }
    }
}

impl Default for RecoveryPolicy {
    fn default() -> Self {
        Self {
            limit: Self::DEFAULT_REPRIME_AFTER,
        }
    }
}

/// Whether every value is finite.
#[inline]
#[allow(clippy::eq_op, reason = "`x - x` is the test: NaN exactly when `x` is not finite")]
pub(crate) fn all_finite<T: RealField + Copy>(values: &[T]) -> bool {
    if cfg!(target_arch = "arm") {
        // `x − x` is +0 for a finite `x` and NaN for ±∞ or NaN, and NaN survives the sum: one
        // compare for the whole set, two FP instructions a value, where a per-value
        // `is_finite` costs seven on a Cortex-M4F (841 → 727 instructions a step, `make
        // firmware-arm`). (`sum + x · 0`, the same test, becomes one `vmla` of 3 cycles
        // where `vsub` + `vadd` take 2.) Not elsewhere: on x86-64 the per-value test
        // vectorises and the sum's chain of dependent additions costs more (callgrind:
        // 361 → 381 a step).
        values.iter().fold(T::zero(), |sum, &x| sum + (x - x)) == T::zero()
    } else {
        values.iter().all(|x| x.is_finite())
    }
}
