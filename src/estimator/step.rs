//! The estimator's step: screen the sample, run DOB → RFOB → observer on copies, commit a
//! finite result.

use super::{EstimatorGains, EstimatorState};
use crate::fault::{all_finite, Status};
use crate::observer::all_finite_column;
use crate::rfob::RfobState;
use nalgebra::{RealField, SVector, Vector1, Vector3};

impl<T: RealField + Copy, const NX: usize> EstimatorGains<T, NX> {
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
    /// the estimator, as its [`RecoveryPolicy`](crate::RecoveryPolicy) says. Never panics, never allocates.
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

    /// [`step`](Self::step), also returning the estimate that [`EstimatorState::estimate`]
    /// then holds (the previous one if the sample was rejected), as a value: a caller that
    /// copies it out stores it from registers instead of reading it back from the state
    /// (the firmware's `arso_step`, 8 states on a Cortex-M4F: ldrd/strd pairs instead of
    /// one store a value).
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
    /// let (status, estimate) = gains.step_estimate(&mut s, 0.0, 0.1);
    /// assert_eq!(status, Status::Accepted);
    /// assert_eq!(estimate, s.estimate());
    /// assert_eq!(gains.step_estimate(&mut s, f64::NAN, 0.1), (Status::RejectedInput, estimate));
    /// ```
    #[inline]
    pub fn step_estimate(&self, state: &mut EstimatorState<T, NX>, x_a: T, i_a: T) -> (Status, SVector<T, NX>) {
        let estimate = self.update(state, x_a, i_a);
        (state.status, estimate)
    }

    /// [`step`](Self::step), returning the estimate it computed in registers. Reading a
    /// vector back from memory just after storing it costs a store-forwarding stall when the
    /// load does not match one store: a 6-state `f32` vector (24 bytes) is stored as pieces
    /// of 16 + 4 or 4 + 16 + 4 bytes and read as 16 + 8. Returning the estimate from the
    /// state took the 6-state `f32` step from 23 to 37 ns out of line; inside criterion's
    /// loop LLVM also kept the observer's update out of line, returning both vectors
    /// through memory (three stalls a step), hence `LinearObserver::advance` is always
    /// inlined.
    #[inline(always)]
    pub(super) fn update(&self, state: &mut EstimatorState<T, NX>, x_a: T, i_a: T) -> SVector<T, NX> {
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
        // What this checks covers the rest: the RFOB state is the force plus a finite term,
        // the DOB's disturbance reaches the force, and a non-finite estimate or force leaves
        // no entry of `ξ` finite (`LinearObserver::advance`).
        let [position, velocity, _, velocity_out, disturbance_out] = dob_state.values();
        let finite =
            all_finite(&[position, velocity, velocity_out, disturbance_out]) && all_finite_column(&next.data.0[0]);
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
