//! The controlled estimator step (`src/feedback.rs`) against golden vectors from the
//! independent NumPy reference (`tests/reference_feedback.py`, written by
//! `tests/data/make_feedback_golden.py`; cargo never calls Python). Same tolerances as the
//! estimator's golden test: f64 to 1e-9 of the signal's peak, f32 to 1e-3.

mod common;

use arso::*;
use common::*;
use nalgebra::{RealField, SVector, Vector2};
use serde_json::Value;

fn cases() -> Vec<Value> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/feedback_golden.json"))
        .expect("tests/data/feedback_golden.json is checked in");
    let golden: Value = serde_json::from_str(&text).expect("feedback_golden.json parses");
    golden["cases"].as_array().expect("cases").clone()
}

fn check_case<T: RealField + Copy + From<f32> + Into<f64>, const NX: usize>(
    case: &Value,
    cast: fn(f64) -> T,
    tolerance: f64,
) {
    let name = case["name"].as_str().unwrap();
    let (p, law) = (&case["estimator"], &case["law"]);
    let dob = Dob::new(&dob_params(&p["dob"], cast)).unwrap();
    let rfob = Rfob::new(&rfob_params(&p["rfob"], cast)).unwrap();
    let (obs, state) = observer::<T, NX, 3>(&p["observer"], cast);
    let est =
        ActionReactionEstimator::with_initial(EstimatorGains::new(dob, rfob, obs).unwrap(), state.initial()).unwrap();
    let ka = list(&law["actuator_gain"]);
    let k = list(&law["gain"]);
    let feedback = StateFeedback::new(
        Vector2::new(cast(ka[0]), cast(ka[1])),
        SVector::<T, NX>::from_fn(|r, _| cast(k[r])),
        cast(num(&law["reference_gain"])),
    )
    .unwrap()
    .with_delay_gain(cast(num(&law["delay_gain"])))
    .unwrap()
    .with_current_limit(cast(num(&law["current_limit"])))
    .unwrap();
    let feedback = if law.get("integral_gain").is_some() {
        let c = list(&law["integral_output"]);
        let limit = law["integral_limit"].as_f64().map(cast);
        feedback
            .with_integral(
                SVector::<T, NX>::from_fn(|r, _| cast(c[r])),
                cast(num(&law["integral_gain"])),
                cast(num(&law["sample_time"])),
                limit,
            )
            .unwrap()
    } else {
        feedback
    };
    let mut axis = ControlledEstimator::new(est, feedback);
    let (x, r) = (list(&case["inputs"]["x_a"]), list(&case["inputs"]["reference"]));
    let (mut applied, mut pending, mut integral) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..x.len() {
        applied.push(axis.step(cast(x[k]), cast(r[k])).into());
        pending.push(axis.pending().into());
        integral.push(axis.integral().into());
    }
    for (signal, got) in [("i_a", &applied), ("pending", &pending), ("integral", &integral)] {
        let want = list(&case["outputs"][signal]);
        let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let worst = got.iter().zip(&want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
        assert!(
            worst <= tolerance * peak,
            "{name}/{signal}: worst error {worst:e} > {tolerance:e} x peak {peak:e}"
        );
    }
}

fn check_all<T: RealField + Copy + From<f32> + Into<f64>>(cast: fn(f64) -> T, tolerance: f64) {
    let all = cases();
    assert_eq!(
        all.len(),
        4,
        "a plant-side and a full-system case, each without and with integral action"
    );
    for case in &all {
        match case["nx"].as_u64().unwrap() {
            6 => check_case::<T, 6>(case, cast, tolerance),
            8 => check_case::<T, 8>(case, cast, tolerance),
            other => panic!("add a size to the feedback golden test: {other}"),
        }
    }
}

#[test]
fn controlled_step_f64_matches_reference() {
    check_all(|v| v, 1e-9);
}

#[test]
fn controlled_step_f32_within_stated_tolerance() {
    check_all(|v| v as f32, 1e-3);
}
