//! Generic fixed-size discrete linear observer with first-order input hold.
//!
//! `x̂[k+1] = Φ x̂[k] + Γ₀ u[k] + Γ₁ u[k+1] + K (y[k] − C x̂[k] − D u[k])`.
//! The ARSO is this observer with `y = f̂_reac`; the encoder Kalman baselines are the same
//! runtime with other matrices.

use crate::error::{finite_entries, Error};
use crate::fault::{all_finite, Status};
use nalgebra::{ArrayStorage, RealField, SMatrix, SVector};

mod kernel;
mod state;
use kernel::InputColumns;
pub use state::ObserverState;

/// Which estimate of `x[k]` a step returns.
///
/// ```
/// use arso::Form;
/// assert_ne!(Form::Predictor, Form::Current);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Form {
    /// `x̂[k|k−1]`: uses outputs up to `k−1` (and inputs up to `k`). `K` is the predictor gain.
    Predictor = 0,
    /// `x̂[k|k]`: uses the output `y[k]` too. `K` is the filter gain; the predictor gain is `Φ K`.
    Current = 1,
}

/// The matrices of a [`LinearObserver`], named so that none can be passed in the place of
/// another (`Γ₀` and `Γ₁` have the same type).
///
/// Start from [`zeros`](Self::zeros) and set what the design needs:
///
/// ```
/// use arso::ObserverMatrices;
/// use nalgebra::Matrix1;
/// let m = ObserverMatrices::<f64, 1, 1, 1> { phi: Matrix1::new(1.0), c: Matrix1::new(1.0), ..ObserverMatrices::zeros() };
/// assert_eq!(m.gamma1[0], 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverMatrices<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize> {
    /// State transition `Φ`, `NX × NX`.
    pub phi: SMatrix<T, NX, NX>,
    /// Input matrix of `u[k]`, `Γ₀`.
    pub gamma0: SMatrix<T, NX, NU>,
    /// Input matrix of `u[k+1]`, `Γ₁` (zero for a zero-order hold).
    pub gamma1: SMatrix<T, NX, NU>,
    /// Output matrix `C`.
    pub c: SMatrix<T, NY, NX>,
    /// Feedthrough `D`.
    pub d: SMatrix<T, NY, NU>,
    /// Observer gain `K`: the predictor gain or the filter gain, as the [`Form`] says.
    pub k: SMatrix<T, NX, NY>,
}

impl<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize> ObserverMatrices<T, NX, NU, NY> {
    /// All six matrices zero.
    ///
    /// ```
    /// use arso::ObserverMatrices;
    /// assert_eq!(ObserverMatrices::<f32, 4, 3, 1>::zeros().phi.norm(), 0.0);
    /// ```
    pub fn zeros() -> Self {
        LinearObserver::default().matrices()
    }
}

/// Gains of a discrete linear observer with `NX` states, `NU` inputs and `NY` outputs.
///
/// ```
/// use arso::{Form, LinearObserver, ObserverMatrices, ObserverState};
/// use nalgebra::{Matrix1, Vector1};
/// // Scalar random walk observed directly, gain 0.5.
/// let obs = LinearObserver::new(
///     &ObserverMatrices { phi: Matrix1::new(1.0), c: Matrix1::new(1.0), k: Matrix1::new(0.5), ..ObserverMatrices::zeros() },
///     Form::Current,
/// ).unwrap();
/// let mut s = ObserverState::default();
/// let x = obs.step(&mut s, &Vector1::new(0.0), &Vector1::new(2.0));
/// assert_eq!(x[0], 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
// On x86-64 the matrices start 16-byte aligned (`repr(C)`, `Φ` first, `D` last), so SSE2
// multiplies and adds read whole columns straight from memory (an operand must be
// 16-byte aligned) instead of loading each with a separate unaligned move: callgrind,
// 8-state estimator step 271.5 → 257.5 instructions in `f32`, 401 → 382 in `f64`. On the
// Cortex-M4F it only added padding and flash.
#[cfg_attr(any(target_arch = "x86", target_arch = "x86_64"), repr(C, align(16)))]
pub struct LinearObserver<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize> {
    phi: SMatrix<T, NX, NX>,
    /// `[Γ₁[:, j], Γ₀[:, j]]` for each input `j`, for a step that forms both products of
    /// `u[j]` in one pass (see [`stacks_held_inputs`]); empty where no step does.
    held: HeldColumns<T, NX, NU, 2>,
    gamma0: SMatrix<T, NX, NU>,
    gamma1: SMatrix<T, NX, NU>,
    c: SMatrix<T, NY, NX>,
    k: SMatrix<T, NX, NY>,
    d: SMatrix<T, NY, NU>,
    /// `−D` column by column, added in the same stacked pass as `held` (negation is exact:
    /// `r + (−d) u` is `r − d u` bit for bit); empty where no step makes that pass.
    minus_d: HeldColumns<T, NY, NU, 1>,
    form: Form,
    /// Which input columns of `Γ₀`, `Γ₁` and `D` are non-zero: a step skips the zero ones
    /// (a zero-order hold has `Γ₁ = 0`; the full-system design feeds only the current).
    used: InputColumns<NU>,
}

