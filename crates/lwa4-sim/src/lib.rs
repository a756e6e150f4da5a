//! # lwa4-sim: closed-loop simulation of the thesis experiments
//!
//! Work in progress (issue 4): the recorded [`series::Series`] type is defined first so
//! outputs can be written against it.

#![warn(missing_docs)]

pub mod aba;
pub mod error;
pub mod integrator;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod record;
pub mod reproduce;
pub mod run;
pub mod scenario;
pub mod series;

pub use error::{Result, SimError};
pub use metrics::Metrics;
pub use output::{SaveOptions, Saved, save};
pub use run::{RunResult, Simulation, run, run_with_progress};
pub use scenario::{BUILTIN, ControlMode, IntegratorKind, RobotSpec, Scenario, SimSpec};
