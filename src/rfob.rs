//! Reaction force observer (RFOB), the paper's eq. 10 with an exact discrete pole.

use crate::error::{finite, non_negative, positive, Error};
use nalgebra::RealField;

/// Identified actuator deviations, friction and bandwidth of an [`Rfob`].
///
/// ```
/// use arso::RfobParams;
/// let p = RfobParams { mass_error: 0.004, ..RfobParams::new(628.0, 1e-3) };
/// assert_eq!(p.viscous, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RfobParams<T> {
    /// Low-pass bandwidth `g_reac` (rad/s); the discrete pole is `exp(−g Ts)`.
    pub bandwidth: T,
    /// Sample time `Ts` (s).
    pub sample_time: T,
    /// Identified mass deviation `Δm = m − m_n` (kg).
    pub mass_error: T,
    /// Identified force-constant deviation `Δk_f = k_f − k_fn` (N/A).
    pub force_constant_error: T,
    /// Viscous friction `b` (N·s/m), subtracted from the disturbance.
    pub viscous: T,
    /// Coulomb friction `F_c` (N), subtracted from the disturbance.
    pub coulomb: T,
    /// Velocity (m/s) over which the Coulomb term ramps from `−F_c` to `F_c`; zero is a sign function.
    pub coulomb_velocity: T,
}

impl<T: RealField + Copy> RfobParams<T> {
    /// Exact parameters and no friction: only the bandwidth and the sample time.
    ///
    /// ```
    /// use arso::RfobParams;
    /// let p = RfobParams::<f32>::new(628.0, 1e-3);
    /// assert_eq!(p.mass_error, 0.0);
    /// ```
    pub fn new(bandwidth: T, sample_time: T) -> Self {
        Self {
            bandwidth,
            sample_time,
            mass_error: T::zero(),
            force_constant_error: T::zero(),
            viscous: T::zero(),
            coulomb: T::zero(),
            coulomb_velocity: T::zero(),
        }
    }
}

/// Gains of a reaction force observer (immutable once built).
///
/// ```
/// use arso::{Rfob, RfobParams, RfobState};
/// let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3)).unwrap();
/// let mut s = RfobState::default();
/// let mut f = 0.0_f64;
/// for _ in 0..100 { f = rfob.step(&mut s, 1.5, 0.0, 0.0); }
/// assert!((f - 1.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rfob<T> {
    pole: T,
    /// `1 − a`, kept as computed by `expm1`: `1 − pole` would cancel when `a ≈ 1`.
    one_minus_pole: T,
    sample_time: T,
    /// `G Δm` of the pseudo-derivative, with `G = (1 − a)/(a Ts)`.
    pseudo_derivative: T,
    force_constant_error: T,
    viscous: T,
    coulomb: T,
    /// `v_ε`, zero for the sign function. Divided by, not inverted: the inverse of a
    /// subnormal `v_ε` overflows and `0 · ∞` would poison the state.
    coulomb_velocity: T,
}

/// Mutable state of an [`Rfob`]: the low-pass filter output.
///
/// ```
/// use arso::RfobState;
/// assert_eq!(RfobState::<f64>::default(), RfobState::default());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RfobState<T> {
    filtered: T,
}

impl<T: RealField + Copy> Default for RfobState<T> {
    fn default() -> Self {
        Self { filtered: T::zero() }
    }
}

impl<T: RealField + Copy> Rfob<T> {
    /// Validates the parameters and builds the filter.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for the bandwidth or sample time, [`Error::Negative`] for
    /// friction terms, [`Error::NonFinite`] for any non-finite value, [`Error::Underflow`] if
    /// `1 − exp(−g Ts)` underflows to zero in `T`.
    ///
    /// ```
    /// use arso::{Error, Rfob, RfobParams};
    /// let bad = RfobParams { viscous: -1.0, ..RfobParams::new(628.0, 1e-3) };
    /// assert_eq!(Rfob::<f64>::new(&bad).unwrap_err(), Error::Negative("viscous"));
    /// ```
    pub fn new(params: &RfobParams<T>) -> Result<Self, Error> {
        let g = positive(params.bandwidth, "bandwidth")?;
        let ts = positive(params.sample_time, "sample_time")?;
        let mass_error = finite(params.mass_error, "mass_error")?;
        let force_constant_error = finite(params.force_constant_error, "force_constant_error")?;
        let viscous = non_negative(params.viscous, "viscous")?;
        let coulomb = non_negative(params.coulomb, "coulomb")?;
        let coulomb_velocity = non_negative(params.coulomb_velocity, "coulomb_velocity")?;
        let one_minus_pole = -(-g * ts).exp_m1(); // no cancellation when g Ts is small
        let pole = T::one() - one_minus_pole;
        let pseudo_derivative = one_minus_pole / (pole * ts) * mass_error;
        if !pseudo_derivative.is_finite() {
            return Err(Error::NonFinite("derived RFOB gain"));
        }
        if one_minus_pole == T::zero() {
            return Err(Error::Underflow("derived RFOB gain"));
        }
        Ok(Self {
            pole,
            one_minus_pole,
            sample_time: ts,
            pseudo_derivative,
            force_constant_error,
            viscous,
            coulomb,
            coulomb_velocity,
        })
    }