/// The zero observer (every matrix zero, predictor form): what
/// `LinearObserver::new(&ObserverMatrices::zeros(), Form::Predictor)` builds, without a
/// `Result`, as a placeholder to [`set`](LinearObserver::set) in place.
///
/// ```
/// use arso::{Form, LinearObserver, ObserverMatrices};
/// let zero = LinearObserver::<f32, 4, 3, 1>::default();
/// assert_eq!(zero, LinearObserver::new(&ObserverMatrices::zeros(), Form::Predictor).unwrap());
/// ```
impl<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize> Default for LinearObserver<T, NX, NU, NY> {
    fn default() -> Self {
        // Field by field (no `ObserverMatrices` in between), so that it can be written in place:
        // through a temporary, the firmware's `arso_init` would need twice the stack.
        Self {
            phi: SMatrix::zeros(),
            gamma0: SMatrix::zeros(),
            gamma1: SMatrix::zeros(),
            c: SMatrix::zeros(),
            d: SMatrix::zeros(),
            k: SMatrix::zeros(),
            held: core::array::from_fn(|_| [[T::zero(); NX]; 2]),
            minus_d: core::array::from_fn(|_| [[T::zero(); NY]]),
            form: Form::Predictor,
            used: InputColumns::none(),
        }
    }
}

impl<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize> LinearObserver<T, NX, NU, NY> {
    /// Builds an observer from its matrices; every entry must be finite.
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming the first matrix with a NaN or infinite entry.
    ///
    /// ```
    /// use arso::{Error, Form, LinearObserver, ObserverMatrices};
    /// use nalgebra::Matrix1;
    /// let m = ObserverMatrices::<f64, 1, 1, 1> { k: Matrix1::new(f64::NAN), ..ObserverMatrices::zeros() };
    /// assert_eq!(LinearObserver::new(&m, Form::Predictor).unwrap_err(), Error::NonFinite("k"));
    /// ```
    pub fn new(matrices: &ObserverMatrices<T, NX, NU, NY>, form: Form) -> Result<Self, Error> {
        check_finite(matrices)?;
        let m = matrices;
        Ok(Self {
            phi: m.phi,
            gamma0: m.gamma0,
            gamma1: m.gamma1,
            c: m.c,
            d: m.d,
            k: m.k,
            held: held(&m.gamma0, &m.gamma1),
            minus_d: minus_columns(&m.d),
            form,
            used: InputColumns::of(&m.gamma0, &m.gamma1, &m.d),
        })
    }

