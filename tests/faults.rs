//! Faults: bad samples never enter the state, the estimator recovers, constructors refuse bad
//! parameters without panicking. Property tests here are the fuzzing that CI runs.

mod common;

use arso::*;
use common::{case, dob_params, list, observer, rfob_params};
use nalgebra::{Matrix4, SMatrix, SVector};
use proptest::prelude::*;

/// The golden plant-side design (6 states, current form, first-order hold): a realistic
/// stable estimator built from the checked-in reference data.
fn golden_estimator() -> (ActionReactionEstimator<f64, 6>, Vec<f64>, Vec<f64>) {
    static CACHE: std::sync::OnceLock<(ActionReactionEstimator<f64, 6>, Vec<f64>, Vec<f64>)> =
        std::sync::OnceLock::new();
    CACHE.get_or_init(load_golden_estimator).clone()
}

fn load_golden_estimator() -> (ActionReactionEstimator<f64, 6>, Vec<f64>, Vec<f64>) {
    let case = case("estimator_plant_nx6_current_foh");
    let p = &case["params"];
    let as_f64 = |v: f64| v;
    let dob = Dob::new(&dob_params(&p["dob"], as_f64)).unwrap();
    let rfob = Rfob::new(&rfob_params(&p["rfob"], as_f64)).unwrap();
    let observer = observer::<f64, 6, 3>(&p["observer"], as_f64)
        .0
        .require_stable()
        .unwrap();
    // Started from zero, not from the case's x0.
    let est = ActionReactionEstimator::new(EstimatorGains::new(dob, rfob, observer).unwrap());
    (est, list(&case["inputs"]["x_a"]), list(&case["inputs"]["i_a"]))
}

fn peak(trace: &[SVector<f64, 6>]) -> SVector<f64, 6> {
    trace
        .iter()
        .fold(SVector::zeros(), |m, x| m.zip_map(x, |a, b| a.max(b.abs())))
}

/// Runs the golden record with `corrupt` applied to samples in `range`; returns the estimates.
fn run_corrupted(
    corrupt: impl Fn(usize, f64, f64) -> (f64, f64),
) -> (Vec<SVector<f64, 6>>, ActionReactionEstimator<f64, 6>) {
    let (mut est, x, i) = golden_estimator();
    let trace = (0..x.len())
        .map(|k| {
            let (xk, ik) = corrupt(k, x[k], i[k]);
            est.step(xk, ik)
        })
        .collect();
    (trace, est)
}

fn assert_recovers(name: &str, disturbed: &[SVector<f64, 6>], clean: &[SVector<f64, 6>], from: usize) {
    let scale = peak(clean);
    for k in from..clean.len() {
        for j in 0..6 {
            let err = (disturbed[k][j] - clean[k][j]).abs();
            assert!(
                err <= 1e-3 * scale[j],
                "{name}: state {j} at sample {k} still off by {err:e} (peak {:e})",
                scale[j]
            );
        }
    }
}

const BURST: std::ops::Range<usize> = 500..550;

#[test]
fn nan_burst_is_rejected_state_frozen_then_recovers() {
    let (clean, _) = run_corrupted(|_, x, i| (x, i));
    let (hit, est) = run_corrupted(|k, x, i| if BURST.contains(&k) { (f64::NAN, i) } else { (x, i) });
    for k in BURST {
        assert_eq!(
            hit[k],
            hit[BURST.start - 1],
            "sample {k}: a rejected sample must leave the estimate unchanged"
        );
    }
    assert_eq!(est.state().rejected(), BURST.len() as u32);
    assert_recovers("NaN burst", &hit, &clean, 1500);
}

#[test]
fn infinite_current_spike_is_rejected_then_recovers() {
    let (clean, _) = run_corrupted(|_, x, i| (x, i));
    let (hit, est) = run_corrupted(|k, x, i| if k == 700 { (x, f64::INFINITY) } else { (x, i) });
    assert_eq!(hit[700], hit[699]);
    assert_eq!(est.state().rejected(), 1);
    assert_recovers("inf spike", &hit, &clean, 1500);
}

#[test]
fn stuck_encoder_is_accepted_and_recovers() {
    let (clean, _) = run_corrupted(|_, x, i| (x, i));
    let x_stuck = golden_estimator().1[BURST.start];
    let (hit, est) = run_corrupted(|k, x, i| if BURST.contains(&k) { (x_stuck, i) } else { (x, i) });
    assert_eq!(
        est.state().rejected(),
        0,
        "a stuck but finite value is indistinguishable from data"
    );
    assert!(hit.iter().all(|x| x.iter().all(|v| v.is_finite())));
    assert_recovers("stuck encoder", &hit, &clean, 1500);
}

