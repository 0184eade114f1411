//! The action-reaction estimator: DOB → RFOB → linear observer, one sample at a time.

use crate::dob::{Dob, DobState};
use crate::error::Error;
use crate::fault::{Bounds, RecoveryPolicy, Status};
use crate::observer::{all_finite, LinearObserver, ObserverState};
use crate::rfob::{Rfob, RfobState};
use nalgebra::{RealField, SVector, Vector1, Vector3};

/// The observer inside the estimator: `NX` states, input `u = [x_a, v̂_a, i_a]`, output `f̂_reac`.
pub type ArsoObserver<T, const NX: usize> = LinearObserver<T, NX, 3, 1>;

/// Everything fixed at design time (gains, bounds, recovery policy); may live in flash.
///
/// ```
/// use arso::*;
/// use nalgebra::{Matrix1, Vector1};
/// let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
/// let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
/// let matrices = ObserverMatrices { phi: Matrix1::new(0.9), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
/// let observer = ArsoObserver::<f64, 1>::new(&matrices, Form::Current).unwrap();
/// let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
/// let mut state = EstimatorState::default();
/// assert_eq!(gains.step(&mut state, 0.0, 0.0), Status::Accepted);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorGains<T: RealField + Copy, const NX: usize> {
    dob: Dob<T>,
    rfob: Rfob<T>,
    observer: ArsoObserver<T, NX>,
    bounds: Option<Bounds<T>>,
    recovery: RecoveryPolicy,
}

/// Everything that changes from sample to sample; a few dozen bytes of RAM.
///
/// ```
/// use arso::EstimatorState;
/// let s = EstimatorState::<f32, 8>::default();
/// assert_eq!(s.rejected(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorState<T: RealField + Copy, const NX: usize> {
    dob: DobState<T>,
    rfob: RfobState<T>,
    observer: ObserverState<T, NX>,
    previous_current: T,
    reaction_force: T,
    status: Status,
    rejected: u32,
    clamped: u32,
    /// Consecutive `RejectedState` samples, for the recovery policy.
    state_rejections: u32,
    recoveries: u32,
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

    /// How many times the [`RecoveryPolicy`] re-primed the estimator (saturates).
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