    /// Replaces the matrices and the form in place, with the validation and the errors of
    /// [`new`](Self::new): everything is checked first, so a refused call leaves the observer
    /// as it was. Nothing of observer size is built on the stack (firmware configures a
    /// static observer this way).
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming the first matrix with a NaN or infinite entry.
    ///
    /// ```
    /// use arso::{Error, Form, LinearObserver, ObserverMatrices};
    /// use nalgebra::Matrix1;
    /// let mut obs = LinearObserver::<f64, 1, 1, 1>::new(&ObserverMatrices::zeros(), Form::Predictor).unwrap();
    /// let m = ObserverMatrices { phi: Matrix1::new(0.5), ..ObserverMatrices::zeros() };
    /// obs.set(&m, Form::Current).unwrap();
    /// assert_eq!((obs.matrices(), obs.form()), (m, Form::Current));
    /// let bad = ObserverMatrices { c: Matrix1::new(f64::NAN), ..m };
    /// assert_eq!(obs.set(&bad, Form::Predictor), Err(Error::NonFinite("c")));
    /// assert_eq!(obs.form(), Form::Current); // unchanged
    /// ```
    pub fn set(&mut self, matrices: &ObserverMatrices<T, NX, NU, NY>, form: Form) -> Result<(), Error> {
        check_finite(matrices)?;
        self.replace(matrices, form);
        Ok(())
    }

    /// Writes the matrices and the form in place; the caller has run [`check_finite`].
    pub(crate) fn replace(&mut self, m: &ObserverMatrices<T, NX, NU, NY>, form: Form) {
        self.phi.copy_from(&m.phi);
        self.gamma0.copy_from(&m.gamma0);
        self.gamma1.copy_from(&m.gamma1);
        self.c.copy_from(&m.c);
        self.d.copy_from(&m.d);
        self.k.copy_from(&m.k);
        self.held = held(&m.gamma0, &m.gamma1);
        self.minus_d = minus_columns(&m.d);
        self.form = form;
        self.used = InputColumns::of(&m.gamma0, &m.gamma1, &m.d);
    }

    /// The matrices it was built from.
    ///
    /// ```
    /// use arso::{Form, LinearObserver, ObserverMatrices};
    /// use nalgebra::Matrix1;
    /// let m = ObserverMatrices::<f64, 1, 1, 1> { phi: Matrix1::new(0.5), ..ObserverMatrices::zeros() };
    /// assert_eq!(LinearObserver::new(&m, Form::Current).unwrap().matrices(), m);
    /// ```
    pub fn matrices(&self) -> ObserverMatrices<T, NX, NU, NY> {
        ObserverMatrices {
            phi: self.phi,
            gamma0: self.gamma0,
            gamma1: self.gamma1,
            c: self.c,
            d: self.d,
            k: self.k,
        }
    }

    /// The form chosen at construction.
    ///
    /// ```
    /// # use arso::{Form, LinearObserver, ObserverMatrices};
    /// let obs = LinearObserver::<f64, 1, 1, 1>::new(&ObserverMatrices::zeros(), Form::Current).unwrap();
    /// assert_eq!(obs.form(), Form::Current);
    /// ```
    pub fn form(&self) -> Form {
        self.form
    }

    /// The matrix governing the estimation error from one prior estimate to the next:
    /// `Φ − K C` (predictor form) or `Φ (I − K C)` (current form).
    ///
    /// ```
    /// # use arso::{Form, LinearObserver, ObserverMatrices};
    /// # use nalgebra::Matrix1;
    /// let m = ObserverMatrices::<f64, 1, 1, 1> {
    ///     phi: Matrix1::new(1.0), c: Matrix1::new(1.0), k: Matrix1::new(0.25), ..ObserverMatrices::zeros()
    /// };
    /// let obs = LinearObserver::new(&m, Form::Predictor).unwrap();
    /// assert_eq!(obs.error_matrix()[0], 0.75);
    /// ```
    pub fn error_matrix(&self) -> SMatrix<T, NX, NX> {
        match self.form {
            Form::Predictor => self.phi - self.k * self.c,
            Form::Current => self.phi - self.phi * self.k * self.c,
        }
    }

