//! How far the `f32` DOB drifts from the `f64` one as `g·Ts` shrinks: the measurement behind
//! the `f32` range stated in `docs/runtime.md`.
//!
//! A 10 mm, 5 Hz sinusoidal motion against a 3 Hz disturbance of 0.1 ± 0.2 N, sampled
//! exactly in f64 and rounded to f32 as firmware would; both DOBs (second and third order)
//! run on it for 1 s. Printed: the worst difference of velocity and disturbance after the
//! first 0.2 s, relative to the f64 signal's peak. Run with `cargo run --release --example
//! dob_precision`.

use arso::{Dob, DobOrder, DobParams, DobState};
use std::f64::consts::PI;

const MASS: f64 = 0.059;
const FORCE_CONSTANT: f64 = 6.43;

fn worst(order: DobOrder, bandwidth: f64, ts: f64) -> (f64, f64) {
    let d64 = Dob::<f64>::new(&DobParams::new(MASS, FORCE_CONSTANT, bandwidth, ts, order)).expect("valid f64 DOB");
    let d32 = Dob::<f32>::new(&DobParams::new(
        MASS as f32,
        FORCE_CONSTANT as f32,
        bandwidth as f32,
        ts as f32,
        order,
    ))
    .expect("valid f32 DOB");
    let (mut s64, mut s32) = (DobState::default(), DobState::default());
    let n = (1.0 / ts).round() as usize;
    let settle = n / 5;
    let (w, wd, amplitude) = (2.0 * PI * 5.0, 2.0 * PI * 3.0, 0.01);
    let (mut peak_v, mut peak_d, mut err_v, mut err_d) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut i_prev = 0.0;
    for k in 0..n {
        let t = k as f64 * ts;
        let x = amplitude * (w * t).sin();
        // Current that produces this motion against the disturbance, held over the interval.
        let accel = -amplitude * w * w * (w * t).sin();
        let disturbance = 0.1 + 0.2 * (wd * t).sin();
        let i = (MASS * accel + disturbance) / FORCE_CONSTANT;
        let o64 = d64.step(&mut s64, x, i_prev);
        let o32 = d32.step(&mut s32, x as f32, i_prev as f32);
        i_prev = i;
        if k >= settle {
            peak_v = peak_v.max(o64.velocity.abs());
            peak_d = peak_d.max(o64.disturbance.abs());
            err_v = err_v.max((o32.velocity as f64 - o64.velocity).abs());
            err_d = err_d.max((o32.disturbance as f64 - o64.disturbance).abs());
        }
    }
    (err_v / peak_v, err_d / peak_d)
}

fn main() {
    println!("order   g (rad/s)  Ts (s)     g*Ts      velocity  disturbance   (worst |f32 - f64| / f64 peak)");
    for order in [DobOrder::Second, DobOrder::Third] {
        for bandwidth in [628.0, 2000.0] {
            for ts in [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6] {
                let (v, d) = worst(order, bandwidth, ts);
                println!(
                    "{:<7} {:<10} {:<10.0e} {:<9.2e} {:<9.1e} {:.1e}",
                    format!("{order:?}"),
                    bandwidth,
                    ts,
                    bandwidth * ts,
                    v,
                    d
                );
            }
        }
    }
}
