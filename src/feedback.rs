//! State feedback on the estimate, and the estimator and controller as one firmware step.
//!
//! The law is `i = −(k_a · [x_a, v̂_a] + K x̂) − k_p p + N r`: `x_a` the encoder, `v̂_a` the
//! disturbance observer's velocity, `x̂` the observer's estimate, `p` the command being
//! applied during this interval (computed at the last sample) and `r` the wanted position
//! of the last mass. The actuator gains `k_a` let one law serve both design views: a
//! plant-side observer (`x̂` = the chain) takes the actuator from the encoder and the DOB,
//! a full-system observer sets `k_a = 0`. Gains come from `arso.lqr_design` in Python.
//!
//! [`ControlledEstimator::step`] is the one call firmware makes per sample: it applies the
//! command computed at the last sample (the estimator's step at sample `k` consumes the
//! current of sample `k`, so a command computed from its estimate can only be applied at
//! the next sample: the one-sample computation delay `lqr_design(delay=True)` designs for).
//!
//! The law has no integral action, so it has no integrator to wind up: saturation clips
//! the command, and the clipped command is what the delay gain sees at the next sample.

use nalgebra::{RealField, SVector, Vector2};

use crate::error::{finite, positive, Error};
use crate::estimator::ActionReactionEstimator;

/// The gains of a state-feedback law; no state (see the module docs for the law).
///
/// ```
/// use arso::StateFeedback;
/// use arso::nalgebra::{Vector1, Vector2};
/// let law = StateFeedback::new(Vector2::new(100.0, 2.0), Vector1::new(50.0), 150.0)
///     .unwrap()
///     .with_current_limit(1.0)
///     .unwrap();
/// // −(100·0.001 + 2·0 + 50·0.001) + 150·0.002 = 0.15 A
/// let i: f64 = law.command(0.001, 0.0, &Vector1::new(0.001), 0.0, 0.002);
/// assert!((i - 0.15).abs() < 1e-12);
/// assert_eq!(law.command(1.0, 0.0, &Vector1::new(0.0), 0.0, 0.0), -1.0); // saturated
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateFeedback<T: RealField + Copy, const NX: usize> {
    actuator_gain: Vector2<T>,
    gain: SVector<T, NX>,
    delay_gain: T,
    reference_gain: T,
    current_limit: Option<T>,
}

fn all_finite<T: RealField + Copy, const N: usize>(v: &SVector<T, N>, what: &'static str) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite(what))
    }
}

impl<T: RealField + Copy, const NX: usize> StateFeedback<T, NX> {
    /// A law with gains `actuator_gain` on `[x_a, v̂_a]` (A/m, A s/m), `gain` on the
    /// observer's estimate and `reference_gain` on the reference (A/m); no delay gain and
    /// no saturation.
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming the argument with a NaN or infinite entry.
    ///
    /// ```
    /// use arso::{Error, StateFeedback};
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let bad = StateFeedback::new(Vector2::new(f64::NAN, 0.0), Vector1::new(1.0), 1.0);
    /// assert_eq!(bad.unwrap_err(), Error::NonFinite("actuator_gain"));
    /// ```
    pub fn new(actuator_gain: Vector2<T>, gain: SVector<T, NX>, reference_gain: T) -> Result<Self, Error> {
        all_finite(&actuator_gain, "actuator_gain")?;
        all_finite(&gain, "gain")?;
        Ok(Self {
            actuator_gain,
            gain,
            delay_gain: T::zero(),
            reference_gain: finite(reference_gain, "reference_gain")?,
            current_limit: None,
        })
    }

