//! The runtime against golden vectors from the independent NumPy reference
//! (`tests/reference.py`, written by `tests/data/make_golden.py`; cargo never calls Python).
//!
//! f64 must match to 1e-9 of each signal's peak. f32 is the firmware's arithmetic: it must
//! match the f64 reference to 1e-3 of each signal's peak. That bound is an a-priori
//! estimate, not a fit: f32 rounding (6e-8) amplified by at most ~1/(1 − ρ) ≈ 800 for the
//! slowest golden design (spectral radius 0.9987) and by the DOB's gain on position
//! quantisation (|β|·ulp(x) ≈ 5e-5 N against forces of order 1 N), with a margin of ~20.

mod common;

use arso::*;
use common::*;
use nalgebra::RealField;
use serde_json::Value;

const F64_TOLERANCE: f64 = 1e-9;
const F32_TOLERANCE: f64 = 1e-3;

/// Compares one signal against the reference; the tolerance is relative to the signal's peak.
fn compare(name: &str, signal: &str, got: &[f64], want: &[f64], tolerance: f64) {
    assert_eq!(got.len(), want.len(), "{name}/{signal}: length");
    let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    let (worst_k, worst) = got
        .iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .enumerate()
        .fold((0, 0.0), |best, (k, e)| if e > best.1 { (k, e) } else { best });
    assert!(
        worst <= tolerance * peak,
        "{name}/{signal}: worst error {worst:e} at sample {worst_k} exceeds {tolerance:e} × peak {peak:e}"
    );
}

fn as_f64(v: f64) -> f64 {
    v
}
fn as_f32(v: f64) -> f32 {
    v as f32
}

fn check_dob<T: RealField + Copy + Into<f64>>(cast: fn(f64) -> T, tolerance: f64) {
    for case in cases("dob") {
        let name = case["name"].as_str().unwrap();
        let dob = Dob::new(&dob_params(&case["params"], cast)).unwrap();
        let mut state = DobState::default();
        let (x, i) = (list(&case["inputs"]["x_a"]), list(&case["inputs"]["i_a"]));
        let (mut v, mut d) = (Vec::new(), Vec::new());
        let mut i_prev = cast(0.0);
        for k in 0..x.len() {
            let out = dob.step(&mut state, cast(x[k]), i_prev);
            i_prev = cast(i[k]);
            v.push(out.velocity.into());
            d.push(out.disturbance.into());
        }
        compare(name, "v_a", &v, &list(&case["outputs"]["v_a"]), tolerance);
        compare(name, "d", &d, &list(&case["outputs"]["d"]), tolerance);
    }
}

fn check_rfob<T: RealField + Copy + Into<f64>>(cast: fn(f64) -> T, tolerance: f64) {
    for case in cases("rfob") {
        let name = case["name"].as_str().unwrap();
        let rfob = Rfob::new(&rfob_params(&case["params"], cast)).unwrap();
        let mut state = RfobState::default();
        let inputs = &case["inputs"];
        let (d, v, i_prev) = (list(&inputs["d"]), list(&inputs["v"]), list(&inputs["i_prev"]));
        let f: Vec<f64> = (0..d.len())
            .map(|k| rfob.step(&mut state, cast(d[k]), cast(v[k]), cast(i_prev[k])).into())
            .collect();
        compare(name, "f_reac", &f, &list(&case["outputs"]["f_reac"]), tolerance);
    }
}

fn check_observer_case<T: RealField + Copy + From<f32> + Into<f64>, const NX: usize, const NU: usize>(
    case: &Value,
    cast: fn(f64) -> T,
    tolerance: f64,
) {
    let name = case["name"].as_str().unwrap();
    let (obs, mut state) = observer::<T, NX, NU>(&case["params"], cast);
    let (u, y) = (rows(&case["inputs"]["u"]), rows(&case["inputs"]["y"]));
    let mut got: Vec<Vec<f64>> = vec![Vec::new(); NX];
    for k in 0..u.len() {
        let uk = nalgebra::SVector::<T, NU>::from_fn(|r, _| cast(u[k][r]));
        let yk = nalgebra::SVector::<T, 1>::new(cast(y[k][0]));
        let x = obs.step(&mut state, &uk, &yk);
        for (j, g) in got.iter_mut().enumerate() {
            g.push(x[j].into());
        }
    }
    let want = rows(&case["outputs"]["x_hat"]);
    for (j, g) in got.iter().enumerate() {
        let wj: Vec<f64> = want.iter().map(|r| r[j]).collect();
        compare(name, &format!("x_hat[{j}]"), g, &wj, tolerance);
    }
}

