//! State feedback on the estimate, and the estimator and controller as one firmware step.
//!
//! The law is `i = −(k_a · [x_a, v̂_a] + K x̂) − k_p p + N r + K_i z`: `x_a` the encoder,
//! `v̂_a` the disturbance observer's velocity, `x̂` the observer's estimate, `p` the command
//! being applied during this interval (computed at the last sample), `r` the wanted
//! position of the last mass and `z` the optional integral of its estimated position error.
//! The actuator gains `k_a` let one law serve both design views: a plant-side observer
//! (`x̂` = the chain) takes the actuator from the encoder and the DOB, a full-system
//! observer sets `k_a = 0`. Gains come from `arso.lqr_design` in Python.
//!
//! **Integral action** (optional, [`StateFeedback::with_integral`]). Sign convention: the
//! error is `e = r − c · x̂` (`c` picks the last mass's position out of the estimate), the
//! integral is `z[k+1] = z[k] + T_s e[k]` (m s) and it enters the command with `+K_i`, so a
//! stabilising design has `K_i > 0` (A/(m s)): a last mass short of its target pushes the
//! current up. The command at sample `k` uses `z[k]`, the value before this sample's error
//! is added (the discrete model `arso.lqr_design(integral=True)` designs for).
//!
//! **Anti-windup** by conditional integration: when the unclipped command is beyond the
//! current limit and this sample's error would drive it further beyond (`K_i e` of the same
//! sign), `z` is held instead of integrated. Optionally `z` is also clamped so that the
//! integral term `K_i z` stays within `±integral_limit` (A). Without a current limit only
//! the clamp guards the integral. A non-finite error or command never enters `z`: it is held.
//!
//! [`ControlledEstimator::step`] is the one call firmware makes per sample: it applies the
//! command computed at the last sample (the estimator's step at sample `k` consumes the
//! current of sample `k`, so a command computed from its estimate can only be applied at
//! the next sample: the one-sample computation delay `lqr_design(delay=True)` designs for).

use nalgebra::{RealField, SVector, Vector2};

use crate::error::{finite, positive, Error};
use crate::estimator::{ActionReactionEstimator, EstimatorGains, EstimatorState};
use crate::fault::Status;