    /// The same law with gain `delay_gain` on the pending command `p` (dimensionless).
    ///
    /// # Errors
    /// [`Error::NonFinite`] if `delay_gain` is NaN or infinite.
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::zeros(), 0.0).unwrap().with_delay_gain(0.5).unwrap();
    /// assert_eq!(law.command(0.0, 0.0, &Vector1::zeros(), 2.0, 0.0), -1.0);
    /// ```
    pub fn with_delay_gain(self, delay_gain: T) -> Result<Self, Error> {
        Ok(Self {
            delay_gain: finite(delay_gain, "delay_gain")?,
            ..self
        })
    }

    /// The same law with its command clipped to `±current_limit` (A).
    ///
    /// # Errors
    /// [`Error::NotPositive`] or [`Error::NonFinite`] if `current_limit` is not a positive
    /// finite current.
    ///
    /// ```
    /// use arso::{Error, StateFeedback};
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(1.0), 1.0).unwrap();
    /// assert_eq!(law.with_current_limit(0.0).unwrap_err(), Error::NotPositive("current_limit"));
    /// ```
    pub fn with_current_limit(self, current_limit: T) -> Result<Self, Error> {
        Ok(Self {
            current_limit: Some(positive(current_limit, "current_limit")?),
            ..self
        })
    }

    /// The saturation, if any (A).
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(1.0), 1.0).unwrap();
    /// assert_eq!(law.current_limit(), None);
    /// ```
    pub fn current_limit(&self) -> Option<T> {
        self.current_limit
    }

    /// The command `−(k_a · [x_a, v_a] + K x̂) − k_p pending + N reference`, clipped to the
    /// limit; `pending` itself (clipped) if any input makes the command NaN or infinite,
    /// so a bad sample holds the command instead of passing NaN on.
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::new(1.0, 0.0), Vector1::new(1.0), 1.0).unwrap();
    /// assert_eq!(law.command(f64::NAN, 0.0, &Vector1::zeros(), 0.25, 0.0), 0.25);
    /// ```
    pub fn command(&self, x_a: T, v_a: T, x_hat: &SVector<T, NX>, pending: T, reference: T) -> T {
        let feedback = self.actuator_gain[0] * x_a + self.actuator_gain[1] * v_a + self.gain.dot(x_hat);
        let raw = self.reference_gain * reference - feedback - self.delay_gain * pending;
        let chosen = if raw.is_finite() {
            raw
        } else if pending.is_finite() {
            pending
        } else {
            T::zero()
        };
        match self.current_limit {
            Some(limit) => chosen.max(-limit).min(limit),
            None => chosen,
        }
    }
}

/// The estimator and a state feedback as one step: what firmware calls once per sample.
///
/// ```
/// # use arso::*;
/// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
/// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
/// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
/// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
/// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
/// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
/// let law = StateFeedback::new(Vector2::new(100.0, 1.0), Vector1::new(0.0), 100.0).unwrap();
/// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
/// assert_eq!(axis.step(0.0, 0.01), 0.0); // the first sample applies no command yet
/// assert!((axis.step(0.0, 0.01) - 1.0).abs() < 1e-12); // computed at the first sample
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlledEstimator<T: RealField + Copy, const NX: usize> {
    estimator: ActionReactionEstimator<T, NX>,
    law: StateFeedback<T, NX>,
    pending: T,
}

impl<T: RealField + Copy, const NX: usize> ControlledEstimator<T, NX> {
    /// The estimator and the law, with no command pending.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 1.0).unwrap();
    /// let axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// assert_eq!(axis.pending(), 0.0);
    /// ```
    pub fn new(estimator: ActionReactionEstimator<T, NX>, law: StateFeedback<T, NX>) -> Self {
        Self {
            estimator,
            law,
            pending: T::zero(),
        }
    }

    /// One sample: returns the current to apply now (computed at the last sample), runs
    /// the estimator on the encoder reading `x_a` (m) and that current, and computes the
    /// command for the next sample from the estimate and `reference` (m). Never NaN: a
    /// rejected sample holds the command.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::new(100.0, 0.0), Vector1::new(0.0), 0.0).unwrap();
    /// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// axis.step(0.001, 0.0);
    /// let held = axis.pending();
    /// assert!((held + 0.1).abs() < 1e-12);
    /// assert_eq!(axis.step(f64::NAN, 0.0), held);
    /// assert_eq!(axis.pending(), held);
    /// ```
    pub fn step(&mut self, x_a: T, reference: T) -> T {
        let applied = self.pending;
        let x_hat = self.estimator.step(x_a, applied);
        let velocity = self.estimator.state().velocity();
        self.pending = self.law.command(x_a, velocity, &x_hat, applied, reference);
        applied
    }

    /// The command computed at the last sample, applied at the next (A).
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 2.0).unwrap();
    /// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// axis.step(0.0, 0.5);
    /// assert_eq!(axis.pending(), 1.0);
    /// ```
    pub fn pending(&self) -> T {
        self.pending
    }

    /// The estimator (its state holds the estimate, status and counters).
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 2.0).unwrap();
    /// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// axis.step(f64::NAN, 0.0);
    /// assert_eq!(axis.estimator().state().rejected(), 1);
    /// ```
    pub fn estimator(&self) -> &ActionReactionEstimator<T, NX> {
        &self.estimator
    }

    /// The law.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 2.0).unwrap();
    /// let axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// assert_eq!(axis.law().current_limit(), None);
    /// ```
    pub fn law(&self) -> &StateFeedback<T, NX> {
        &self.law
    }

    /// Starts over: estimator reset (see [`ActionReactionEstimator::reset`]), no command pending.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 2.0).unwrap();
    /// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// axis.step(0.0, 0.5);
    /// axis.reset();
    /// assert_eq!(axis.pending(), 0.0);
    /// ```
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.pending = T::zero();
    }
}
