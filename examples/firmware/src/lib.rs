//! Firmware-style use of `arso`: one static 8-state `f32` action-reaction estimator behind
//! `extern "C"` functions, in a `#![no_std]` static library with its own panic handler.
//!
//! The C interface is `include/arso.h`; `c/test_firmware.c` is a host test of it. Every
//! function returns (or documents) an `int32_t` code: negative values are errors, `0` is
//! success for the functions that configure, and `arso_step` returns the step status
//! (`1` accepted, `2` clamped, `3` rejected input, `4` rejected state), see [`codes`].
//!
//! # Where the estimator lives, and why this needs `unsafe`
//!
//! The estimator is a `static` (`SLOT`): the C side owns no memory for it and the API has no
//! handle, which suits the usual one-axis firmware that calls `arso_step` from its control
//! ISR. A `static` that is written needs interior mutability, and the only interior
//! mutability that is `Sync` without a lock crate is `UnsafeCell` with a hand-written
//! `unsafe impl Sync`. (`RefCell` is not `Sync`; a `static mut` would need `unsafe` at every
//! access and would make a re-entrant call — `arso_step` from an ISR that interrupted
//! `arso_init` — undefined behaviour.) So the slot pairs the cell with a `busy` flag: a call
//! that finds the estimator in use returns `ARSO_ERR_BUSY` instead of aliasing it. On targets
//! with compare-and-swap the flag is taken with `compare_exchange`, which is sound on any
//! number of cores; on targets with only atomic loads and stores (Cortex-M0/M0+, `thumbv6m`)
//! it is a load then a store, which is sound on a single core, where an interrupting caller
//! runs to completion (and clears the flag) before the interrupted one resumes. The other
//! `unsafe` is reading the C caller's pointers, each checked for null and alignment first.
//!
//! The core crate itself stays `#![forbid(unsafe_code)]`; all of this is in this example.
#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

use core::cell::UnsafeCell;
use core::sync::atomic::{compiler_fence, AtomicBool, Ordering};

use arso::nalgebra::SMatrix;
use arso::{
    ActionReactionEstimator, ArsoObserver, Bounds, Dob, DobOrder, DobParams, Error, EstimatorGains, Form,
    ObserverMatrices, Rfob, RfobParams,
};

/// Number of observer states of this build (actuator + 3 masses, full system).
pub const NX: usize = 8;

type Estimator = ActionReactionEstimator<f32, NX>;

/// The return codes (mirrored as `#define`s in `include/arso.h`).
pub mod codes {
    /// Success (`arso_init`, `arso_reset`, `arso_signals`).
    pub const ARSO_OK: i32 = 0;
    /// `arso_step`: the sample was used as given.
    pub const ARSO_STATUS_ACCEPTED: i32 = 1;
    /// `arso_step`: the sample was outside the bounds, clamped, then used.
    pub const ARSO_STATUS_CLAMPED: i32 = 2;
    /// `arso_step`: `x_a` or `i_a` was NaN or infinite; the state is unchanged.
    pub const ARSO_STATUS_REJECTED_INPUT: i32 = 3;
    /// `arso_step`: the sample would have made the state non-finite; the state is unchanged.
    pub const ARSO_STATUS_REJECTED_STATE: i32 = 4;
    /// A required pointer argument was NULL.
    pub const ARSO_ERR_NULL: i32 = -1;
    /// A parameter or matrix entry was NaN or infinite (or a derived gain overflowed).
    pub const ARSO_ERR_NON_FINITE: i32 = -2;
    /// A parameter that must be > 0 (mass, bandwidth, sample time) was not.
    pub const ARSO_ERR_NOT_POSITIVE: i32 = -3;
    /// A parameter that must be >= 0 (friction terms) was negative.
    pub const ARSO_ERR_NEGATIVE: i32 = -4;
    /// A bound had its lower end above its upper end.
    pub const ARSO_ERR_INVALID_BOUNDS: i32 = -5;
    /// An enum argument (form, DOB order) out of range, or a misaligned pointer.
    pub const ARSO_ERR_INVALID_ARGUMENT: i32 = -6;
    /// `arso_init` has not succeeded yet.
    pub const ARSO_ERR_NOT_INITIALISED: i32 = -7;
    /// The estimator is in use by an interrupted call (re-entrant use); nothing was done.
    pub const ARSO_ERR_BUSY: i32 = -8;
}
use codes::*;

