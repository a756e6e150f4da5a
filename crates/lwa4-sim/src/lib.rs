//! # lwa4-sim: closed-loop simulation of the thesis experiments
//!
//! Work in progress (issue 4): the recorded [`series::Series`] type is defined first so
//! outputs can be written against it.

#![warn(missing_docs)]

pub mod record;
pub mod series;
