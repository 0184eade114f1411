//! Wall time per estimator step on a shared machine: the four estimators of
//! `benches/estimator.rs` (`estimator_step`), each run as many short batches, reporting the
//! fastest batch and the 10th percentile instead of criterion's median.
//!
//! ```text
//! cargo run --profile profiling --example step_time -- [BATCHES] [STEPS]   (defaults 300 20000)
//! ```
//!
//! A batch of 20 000 steps takes under a millisecond, so most batches run without being
//! preempted even when other processes compete for the cores; the low percentiles then
//! show the step's own time, where criterion's median also counts the waits for a core.
//! Caches and the memory bus shared with other processes still count, and the lowest
//! batch is an optimistic figure: quote both with the load average. The first 20 batches
//! are a warm-up and not counted. Same driver as the criterion bench: the next sample of a
//! 4096-sample cyclic table through `black_box`, the estimate `black_box`ed.

use std::hint::black_box;
use std::time::Instant;

#[path = "../benches/common/mod.rs"]
mod common;

const WARM_UP: usize = 20;

fn case<T: arso::nalgebra::RealField + Copy, const NX: usize>(
    design: &common::Design,
    name: &str,
    batches: usize,
    steps: usize,
) {
    let mut est = common::estimator::<T, NX>(design);
    let inputs = common::drive_sequence::<T>();
    let mask = common::SEQUENCE_LEN - 1;
    let mut k = 0usize;
    let mut times = Vec::with_capacity(batches);
    for batch in 0..WARM_UP + batches {
        let start = Instant::now();
        for _ in 0..steps {
            let (x_a, i_a) = inputs[k & mask];
            k = k.wrapping_add(1);
            black_box(est.step(black_box(x_a), black_box(i_a)));
        }
        if batch >= WARM_UP {
            times.push(start.elapsed().as_nanos() as f64 / steps as f64);
        }
    }
    assert_eq!(est.state().rejected(), 0, "no sample may be rejected");
    times.sort_by(f64::total_cmp);
    println!(
        "{name:<20} {:<4} fastest {:6.1} ns   10th percentile {:6.1} ns   median {:6.1} ns",
        core::any::type_name::<T>(),
        times[0],
        times[times.len() / 10],
        times[times.len() / 2]
    );
}

fn main() {
    let arg = |n: usize, default: usize| {
        std::env::args().nth(n).map_or(default, |a| {
            a.parse().ok().filter(|&v| v > 0).unwrap_or_else(|| {
                eprintln!("usage: step_time [BATCHES] [STEPS]   (positive integers, defaults 300 20000)");
                std::process::exit(2)
            })
        })
    };
    let (batches, steps) = (arg(1, 300), arg(2, 20_000));
    let (plant, full) = (common::plant_side(3), common::full_system(3));
    case::<f64, 6>(&plant, "plant_side_nx6", batches, steps);
    case::<f32, 6>(&plant, "plant_side_nx6", batches, steps);
    case::<f64, 8>(&full, "full_system_nx8", batches, steps);
    case::<f32, 8>(&full, "full_system_nx8", batches, steps);
}
