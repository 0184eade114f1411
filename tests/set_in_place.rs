//! The in-place constructors (`LinearObserver::set`, `EstimatorGains::set`,
//! `EstimatorGains::set_bounds`): they build what `new` builds, refuse what `new` refuses
//! with the same error, and a refused call leaves the target unchanged.

use arso::*;
use nalgebra::SMatrix;
use proptest::prelude::*;

type Matrices = ObserverMatrices<f64, 4, 3, 1>;

fn matrix<const R: usize, const C: usize>(values: &[f64], offset: usize) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|r, c| values[(offset + r * C + c) % values.len()])
}

/// Six matrices from one list of values (repeated as needed).
fn matrices(values: &[f64]) -> Matrices {
    ObserverMatrices {
        phi: matrix(values, 0),
        gamma0: matrix(values, 16),
        gamma1: matrix(values, 28),
        c: matrix(values, 40),
        d: matrix(values, 44),
        k: matrix(values, 47),
    }
}

/// Entry `index` (counted over the six matrices in the order of `ObserverMatrices`) set to
/// `value`; returns the name of the matrix it is in.
fn poison(m: &mut Matrices, index: usize, value: f64) -> &'static str {
    let parts: [(&mut [f64], &'static str); 6] = [
        (m.phi.as_mut_slice(), "phi"),
        (m.gamma0.as_mut_slice(), "gamma0"),
        (m.gamma1.as_mut_slice(), "gamma1"),
        (m.c.as_mut_slice(), "c"),
        (m.d.as_mut_slice(), "d"),
        (m.k.as_mut_slice(), "k"),
    ];
    let mut index = index;
    for (values, name) in parts {
        if let Some(entry) = values.get_mut(index) {
            *entry = value;
            return name;
        }
        index -= values.len();
    }
    unreachable!("index beyond the 51 entries")
}

fn blocks(sample_time: f64) -> (Dob<f64>, Rfob<f64>) {
    (
        Dob::new(&DobParams::new(0.059, 6.43, 628.0, sample_time, DobOrder::Third)).unwrap(),
        Rfob::new(&RfobParams {
            mass_error: 0.004,
            ..RfobParams::new(300.0, sample_time)
        })
        .unwrap(),
    )
}

fn form(current: bool) -> Form {
    if current {
        Form::Current
    } else {
        Form::Predictor
    }
}

fn finite_values() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-10.0..10.0_f64, 1..60)
}

fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

proptest! {
    #[test]
    fn observer_set_builds_what_new_builds(before in finite_values(), after in finite_values(), current: bool) {
        let mut obs = LinearObserver::new(&matrices(&before), form(!current)).unwrap();
        obs.set(&matrices(&after), form(current)).unwrap();
        prop_assert_eq!(obs, LinearObserver::new(&matrices(&after), form(current)).unwrap());
    }

    #[test]
    fn refused_observer_set_leaves_it_unchanged(
        before in finite_values(),
        after in finite_values(),
        index in 0..51_usize,
        bad in non_finite(),
        current: bool,
    ) {
        let original = LinearObserver::new(&matrices(&before), form(current)).unwrap();
        let mut refused = matrices(&after);
        let name = poison(&mut refused, index, bad);
        let mut obs = original;
        let error = obs.set(&refused, form(!current)).unwrap_err();
        prop_assert_eq!(error, Error::NonFinite(name));
        prop_assert_eq!(LinearObserver::new(&refused, form(!current)).unwrap_err(), error);
        prop_assert_eq!(obs, original);
    }

    #[test]
    fn gains_set_builds_what_new_builds(before in finite_values(), after in finite_values(), current: bool) {
        let (dob, rfob) = blocks(1e-3);
        let observer = LinearObserver::new(&matrices(&before), form(!current)).unwrap();
        let bounds = Bounds::new((-0.1, 0.1), (-3.0, 3.0)).unwrap();
        let mut gains = EstimatorGains::new(dob, rfob, observer)
            .unwrap()
            .with_bounds(bounds)
            .with_recovery(RecoveryPolicy::reprime_after(3).unwrap());
        let (dob2, rfob2) = blocks(2e-3);
        gains.set(dob2, rfob2, &matrices(&after), form(current)).unwrap();
        let built = EstimatorGains::new(dob2, rfob2, LinearObserver::new(&matrices(&after), form(current)).unwrap());
        prop_assert_eq!(gains, built.unwrap());
    }

    #[test]
    fn refused_gains_set_leaves_them_unchanged(
        before in finite_values(),
        after in finite_values(),
        index in 0..51_usize,
        bad in non_finite(),
        poisoned: bool,
        mismatched: bool,
    ) {
        prop_assume!(poisoned || mismatched);
        let (dob, rfob) = blocks(1e-3);
        let observer = LinearObserver::new(&matrices(&before), Form::Current).unwrap();
        let original = EstimatorGains::new(dob, rfob, observer)
            .unwrap()
            .with_bounds(Bounds::new((-0.1, 0.1), (-3.0, 3.0)).unwrap());
        let mut refused = matrices(&after);
        if poisoned {
            poison(&mut refused, index, bad);
        }
        let (dob2, _) = blocks(2e-3);
        let (_, rfob2) = blocks(if mismatched { 1e-3 } else { 2e-3 });
        let mut gains = original;
        let error = gains.set(dob2, rfob2, &refused, Form::Predictor).unwrap_err();
        // The error `new` gives for the same arguments (matrices first, as a caller of
        // `EstimatorGains::new(dob, rfob, LinearObserver::new(..)?)` sees it).
        let expected = LinearObserver::new(&refused, Form::Predictor)
            .and_then(|obs| EstimatorGains::new(dob2, rfob2, obs))
            .unwrap_err();
        prop_assert_eq!(error, expected);
        prop_assert_eq!(gains, original);
    }
}

#[test]
fn set_bounds_in_place_equals_with_bounds_and_none_removes_them() {
    let (dob, rfob) = blocks(1e-3);
    let observer = LinearObserver::new(&matrices(&[0.5, -0.25, 0.125]), Form::Current).unwrap();
    let gains = EstimatorGains::new(dob, rfob, observer).unwrap();
    let bounds = Bounds::new((-0.2, 0.3), (-1.0, 2.0)).unwrap();
    let mut in_place = gains;
    in_place.set_bounds(Some(bounds));
    assert_eq!(in_place, gains.with_bounds(bounds));
    assert_eq!(in_place.bounds(), Some(bounds));
    in_place.set_bounds(None);
    assert_eq!(in_place, gains);
}

#[test]
fn default_observer_is_the_zero_observer() {
    let zero = LinearObserver::<f64, 4, 3, 1>::default();
    assert_eq!(zero.matrices(), ObserverMatrices::zeros());
    assert_eq!(zero.form(), Form::Predictor);
    // It runs, and forgets: Φ = 0 takes every estimate after the first to zero.
    let mut s = ObserverState::new(nalgebra::Vector4::new(1.0, 2.0, 3.0, 4.0));
    let u = nalgebra::Vector3::new(1.0, 1.0, 1.0);
    zero.step(&mut s, &u, &nalgebra::Vector1::new(1.0));
    assert_eq!(
        zero.step(&mut s, &u, &nalgebra::Vector1::new(1.0)),
        nalgebra::Vector4::zeros()
    );
}