fn check_observers<T: RealField + Copy + From<f32> + Into<f64>>(cast: fn(f64) -> T, tolerance: f64) {
    for case in cases("observer") {
        let p = &case["params"];
        match (p["nx"].as_u64().unwrap(), p["nu"].as_u64().unwrap()) {
            (2, 3) => check_observer_case::<T, 2, 3>(&case, cast, tolerance),
            (6, 3) => check_observer_case::<T, 6, 3>(&case, cast, tolerance),
            (8, 3) => check_observer_case::<T, 8, 3>(&case, cast, tolerance),
            (8, 1) => check_observer_case::<T, 8, 1>(&case, cast, tolerance),
            other => panic!("add a size to the golden test: {other:?}"),
        }
    }
}

fn check_estimator_case<T: RealField + Copy + From<f32> + Into<f64>, const NX: usize>(
    case: &Value,
    cast: fn(f64) -> T,
    tolerance: f64,
) {
    let name = case["name"].as_str().unwrap();
    let p = &case["params"];
    let dob = Dob::new(&dob_params(&p["dob"], cast)).unwrap();
    let rfob = Rfob::new(&rfob_params(&p["rfob"], cast)).unwrap();
    let (obs, state) = observer::<T, NX, 3>(&p["observer"], cast);
    let mut est =
        ActionReactionEstimator::with_initial(EstimatorGains::new(dob, rfob, obs).unwrap(), state.initial()).unwrap();
    let (x, i) = (list(&case["inputs"]["x_a"]), list(&case["inputs"]["i_a"]));
    let mut x_hat: Vec<Vec<f64>> = vec![Vec::new(); NX];
    let (mut v, mut d, mut f) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..x.len() {
        let e = est.step(cast(x[k]), cast(i[k]));
        assert_eq!(
            est.state().status(),
            Status::Accepted,
            "{name}: sample {k} not accepted"
        );
        for (j, s) in x_hat.iter_mut().enumerate() {
            s.push(e[j].into());
        }
        v.push(est.state().velocity().into());
        d.push(est.state().disturbance().into());
        f.push(est.state().reaction_force().into());
    }
    let out = &case["outputs"];
    compare(name, "v_a", &v, &list(&out["v_a"]), tolerance);
    compare(name, "d", &d, &list(&out["d"]), tolerance);
    compare(name, "f_reac", &f, &list(&out["f_reac"]), tolerance);
    let want = rows(&out["x_hat"]);
    for (j, s) in x_hat.iter().enumerate() {
        let wj: Vec<f64> = want.iter().map(|r| r[j]).collect();
        compare(name, &format!("x_hat[{j}]"), s, &wj, tolerance);
    }
}

fn check_estimators<T: RealField + Copy + From<f32> + Into<f64>>(cast: fn(f64) -> T, tolerance: f64) {
    for case in cases("estimator") {
        match case["params"]["observer"]["nx"].as_u64().unwrap() {
            6 => check_estimator_case::<T, 6>(&case, cast, tolerance),
            8 => check_estimator_case::<T, 8>(&case, cast, tolerance),
            other => panic!("add a size to the golden test: {other}"),
        }
    }
}

#[test]
fn dob_f64_matches_reference() {
    check_dob(as_f64, F64_TOLERANCE);
}
#[test]
fn dob_f32_within_stated_tolerance() {
    check_dob(as_f32, F32_TOLERANCE);
}
#[test]
fn rfob_f64_matches_reference() {
    check_rfob(as_f64, F64_TOLERANCE);
}
#[test]
fn rfob_f32_within_stated_tolerance() {
    check_rfob(as_f32, F32_TOLERANCE);
}
#[test]
fn observer_f64_matches_reference() {
    check_observers(as_f64, F64_TOLERANCE);
}
#[test]
fn observer_f32_within_stated_tolerance() {
    check_observers(as_f32, F32_TOLERANCE);
}
#[test]
fn estimator_f64_matches_reference() {
    check_estimators(as_f64, F64_TOLERANCE);
}
#[test]
fn estimator_f32_within_stated_tolerance() {
    check_estimators(as_f32, F32_TOLERANCE);
}
