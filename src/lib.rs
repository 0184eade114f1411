//! Sensorless state estimation for flexible motion systems: the action-reaction state
//! observer (ARSO) of Khalil, Nergiz and Sabanovic, as a `no_std` runtime.
//!
//! A linear motor with an encoder and a current loop drives a chain of masses joined by
//! springs and dampers that carry no sensors. Each sample, three blocks turn the encoder
//! position `x_a[k]` (m) and the commanded current `i_a[k]` (A) into estimates of every
//! state of the chain:
//!
//! 1. the disturbance observer [`Dob`] estimates the actuator velocity and the disturbance
//!    force;
//! 2. the reaction force observer [`Rfob`] removes the identified friction and parameter
//!    errors from it, leaving the force the plant exerts on the actuator;
//! 3. a [`LinearObserver`] ([`ArsoObserver`] in the estimator) uses that force as its output.
//!
//! [`EstimatorGains`] holds the three (read-only, may live in flash); [`EstimatorState`]
//! holds what changes per sample (164 B for 8 `f32` states on x86-64);
//! [`ActionReactionEstimator`] holds both.
//! The crate is generic over the float type (`f32` for firmware, `f64` on a host) and the
//! number of states (const generics on nalgebra's fixed-size matrices). It never allocates,
//! and `step` never panics: a bad sample is rejected and held, never entering the state
//! ([`Status`], [`Bounds`], [`RecoveryPolicy`]). The equations, sample by sample, are in
//! `docs/runtime.md`; their derivation in `docs/design.md`.
//!
//! # Example
//!
//! ```
//! use arso::*;
//! use nalgebra::{Matrix1, Vector1};
//!
//! // Actuator: 59 g, 6.43 N/A, sampled at 1 kHz; DOB and RFOB at 628 rad/s.
//! let dob = Dob::new(&DobParams::new(0.059, 6.43, 628.0, 1e-3, DobOrder::Second))?;
//! let rfob = Rfob::new(&RfobParams::new(628.0, 1e-3))?;
//! // A one-state observer for the example; real matrices come from a design (below).
//! let matrices = ObserverMatrices {
//!     phi: Matrix1::new(0.9),
//!     c: Matrix1::new(1.0),
//!     k: Vector1::new(0.1),
//!     ..ObserverMatrices::zeros()
//! };
//! let observer = ArsoObserver::<f64, 1>::new(&matrices, Form::Current)?;
//! let mut estimator = ActionReactionEstimator::new(EstimatorGains::new(dob, rfob, observer)?);
//!
//! // Each sample: encoder position x_a[k] (m) and the current i_a[k] (A) commanded now.
//! let x_hat = estimator.step(0.0, 0.0);
//! assert_eq!(estimator.state().status(), Status::Accepted);
//! assert!(estimator.step(f64::NAN, 0.0) == x_hat); // rejected, estimate held
//! # Ok::<(), arso::Error>(())
//! ```
//!
//! # Where the matrices come from
//!
//! The Python package `arso` (in the same repository) designs the observer (pole placement
//! in the paper's form or a Kalman-tuned one), checks observability, identifies the plant,
//! and writes a Rust file of `const` matrices with a `build()` function:
//! `arso.to_rust(design, "estimator.rs", scalar="f32")`. Include it as a module:
//!
//! ```ignore
//! mod estimator; // the generated estimator.rs
//! let mut est = estimator::build()?; // ActionReactionEstimator<f32, NX>
//! ```
//!
//! # Firmware
//!
//! Build with `default-features = false` for a `no_std` target. The repository's
//! `examples/firmware` is a `staticlib` with a C API (`arso_init`, `arso_step`, …) and a C
//! header, built for the host and for a Cortex-M4F; the C host test runs it. Gains and state
//! are plain `Copy` structs, so they can be placed in static memory.
//!
//! # Crate features
//!
//! * `std` (default): enables nalgebra's `std` feature. Without it the crate is `no_std` and
//!   uses `libm` for `exp`, `expm1`, `ln` and `sqrt` (in the constructors and
//!   [`LinearObserver::spectral_radius`]; `step` uses none of them); nothing else changes.
//! * `python`: the PyO3 bindings behind the Python package (`arso._core`). It implies `std`
//!   and is never part of a firmware build; it is the only configuration that is not
//!   `#![forbid(unsafe_code)]` (PyO3's generated code).
#![cfg_attr(not(feature = "std"), no_std)]
#![cfg_attr(not(feature = "python"), forbid(unsafe_code))]
#![warn(missing_docs)]

pub mod dob;
pub mod error;
pub mod estimator;
pub mod fault;
pub mod feedback;
pub mod observer;
pub mod rfob;

#[cfg(feature = "python")]
mod python;

pub use dob::{Dob, DobOrder, DobOutput, DobParams, DobState};
pub use error::Error;
pub use estimator::{ActionReactionEstimator, ArsoObserver, EstimatorGains, EstimatorState};
pub use fault::{Bounds, RecoveryPolicy, Status};
pub use feedback::{ControlledEstimator, StateFeedback};
pub use observer::{Form, LinearObserver, ObserverMatrices, ObserverState};
pub use rfob::{Rfob, RfobParams, RfobState};

/// nalgebra, re-exported so users build matrices with the same version.
pub use nalgebra;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
