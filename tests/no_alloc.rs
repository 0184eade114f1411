//! The estimator never touches the heap: neither its construction from fixed-size matrices
//! nor 100 000 steps (accepted, clamped and rejected samples alike) allocate.
//!
//! A counting global allocator wraps the system one. It counts only on a thread that has
//! switched counting on, so the test harness's own threads (and the other test of this
//! file, running in parallel) cannot disturb the count. The design matrices themselves are
//! computed on the host with heap-allocated `DMatrix` (as Python would do it) before
//! counting starts; everything from the fixed-size matrices onwards is counted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

use arso::nalgebra::{RealField, SMatrix};
use arso::{ActionReactionEstimator, ArsoObserver, Bounds, Form, ObserverMatrices, Status};

#[path = "../benches/common/mod.rs"]
mod common;

/// Allocations (alloc, alloc_zeroed, realloc) made while a thread had counting switched on.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

struct CountingAllocator;

impl CountingAllocator {
    fn count() {
        // `try_with`: never panic inside the allocator, even while a thread is torn down.
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
    }
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the `GlobalAlloc`
// contract; the counting itself touches only an atomic and a const-initialised thread-local.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        Self::count();
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        Self::count();
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        Self::count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Runs `f` with counting on for this thread; returns its result and the allocations it made.
/// The counter is global, so tests that count run one at a time (a mutex serialises them).
fn count_allocations<R>(f: impl FnOnce() -> R) -> (R, usize) {
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let result = f();
    COUNTING.with(|c| c.set(false));
    (result, ALLOCATIONS.load(Ordering::SeqCst) - before)
}

const STEPS: usize = 100_000;

/// The 8-state full-system design as fixed-size matrices (computed outside the count).
fn matrices<T: RealField + Copy>() -> ObserverMatrices<T, 8, 3, 1> {
    let design = common::full_system(3);
    let fixed = |m: &arso::nalgebra::DMatrix<f64>| m.map(|v| arso::nalgebra::convert::<f64, T>(v));
    ObserverMatrices {
        phi: SMatrix::from_iterator(fixed(&design.phi).iter().copied()),
        gamma0: SMatrix::from_iterator(fixed(&design.gamma0).iter().copied()),
        gamma1: SMatrix::from_iterator(fixed(&design.gamma1).iter().copied()),
        c: SMatrix::from_iterator(fixed(&design.c).iter().copied()),
        d: SMatrix::from_iterator(fixed(&design.d).iter().copied()),
        k: SMatrix::from_iterator(fixed(&design.k).iter().copied()),
    }
}

/// Builds the estimator and runs the steps, all under the counter; checks what the steps did.
fn run<T: RealField + Copy>() {
    let m = matrices::<T>();
    let inputs = common::drive_sequence::<T>();
    let (dob, rfob) = common::blocks::<T>();
    let limit: T = arso::nalgebra::convert(1e-3);
    let nan: T = arso::nalgebra::convert(f64::NAN);

    let (mut est, construction) = count_allocations(|| {
        let observer = ArsoObserver::<T, 8>::new(&m, Form::Current).expect("finite design");
        let bounds = Bounds::new((-limit, limit), (-T::one(), T::one())).expect("valid bounds");
        ActionReactionEstimator::new(
            arso::EstimatorGains::new(dob, rfob, observer)
                .expect("same sample time")
                .with_bounds(bounds),
        )
    });
    assert_eq!(construction, 0, "construction allocated {construction} times");

    let mask = common::SEQUENCE_LEN - 1;
    let ((accepted, clamped, rejected), steps) = count_allocations(|| {
        let (mut accepted, mut clamped, mut rejected) = (0usize, 0usize, 0usize);
        for k in 0..STEPS {
            let (x_a, i_a) = inputs[k & mask];
            // Every 1000th sample is a NaN encoder reading: the rejection path is counted too.
            let x_a = if k % 1000 == 999 { nan } else { x_a };
            black_box(est.step(black_box(x_a), black_box(i_a)));
            match est.state().status() {
                Status::Accepted => accepted += 1,
                Status::Clamped => clamped += 1,
                Status::RejectedInput | Status::RejectedState => rejected += 1,
                Status::Idle => unreachable!("a step ran"),
            }
        }
        (accepted, clamped, rejected)
    });
    assert_eq!(steps, 0, "{STEPS} steps allocated {steps} times");
    // The run really exercised every path of `step`.
    assert_eq!(rejected, STEPS / 1000);
    assert_eq!(est.state().rejected() as usize, rejected);
    assert!(accepted > 0 && clamped > 0, "accepted {accepted}, clamped {clamped}");
    assert_eq!(est.state().clamped() as usize, clamped);
    assert!(est.state().estimate().iter().all(|v| v.is_finite()));
}

#[test]
fn counter_sees_allocations() {
    // The counter must be able to fail the tests below: a boxed value is one allocation.
    let (boxed, n) = count_allocations(|| Box::new(black_box(42u64)));
    assert_eq!(*boxed, 42);
    assert_eq!(n, 1);
    let (v, n) = count_allocations(|| {
        let mut v: Vec<u64> = Vec::with_capacity(1);
        v.extend([1, 2, 3, 4]);
        v
    });
    assert_eq!(v.len(), 4);
    assert_eq!(n, 2, "alloc and realloc are both counted");
}

#[test]
fn f32_estimator_8_states_does_not_allocate() {
    run::<f32>();
}

#[test]
fn f64_estimator_8_states_does_not_allocate() {
    run::<f64>();
}

/// The estimator and the state feedback as one step (`ControlledEstimator`): building the
/// law and 100 000 controlled steps (saturated, integrating, and holding on NaN readings)
/// allocate nothing.
fn run_controlled<T: RealField + Copy>() {
    use arso::nalgebra::{SVector, Vector2};
    use arso::{ControlledEstimator, StateFeedback};
    let m = matrices::<T>();
    let inputs = common::drive_sequence::<T>();
    let (dob, rfob) = common::blocks::<T>();
    let c = |v: f64| -> T { arso::nalgebra::convert(v) };
    let (mut axis, construction) = count_allocations(|| {
        let observer = ArsoObserver::<T, 8>::new(&m, Form::Current).expect("finite design");
        let estimator =
            ActionReactionEstimator::new(arso::EstimatorGains::new(dob, rfob, observer).expect("same sample time"));
        let law = StateFeedback::new(
            Vector2::zeros(),
            SVector::<T, 8>::from_fn(|r, _| c(10.0 / (1.0 + r as f64))),
            c(10.0),
        )
        .and_then(|law| law.with_delay_gain(c(0.1)))
        .and_then(|law| law.with_current_limit(c(0.5)))
        .and_then(|law| {
            law.with_integral(
                SVector::<T, 8>::from_fn(|r, _| c(f64::from(u8::from(r == 6)))),
                c(50.0),
                c(1e-3),
                Some(c(0.2)),
            )
        })
        .expect("finite gains");
        ControlledEstimator::new(estimator, law)
    });
    assert_eq!(construction, 0, "construction allocated {construction} times");
    let mask = common::SEQUENCE_LEN - 1;
    let nan = c(f64::NAN);
    let (saturated, steps) = count_allocations(|| {
        let mut saturated = 0usize;
        for k in 0..STEPS {
            let x_a = if k % 1000 == 999 { nan } else { inputs[k & mask].0 };
            let i = black_box(axis.step(black_box(x_a), black_box(c(if k % 2000 < 1000 { 0.0 } else { 0.01 }))));
            assert!(i.is_finite() && axis.integral().is_finite());
            saturated += usize::from(i.abs() >= c(0.5));
        }
        saturated
    });
    assert_eq!(steps, 0, "{STEPS} controlled steps allocated {steps} times");
    assert!(saturated > 0, "the saturation path was exercised");
    assert_eq!(axis.estimator().state().rejected() as usize, STEPS / 1000);
}

#[test]
fn f32_controlled_estimator_does_not_allocate() {
    run_controlled::<f32>();
}

#[test]
fn f64_controlled_estimator_does_not_allocate() {
    run_controlled::<f64>();
}
