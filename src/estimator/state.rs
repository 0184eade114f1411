//! The estimator's per-sample state: block states, last outputs, status and counters.

use crate::dob::DobState;
use crate::fault::Status;
use crate::observer::ObserverState;
use crate::rfob::RfobState;
use nalgebra::{RealField, SVector};

/// Everything that changes from sample to sample; a few dozen bytes of RAM.
///
/// ```
/// use arso::EstimatorState;
/// let s = EstimatorState::<f32, 8>::default();
/// assert_eq!(s.rejected(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorState<T: RealField + Copy, const NX: usize> {
    pub(super) dob: DobState<T>,
    pub(super) rfob: RfobState<T>,
    pub(super) observer: ObserverState<T, NX>,
    pub(super) previous_current: T,
    pub(super) reaction_force: T,
    pub(super) status: Status,
    pub(super) rejected: u32,
    pub(super) clamped: u32,
    /// Consecutive `RejectedState` samples, for the recovery policy.
    pub(super) state_rejections: u32,
    pub(super) recoveries: u32,
}

impl<T: RealField + Copy, const NX: usize> Default for EstimatorState<T, NX> {
    fn default() -> Self {
        Self::new(SVector::zeros())
    }
}

impl<T: RealField + Copy, const NX: usize> EstimatorState<T, NX> {
    /// A fresh state whose observer starts from `initial` (the DOB starts from the first encoder sample).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// use nalgebra::Vector2;
    /// let s = EstimatorState::new(Vector2::new(0.01, 0.0));
    /// assert_eq!(s.estimate()[0], 0.01);
    /// ```
    pub fn new(initial: SVector<T, NX>) -> Self {
        Self {
            dob: DobState::default(),
            rfob: RfobState::default(),
            observer: ObserverState::new(initial),
            previous_current: T::zero(),
            reaction_force: T::zero(),
            status: Status::Idle,
            rejected: 0,
            clamped: 0,
            state_rejections: 0,
            recoveries: 0,
        }
    }

    /// The latest state estimate (all observer states; the plant states come first in arso's designs).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 4>::default().estimate().len(), 4);
    /// ```
    pub fn estimate(&self) -> SVector<T, NX> {
        self.observer.estimate()
    }

    /// The latest actuator velocity estimate `v̂_a` (m/s).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().velocity(), 0.0);
    /// ```
    pub fn velocity(&self) -> T {
        self.dob.output().velocity
    }

    /// The latest disturbance estimate `d̂` (N).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().disturbance(), 0.0);
    /// ```
    pub fn disturbance(&self) -> T {
        self.dob.output().disturbance
    }

    /// The latest reaction force estimate `f̂_reac` (N).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().reaction_force(), 0.0);
    /// ```
    pub fn reaction_force(&self) -> T {
        self.reaction_force
    }

    /// What the last step did with its sample.
    ///
    /// ```
    /// use arso::{EstimatorState, Status};
    /// assert_eq!(EstimatorState::<f64, 2>::default().status(), Status::Idle);
    /// ```
    pub fn status(&self) -> Status {
        self.status
    }

    /// How many samples were rejected since construction (saturates at `u32::MAX`).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().rejected(), 0);
    /// ```
    pub fn rejected(&self) -> u32 {
        self.rejected
    }

    /// How many samples were clamped to the bounds since construction (saturates).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().clamped(), 0);
    /// ```
    pub fn clamped(&self) -> u32 {
        self.clamped
    }

    /// How many times the [`RecoveryPolicy`](crate::RecoveryPolicy) re-primed the estimator (saturates).
    ///
    /// ```
    /// use arso::EstimatorState;
    /// assert_eq!(EstimatorState::<f64, 2>::default().recoveries(), 0);
    /// ```
    pub fn recoveries(&self) -> u32 {
        self.recoveries
    }

    #[cfg(feature = "python")]
    pub(crate) fn estimate_slice(&self) -> &[T] {
        self.observer.estimate_slice()
    }
}