impl<T: RealField + Copy, const NX: usize> EstimatorGains<T, NX> {
    /// Composes validated blocks (each constructor already checked its own parameters) and
    /// checks that the DOB and the RFOB run at the same sample time.
    ///
    /// # Errors
    /// [`Error::SampleTimeMismatch`] if the two sample times differ by more than a relative
    /// `1e-6` (rounding of one value to `f32`, not a different rate).
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Predictor).unwrap();
    /// let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-2, DobOrder::Third)).unwrap();
    /// let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// assert_eq!(
    ///     EstimatorGains::new(dob, rfob, observer).unwrap_err(),
    ///     Error::SampleTimeMismatch { dob: 1e-2, rfob: 1e-3 }
    /// );
    /// ```
    pub fn new(dob: Dob<T>, rfob: Rfob<T>, observer: ArsoObserver<T, NX>) -> Result<Self, Error> {
        let (dob_ts, rfob_ts) = (dob.sample_time(), rfob.sample_time());
        let tolerance: T = nalgebra::convert(1e-6);
        if (dob_ts - rfob_ts).abs() > tolerance * dob_ts.max(rfob_ts) {
            return Err(Error::SampleTimeMismatch {
                dob: dob_ts.to_subset().unwrap_or(f64::NAN),
                rfob: rfob_ts.to_subset().unwrap_or(f64::NAN),
            });
        }
        Ok(Self {
            dob,
            rfob,
            observer,
            bounds: None,
            recovery: RecoveryPolicy::default(),
        })
    }

    /// The same gains with samples clamped to `bounds` before use.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Predictor).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let gains = gains.with_bounds(Bounds::new((-0.1, 0.1), (-3.0, 3.0)).unwrap());
    /// let mut s = EstimatorState::default();
    /// assert_eq!(gains.step(&mut s, 0.2, 0.0), Status::Clamped);
    /// assert_eq!(s.clamped(), 1);
    /// ```
    pub fn with_bounds(self, bounds: Bounds<T>) -> Self {
        Self {
            bounds: Some(bounds),
            ..self
        }
    }

    /// The same gains with another [`RecoveryPolicy`] (the default re-primes after 10
    /// consecutive state rejections).
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f32, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let gains = gains.with_recovery(RecoveryPolicy::reprime_after(2).unwrap());
    /// let mut s = EstimatorState::default();
    /// gains.step(&mut s, 0.0, 0.0);
    /// gains.step(&mut s, 3e34, 0.0); // finite, but the DOB's response overflows f32
    /// gains.step(&mut s, 3e34, 0.0); // the second state rejection in a row re-primes
    /// assert_eq!((s.rejected(), s.recoveries()), (2, 1));
    /// assert_eq!(gains.step(&mut s, 0.0, 0.0), Status::Accepted);
    /// ```
    pub fn with_recovery(self, recovery: RecoveryPolicy) -> Self {
        Self { recovery, ..self }
    }

    /// The recovery policy.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// assert_eq!(gains.recovery(), RecoveryPolicy::default());
    /// ```
    pub fn recovery(&self) -> RecoveryPolicy {
        self.recovery
    }

    /// The configured bounds, if any.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Predictor).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// assert_eq!(gains.bounds(), None);
    /// ```
    pub fn bounds(&self) -> Option<Bounds<T>> {
        self.bounds
    }

    /// The observer inside.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// assert_eq!(gains.observer().form(), Form::Current);
    /// ```
    pub fn observer(&self) -> &ArsoObserver<T, NX> {
        &self.observer
    }

    /// One sample.
    ///
    /// **Timing contract.** At sample `k` pass the encoder position `x_a[k]` (m, read at
    /// `t_k`) and the current `i_a[k]` (A) commanded at `t_k` and held until `t_{k+1}`. The
    /// DOB and RFOB use the current applied over the interval that just ended, `i_a[k−1]`,
    /// which the state keeps; the observer gets `u[k] = [x_a[k], v̂_a[k], i_a[k]]` and
    /// `y[k] = f̂_reac[k]`. The returned status says whether the sample was used; the
    /// estimate of `x[k]` (predictor or current form, as designed) is in
    /// [`EstimatorState::estimate`].
    ///
    /// **Faults.** A non-finite `x_a` or `i_a`, or a sample that would make the state
    /// non-finite, leaves the state exactly as it was (including the stored current) and
    /// is counted in [`EstimatorState::rejected`]; a run of state rejections may re-prime
    /// the estimator, as its [`RecoveryPolicy`] says. Never panics, never allocates.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let mut s = EstimatorState::default();
    /// gains.step(&mut s, 0.0, 0.1);
    /// let before = s;
    /// assert_eq!(gains.step(&mut s, f64::NAN, 0.1), Status::RejectedInput);
    /// assert_eq!(s.estimate(), before.estimate());
    /// assert_eq!(s.rejected(), 1);
    /// ```
    pub fn step(&self, state: &mut EstimatorState<T, NX>, x_a: T, i_a: T) -> Status {
        self.update(state, x_a, i_a);
        state.status
    }

    /// [`step`](Self::step), returning the estimate it computed in registers. Reading it
    /// back from the state just after storing it costs a store-forwarding stall when its
    /// size is not a multiple of the vector width: 6 `f32` states took 37 ns a step that
    /// way, 23 ns this way (`examples/step_count.rs`, user CPU time).
    #[inline]
    fn update(&self, state: &mut EstimatorState<T, NX>, x_a: T, i_a: T) -> SVector<T, NX> {
        if !(x_a.is_finite() && i_a.is_finite()) {
            state.rejected = state.rejected.saturating_add(1);
            state.status = Status::RejectedInput;
            return state.estimate();
        }
        let (x_a, i_a, clamped) = match &self.bounds {
            Some(bounds) => bounds.clamp(x_a, i_a),
            None => (x_a, i_a, false),
        };
        // Work on copies of the block states and commit only a finite result, so nothing
        // bad reaches the state (copying the whole state instead costs ~40 ns a step).
        let (mut dob_state, mut rfob_state) = (state.dob, state.rfob);
        let i_prev = state.previous_current;
        let dob = self.dob.advance(&mut dob_state, x_a, i_prev);
        let force = self.rfob.step(&mut rfob_state, dob.disturbance, dob.velocity, i_prev);
        let u = Vector3::new(x_a, dob.velocity, i_a);
        let (estimate, next) = self.observer.advance(&state.observer, &u, &Vector1::new(force));
        // The DOB state holds its outputs; the RFOB state is the force plus a finite term.
        let finite = dob_state.is_finite()
            && rfob_state.is_finite()
            && all_finite(&next)
            && all_finite(&estimate)
            && force.is_finite();
        if !finite {
            self.reject_state(state);
            return state.estimate();
        }
        state.dob = dob_state;
        state.rfob = rfob_state;
        state.observer.commit(estimate, next);
        state.reaction_force = force;
        state.previous_current = i_a;
        state.state_rejections = 0;
        state.status = if clamped {
            state.clamped = state.clamped.saturating_add(1);
            Status::Clamped
        } else {
            Status::Accepted
        };
        estimate
    }

    /// Counts a state rejection and re-primes the blocks if the policy says so.
    fn reject_state(&self, state: &mut EstimatorState<T, NX>) {
        state.rejected = state.rejected.saturating_add(1);
        state.status = Status::RejectedState;
        state.state_rejections = state.state_rejections.saturating_add(1);
        if self.recovery.limit().is_some_and(|n| state.state_rejections >= n) {
            // The next sample starts every block afresh; until then the outputs are held.
            state.dob.restart();
            state.rfob = RfobState::default();
            state.observer.restart();
            state.previous_current = T::zero();
            state.state_rejections = 0;
            state.recoveries = state.recoveries.saturating_add(1);
        }
    }
}

