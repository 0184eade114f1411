//! Disturbance observer (DOB): encoder position and current in, actuator velocity and
//! disturbance force out, designed in discrete time (see `docs/runtime.md`).

use crate::error::{finite_entries, positive, Error};
use crate::fault::{all_finite, Status};
use nalgebra::RealField;

/// Structure of the disturbance observer.
///
/// ```
/// use arso::DobOrder;
/// assert_ne!(DobOrder::Second, DobOrder::Third);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum DobOrder {
    /// The paper's structure: a two-state observer `[x, v]` whose disturbance estimate is a
    /// static gain on the innovation (`d̂/d ≈ g²/(s+g)²`).
    Second = 2,
    /// Augmented state `[x, v, d]` with the disturbance modelled as constant.
    Third = 3,
}

/// Physical parameters and bandwidth of a [`Dob`].
///
/// ```
/// use arso::{DobOrder, DobParams};
/// let p = DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second);
/// assert_eq!(p.mass, 0.059);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DobParams<T> {
    /// Nominal actuator mass `m_n` (kg).
    pub mass: T,
    /// Nominal force constant `k_fn` (N/A).
    pub force_constant: T,
    /// Bandwidth `g` (rad/s); every observer pole is placed at `exp(−g Ts)`.
    pub bandwidth: T,
    /// Sample time `Ts` (s).
    pub sample_time: T,
    /// Observer structure.
    pub order: DobOrder,
}

impl<T: RealField + Copy> DobParams<T> {
    /// The smallest `g·Ts` at which an `f32` DOB keeps its velocity within `1e-3` of the
    /// peak of the `f64` one (measured by `examples/dob_precision.rs`; see `docs/runtime.md`).
    pub const F32_MIN_BANDWIDTH_SAMPLE_TIME: f64 = 3e-3;

    /// Whether `g·Ts` is in the range where `f32` arithmetic keeps the documented accuracy
    /// (`g·Ts ≥ 3e-3`). A flag, not a refusal: [`Dob::new`] accepts designs outside it,
    /// which are exact in `f64`. The disturbance estimate needs more (it scales with `g²`):
    /// `docs/runtime.md` gives the measured figures.
    ///
    /// ```
    /// use arso::{DobOrder, DobParams};
    /// assert!(DobParams::new(0.059_f32, 6.43, 628.0, 1e-3, DobOrder::Second).f32_in_range());
    /// assert!(!DobParams::new(0.059_f32, 6.43, 628.0, 1e-6, DobOrder::Second).f32_in_range());
    /// ```
    pub fn f32_in_range(&self) -> bool {
        let limit: T = nalgebra::convert(Self::F32_MIN_BANDWIDTH_SAMPLE_TIME);
        self.bandwidth * self.sample_time >= limit
    }
}

impl<T> DobParams<T> {
    /// Collects the parameters (validated by [`Dob::new`]).
    ///
    /// ```
    /// use arso::{DobOrder, DobParams};
    /// let p = DobParams::new(0.059_f32, 6.43, 628.0, 1e-3, DobOrder::Third);
    /// assert_eq!(p.order, DobOrder::Third);
    /// ```
    pub const fn new(mass: T, force_constant: T, bandwidth: T, sample_time: T, order: DobOrder) -> Self {
        Self {
            mass,
            force_constant,
            bandwidth,
            sample_time,
            order,
        }
    }
}

/// Gains of a discrete disturbance observer (immutable once built).
///
/// ```
/// use arso::{Dob, DobOrder, DobParams, DobState};
/// let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
/// let mut state = DobState::default();
/// let out = dob.step(&mut state, 0.0, 0.0);
/// assert_eq!(out.disturbance, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dob<T> {
    order: DobOrder,
    sample_time: T,
    /// Effect of the held current on position and velocity over one sample.
    current_to_position: T,
    current_to_velocity: T,
    /// Effect of the disturbance state on position and velocity (third order only).
    disturbance_to_position: T,
    disturbance_to_velocity: T,
    /// Filter gain `Lc` on the innovation.
    gain: [T; 3],
    /// Second order only: innovation to disturbance (`β`) and velocity correction (`γ`).
    beta: T,
    gamma: T,
}

