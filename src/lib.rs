#![doc = include_str!("../README.md")]
#![cfg_attr(not(feature = "std"), no_std)]
#![cfg_attr(not(feature = "python"), forbid(unsafe_code))]
#![warn(missing_docs)]

pub mod dob;
pub mod error;
pub mod estimator;
pub mod fault;
pub mod observer;
pub mod rfob;

#[cfg(feature = "python")]
mod python;

pub use dob::{Dob, DobOrder, DobOutput, DobParams, DobState};
pub use error::Error;
pub use estimator::{ActionReactionEstimator, ArsoObserver, EstimatorGains, EstimatorState};
pub use fault::{Bounds, RecoveryPolicy, Status};
pub use observer::{Form, LinearObserver, ObserverMatrices, ObserverState};
pub use rfob::{Rfob, RfobParams, RfobState};

/// nalgebra, re-exported so users build matrices with the same version.
pub use nalgebra;