/// Gains and state together: the estimator a firmware loop or a Python user holds.
///
/// ```
/// # use arso::*;
/// # use nalgebra::{Matrix1, Vector1};
/// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
/// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
/// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
/// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
/// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
/// let mut est = ActionReactionEstimator::new(gains);
/// let x_hat = est.step(0.0, 0.0);
/// assert_eq!(x_hat.len(), 1);
/// assert_eq!(est.state().status(), Status::Accepted);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionReactionEstimator<T: RealField + Copy, const NX: usize> {
    gains: EstimatorGains<T, NX>,
    state: EstimatorState<T, NX>,
}

impl<T: RealField + Copy, const NX: usize> ActionReactionEstimator<T, NX> {
    /// An estimator starting from a zero observer state.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let est = ActionReactionEstimator::new(gains);
    /// assert_eq!(est.state().estimate()[0], 0.0);
    /// ```
    pub fn new(gains: EstimatorGains<T, NX>) -> Self {
        Self {
            gains,
            state: EstimatorState::default(),
        }
    }

    /// An estimator whose observer starts from `initial`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] if `initial` has a non-finite entry.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// assert!(ActionReactionEstimator::with_initial(gains, Vector1::new(f64::NAN)).is_err());
    /// ```
    pub fn with_initial(gains: EstimatorGains<T, NX>, initial: SVector<T, NX>) -> Result<Self, Error> {
        if !initial.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite("initial"));
        }
        Ok(Self {
            gains,
            state: EstimatorState::new(initial),
        })
    }

    /// One sample (see [`EstimatorGains::step`] for the timing contract); returns the
    /// estimate, the previous one if the sample was rejected.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let mut est = ActionReactionEstimator::new(gains);
    /// let a = est.step(0.0, 1.0);
    /// assert_eq!(est.step(f64::INFINITY, 1.0), a);
    /// ```
    pub fn step(&mut self, x_a: T, i_a: T) -> SVector<T, NX> {
        self.gains.update(&mut self.state, x_a, i_a)
    }

    /// The gains.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let est = ActionReactionEstimator::new(gains);
    /// assert!(est.gains().bounds().is_none());
    /// ```
    pub fn gains(&self) -> &EstimatorGains<T, NX> {
        &self.gains
    }

    /// The state: estimate, intermediate signals, status and counters.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let est = ActionReactionEstimator::new(gains);
    /// assert_eq!(est.state().rejected(), 0);
    /// ```
    pub fn state(&self) -> &EstimatorState<T, NX> {
        &self.state
    }

    /// Starts over from the initial estimate, keeping the gains (counters restart too).
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let mut est = ActionReactionEstimator::new(gains);
    /// est.step(f64::NAN, 0.0);
    /// est.reset();
    /// assert_eq!(est.state().rejected(), 0);
    /// ```
    pub fn reset(&mut self) {
        self.state = EstimatorState::new(self.state.observer.initial());
    }
}