/// Mutable state of a [`Dob`]: the posterior `[x̂, v̂, d̂]` of the last sample, its
/// output, and what the last step did (status and rejection counter).
///
/// ```
/// use arso::{DobState, Status};
/// let s = DobState::<f64>::default();
/// assert!(!s.is_primed());
/// assert_eq!(s.status(), Status::Idle);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DobState<T> {
    position: T,
    velocity: T,
    disturbance: T,
    primed: bool,
    output: DobOutput<T>,
    status: Status,
    rejected: u32,
}

impl<T: RealField + Copy> Default for DobState<T> {
    fn default() -> Self {
        Self {
            position: T::zero(),
            velocity: T::zero(),
            disturbance: T::zero(),
            primed: false,
            output: DobOutput {
                velocity: T::zero(),
                disturbance: T::zero(),
            },
            status: Status::Idle,
            rejected: 0,
        }
    }
}

impl<T: RealField + Copy> DobState<T> {
    /// Whether the first sample has been seen (it initialises the position estimate).
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams, DobState};
    /// let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// let mut s = DobState::default();
    /// dob.step(&mut s, 0.01, 0.0);
    /// assert!(s.is_primed());
    /// ```
    pub fn is_primed(&self) -> bool {
        self.primed
    }

    /// The output of the last accepted sample (zero before the first).
    ///
    /// ```
    /// use arso::DobState;
    /// assert_eq!(DobState::<f32>::default().output().velocity, 0.0);
    /// ```
    pub fn output(&self) -> DobOutput<T> {
        self.output
    }

    /// What [`Dob::step`] did with the last sample.
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams, DobState, Status};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// let mut s = DobState::default();
    /// dob.step(&mut s, f64::NAN, 0.0);
    /// assert_eq!(s.status(), Status::RejectedInput);
    /// ```
    pub fn status(&self) -> Status {
        self.status
    }

    /// How many samples [`Dob::step`] rejected since construction (saturates at `u32::MAX`).
    ///
    /// ```
    /// use arso::DobState;
    /// assert_eq!(DobState::<f64>::default().rejected(), 0);
    /// ```
    pub fn rejected(&self) -> u32 {
        self.rejected
    }

    /// Every stored value (for the finiteness screen).
    #[inline]
    pub(crate) fn values(&self) -> [T; 5] {
        [
            self.position,
            self.velocity,
            self.disturbance,
            self.output.velocity,
            self.output.disturbance,
        ]
    }

    /// Whether every stored value is finite.
    pub(crate) fn is_finite(&self) -> bool {
        all_finite(&self.values())
    }

    /// Makes the next sample a first sample again (the output is held until then).
    pub(crate) fn restart(&mut self) {
        self.primed = false;
    }

    pub(crate) fn reject(&mut self, status: Status) -> DobOutput<T> {
        self.status = status;
        self.rejected = self.rejected.saturating_add(1);
        self.output
    }
}

/// What a [`Dob`] step estimates.
///
/// ```
/// use arso::DobOutput;
/// let o = DobOutput { velocity: 0.1_f64, disturbance: 0.5 };
/// assert_eq!(o.velocity, 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DobOutput<T> {
    /// Actuator velocity estimate `v̂_a[k]` (m/s).
    pub velocity: T,
    /// Disturbance force estimate `d̂[k]` (N), in the sign of `m ẍ = k_f i − d`.
    pub disturbance: T,
}

