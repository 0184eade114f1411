//! The action-reaction estimator: DOB → RFOB → linear observer, one sample at a time.

use crate::dob::Dob;
use crate::error::Error;
use crate::fault::{Bounds, RecoveryPolicy};
use crate::observer::{check_finite, Form, LinearObserver, ObserverMatrices};
use crate::rfob::Rfob;
use nalgebra::{RealField, SVector};

mod state;
mod step;

pub use state::EstimatorState;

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
        Self::check_sample_times(&dob, &rfob)?;
        Ok(Self {
            dob,
            rfob,
            observer,
            bounds: None,
            recovery: RecoveryPolicy::default(),
        })
    }

    /// Replaces every gain in place with those `new(dob, rfob, ArsoObserver::new(matrices,
    /// form)?)` would build (no bounds, the default [`RecoveryPolicy`]), with their validation
    /// and errors: the sample times and the matrices are checked first, so a refused call
    /// leaves the gains as they were. Nothing of the gains' size is built on the stack
    /// (firmware reconfigures its static estimator this way).
    ///
    /// # Errors
    /// [`Error::SampleTimeMismatch`], as [`new`](Self::new); [`Error::NonFinite`], as
    /// [`LinearObserver::new`].
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// let mut gains = EstimatorGains::new(dob, rfob, ArsoObserver::<f64, 1>::new(&m, Form::Predictor).unwrap()).unwrap();
    /// let faster = ObserverMatrices { k: Vector1::new(0.3), ..m };
    /// gains.set(dob, rfob, &faster, Form::Current).unwrap();
    /// assert_eq!(gains.observer().matrices(), faster);
    /// let bad = ObserverMatrices { phi: Matrix1::new(f64::NAN), ..m };
    /// assert_eq!(gains.set(dob, rfob, &bad, Form::Predictor), Err(Error::NonFinite("phi")));
    /// assert_eq!(gains.observer().form(), Form::Current); // unchanged
    /// ```
    pub fn set(
        &mut self,
        dob: Dob<T>,
        rfob: Rfob<T>,
        matrices: &ObserverMatrices<T, NX, 3, 1>,
        form: Form,
    ) -> Result<(), Error> {
        // In the order of `new(dob, rfob, ArsoObserver::new(matrices, form)?)`.
        check_finite(matrices)?;
        Self::check_sample_times(&dob, &rfob)?;
        self.observer.replace(matrices, form);
        self.dob = dob;
        self.rfob = rfob;
        self.bounds = None;
        self.recovery = RecoveryPolicy::default();
        Ok(())
    }

    /// The sample-time check of [`new`](Self::new) on its own, for a caller that validates a
    /// configuration before it builds the observer (the firmware does, to build the gains in
    /// place).
    ///
    /// # Errors
    /// [`Error::SampleTimeMismatch`], as [`new`](Self::new).
    ///
    /// ```
    /// # use arso::*;
    /// let dob = Dob::new(&DobParams::new(0.059_f32, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// let rfob = Rfob::new(&RfobParams::new(628.0, 2e-3)).unwrap();
    /// assert!(EstimatorGains::<f32, 8>::check_sample_times(&dob, &rfob).is_err());
    /// ```
    pub fn check_sample_times(dob: &Dob<T>, rfob: &Rfob<T>) -> Result<(), Error> {
        if !Self::sample_times_match(dob, rfob) {
            let (dob_ts, rfob_ts) = (dob.sample_time(), rfob.sample_time());
            return Err(Error::SampleTimeMismatch {
                dob: dob_ts.to_subset().unwrap_or(f64::NAN),
                rfob: rfob_ts.to_subset().unwrap_or(f64::NAN),
            });
        }
        Ok(())
    }

    /// Whether the two sample times agree within a relative `1e-6`, the rule of
    /// [`check_sample_times`](Self::check_sample_times), without building its error (a
    /// caller that only needs a code saves the conversion of the two times to `f64`,
    /// 0.1 KB of soft-float code on a Cortex-M4F).
    ///
    /// ```
    /// # use arso::*;
    /// let dob = Dob::new(&DobParams::new(0.059_f32, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// assert!(EstimatorGains::<f32, 8>::sample_times_match(&dob, &Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap()));
    /// assert!(!EstimatorGains::<f32, 8>::sample_times_match(&dob, &Rfob::new(&RfobParams::new(628.0, 2e-3)).unwrap()));
    /// ```
    pub fn sample_times_match(dob: &Dob<T>, rfob: &Rfob<T>) -> bool {
        let (dob_ts, rfob_ts) = (dob.sample_time(), rfob.sample_time());
        let tolerance: T = nalgebra::convert(1e-6);
        (dob_ts - rfob_ts).abs() <= tolerance * dob_ts.max(rfob_ts)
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

    /// Sets (`Some`) or removes (`None`) the bounds in place: [`with_bounds`](Self::with_bounds)
    /// without a copy of the gains.
    ///
    /// ```
    /// # use arso::*;
    /// # use nalgebra::{Matrix1, Vector1};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Predictor).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// let mut gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let bounds = Bounds::new((-0.1, 0.1), (-3.0, 3.0)).unwrap();
    /// gains.set_bounds(Some(bounds));
    /// assert_eq!(gains, gains.with_bounds(bounds));
    /// gains.set_bounds(None);
    /// assert_eq!(gains.bounds(), None);
    /// ```
    pub fn set_bounds(&mut self, bounds: Option<Bounds<T>>) {
        self.bounds = bounds;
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
