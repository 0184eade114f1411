//! Time per sample of the estimator and of the bare linear observer.
//!
//! * `estimator_step/{plant_side_nx6,full_system_nx8}/{f64,f32}`: one
//!   `ActionReactionEstimator::step` (DOB → RFOB → observer → finiteness screen) of the
//!   3-mass chain, plant-side view (6 states, first-order hold) and full-system view
//!   (8 states, zero-order hold of the current).
//! * `observer_step/{f64,f32}/NX`: one `LinearObserver::<T, NX, 3, 1>::step` (current form)
//!   of the plant-side model of a chain of NX/2 masses, NX = 2, 4, 6, 8, 12.
//!
//! Matrices and input sequences: see `benches/common/mod.rs` (exactly discretised physical
//! chains with steady-state Kalman gains). Each iteration takes the next sample of a
//! 4096-sample cyclic table through `black_box`, so neither the inputs nor the state can be
//! constant-folded; the returned estimate goes back to criterion, which black-boxes it.
//!
//! Short runs (0.5 s warm-up, 2 s measurement per benchmark) so the whole file takes about a
//! minute; pass criterion's own flags (`-- --measurement-time 10`) for longer ones.

use std::hint::black_box;
use std::time::Duration;

use arso::nalgebra::RealField;
use arso::ObserverState;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

mod common;
use common::SEQUENCE_LEN;

const MASK: usize = SEQUENCE_LEN - 1;

fn estimator_case<T: RealField + Copy, const NX: usize>(c: &mut Criterion, name: &str, design: &common::Design) {
    let mut est = common::estimator::<T, NX>(design);
    let inputs = common::drive_sequence::<T>();
    // One pass to leave the start-up (first-sample) branches behind.
    for &(x_a, i_a) in &inputs {
        est.step(x_a, i_a);
    }
    assert!(
        est.state().status().is_accepted(),
        "bench must run on the accepted path"
    );
    let mut k = 0usize;
    c.bench_function(&format!("estimator_step/{name}/{}", core::any::type_name::<T>()), |b| {
        b.iter(|| {
            let (x_a, i_a) = inputs[k & MASK];
            k = k.wrapping_add(1);
            est.step(black_box(x_a), black_box(i_a))
        })
    });
    assert_eq!(est.state().rejected(), 0, "no sample may be rejected during the bench");
}

fn estimator(c: &mut Criterion) {
    let plant = common::plant_side(3);
    let full = common::full_system(3);
    estimator_case::<f64, 6>(c, "plant_side_nx6", &plant);
    estimator_case::<f32, 6>(c, "plant_side_nx6", &plant);
    estimator_case::<f64, 8>(c, "full_system_nx8", &full);
    estimator_case::<f32, 8>(c, "full_system_nx8", &full);
}

fn observer_case<T: RealField + Copy, const NX: usize>(c: &mut Criterion) {
    let design = common::plant_side(NX / 2);
    let obs = common::observer::<T, NX>(&design);
    let samples = common::observer_sequence::<T>(&design);
    let mut state = ObserverState::default();
    let mut group = c.benchmark_group(format!("observer_step/{}", core::any::type_name::<T>()));
    let mut k = 0usize;
    group.bench_function(BenchmarkId::from_parameter(NX), |b| {
        b.iter(|| {
            let (u, y) = &samples[k & MASK];
            k = k.wrapping_add(1);
            obs.step(&mut state, black_box(u), black_box(y))
        })
    });
    group.finish();
    assert!(state.pending().iter().all(|v| v.is_finite()));
}

fn observer(c: &mut Criterion) {
    observer_case::<f64, 2>(c);
    observer_case::<f64, 4>(c);
    observer_case::<f64, 6>(c);
    observer_case::<f64, 8>(c);
    observer_case::<f64, 12>(c);
    observer_case::<f32, 2>(c);
    observer_case::<f32, 4>(c);
    observer_case::<f32, 6>(c);
    observer_case::<f32, 8>(c);
    observer_case::<f32, 12>(c);
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = estimator, observer
}
criterion_main!(benches);
