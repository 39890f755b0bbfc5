//! # stackstl
//!
//! Exact Stackelberg Signal Temporal Logic (STL) control synthesis with uncontrollable
//! agents: a leader commits to an input sequence, a rational follower answers with any
//! sequence meeting its own STL task (or a fallback when none exists), and the leader's
//! task must hold under every such best response. All numbers are exact rationals.
//!
//! Pipeline, one module per stage, data flowing one way. The layers, lowest first; a
//! module imports only from its own layer's lower rows (`tests/layering.rs` reads
//! `src/` and fails on any `crate::` import that points up):
//!
//! | layer | modules | what |
//! |---|---|---|
//! | 1 | rational, diag, interrupt, deadline, stop, z3opt | exact numbers, located diagnostics, SIGINT, time limits, why a run stopped |
//! | 2 | stl | syntax, parser, exact semantics |
//! | 3 | problem | file → validated [`problem::Problem`] |
//! | 4 | dynamics | exact simulation, affine maps |
//! | 5 | relax, robust, io | relaxation facts as data, Lagrangian bounds, plans and traces |
//! | 6 | encode | STL and dynamics → Z3 terms |
//! | 7 | game | the Stackelberg semantics and the exact checker |
//! | 8 | cvc5, external | the second solver and the qe portfolio's (cvc5 from PyPI, Yices), run as processes |
//! | 9 | cegis, portfolio | the CEGIS loop, its backend trait and the Z3 relaxation; one query raced across Z3 and the external solvers |
//! | 10 | milp, qe | the MILP backend, the exists-forall engine |
//! | 11 | synth | the library entry: one problem, one engine, the asked kinds |
//! | 12 | certificate | the JSON documents |
//! | 13 | verify, mpc | the independent re-check; the closed loop (a certified commitment per step) |
//! | 14 | report, plot, bench, why | what users read and measure; why there is no plan (modified problems re-run) |
//! | 15 | sweep | parameter synthesis: bisection over a placeholder |
//!
//! ```
//! use stackstl::game::{CheckOptions, Checker, Verdict};
//! use stackstl::problem::Problem;
//! use stackstl::rational::{format_rational, int};
//!
//! // x[t+1] = x[t] + uL[t] + uF[t]: the follower wants x[2] >= 2, the leader x[2] >= 1.
//! let toml = r#"
//! name = "doc"
//! horizon = 2
//! [system]
//! state = ["x"]
//! leader_inputs = ["uL"]
//! follower_inputs = ["uF"]
//! A = [[1]]
//! B_leader = [[1]]
//! B_follower = [[1]]
//! initial = [0]
//! [bounds]
//! state = { x = [-10, 10] }
//! leader = { uL = [-1, 1] }
//! follower = { uF = [-1, 1] }
//! [leader]
//! spec = "F[2,2] x >= 1"
//! [follower]
//! spec = "F[2,2] x >= 2"
//! "#;
//! let p = Problem::from_toml("doc.toml", toml).unwrap();
//! let plan = vec![vec![int(0)], vec![int(0)]];
//! let r = Checker::new(&p).check(&plan, &CheckOptions::default()).unwrap();
//! assert_eq!(r.verdict, Verdict::Cooperative);
//! // every successful response ends at x[2] >= 2; the worst one at exactly 2
//! let w = r.worst_case.unwrap();
//! assert_eq!(format_rational(&w.leader_robustness), "1");
//! ```
#![deny(missing_docs)]
// `unsafe` only for HiGHS' C API, allowed where it is called: its MPS writer and version
// (`milp/mps.rs`) and its interrupt callback (`milp/callback.rs`).
#![deny(unsafe_code)]
// Errors carry a located, rendered diagnostic; they are built once on a cold path, so their
// size does not matter and boxing them would only add noise.
#![allow(clippy::result_large_err)]

// The public API: the pipeline's stages, each module re-exporting what its users need
// (the way `stl` does). The internals below are private: the time-limit arithmetic, the
// Z3 encoding, the relaxation's facts and the Lagrangian bounds; what of them appears in a
// public type is re-exported where it appears (`game::StateEncoding`, `cegis::Fact`).
pub mod bench;
pub mod cegis;
pub mod certificate;
pub mod cvc5;
pub mod diag;
pub mod dynamics;
pub mod external;
pub mod game;
pub mod interrupt;
pub mod io;
pub mod milp;
pub mod mpc;
pub mod plot;
pub mod portfolio;
pub mod problem;
pub mod qe;
pub mod rational;
pub mod report;
pub mod stl;
pub mod stop;
pub mod sweep;
pub mod synth;
pub mod verify;
pub mod why;
pub mod z3opt;

mod deadline;
mod encode;
mod relax;
mod robust;

/// The README's code blocks, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The guide's code blocks, compiled and run as doctests (its "Library" example).
#[cfg(doctest)]
#[doc = include_str!("../docs/GUIDE.md")]
pub struct GuideDoctests;