/// DOB parameters as C passes them (`arso_dob_params_t`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArsoDobParams {
    /// Nominal actuator mass (kg).
    pub mass: f32,
    /// Nominal force constant (N/A).
    pub force_constant: f32,
    /// Bandwidth (rad/s).
    pub bandwidth: f32,
    /// Sample time (s).
    pub sample_time: f32,
    /// 2 (the paper's structure) or 3 (augmented disturbance state).
    pub order: i32,
}

/// RFOB parameters as C passes them (`arso_rfob_params_t`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArsoRfobParams {
    /// Low-pass bandwidth (rad/s).
    pub bandwidth: f32,
    /// Sample time (s).
    pub sample_time: f32,
    /// Identified mass deviation `m − m_n` (kg).
    pub mass_error: f32,
    /// Identified force-constant deviation `k_f − k_fn` (N/A).
    pub force_constant_error: f32,
    /// Viscous friction (N·s/m).
    pub viscous: f32,
    /// Coulomb friction (N).
    pub coulomb: f32,
    /// Coulomb smoothing velocity (m/s), 0 for a sign function.
    pub coulomb_velocity: f32,
}

/// Sample bounds as C passes them (`arso_bounds_t`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ArsoBounds {
    /// Lowest encoder position (m).
    pub position_min: f32,
    /// Highest encoder position (m).
    pub position_max: f32,
    /// Lowest current (A).
    pub current_min: f32,
    /// Highest current (A).
    pub current_max: f32,
}

/// The static estimator and the flag that guards it (see the crate docs).
struct Slot {
    busy: AtomicBool,
    estimator: UnsafeCell<Option<Estimator>>,
}

// SAFETY: `estimator` is only reached through `Slot::with`, which hands out the `&mut` only
// while it holds `busy`; a second caller meanwhile gets `ARSO_ERR_BUSY` and never touches
// the cell. `Estimator` is plain data (`Copy`, no pointers), so moving access between
// contexts is fine.
unsafe impl Sync for Slot {}

static SLOT: Slot = Slot {
    busy: AtomicBool::new(false),
    estimator: UnsafeCell::new(None),
};

impl Slot {
    #[cfg(target_has_atomic = "8")]
    fn acquire(&self) -> bool {
        self.busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
    }

    /// Load-then-store: sound on a single core (see the crate docs).
    #[cfg(not(target_has_atomic = "8"))]
    fn acquire(&self) -> bool {
        if self.busy.load(Ordering::Acquire) {
            return false;
        }
        self.busy.store(true, Ordering::Relaxed);
        true
    }

    /// Runs `f` on the estimator with exclusive access, or returns `ARSO_ERR_BUSY`.
    fn with<R>(&self, f: impl FnOnce(&mut Option<Estimator>) -> R) -> Result<R, i32> {
        if !self.acquire() {
            return Err(ARSO_ERR_BUSY);
        }
        // Keep the compiler from moving accesses to the cell above the flag.
        compiler_fence(Ordering::SeqCst);
        // SAFETY: `busy` is ours until the store below, so no other reference to the cell
        // exists (the `Sync` argument above); the reference does not outlive this call.
        let result = f(unsafe { &mut *self.estimator.get() });
        compiler_fence(Ordering::SeqCst);
        self.busy.store(false, Ordering::Release);
        Ok(result)
    }
}

fn error_code(error: Error) -> i32 {
    match error {
        Error::NonFinite(_) => ARSO_ERR_NON_FINITE,
        Error::NotPositive(_) => ARSO_ERR_NOT_POSITIVE,
        Error::Negative(_) => ARSO_ERR_NEGATIVE,
        Error::InvalidBounds(_) => ARSO_ERR_INVALID_BOUNDS,
        // Unstable is not produced here (no stability check).
        Error::SampleTimeMismatch { .. } | Error::Unstable { .. } => ARSO_ERR_INVALID_ARGUMENT,
    }
}

/// A row-major `R × C` matrix from a C array of `R * C` floats.
///
/// # Safety
/// `ptr` is NULL or points to `R * C` readable `float`s.
unsafe fn matrix<const R: usize, const C: usize>(ptr: *const f32) -> Result<SMatrix<f32, R, C>, i32> {
    if ptr.is_null() {
        return Err(ARSO_ERR_NULL);
    }
    if !ptr.is_aligned() {
        return Err(ARSO_ERR_INVALID_ARGUMENT);
    }
    // SAFETY: non-null and aligned (checked), `R * C` floats readable (the caller's contract).
    let data = unsafe { core::slice::from_raw_parts(ptr, R * C) };
    Ok(SMatrix::from_fn(|i, j| data[i * C + j]))
}

