//! Ten million samples (2.8 hours at 1 kHz) of the 8-state full-system estimator in f32 stay
//! bounded and within the stated tolerance of the same run in f64.
//!
//! Stated tolerance (docs and README): over the whole run, every f32 estimate stays within
//! 1e-3 of the f64 run's peak for that state. Reasoning, fixed before measuring: the design
//! is a stable linear recursion (spectral radius 0.9936), so f32 rounding (6e-8) cannot
//! accumulate; it is amplified by at most ~1/(1 − ρ) ≈ 160 plus the DOB's gain on position
//! rounding, about 1e-5 of peak in all, and 1e-3 leaves a margin of ~100.

use arso::*;
use nalgebra::{RealField, SMatrix, SVector};
use serde_json::Value;

const STEPS: usize = 10_000_000;
const TOLERANCE: f64 = 1e-3;

struct Design {
    phi: Vec<f64>,
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    k: Vec<f64>,
    form: Form,
    dob: (f64, f64, f64, f64, DobOrder),
    rfob: (f64, f64),
}

fn design() -> Design {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden.json")).unwrap();
    let golden: Value = serde_json::from_str(&text).unwrap();
    let case = golden["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "estimator_full_nx8_predictor_zoh")
        .unwrap();
    let p = &case["params"];
    let flat = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let f = |v: &Value| v.as_f64().unwrap();
    let (o, d, r) = (&p["observer"], &p["dob"], &p["rfob"]);
    Design {
        phi: flat(&o["phi"]),
        gamma0: flat(&o["gamma0"]),
        gamma1: flat(&o["gamma1"]),
        c: flat(&o["c"]),
        d: flat(&o["d"]),
        k: flat(&o["k"]),
        form: if o["form"] == "current" {
            Form::Current
        } else {
            Form::Predictor
        },
        dob: (
            f(&d["mass"]),
            f(&d["force_constant"]),
            f(&d["bandwidth"]),
            f(&d["sample_time"]),
            if d["order"] == 2 {
                DobOrder::Second
            } else {
                DobOrder::Third
            },
        ),
        rfob: (f(&r["bandwidth"]), f(&r["sample_time"])),
    }
}

fn build<T: RealField + Copy>(d: &Design, cast: fn(f64) -> T) -> ActionReactionEstimator<T, 8> {
    fn m<T: RealField + Copy, const R: usize, const C: usize>(v: &[f64], cast: fn(f64) -> T) -> SMatrix<T, R, C> {
        SMatrix::from_row_iterator(v.iter().map(|x| cast(*x)))
    }
    let observer = ArsoObserver::<T, 8>::new(
        m(&d.phi, cast),
        m(&d.gamma0, cast),
        m(&d.gamma1, cast),
        m(&d.c, cast),
        m(&d.d, cast),
        m(&d.k, cast),
        d.form,
    )
    .unwrap()
    .require_stable()
    .unwrap();
    let (mass, kf, g, ts, order) = d.dob;
    let dob = Dob::new(&DobParams::new(cast(mass), cast(kf), cast(g), cast(ts), order)).unwrap();
    let rfob = Rfob::new(&RfobParams::new(cast(d.rfob.0), cast(d.rfob.1))).unwrap();
    ActionReactionEstimator::new(EstimatorGains::new(dob, rfob, observer))
}

#[test]
fn ten_million_f32_steps_stay_bounded_and_close_to_f64() {
    let design = design();
    let mut e64 = build(&design, |v| v);
    let mut e32 = build(&design, |v| v as f32);
    // The nominal full-system model (the observer's Φ and the current column of Γ₀) is the
    // plant; a collocated PD position loop imposes a multi-sine motion.
    let phi: SMatrix<f64, 8, 8> = SMatrix::from_row_slice(&design.phi);
    let b: SVector<f64, 8> = SVector::from_fn(|r, _| design.gamma0[r * 3 + 2]);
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
