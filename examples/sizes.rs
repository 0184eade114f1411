//! Prints the memory footprint of the estimator types (`make sizes`).
//!
//! The firmware case is `f32` with 8 states (actuator + 3 masses, full system): the gains
//! may live in flash, the state is the RAM that changes every sample.

use arso::nalgebra::RealField;
use arso::{ActionReactionEstimator, EstimatorGains, EstimatorState};
use core::mem::{align_of, size_of};

fn report<T: RealField + Copy, const NX: usize>() {
    let scalar = core::any::type_name::<T>();
    println!("{scalar}, NX = {NX}:");
    println!(
        "  EstimatorGains          {:5} bytes (align {})",
        size_of::<EstimatorGains<T, NX>>(),
        align_of::<EstimatorGains<T, NX>>()
    );
    println!(
        "  EstimatorState          {:5} bytes (align {})",
        size_of::<EstimatorState<T, NX>>(),
        align_of::<EstimatorState<T, NX>>()
    );
    println!(
        "  ActionReactionEstimator {:5} bytes (align {})",
        size_of::<ActionReactionEstimator<T, NX>>(),
        align_of::<ActionReactionEstimator<T, NX>>()
    );
}

fn main() {
    report::<f32, 8>();
    report::<f32, 6>();
    report::<f64, 8>();
    report::<f64, 6>();
}
