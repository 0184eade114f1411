//! Runs `N` steps of the 8-state `f32` estimator (3-mass chain, full system), for counting
//! instructions with `valgrind --tool=callgrind` (see `benches/callgrind.sh`).
//!
//! ```text
//! cargo run --release --example step_count -- 100000
//! ```
//!
//! Everything but the steps (building the design, the input table) is the same for every
//! `N`, so `(I(N2) − I(N1)) / (N2 − N1)` is the cost of one step plus one indexed load of
//! the next sample from a cyclic table.

use std::hint::black_box;

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let steps: usize = match std::env::args().nth(1) {
        Some(arg) => arg.parse().unwrap_or_else(|_| {
            eprintln!("usage: step_count [STEPS]   (STEPS a non-negative integer, default 100000)");
            std::process::exit(2)
        }),
        None => 100_000,
    };
    let design = common::full_system(3);
    let mut est = common::estimator::<f32, 8>(&design);
    let inputs = common::drive_sequence::<f32>();
    let mask = common::SEQUENCE_LEN - 1;
    for k in 0..steps {
        let (x_a, i_a) = inputs[k & mask];
        black_box(est.step(black_box(x_a), black_box(i_a)));
    }
    let state = est.state();
    println!(
        "steps {steps}  rejected {}  status {:?}  x_hat[2] {:.6e}  f_reac {:.6e}",
        state.rejected(),
        state.status(),
        state.estimate()[2],
        state.reaction_force()
    );
}