    /// The spectral radius of [`error_matrix`](Self::error_matrix), computed without an
    /// eigen-decomposition: by Gelfand's formula `ρ = lim ‖Aᴺ‖^(1/N)` with `N = 2⁴⁸` reached by
    /// normalised repeated squaring. (nalgebra's Schur form needs dimension bounds that a
    /// generic const `NX` cannot state, and this runs in `no_std`.) The estimate is an upper
    /// bound that is exact to about `ln(cond)/N`, far below f32 resolution for real designs.
    ///
    /// ```
    /// # use arso::{Form, LinearObserver, ObserverMatrices};
    /// # use nalgebra::Matrix2;
    /// // A rotation by 0.3 rad scaled by 0.9: eigenvalues 0.9·e^{±0.3i}.
    /// let (c, s) = (0.9 * 0.3f64.cos(), 0.9 * 0.3f64.sin());
    /// let m = ObserverMatrices::<f64, 2, 1, 1> { phi: Matrix2::new(c, -s, s, c), ..ObserverMatrices::zeros() };
    /// let obs = LinearObserver::new(&m, Form::Predictor).unwrap();
    /// assert!((obs.spectral_radius() - 0.9).abs() < 1e-9);
    /// ```
    pub fn spectral_radius(&self) -> T {
        let mut power = self.error_matrix();
        // power · exp(log_scale) = Aᴺ with N = 2^squarings.
        let mut log_scale = T::zero();
        let two: T = nalgebra::convert(2.0);
        for _ in 0..48 {
            let norm = power.norm();
            if norm == T::zero() {
                return T::zero();
            }
            if !norm.is_finite() {
                break;
            }
            power /= norm;
            log_scale += norm.ln();
            power = power * power;
            log_scale *= two;
        }
        let n: T = nalgebra::convert(281_474_976_710_656.0_f64); // 2^48, written out: powi is std-only
        ((log_scale + power.norm().ln()) / n).exp()
    }

    /// The same observer if its error matrix has spectral radius below one.
    ///
    /// # Errors
    /// [`Error::Unstable`] with the spectral radius found.
    ///
    /// ```
    /// # use arso::{Error, Form, LinearObserver, ObserverMatrices};
    /// # use nalgebra::Matrix1;
    /// let m = ObserverMatrices::<f64, 1, 1, 1> {
    ///     phi: Matrix1::new(1.2), c: Matrix1::new(1.0), k: Matrix1::new(0.1), ..ObserverMatrices::zeros()
    /// };
    /// let unstable = LinearObserver::new(&m, Form::Predictor).unwrap();
    /// assert!(matches!(unstable.require_stable(), Err(Error::Unstable { .. })));
    /// ```
    pub fn require_stable(self) -> Result<Self, Error> {
        let rho = self.spectral_radius();
        if rho < T::one() {
            Ok(self)
        } else {
            Err(Error::Unstable {
                spectral_radius: rho.to_subset().unwrap_or(f64::INFINITY),
            })
        }
    }

    /// One sample: input `u[k]` and output `y[k]`; returns the estimate of `x[k]` chosen by
    /// the [`Form`].
    ///
    /// **Faults.** A non-finite entry of `u` or `y`, or a sample that would make the estimate
    /// or `ξ` non-finite, leaves the state as it was, returns the last estimate, sets
    /// [`ObserverState::status`] and counts the sample in [`ObserverState::rejected`]: a
    /// rejected sample is a sample that never happened. Never panics.
    ///
    /// ```
    /// # use arso::{Form, LinearObserver, ObserverMatrices, ObserverState, Status};
    /// # use nalgebra::{Matrix1, Vector1};
    /// // Predictor form returns the prior, before y[k] is used.
    /// let m = ObserverMatrices { phi: Matrix1::new(1.0), c: Matrix1::new(1.0), k: Matrix1::new(0.5), ..ObserverMatrices::zeros() };
    /// let obs = LinearObserver::new(&m, Form::Predictor).unwrap();
    /// let mut s = ObserverState::default();
    /// assert_eq!(obs.step(&mut s, &Vector1::new(0.0), &Vector1::new(2.0))[0], 0.0);
    /// assert_eq!(obs.step(&mut s, &Vector1::new(0.0), &Vector1::new(2.0))[0], 1.0);
    /// // A NaN output is rejected: the estimate is held.
    /// assert_eq!(obs.step(&mut s, &Vector1::new(0.0), &Vector1::new(f64::NAN))[0], 1.0);
    /// assert_eq!((s.status(), s.rejected()), (Status::RejectedInput, 1));
    /// ```
    pub fn step(&self, state: &mut ObserverState<T, NX>, u: &SVector<T, NU>, y: &SVector<T, NY>) -> SVector<T, NX> {
        if !(all_finite(u.as_slice()) && all_finite(y.as_slice())) {
            return state.reject(Status::RejectedInput);
        }
        let (estimate, next) = self.advance(state, u, y);
        // A non-finite estimate makes every entry of `ξ` non-finite (see `advance`).
        if !all_finite_column(&next.data.0[0]) {
            return state.reject(Status::RejectedState);
        }
        state.commit(estimate, next);
        state.status = Status::Accepted;
        estimate
    }