impl<T: RealField + Copy> Dob<T> {
    /// Designs the observer: validates the parameters and places its poles at `exp(−g Ts)`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::NotPositive`] naming the offending parameter (mass,
    /// force constant, bandwidth and sample time must all be finite and positive);
    /// [`Error::NonFinite`] or [`Error::Underflow`] if a derived gain overflows or
    /// underflows to zero in `T` (`g·Ts` or `Ts` far outside any real design).
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// assert!(Dob::<f32>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).is_ok());
    /// assert!(Dob::<f32>::new(&DobParams::new(0.059, 6.43, 628.0, 0.0, DobOrder::Third)).is_err());
    /// let tiny = DobParams::new(0.059, 6.43, 1e-300, 1e-3, DobOrder::Second);
    /// assert_eq!(Dob::<f64>::new(&tiny).unwrap_err(), arso::Error::Underflow("derived DOB gain"));
    /// ```
    pub fn new(params: &DobParams<T>) -> Result<Self, Error> {
        let m = positive(params.mass, "mass")?;
        let kf = positive(params.force_constant, "force_constant")?;
        let g = positive(params.bandwidth, "bandwidth")?;
        let ts = positive(params.sample_time, "sample_time")?;
        let two: T = nalgebra::convert(2.0);
        let three: T = nalgebra::convert(3.0);
        let half: T = nalgebra::convert(0.5);
        // q = 1 − p = 1 − exp(−g Ts), and every gain below written in q, without the
        // cancellation of forms such as 1 − p² when p is near 1 (small g Ts).
        let q = -(-g * ts).exp_m1();
        let (gain, beta, gamma) = match params.order {
            DobOrder::Second => {
                // Predictor gain L = [2q, q²/Ts]; filter gain Lc = Φ⁻¹L = [1 − p², q²/Ts].
                let l1 = two * q;
                let l2 = q * q / ts;
                let gain = [q * (two - q), l2, T::zero()];
                (gain, -m * l2 / ts, l1 / ts - three * l2 / two)
            }
            DobOrder::Third => {
                // Scaled coordinates [x, Ts v, Ts² d / m]: predictor gain (a, b, c), then Φ'⁻¹.
                let a = three * q;
                let b = three * q * q - q * q * q * half;
                let c = -q * q * q;
                let gain = [a - b - c * half, (b + c) / ts, c * m / (ts * ts)];
                (gain, T::zero(), T::zero())
            }
        };
        let dob = Self {
            order: params.order,
            sample_time: ts,
            current_to_position: kf / m * ts * ts * half,
            current_to_velocity: kf / m * ts,
            disturbance_to_position: -ts * ts * half / m,
            disturbance_to_velocity: -ts / m,
            gain,
            beta,
            gamma,
        };
        // Extreme but finite inputs (e.g. Ts = 1e-300) can overflow the gains.
        let all = [
            dob.current_to_position,
            dob.current_to_velocity,
            dob.disturbance_to_position,
            beta,
            gamma,
            gain[0],
            gain[1],
            gain[2],
        ];
        if !finite_entries(&all) {
            return Err(Error::NonFinite("derived DOB gain"));
        }
        // Tiny but positive inputs (a bandwidth or sample time of 1e-300) can underflow the
        // gains to zero: an observer that never corrects is refused.
        let used = match params.order {
            DobOrder::Second => [gain[0], gain[1], beta],
            DobOrder::Third => gain,
        };
        if used.iter().any(|v| *v == T::zero()) {
            return Err(Error::Underflow("derived DOB gain"));
        }
        Ok(dob)
    }

    /// The structure this observer was built with.
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// assert_eq!(dob.order(), DobOrder::Third);
    /// ```
    pub fn order(&self) -> DobOrder {
        self.order
    }

    /// The sample time `Ts` (s) it was designed for.
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// assert_eq!(dob.sample_time(), 1e-3);
    /// ```
    pub fn sample_time(&self) -> T {
        self.sample_time
    }

    /// The filter gain `Lc` on the innovation (third entry zero for the second order).
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// let p = (-0.628_f64).exp();
    /// assert!((dob.gain()[0] - (1.0 - p * p)).abs() < 1e-15);
    /// // Written as q(2 − q) with q = −expm1(−g Ts), it keeps its precision when p ≈ 1.
    /// let slow = Dob::<f32>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-9, DobOrder::Second)).unwrap();
    /// let exact = -(-628e-9_f64).exp_m1() * (2.0 + (-628e-9_f64).exp_m1());
    /// assert!((slow.gain()[0] as f64 / exact - 1.0).abs() < 1e-6);
    /// ```
    pub fn gain(&self) -> [T; 3] {
        self.gain
    }