/// A `#[repr(C)]` struct from a C pointer.
///
/// # Safety
/// `ptr` is NULL or points to a readable `T`.
unsafe fn read<T: Copy>(ptr: *const T) -> Result<T, i32> {
    if ptr.is_null() {
        return Err(ARSO_ERR_NULL);
    }
    if !ptr.is_aligned() {
        return Err(ARSO_ERR_INVALID_ARGUMENT);
    }
    // SAFETY: non-null and aligned (checked), readable (the caller's contract).
    Ok(unsafe { *ptr })
}

/// Validates everything and builds a fresh estimator (state zero, counters zero).
///
/// # Safety
/// As for [`arso_init`].
#[allow(clippy::too_many_arguments)]
unsafe fn build(
    phi: *const f32,
    gamma0: *const f32,
    gamma1: *const f32,
    c: *const f32,
    d: *const f32,
    k: *const f32,
    form: i32,
    dob: *const ArsoDobParams,
    rfob: *const ArsoRfobParams,
    bounds: *const ArsoBounds,
) -> Result<Estimator, i32> {
    // SAFETY (all reads): forwarded from the caller's contract.
    let (phi, gamma0, gamma1) = unsafe { (matrix(phi)?, matrix(gamma0)?, matrix(gamma1)?) };
    let (c, d, k) = unsafe { (matrix(c)?, matrix(d)?, matrix(k)?) };
    let (dob, rfob) = unsafe { (read(dob)?, read(rfob)?) };
    let bounds = if bounds.is_null() {
        None
    } else {
        Some(unsafe { read(bounds)? })
    };
    let form = match form {
        0 => Form::Predictor,
        1 => Form::Current,
        _ => return Err(ARSO_ERR_INVALID_ARGUMENT),
    };
    let order = match dob.order {
        2 => DobOrder::Second,
        3 => DobOrder::Third,
        _ => return Err(ARSO_ERR_INVALID_ARGUMENT),
    };
    let dob = Dob::new(&DobParams::new(
        dob.mass,
        dob.force_constant,
        dob.bandwidth,
        dob.sample_time,
        order,
    ))
    .map_err(error_code)?;
    let rfob = Rfob::new(&RfobParams {
        bandwidth: rfob.bandwidth,
        sample_time: rfob.sample_time,
        mass_error: rfob.mass_error,
        force_constant_error: rfob.force_constant_error,
        viscous: rfob.viscous,
        coulomb: rfob.coulomb,
        coulomb_velocity: rfob.coulomb_velocity,
    })
    .map_err(error_code)?;
    let matrices = ObserverMatrices { phi, gamma0, gamma1, c, d, k };
    let observer = ArsoObserver::<f32, NX>::new(&matrices, form).map_err(error_code)?;
    let mut gains = EstimatorGains::new(dob, rfob, observer).map_err(error_code)?;
    if let Some(b) = bounds {
        let bounds =
            Bounds::new((b.position_min, b.position_max), (b.current_min, b.current_max)).map_err(error_code)?;
        gains = gains.with_bounds(bounds);
    }
    Ok(ActionReactionEstimator::new(gains))
}

/// Configures (or reconfigures) the estimator and starts it from a zero state.
///
/// Matrices are row-major `float` arrays: `phi` 8×8, `gamma0` and `gamma1` 8×3, `c` 1×8,
/// `d` 1×3, `k` 8×1, for `x̂[k+1] = Φ x̂ + Γ₀ u[k] + Γ₁ u[k+1] + K (y − C x̂ − D u)` with
/// `u = [x_a, v̂_a, i_a]` and `y = f̂_reac`. `form` is 0 (predictor) or 1 (current, `K` the
/// filter gain). `bounds` may be NULL (no clamping). Returns `ARSO_OK` or a negative code;
/// on error the previous configuration and state (if any) are kept unchanged.
///
/// # Safety
/// Each non-NULL pointer points to readable memory of the stated size and type.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn arso_init(
    phi: *const f32,
    gamma0: *const f32,
    gamma1: *const f32,
    c: *const f32,
    d: *const f32,
    k: *const f32,
    form: i32,
    dob: *const ArsoDobParams,
    rfob: *const ArsoRfobParams,
    bounds: *const ArsoBounds,
) -> i32 {
    // SAFETY: forwarded from this function's contract.
    let estimator = match unsafe { build(phi, gamma0, gamma1, c, d, k, form, dob, rfob, bounds) } {
        Ok(estimator) => estimator,
        Err(code) => return code,
    };
    SLOT.with(|slot| *slot = Some(estimator))
        .map_or_else(|busy| busy, |()| ARSO_OK)
}