    /// The estimate of `x[k]` and the next `ξ`, without touching the state (so a caller can
    /// check them before committing with [`ObserverState::commit`]).
    ///
    /// `ξ` gets `Φ x̂` with every column of `Φ`, so a non-finite entry anywhere in the estimate
    /// (or in `y`, through `K`) makes every entry of `ξ` non-finite (`0 · ∞` is NaN):
    /// checking `ξ` checks both.
    ///
    /// Always inlined: called out of line, it returns its two vectors through memory, and
    /// the caller's reads of them right after the stores can stall (below).
    #[inline(always)]
    pub(crate) fn advance(
        &self,
        state: &ObserverState<T, NX>,
        u: &SVector<T, NU>,
        y: &SVector<T, NY>,
    ) -> (SVector<T, NX>, SVector<T, NX>) {
        let [u] = &u.data.0;
        let [y] = &y.data.0;
        let used = &self.used;
        let mut next = [-T::zero(); NX];
        let mut residual = *y;
        let prior = match () {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            () if stacks_held_inputs::<T, NX>() && used.first_order && state.primed => {
                // `[prior; Γ₀ u]` in one accumulator of `2·NX` entries, and `D u` into the
                // residual, in one pass over the inputs: one column test an input instead of
                // three (an unused column of one matrix adds `0 · u[j]`, which can only change
                // the sign of a zero sum).
                let mut acc = [state.next.data.0[0], next];
                for (((column, [minus_d]), &x), &used) in self.held.iter().zip(&self.minus_d).zip(u).zip(&used.held) {
                    if used {
                        for (a, &mij) in acc.as_flattened_mut().iter_mut().zip(column.as_flattened()) {
                            *a += mij * x;
                        }
                        for (a, &mij) in residual.iter_mut().zip(minus_d) {
                            *a += mij * x;
                        }
                    }
                }
                let [prior, partial] = acc;
                next = partial;
                prior
            }
            () => {
                let prior = if state.primed {
                    let [mut prior] = state.next.data.0;
                    kernel::mul_add_used(&mut prior, &self.gamma1.data.0, u, &used.gamma1);
                    prior
                } else {
                    let [initial] = state.initial.data.0;
                    initial
                };
                if stacks_held_inputs::<T, NX>() {
                    kernel::mul_add_used(&mut next, &self.gamma0.data.0, u, &used.gamma0);
                    kernel::mul_sub_used(&mut residual, &self.d.data.0, u, &used.d);
                }
                prior
            }
        };
        // The terms in `u` first: they do not depend on the state, so they stay off the
        // chain from one sample's state to the next. Sums start from −0, which adding `x`
        // leaves exactly `x` (the compiler drops that addition; it cannot drop `0 + x`).
        if !stacks_held_inputs::<T, NX>() {
            kernel::mul_sub_used(&mut residual, &self.d.data.0, u, &used.d);
        }
        // The halves of `C x̂`'s partial sums first where they fill whole registers that way
        // (see `mul_sub_split`); the Cortex-M4F and the 8- and 9-state builds keep the order
        // the firmware's bit-exact check compares.
        kernel::mul_sub_split(&mut residual, &self.c.data.0, &prior, ends_in_half_register::<T, NX>());
        // `K r`, added to the prior (current form) or to `Φ x̂` (predictor form). Computed
        // once, up front, on x86-64, where its products vectorise (callgrind: 17 instructions
        // a step fewer than below); where it is added on a Cortex-M4F, whose products then
        // become `vmla`s instead of eight values held in registers across `Φ x̂` (8 states:
        // five of them spilled to the stack). With one output (the ARSO's, which the firmware
        // runs) both give the same bits, `a + (−0 + k r)` being `a + k r`; with two, the sums
        // group differently, and the two targets may differ in the last bit.
        let mut correction = [-T::zero(); NX];
        if !CORRECTION_WHERE_ADDED {
            kernel::mul_add(&mut correction, &self.k.data.0, &residual);
        }
        let correct = |acc: &mut [T; NX]| {
            if CORRECTION_WHERE_ADDED {
                kernel::mul_add(acc, &self.k.data.0, &residual);
            } else {
                kernel::add(acc, &correction);
            }
        };
        if !stacks_held_inputs::<T, NX>() {
            kernel::mul_add_used(&mut next, &self.gamma0.data.0, u, &used.gamma0);
        }
        // One `Φ` product for both forms. In the predictor form `K r` is added after it:
        // `Φ x̂` needs only the prior, so it does not wait for the residual, and the
        // correction stays off the chain from one state to the next.
        let estimate = match self.form {
            Form::Predictor => prior,
            Form::Current => {
                let mut posterior = prior;
                correct(&mut posterior);
                posterior
            }
        };
        if ends_in_half_register::<T, NX>() {
            // In two chains where the columns end in half a register (6 states in `f32`): the
            // state's path from one sample to the next is then shorter than at 8 states, where
            // the order stays the one the firmware's bit-exact check compares (callgrind and
            // times in docs/performance.md; the sums round differently in the last bits).
            kernel::mul_add_halves(&mut next, &self.phi.data.0, &estimate);
        } else {
            kernel::mul_add(&mut next, &self.phi.data.0, &estimate);
        }
        if self.form == Form::Predictor {
            correct(&mut next);
        }
        (vector(estimate), vector(next))
    }
}