    /// Second order only: the gain `β` from the innovation to the disturbance estimate,
    /// `d̂[k] = β e[k]` (N/m; zero for the third order).
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second)).unwrap();
    /// let q = 1.0 - (-0.628_f64).exp();
    /// assert!((dob.beta() + 0.059 * q * q / 1e-6).abs() < 1e-9);
    /// ```
    pub fn beta(&self) -> T {
        self.beta
    }

    /// Second order only: the velocity correction `γ`, `v̂[k] = v[k|k] + γ e[k]` (1/s; zero
    /// for the third order).
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// assert_eq!(dob.gamma(), 0.0);
    /// ```
    pub fn gamma(&self) -> T {
        self.gamma
    }

    /// One sample: encoder position `x_a[k]` and the current applied over the last interval
    /// `i_prev = i_a[k−1]`. The first call only initialises the position estimate and
    /// returns zero velocity and disturbance.
    ///
    /// **Faults.** A non-finite `x_a` or `i_prev`, or a sample that would make the state
    /// non-finite, leaves the state as it was, returns the last output, sets
    /// [`DobState::status`] and counts the sample in [`DobState::rejected`]. A caller that
    /// keeps `i_prev` itself should keep it too when the status is not accepted (the
    /// [`ActionReactionEstimator`](crate::ActionReactionEstimator) does). Never panics.
    ///
    /// ```
    /// use arso::{Dob, DobOrder, DobParams, DobState, Status};
    /// let dob = Dob::<f64>::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Third)).unwrap();
    /// let mut s = DobState::default();
    /// // Actuator at rest held by a constant 0.2 N push: the current balances it.
    /// let mut out = dob.step(&mut s, 0.0, 0.0);
    /// for _ in 0..200 { out = dob.step(&mut s, 0.0, 0.2 / 6.43); }
    /// assert!((out.disturbance - 0.2).abs() < 1e-9);
    /// // A NaN sample is rejected: the output and the state are held.
    /// assert_eq!(dob.step(&mut s, f64::NAN, 0.0), out);
    /// assert_eq!((s.status(), s.rejected()), (Status::RejectedInput, 1));
    /// ```
    pub fn step(&self, state: &mut DobState<T>, x_a: T, i_prev: T) -> DobOutput<T> {
        if !(x_a.is_finite() && i_prev.is_finite()) {
            return state.reject(Status::RejectedInput);
        }
        let mut next = *state;
        self.advance(&mut next, x_a, i_prev);
        if !next.is_finite() {
            return state.reject(Status::RejectedState);
        }
        next.status = Status::Accepted;
        *state = next;
        state.output
    }

    /// The unguarded update (the estimator runs it on a copy and checks the whole sample).
    #[inline]
    pub(crate) fn advance(&self, state: &mut DobState<T>, x_a: T, i_prev: T) -> DobOutput<T> {
        if !state.primed {
            state.position = x_a;
            state.velocity = T::zero();
            state.disturbance = T::zero();
            state.primed = true;
            state.output = DobOutput {
                velocity: T::zero(),
                disturbance: T::zero(),
            };
            return state.output;
        }
        let [l0, l1, l2] = self.gain;
        match self.order {
            DobOrder::Second => {
                let x_prior = state.position + self.sample_time * state.velocity + self.current_to_position * i_prev;
                let v_prior = state.velocity + self.current_to_velocity * i_prev;
                let e = x_a - x_prior;
                state.position = x_prior + l0 * e;
                state.velocity = v_prior + l1 * e;
                state.disturbance = self.beta * e;
                // `v_prior + (l₁ + γ) e`: one multiply-add after `e`, where `(v_prior + l₁ e)
                // + γ e` is two; the output velocity feeds the RFOB and the observer, on the
                // step's longest chain. `l₁ + γ` depends on no sample, so it is summed off
                // that chain (each step: a stored constant would add to the firmware's RAM).
                state.output = DobOutput {
                    velocity: v_prior + (l1 + self.gamma) * e,
                    disturbance: state.disturbance,
                };
                state.output
            }
            DobOrder::Third => {
                let x_prior = state.position
                    + self.sample_time * state.velocity
                    + self.disturbance_to_position * state.disturbance
                    + self.current_to_position * i_prev;
                let v_prior = state.velocity
                    + self.disturbance_to_velocity * state.disturbance
                    + self.current_to_velocity * i_prev;
                let e = x_a - x_prior;
                state.position = x_prior + l0 * e;
                state.velocity = v_prior + l1 * e;
                state.disturbance += l2 * e;
                state.output = DobOutput {
                    velocity: state.velocity,
                    disturbance: state.disturbance,
                };
                state.output
            }
        }
    }
}
