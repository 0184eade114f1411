//! Runs `N` steps of an estimator of the 3-mass chain, for counting instructions with
//! `valgrind --tool=callgrind` (see `benches/callgrind.sh`): by default the 8-state `f32`
//! full-system one; the optional second argument picks another of the benchmarked four
//! (`full-f32`, `full-f64`, `plant-f32`, `plant-f64`; plant side has 6 states).
//!
//! ```text
//! cargo run --release --example step_count -- 100000 plant-f32
//! ```
//!
//! It also prints the multiply-adds of one step: the observer's products over the non-zero
//! input columns (the step skips zero ones) plus the 13 of the second-order DOB and the RFOB.
//!
//! Everything but the steps (building the design, the input table) is the same for every
//! `N`, so `(I(N2) − I(N1)) / (N2 − N1)` is the cost of one step plus one indexed load of
//! the next sample from a cyclic table.

use std::hint::black_box;

#[path = "../benches/common/mod.rs"]
mod common;

/// One step as a caller outside the crate makes it (firmware through the C API, a benchmark
/// harness): not inlined into the loop, so the state lives in memory between steps.
#[inline(never)]
fn step<T: arso::nalgebra::RealField + Copy, const NX: usize>(
    est: &mut arso::ActionReactionEstimator<T, NX>,
    x_a: T,
    i_a: T,
) -> arso::nalgebra::SVector<T, NX> {
    est.step(x_a, i_a)
}

/// Multiply-adds of one estimator step of `design`.
fn multiply_adds(design: &common::Design) -> usize {
    let n = design.n();
    let used = |m: &arso::nalgebra::DMatrix<f64>| m.column_iter().filter(|c| c.iter().any(|v| *v != 0.0)).count();
    // Φ x̂, C x̂, K r, then Γ₀ u, Γ₁ u and D u over their non-zero columns.
    let observer = n * n + 2 * n + n * used(&design.gamma0) + n * used(&design.gamma1) + used(&design.d);
    observer + 13
}

fn run<T: arso::nalgebra::RealField + Copy + core::fmt::LowerExp, const NX: usize>(
    steps: usize,
    design: &common::Design,
) {
    let mut est = common::estimator::<T, NX>(design);
    let inputs = common::drive_sequence::<T>();
    let mask = common::SEQUENCE_LEN - 1;
    for k in 0..steps {
        let (x_a, i_a) = inputs[k & mask];
        black_box(step(&mut est, black_box(x_a), black_box(i_a)));
    }
    let state = est.state();
    println!(
        "multiply-adds per step {}  steps {steps}  rejected {}  status {:?}  x_hat[2] {:.6e}  f_reac {:.6e}",
        multiply_adds(design),
        state.rejected(),
        state.status(),
        state.estimate()[2],
        state.reaction_force()
    );
}

fn main() {
    let steps: usize = match std::env::args().nth(1) {
        Some(arg) => arg.parse().unwrap_or_else(|_| {
            eprintln!("usage: step_count [STEPS]   (STEPS a non-negative integer, default 100000)");
            std::process::exit(2)
        }),
        None => 100_000,
    };
    match std::env::args().nth(2).as_deref().unwrap_or("full-f32") {
        "full-f32" => run::<f32, 8>(steps, &common::full_system(3)),
        "full-f64" => run::<f64, 8>(steps, &common::full_system(3)),
        "plant-f32" => run::<f32, 6>(steps, &common::plant_side(3)),
        "plant-f64" => run::<f64, 6>(steps, &common::plant_side(3)),
        other => {
            eprintln!("unknown estimator {other:?}: expected full-f32, full-f64, plant-f32 or plant-f64");
            std::process::exit(2)
        }
    }
}