    /// The discrete low-pass pole `a = exp(−g Ts)`.
    ///
    /// ```
    /// use arso::{Rfob, RfobParams};
    /// let rfob = Rfob::<f64>::new(&RfobParams::new(628.0, 1e-3)).unwrap();
    /// assert!((rfob.pole() - (-0.628_f64).exp()).abs() < 1e-15);
    /// ```
    pub fn pole(&self) -> T {
        self.pole
    }

    /// The sample time `Ts` (s) it was designed for.
    ///
    /// ```
    /// use arso::{Rfob, RfobParams};
    /// assert_eq!(Rfob::<f64>::new(&RfobParams::new(628.0, 1e-3)).unwrap().sample_time(), 1e-3);
    /// ```
    pub fn sample_time(&self) -> T {
        self.sample_time
    }

    /// The pseudo-derivative gain `G Δm` with `G = (1 − a)/(a Ts)` (kg/s): the momentum term
    /// `G Δm v̂` is added before the low-pass filter and subtracted after it.
    ///
    /// ```
    /// use arso::{Rfob, RfobParams};
    /// let rfob = Rfob::<f64>::new(&RfobParams { mass_error: 0.004, ..RfobParams::new(628.0, 1e-3) }).unwrap();
    /// let a = (-0.628_f64).exp();
    /// assert!((rfob.pseudo_derivative() - (1.0 - a) / (a * 1e-3) * 0.004).abs() < 1e-12);
    /// ```
    pub fn pseudo_derivative(&self) -> T {
        self.pseudo_derivative
    }

    /// The identified friction force at velocity `v` (viscous plus smoothed Coulomb).
    ///
    /// ```
    /// use arso::{Rfob, RfobParams};
    /// let rfob = Rfob::new(&RfobParams { viscous: 2.0, coulomb: 0.5, ..RfobParams::new(628.0, 1e-3) }).unwrap();
    /// assert_eq!(rfob.friction(0.1), 0.7);
    /// assert_eq!(rfob.friction(0.0), 0.0);
    /// ```
    pub fn friction(&self, v: T) -> T {
        self.viscous * v + self.coulomb * self.direction(v)
    }

    /// The Coulomb term's direction at `v`: `v / v_ε` clamped to ±1, or the sign of `v`.
    #[inline]
    fn direction(&self, v: T) -> T {
        if self.coulomb_velocity > T::zero() {
            (v / self.coulomb_velocity).clamp(-T::one(), T::one())
        } else if v > T::zero() {
            T::one()
        } else if v < T::zero() {
            -T::one()
        } else {
            T::zero()
        }
    }

    /// One sample: DOB outputs `d̂[k]`, `v̂[k]` and the current of the last interval;
    /// returns the reaction force estimate `f̂_reac[k]` (N).
    ///
    /// ```
    /// use arso::{Rfob, RfobParams, RfobState};
    /// // A force-constant error of +0.1 N/A: 2 A read as 0.2 N more reaction force.
    /// let rfob = Rfob::new(&RfobParams { force_constant_error: 0.1, ..RfobParams::new(628.0, 1e-3) }).unwrap();
    /// let mut s = RfobState::default();
    /// let mut f = 0.0_f64;
    /// for _ in 0..100 { f = rfob.step(&mut s, 1.0, 0.0, 2.0); }
    /// assert!((f - 1.2).abs() < 1e-12);
    /// ```
    pub fn step(&self, state: &mut RfobState<T>, disturbance: T, velocity: T, i_prev: T) -> T {
        let momentum_term = self.pseudo_derivative * velocity;
        // `d̂ + Δk_f i − (b v̂ + F_c s) + G Δm v̂`, regrouped so that `v̂` passes one product and
        // one subtraction before the sum (the same value up to rounding): the step's longest
        // chain runs through `v̂`. `G Δm − b` depends on no sample, so it is formed off that
        // chain (each step: a stored constant would add to the firmware's RAM).
        let input = (disturbance + self.force_constant_error * i_prev)
            + ((self.pseudo_derivative - self.viscous) * velocity - self.coulomb * self.direction(velocity));
        state.filtered = self.pole * state.filtered + self.one_minus_pole * input;
        state.filtered - momentum_term
    }
}
