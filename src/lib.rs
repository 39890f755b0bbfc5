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
// Errors carry a located, rendered diagnostic; they are built once on a cold path, so their
// size does not matter and boxing them would only add noise.
#![allow(clippy::result_large_err)]

pub mod cegis;
pub mod certificate;
pub mod diag;
pub mod dynamics;
pub mod encode;
pub mod game;
pub mod io;
pub mod problem;
pub mod rational;
pub mod report;
pub mod stl;
pub mod verify;