/// Whether [`LinearObserver::advance`] computes `K r` where it adds it rather than up front
/// (see there).
const CORRECTION_WHERE_ADDED: bool = cfg!(target_arch = "arm");

/// Whether `advance` forms a first-order hold's `Γ₁ u` and `Γ₀ u` in one pass: on x86-64,
/// where an `NX`-entry column is not a whole number of 16-byte SSE registers (6 states in
/// `f32`: 4 + 2 lanes, where two stacked columns are three whole registers). Where the
/// columns fill whole registers it only adds work (see docs/performance.md).
const fn stacks_held_inputs<T, const NX: usize>() -> bool {
    cfg!(any(target_arch = "x86", target_arch = "x86_64")) && (NX * core::mem::size_of::<T>()) % 16 != 0
}

/// On x86-64, the entries of an `NX`-entry column after its last whole 16-byte SSE register
/// where they fill half of one (6 states in `f32`: 2), else 0: two such rests side by side
/// fill a register.
const fn half_register_tail<T, const NX: usize>() -> usize {
    let size = core::mem::size_of::<T>();
    if cfg!(any(target_arch = "x86", target_arch = "x86_64")) && (NX * size) % 16 == 8 {
        8 / size
    } else {
        0
    }
}

/// Whether an `NX`-entry column is at least one whole 16-byte register and a
/// [`half_register_tail`] (6 or 10 states in `f32`, 3, 5 or 7 in `f64`; not 2 in `f32`, which
/// is all tail): where `advance` and the screens arrange their work for that shape.
const fn ends_in_half_register<T, const NX: usize>() -> bool {
    let tail = half_register_tail::<T, NX>();
    tail > 0 && NX >= tail + 16 / core::mem::size_of::<T>()
}