#[test]
fn overflowing_sample_is_rejected_as_state_fault() {
    let (clean, _) = run_corrupted(|_, x, i| (x, i));
    // f64::MAX metres overflows the DOB (|β| ≈ 1.3e4). A huge but representable sample such
    // as 1e300 would be accepted: that is what Bounds are for (next test).
    let (hit, est) = run_corrupted(|k, x, i| if k == 600 { (f64::MAX, i) } else { (x, i) });
    assert_eq!(est.state().rejected(), 1, "an overflowing sample must be refused");
    assert_eq!(
        est.state().status(),
        Status::Accepted,
        "the samples after it are used again"
    );
    assert_eq!(hit[600], hit[599]);
    assert_recovers("overflow", &hit, &clean, 1500);
}

#[test]
fn encoder_spike_is_clamped_to_bounds_and_counted() {
    let (est, x, i) = golden_estimator();
    let mut est = ActionReactionEstimator::new(
        est.gains()
            .with_bounds(Bounds::new((-0.05, 0.05), (-5.0, 5.0)).unwrap()),
    );
    for k in 0..x.len() {
        let xk = if k == 800 { 1e3 } else { x[k] };
        est.step(xk, i[k]);
        if k == 800 {
            assert_eq!(est.state().status(), Status::Clamped);
        }
    }
    assert_eq!(est.state().clamped(), 1);
    assert_eq!(est.state().rejected(), 0);
}

/// The golden plant-side design in f32, with the given recovery policy.
fn golden_estimator_f32(recovery: RecoveryPolicy) -> ActionReactionEstimator<f32, 6> {
    let case = case("estimator_plant_nx6_current_foh");
    let p = &case["params"];
    let as_f32 = |v: f64| v as f32;
    let dob = Dob::new(&dob_params(&p["dob"], as_f32)).unwrap();
    let rfob = Rfob::new(&rfob_params(&p["rfob"], as_f32)).unwrap();
    let observer = observer::<f32, 6, 3>(&p["observer"], as_f32).0;
    ActionReactionEstimator::new(
        EstimatorGains::new(dob, rfob, observer)
            .unwrap()
            .with_recovery(recovery),
    )
}

/// An f32 encoder ramp to 3e34 m is finite, so it is not an input fault; it drives the state
/// to where no later sample fits. With the default policy the estimator re-primes and, once
/// sane samples return, runs exactly like a fresh estimator started on them.
#[test]
fn absurd_f32_ramp_recovers_by_reprime() {
    let (_, x, i) = golden_estimator();
    let ramp = 1000;
    let feed = |est: &mut ActionReactionEstimator<f32, 6>| {
        for k in 0..ramp {
            est.step(3e34 * k as f32 / (ramp - 1) as f32, 0.0);
        }
    };
    let mut stuck = golden_estimator_f32(RecoveryPolicy::never());
    feed(&mut stuck);
    for k in 0..200 {
        stuck.step(x[k] as f32, i[k] as f32);
    }
    assert_eq!(
        stuck.state().status(),
        Status::RejectedState,
        "without recovery the state stays stuck"
    );

    let mut est = golden_estimator_f32(RecoveryPolicy::default());
    feed(&mut est);
    // Sane samples again: within the policy's limit the estimator has re-primed.
    let limit = RecoveryPolicy::DEFAULT_REPRIME_AFTER as usize;
    let restart = (0..=limit)
        .find(|&k| {
            est.step(x[k] as f32, i[k] as f32);
            est.state().status() == Status::Accepted
        })
        .expect("accepted again within the recovery limit");
    assert!(est.state().recoveries() >= 1);
    let mut fresh = golden_estimator_f32(RecoveryPolicy::default());
    for k in restart..x.len() {
        let (a, b) = if k == restart {
            (est.state().estimate(), fresh.step(x[k] as f32, i[k] as f32))
        } else {
            (est.step(x[k] as f32, i[k] as f32), fresh.step(x[k] as f32, i[k] as f32))
        };
        assert_eq!(a, b, "sample {k}: a re-primed estimator runs as a fresh one");
    }
    assert_eq!(est.state().status(), Status::Accepted);
}

/// The standalone DOB holds its state and output on a bad sample, as the estimator does.
#[test]
fn standalone_dob_rejects_and_holds() {
    let case = case("estimator_plant_nx6_current_foh");
    let dob = Dob::new(&dob_params(&case["params"]["dob"], |v| v)).unwrap();
    let (_, x, i) = golden_estimator();
    let mut state = DobState::default();
    for k in 0..300 {
        dob.step(&mut state, x[k], i[k]);
    }
    let before = state;
    for (xk, ik, status) in [
        (f64::NAN, 0.0, Status::RejectedInput),
        (0.0, f64::INFINITY, Status::RejectedInput),
        (f64::MAX, 0.0, Status::RejectedState),
    ] {
        assert_eq!(dob.step(&mut state, xk, ik), before.output());
        assert_eq!(state.status(), status);
        assert_eq!(state.output(), before.output());
    }
    assert_eq!(state.rejected(), 3);
    assert_eq!(
        dob.step(&mut state, x[300], i[300]),
        dob.step(&mut { before }, x[300], i[300])
    );
    assert_eq!(state.status(), Status::Accepted);
}

