//! # stackstl
//!
//! Exact Stackelberg Signal Temporal Logic (STL) control synthesis with uncontrollable
//! agents: a leader commits to an input sequence, a rational follower answers with any
//! sequence meeting its own STL task (or a fallback when none exists), and the leader's
//! task must hold under every such best response. All numbers are exact rationals.
//!
//! Pipeline, one module per stage, data flowing one way:
//! [`rational`] → [`problem`] → [`stl`] → [`dynamics`] → (encoders, engines) → reports.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod diag;
pub mod rational;
pub mod stl;