/// Whether every entry of `v` is finite: `all_finite(v)`, arranged for a column that
/// [`ends_in_half_register`] (6 states in `f32`). The tail's
/// entries are folded into the last whole register's as `(v_i − v_i) + (v_t − v_t)`, which is
/// +0 where both are finite and NaN otherwise, so that the test runs on whole registers
/// instead of on the tail's entries one at a time (callgrind, 6-state `f32` estimator step:
/// 272.5 → 263.5 instructions out of line, 278.5 → 261.5 in criterion's loop). The same
/// answer bit for bit; elsewhere it is `all_finite`.
#[inline(always)]
#[allow(clippy::eq_op, reason = "`x - x` is the test: NaN exactly when `x` is not finite")]
pub(crate) fn all_finite_column<T: RealField + Copy, const NX: usize>(v: &[T; NX]) -> bool {
    if !ends_in_half_register::<T, NX>() {
        return all_finite(v);
    }
    let tail = half_register_tail::<T, NX>();
    let lanes = 16 / core::mem::size_of::<T>();
    let mut folded = *v;
    let (body, rest) = folded.split_at_mut(NX - tail);
    let (_, last) = body.split_at_mut(NX - tail - lanes);
    for (x, &t) in last.iter_mut().zip(rest.iter().cycle()) {
        *x = (*x - *x) + (t - t);
    }
    // `&`, not `&&`: a test without early exits, which the compiler can run on whole registers.
    body.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// `[Γ₁[:, j], Γ₀[:, j]]` for each input `j` (none off x86-64, which does not stack them: the
/// Cortex-M4F's RAM is not spent on a copy).
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
type HeldColumns<T, const NX: usize, const NU: usize, const K: usize> = [[[T; NX]; K]; NU];
#[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
type HeldColumns<T, const NX: usize, const NU: usize, const K: usize> = [[[T; NX]; K]; 0];

/// The [`HeldColumns`] of `Γ₀` and `Γ₁`.
fn held<T: RealField + Copy, const NX: usize, const NU: usize>(
    gamma0: &SMatrix<T, NX, NU>,
    gamma1: &SMatrix<T, NX, NU>,
) -> HeldColumns<T, NX, NU, 2> {
    let mut held: HeldColumns<T, NX, NU, 2> = core::array::from_fn(|_| [[T::zero(); NX]; 2]);
    for ((h, g0), g1) in held.iter_mut().zip(&gamma0.data.0).zip(&gamma1.data.0) {
        *h = [*g1, *g0];
    }
    held
}

/// The [`HeldColumns`] of `−D`, column by column (negation is exact).
fn minus_columns<T: RealField + Copy, const NY: usize, const NU: usize>(
    d: &SMatrix<T, NY, NU>,
) -> HeldColumns<T, NY, NU, 1> {
    core::array::from_fn(|j| [d.data.0[j].map(|x| -x)])
}

/// `Err(Error::NonFinite(name))` for the first of the six matrices with a NaN or infinite
/// entry. One out-of-line loop called per matrix: it runs once, at construction, and six
/// inlined checks were 1.2 KB of Cortex-M4F flash (nor is a table of the six slices built,
/// which would take stack).
pub(crate) fn check_finite<T: RealField + Copy, const NX: usize, const NU: usize, const NY: usize>(
    m: &ObserverMatrices<T, NX, NU, NY>,
) -> Result<(), Error> {
    let name = if !finite_entries(m.phi.as_slice()) {
        "phi"
    } else if !finite_entries(m.gamma0.as_slice()) {
        "gamma0"
    } else if !finite_entries(m.gamma1.as_slice()) {
        "gamma1"
    } else if !finite_entries(m.c.as_slice()) {
        "c"
    } else if !finite_entries(m.d.as_slice()) {
        "d"
    } else if !finite_entries(m.k.as_slice()) {
        "k"
    } else {
        return Ok(());
    };
    Err(Error::NonFinite(name))
}

/// The vector of an array, without a copy through nalgebra's generic constructors.
#[inline(always)]
fn vector<T: RealField + Copy, const R: usize>(entries: [T; R]) -> SVector<T, R> {
    SVector::from_array_storage(ArrayStorage([entries]))
}