/// One sample: encoder position `x_a` (m) read now, current `i_a` (A) commanded now and held
/// until the next call. Writes the 8 estimated states to `x_hat_out` (the previous estimate
/// if the sample is rejected) and returns the status (`ARSO_STATUS_*`, 1–4) or a negative
/// error code (`ARSO_ERR_NULL`, `ARSO_ERR_NOT_INITIALISED`, `ARSO_ERR_BUSY`; then nothing
/// is written and no state changes).
///
/// # Safety
/// `x_hat_out` is NULL or points to 8 writable `float`s.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn arso_step(x_a: f32, i_a: f32, x_hat_out: *mut f32) -> i32 {
    if x_hat_out.is_null() {
        return ARSO_ERR_NULL;
    }
    if !x_hat_out.is_aligned() {
        return ARSO_ERR_INVALID_ARGUMENT;
    }
    let stepped = SLOT.with(|slot| {
        slot.as_mut().map(|est| {
            let x_hat = est.step(x_a, i_a);
            (x_hat, est.state().status())
        })
    });
    match stepped {
        Ok(Some((x_hat, status))) => {
            // SAFETY: non-null and aligned (checked), 8 floats writable (the caller's contract).
            let out = unsafe { core::slice::from_raw_parts_mut(x_hat_out, NX) };
            out.copy_from_slice(x_hat.as_slice());
            i32::from(status as u8)
        }
        Ok(None) => ARSO_ERR_NOT_INITIALISED,
        Err(busy) => busy,
    }
}

/// Samples rejected since `arso_init` / `arso_reset` (0 before init or while busy).
#[unsafe(no_mangle)]
pub extern "C" fn arso_rejected() -> u32 {
    SLOT.with(|slot| slot.as_ref().map_or(0, |est| est.state().rejected()))
        .unwrap_or(0)
}

/// Samples clamped to the bounds since `arso_init` / `arso_reset` (0 before init or while busy).
#[unsafe(no_mangle)]
pub extern "C" fn arso_clamped() -> u32 {
    SLOT.with(|slot| slot.as_ref().map_or(0, |est| est.state().clamped()))
        .unwrap_or(0)
}

/// The intermediate signals of the last accepted sample: actuator velocity `v̂_a` (m/s),
/// disturbance `d̂` (N) and reaction force `f̂_reac` (N). Returns `ARSO_OK` or a negative code.
///
/// # Safety
/// Each pointer is NULL or points to a writable `float`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn arso_signals(velocity: *mut f32, disturbance: *mut f32, reaction_force: *mut f32) -> i32 {
    let outs = [velocity, disturbance, reaction_force];
    if outs.iter().any(|p| p.is_null()) {
        return ARSO_ERR_NULL;
    }
    if !outs.iter().all(|p| p.is_aligned()) {
        return ARSO_ERR_INVALID_ARGUMENT;
    }
    let signals = SLOT.with(|slot| {
        slot.as_ref().map(|est| {
            let s = est.state();
            [s.velocity(), s.disturbance(), s.reaction_force()]
        })
    });
    match signals {
        Ok(Some(values)) => {
            for (p, v) in outs.into_iter().zip(values) {
                // SAFETY: non-null and aligned (checked), writable (the caller's contract).
                unsafe { p.write(v) };
            }
            ARSO_OK
        }
        Ok(None) => ARSO_ERR_NOT_INITIALISED,
        Err(busy) => busy,
    }
}

/// Starts over from the zero state with the same gains (counters restart). Returns
/// `ARSO_OK` or a negative code.
#[unsafe(no_mangle)]
pub extern "C" fn arso_reset() -> i32 {
    match SLOT.with(|slot| slot.as_mut().map(Estimator::reset)) {
        Ok(Some(())) => ARSO_OK,
        Ok(None) => ARSO_ERR_NOT_INITIALISED,
        Err(busy) => busy,
    }
}

/// Bytes of static RAM the estimator occupies (gains and state), for the firmware's map file.
#[unsafe(no_mangle)]
pub extern "C" fn arso_footprint() -> u32 {
    core::mem::size_of::<Slot>() as u32
}

/// Firmware has nowhere to unwind to: stop here (a watchdog resets the controller). Built
/// with `panic = "abort"`; `arso`'s `step` has no panicking path, and defining this handler
/// is what makes the build fail if anything links `std`.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