/// The standalone linear observer holds its estimate on a bad sample.
#[test]
fn standalone_observer_rejects_and_holds() {
    let case = case("estimator_plant_nx6_current_foh");
    let (obs, mut state) = observer::<f64, 6, 3>(&case["params"]["observer"], |v| v);
    let u = nalgebra::Vector3::new(1e-3, 0.0, 0.1);
    let y = nalgebra::Vector1::new(0.05);
    for _ in 0..50 {
        obs.step(&mut state, &u, &y);
    }
    let before = state;
    let held = obs.step(&mut state, &u, &nalgebra::Vector1::new(f64::NAN));
    assert_eq!((held, state.status()), (before.estimate(), Status::RejectedInput));
    let held = obs.step(&mut state, &nalgebra::Vector3::new(f64::MAX, f64::MAX, 0.0), &y);
    assert_eq!((held, state.status()), (before.estimate(), Status::RejectedState));
    assert_eq!(state.rejected(), 2);
    assert_eq!(obs.step(&mut state, &u, &y), obs.step(&mut { before }, &u, &y));
}

#[test]
fn require_stable_refuses_an_unstable_design() {
    let (est, ..) = golden_estimator();
    let good = *est.gains().observer();
    assert!(good.spectral_radius() < 1.0);
    let matrices = ObserverMatrices {
        phi: SMatrix::identity() * 1.01,
        ..ObserverMatrices::zeros()
    };
    let unstable = ArsoObserver::<f64, 6>::new(&matrices, Form::Current).unwrap();
    match unstable.require_stable() {
        Err(Error::Unstable { spectral_radius }) => assert!((spectral_radius - 1.01).abs() < 1e-9),
        other => panic!("expected Unstable, got {other:?}"),
    }
}

/// A value the fuzzers draw: mostly plausible samples, often pathological ones.
fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -0.1..0.1f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(f64::MIN_POSITIVE), Just(5e-324)],
        1 => any::<f64>(),
    ]
}

fn parameter() -> impl Strategy<Value = f64> {
    prop_oneof![3 => 1e-6..1e4f64, 1 => -1e4..0.0f64, 1 => Just(0.0), 1 => any::<f64>()]
}

/// Fuzz cases per property: 256 in `cargo test`; `ARSO_FUZZ_CASES=N` for a longer run (`make fuzz`).
fn fuzz_cases() -> u32 {
    std::env::var("ARSO_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), ..ProptestConfig::default() })]

    /// Whatever arrives, step never panics, the state stays finite, and the counters add up.
    #[test]
    fn step_never_poisons_the_state(samples in proptest::collection::vec((sample(), sample()), 1..400)) {
        let (mut est, ..) = golden_estimator();
        let mut rejected = 0u32;
        for (x, i) in samples {
            let before = *est.state();
            let x_hat = est.step(x, i);
            let s = est.state();
            prop_assert!(x_hat.iter().all(|v| v.is_finite()));
            prop_assert!(s.velocity().is_finite() && s.disturbance().is_finite() && s.reaction_force().is_finite());
            if !s.status().is_accepted() {
                rejected += 1;
                prop_assert_eq!(s.estimate(), before.estimate());
            }
            if !(x.is_finite() && i.is_finite()) {
                prop_assert_eq!(s.status(), Status::RejectedInput);
            }
        }
        prop_assert_eq!(est.state().rejected(), rejected);
    }

    /// Constructors either build something usable or name what is wrong; they never panic.
    #[test]
    fn constructors_never_panic(m in parameter(), kf in parameter(), g in parameter(), ts in parameter(),
                                dm in parameter(), b in parameter(), fc in parameter(), ve in parameter()) {
        for order in [DobOrder::Second, DobOrder::Third] {
            if let Ok(dob) = Dob::new(&DobParams::new(m, kf, g, ts, order)) {
                prop_assert!(dob.gain().iter().all(|v| v.is_finite()));
                prop_assert!(m > 0.0 && g > 0.0 && ts > 0.0);
            }
        }
        let r = Rfob::new(&RfobParams { mass_error: dm, viscous: b, coulomb: fc, coulomb_velocity: ve, ..RfobParams::new(g, ts) });
        if r.is_ok() {
            prop_assert!(b >= 0.0 && fc >= 0.0 && ve >= 0.0 && g > 0.0 && ts > 0.0);
        }
        let _ = Bounds::new((m, kf), (g, ts));
    }

    /// The squaring estimate equals the largest eigenvalue modulus from a Schur decomposition.
    #[test]
    fn spectral_radius_matches_eigenvalues(entries in proptest::collection::vec(-1.0..1.0f64, 16)) {
        let a = Matrix4::from_row_slice(&entries);
        let obs = LinearObserver::<f64, 4, 1, 1>::new(&ObserverMatrices { phi: a, ..ObserverMatrices::zeros() }, Form::Predictor).unwrap();
        let exact = a.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max);
        prop_assert!((obs.spectral_radius() - exact).abs() <= 1e-6 * exact.max(1e-3), "{} vs {}", obs.spectral_radius(), exact);
    }
}
