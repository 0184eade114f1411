//! [`ObserverState`]: what a [`LinearObserver`](crate::LinearObserver) carries from one step to the next.

use crate::fault::Status;
use nalgebra::{RealField, SVector};

/// Mutable state of a [`LinearObserver`](crate::LinearObserver).
///
/// It holds `ξ`, all of `x̂[k+1]` but the term `Γ₁ u[k+1]`, which is added when `u[k+1]`
/// arrives, the initial estimate used by the first step, the last estimate, and what the
/// last [`LinearObserver::step`](crate::LinearObserver::step) did (status and rejection counter).
///
/// ```
/// use arso::ObserverState;
/// use nalgebra::Vector2;
/// let s = ObserverState::new(Vector2::new(1.0, 0.0));
/// assert_eq!(s.initial(), Vector2::new(1.0, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverState<T: RealField + Copy, const NX: usize> {
    pub(super) next: SVector<T, NX>,
    pub(super) initial: SVector<T, NX>,
    estimate: SVector<T, NX>,
    pub(super) primed: bool,
    pub(super) status: Status,
    rejected: u32,
}

impl<T: RealField + Copy, const NX: usize> Default for ObserverState<T, NX> {
    fn default() -> Self {
        Self::new(SVector::zeros())
    }
}

impl<T: RealField + Copy, const NX: usize> ObserverState<T, NX> {
    /// A state whose first step returns `initial` as the prior estimate of `x[0]`.
    ///
    /// ```
    /// use arso::ObserverState;
    /// use nalgebra::Vector1;
    /// assert_eq!(ObserverState::new(Vector1::new(3.0_f32)).initial()[0], 3.0);
    /// ```
    pub fn new(initial: SVector<T, NX>) -> Self {
        Self {
            next: initial,
            initial,
            estimate: initial,
            primed: false,
            status: Status::Idle,
            rejected: 0,
        }
    }

    /// The initial estimate this state starts (and restarts) from.
    ///
    /// ```
    /// use arso::ObserverState;
    /// assert_eq!(ObserverState::<f64, 3>::default().initial().norm(), 0.0);
    /// ```
    pub fn initial(&self) -> SVector<T, NX> {
        self.initial
    }

    /// `ξ`: the part of `x̂[k+1]` known before `u[k+1]` arrives (with a zero-order hold,
    /// `Γ₁ = 0`, this is the whole one-step prediction `x̂[k+1|k]`).
    ///
    /// ```
    /// use arso::ObserverState;
    /// use nalgebra::Vector1;
    /// assert_eq!(ObserverState::new(Vector1::new(2.0)).pending()[0], 2.0);
    /// ```
    pub fn pending(&self) -> SVector<T, NX> {
        self.next
    }

    /// The estimate of the last accepted step (the initial estimate before the first).
    ///
    /// ```
    /// use arso::ObserverState;
    /// use nalgebra::Vector1;
    /// assert_eq!(ObserverState::new(Vector1::new(2.0)).estimate()[0], 2.0);
    /// ```
    pub fn estimate(&self) -> SVector<T, NX> {
        self.estimate
    }

    /// What [`LinearObserver::step`](crate::LinearObserver::step) did with the last sample.
    ///
    /// ```
    /// use arso::{ObserverState, Status};
    /// assert_eq!(ObserverState::<f64, 2>::default().status(), Status::Idle);
    /// ```
    pub fn status(&self) -> Status {
        self.status
    }

    /// How many samples [`LinearObserver::step`](crate::LinearObserver::step) rejected since construction or the last
    /// [`reset`](Self::reset) (saturates at `u32::MAX`).
    ///
    /// ```
    /// use arso::ObserverState;
    /// assert_eq!(ObserverState::<f64, 2>::default().rejected(), 0);
    /// ```
    pub fn rejected(&self) -> u32 {
        self.rejected
    }

    /// Forgets the history (counters too): the next step starts again from the initial estimate.
    ///
    /// ```
    /// use arso::ObserverState;
    /// use nalgebra::Vector1;
    /// let mut s = ObserverState::new(Vector1::new(1.0));
    /// s.reset();
    /// assert_eq!(s.pending()[0], 1.0);
    /// ```
    pub fn reset(&mut self) {
        *self = Self::new(self.initial);
    }

    #[cfg(feature = "python")]
    pub(crate) fn estimate_slice(&self) -> &[T] {
        self.estimate.as_slice()
    }

    /// Makes the next step start from the initial estimate again (the estimate is held until then).
    pub(crate) fn restart(&mut self) {
        self.primed = false;
    }

    pub(crate) fn reject(&mut self, status: Status) -> SVector<T, NX> {
        self.status = status;
        self.rejected = self.rejected.saturating_add(1);
        self.estimate
    }

    /// Stores the estimate and the next `ξ` computed by [`LinearObserver::advance`](super::LinearObserver::advance).
    #[inline]
    pub(crate) fn commit(&mut self, estimate: SVector<T, NX>, next: SVector<T, NX>) {
        self.estimate = estimate;
        self.next = next;
        self.primed = true;
    }
}