/// The gains of a state-feedback law; no state (the pending command and the integral are
/// the caller's, see the module docs for the law).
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
    integral_output: SVector<T, NX>,
    integral_gain: T,
    sample_time: T,
    integral_bound: Option<T>,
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
            integral_output: SVector::zeros(),
            integral_gain: T::zero(),
            sample_time: T::zero(),
            integral_bound: None,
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

    /// The same law with integral action: `z[k+1] = z[k] + sample_time · (r − output · x̂)`
    /// enters the command as `+integral_gain · z` (see the module docs for the sign
    /// convention and the anti-windup). `output` picks the integrated position out of the
    /// observer's estimate (usually a one-hot row on the last mass); `integral_limit`, if
    /// given, clamps the integral term `integral_gain · z` to that many amperes.
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming `integral_output` or `integral_gain`; [`Error::NotPositive`]
    /// (or `NonFinite`) naming `sample_time` or `integral_limit` if not a positive finite value.
    ///
    /// ```
    /// use arso::{Error, StateFeedback};
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::zeros(), 0.0).unwrap();
    /// let pi = law.with_integral(Vector1::new(1.0), 20.0, 1e-3, Some(0.5)).unwrap();
    /// assert_eq!(pi.integral_gain(), 20.0);
    /// let bad = law.with_integral(Vector1::new(1.0), 20.0, 0.0, None);
    /// assert_eq!(bad.unwrap_err(), Error::NotPositive("sample_time"));
    /// ```
    pub fn with_integral(
        self,
        output: SVector<T, NX>,
        integral_gain: T,
        sample_time: T,
        integral_limit: Option<T>,
    ) -> Result<Self, Error> {
        all_finite(&output, "integral_output")?;
        let integral_gain = finite(integral_gain, "integral_gain")?;
        let sample_time = positive(sample_time, "sample_time")?;
        let integral_limit = integral_limit.map(|l| positive(l, "integral_limit")).transpose()?;
        Ok(Self {
            integral_output: output,
            integral_gain,
            sample_time,
            // On z itself (m s); with a zero gain the term is zero anyway, so no clamp.
            integral_bound: integral_limit
                .filter(|_| integral_gain != T::zero())
                .map(|l| l / integral_gain.abs()),
            ..self
        })
    }

    /// The gain on the integral (A/(m s)); zero without integral action.
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(1.0), 1.0).unwrap();
    /// assert_eq!(law.integral_gain(), 0.0);
    /// ```
    pub fn integral_gain(&self) -> T {
        self.integral_gain
    }

    /// The command `−(k_a · [x_a, v_a] + K x̂) − k_p pending + N reference` with no
    /// integral accumulated (`z = 0`), clipped to the limit: [`StateFeedback::update`]'s
    /// command at `z = 0`.
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::new(1.0, 0.0), Vector1::new(1.0), 1.0).unwrap();
    /// assert_eq!(law.command(f64::NAN, 0.0, &Vector1::zeros(), 0.25, 0.0), 0.25);
    /// ```
    pub fn command(&self, x_a: T, v_a: T, x_hat: &SVector<T, NX>, pending: T, reference: T) -> T {
        self.update(x_a, v_a, x_hat, pending, reference, T::zero()).0
    }

    /// One sample of the law: the command from the integral `integral` (`z[k]`, m s) and the
    /// next integral `z[k+1]`, with conditional integration and the clamp (module docs).
    ///
    /// The command is clipped to the current limit; if any input makes it NaN or infinite
    /// it is `pending` (clipped; 0 if `pending` is not finite either) and the integral is
    /// held, so a bad sample holds the command instead of passing NaN on. The returned
    /// integral is always finite (0 if `integral` itself was not). Never panics.
    ///
    /// ```
    /// use arso::StateFeedback;
    /// use arso::nalgebra::{Vector1, Vector2};
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::zeros(), 0.0)
    ///     .unwrap()
    ///     .with_current_limit(1.0)
    ///     .unwrap()
    ///     .with_integral(Vector1::new(1.0), 100.0, 1e-3, None)
    ///     .unwrap();
    /// // 1 mm short of the target: integrate 1e-3 · 1e-3 m s; the command uses z[k] = 0.002.
    /// let (i, z): (f64, f64) = law.update(0.0, 0.0, &Vector1::new(0.0), 0.0, 0.001, 0.002);
    /// assert!((i - 0.2).abs() < 1e-12 && (z - 0.002001).abs() < 1e-15);
    /// // Saturated (100 · 0.02 = 2 A > 1 A) and the error pushes further: z is held.
    /// assert_eq!(law.update(0.0, 0.0, &Vector1::new(0.0), 0.0, 0.001, 0.02), (1.0, 0.02));
    /// ```
    pub fn update(&self, x_a: T, v_a: T, x_hat: &SVector<T, NX>, pending: T, reference: T, integral: T) -> (T, T) {
        let held = if integral.is_finite() { integral } else { T::zero() };
        let feedback = self.actuator_gain[0] * x_a + self.actuator_gain[1] * v_a + self.gain.dot(x_hat);
        let raw = self.reference_gain * reference - feedback - self.delay_gain * pending + self.integral_gain * held;
        let clip = |u: T| match self.current_limit {
            Some(limit) => u.max(-limit).min(limit),
            None => u,
        };
        if !raw.is_finite() {
            return (clip(if pending.is_finite() { pending } else { T::zero() }), held);
        }
        if self.integral_gain == T::zero() {
            return (clip(raw), held);
        }
        let error = reference - self.integral_output.dot(x_hat);
        let push = self.integral_gain * error;
        let winding = match self.current_limit {
            Some(limit) => (raw > limit && push > T::zero()) || (raw < -limit && push < T::zero()),
            None => false,
        };
        let mut next = if winding { held } else { held + self.sample_time * error };
        if let Some(bound) = self.integral_bound {
            next = next.max(-bound).min(bound);
        }
        (clip(raw), if next.is_finite() { next } else { held })
    }

    /// [`update`](Self::update) after the estimator's step on the encoder reading `x_a`
    /// with the current `pending`: a sample the estimator rejected holds the command and
    /// the integral, and in one it clamped the law takes `x_a` clamped as the estimator did
    /// (the actuator gain would otherwise feed back the reading the bounds refused). The
    /// velocity and the estimate are the state's. What [`ControlledEstimator::step`] and the
    /// firmware's controlled step run.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// let bounds = Bounds::new((-0.01, 0.01), (-5.0, 5.0)).unwrap();
    /// let gains = EstimatorGains::new(dob, rfob, observer).unwrap().with_bounds(bounds);
    /// let law = StateFeedback::new(Vector2::new(100.0, 0.0), Vector1::new(0.0), 0.0).unwrap();
    /// let mut state = EstimatorState::default();
    /// // A reading beyond the bounds is clamped to 0.01 m, for the law too: −100 · 0.01 A.
    /// assert_eq!(gains.step(&mut state, 0.5, 0.0), Status::Clamped);
    /// let (i, _) = law.update_after_step(&gains, &state, 0.5, 0.0, 0.0, 0.0);
    /// assert!((i + 1.0).abs() < 1e-12);
    /// // A rejected sample holds the command that is being applied, and the integral.
    /// assert_eq!(gains.step(&mut state, f64::NAN, i), Status::RejectedInput);
    /// assert_eq!(law.update_after_step(&gains, &state, f64::NAN, i, 0.0, 0.25), (i, 0.25));
    /// ```
    pub fn update_after_step(
        &self,
        gains: &EstimatorGains<T, NX>,
        state: &EstimatorState<T, NX>,
        x_a: T,
        pending: T,
        reference: T,
        integral: T,
    ) -> (T, T) {
        let x_a = match state.status() {
            Status::RejectedInput | Status::RejectedState => return (pending, integral),
            Status::Clamped => gains.bounds().map_or(x_a, |bounds| bounds.clamp(x_a, pending).0),
            Status::Idle | Status::Accepted => x_a,
        };
        self.update(x_a, state.velocity(), &state.estimate(), pending, reference, integral)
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
    integral: T,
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
            integral: T::zero(),
        }
    }

    /// One sample: returns the current to apply now (computed at the last sample), runs
    /// the estimator on the encoder reading `x_a` (m) and that current, and computes the
    /// command for the next sample from the estimate and `reference` (m). Never NaN: a
    /// sample the estimator rejects, or a non-finite `reference`, holds the command and the
    /// integral; in a sample it clamps, the law takes `x_a` clamped as the estimator did
    /// ([`StateFeedback::update_after_step`]).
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
    /// // A finite reading that would make the estimator's state overflow is rejected too.
    /// axis.step(1e306, 0.0); // −100 A/m · 1e306 m is finite: the law alone would not hold
    /// assert_eq!(axis.estimator().state().status(), Status::RejectedState);
    /// assert_eq!(axis.pending(), held);
    /// ```
    pub fn step(&mut self, x_a: T, reference: T) -> T {
        let applied = self.pending;
        self.estimator.step(x_a, applied);
        let (gains, state) = (self.estimator.gains(), self.estimator.state());
        (self.pending, self.integral) =
            self.law
                .update_after_step(gains, state, x_a, applied, reference, self.integral);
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

    /// The law's integral `z` (m s) the next command will use; 0 without integral action.
    ///
    /// ```
    /// # use arso::*;
    /// # use arso::nalgebra::{Matrix1, Vector1, Vector2};
    /// # let m = ObserverMatrices { phi: Matrix1::new(0.5), c: Matrix1::new(1.0), k: Vector1::new(0.1), ..ObserverMatrices::zeros() };
    /// # let observer = ArsoObserver::<f64, 1>::new(&m, Form::Current).unwrap();
    /// # let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// # let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// # let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    /// let law = StateFeedback::new(Vector2::zeros(), Vector1::new(0.0), 0.0)
    ///     .unwrap()
    ///     .with_integral(Vector1::new(1.0), 10.0, 1e-3, None)
    ///     .unwrap();
    /// let mut axis = ControlledEstimator::new(ActionReactionEstimator::new(gains), law);
    /// axis.step(0.0, 0.002); // the estimate starts at 0: 2 mm short for 1 ms
    /// assert!((axis.integral() - 2e-6).abs() < 1e-18);
    /// ```
    pub fn integral(&self) -> T {
        self.integral
    }

    /// Starts over: estimator reset (see [`ActionReactionEstimator::reset`]), no command
    /// pending, integral zero.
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
        self.integral = T::zero();
    }
}
