//! Ten million samples (2.8 hours at 1 kHz) of the 8-state full-system estimator in f32 stay
//! bounded and within the stated tolerance of the same run in f64.
//!
//! Stated tolerance (docs and README): over the whole run, every f32 estimate stays within
//! 1e-3 of the f64 run's peak for that state. Reasoning, fixed before measuring: the design
//! is a stable linear recursion (spectral radius 0.9936), so f32 rounding (6e-8) cannot
//! accumulate; it is amplified by at most ~1/(1 − ρ) ≈ 160 plus the DOB's gain on position
//! rounding, about 1e-5 of peak in all, and 1e-3 leaves a margin of ~100.

mod common;

use arso::*;
use common::{case, dob_params, mat, num, observer};
use nalgebra::{RealField, SMatrix, SVector};
use serde_json::Value;

const STEPS: usize = 10_000_000;
const TOLERANCE: f64 = 1e-3;

/// The golden 8-state full-system design (nominal RFOB: no Δm, Δk_f or friction terms).
fn build<T: RealField + Copy>(p: &Value, cast: fn(f64) -> T) -> ActionReactionEstimator<T, 8> {
    let observer = observer::<T, 8, 3>(&p["observer"], cast).0.require_stable().unwrap();
    let dob = Dob::new(&dob_params(&p["dob"], cast)).unwrap();
    let r = &p["rfob"];
    let rfob = Rfob::new(&RfobParams::new(
        cast(num(&r["bandwidth"])),
        cast(num(&r["sample_time"])),
    ))
    .unwrap();
    ActionReactionEstimator::new(EstimatorGains::new(dob, rfob, observer).unwrap())
}

#[test]
fn ten_million_f32_steps_stay_bounded_and_close_to_f64() {
    let case = case("estimator_full_nx8_predictor_zoh");
    let params = &case["params"];
    let mut e64 = build(params, |v| v);
    let mut e32 = build(params, |v| v as f32);
    // The nominal full-system model (the observer's Φ and the current column of Γ₀) is the
    // plant; a collocated PD position loop imposes a multi-sine motion.
    let phi: SMatrix<f64, 8, 8> = mat(&params["observer"]["phi"], |v| v);
    let gamma0: SMatrix<f64, 8, 3> = mat(&params["observer"]["gamma0"], |v| v);
    let b: SVector<f64, 8> = gamma0.column(2).into_owned();
    let (kp, kd) = (331.0, 2.44); // ~30 Hz closed-loop bandwidth on the 0.059 kg actuator
    let mut x = SVector::<f64, 8>::zeros();
    let mut peak = SVector::<f64, 8>::zeros();
    let mut worst = SVector::<f64, 8>::zeros();
    for k in 0..STEPS {
        let t = k as f64 * 1e-3;
        let tau = std::f64::consts::TAU;
        let reference = 0.01 * (tau * 1.3 * t).sin() + 0.003 * (tau * 7.1 * t).sin() + 0.001 * (tau * 23.0 * t).sin();
        let encoder = (x[0] / 1e-6).round() * 1e-6;
        let current = kp * (reference - x[0]) - kd * x[1];
        let a = e64.step(encoder, current);
        let b32 = e32.step(encoder as f32, current as f32);
        for j in 0..8 {
            peak[j] = peak[j].max(a[j].abs());
            worst[j] = worst[j].max((a[j] - b32[j] as f64).abs());
        }
        x = phi * x + b * current;
    }
    assert_eq!(e32.state().rejected(), 0);
    assert_eq!(e64.state().rejected(), 0);
    for j in 0..8 {
        assert!(
            peak[j].is_finite() && peak[j] < 1.0,
            "state {j} unbounded: peak {}",
            peak[j]
        );
        assert!(
            worst[j] <= TOLERANCE * peak[j],
            "state {j}: f32 off by {:e}, {:e} of peak {:e}",
            worst[j],
            worst[j] / peak[j],
            peak[j]
        );
    }
    println!(
        "f32 vs f64 worst / peak per state: {:?}",
        worst.component_div(&peak).as_slice()
    );
}
