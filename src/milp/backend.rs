//! [`MilpSynth`], the MILP backend of the CEGIS loop: its state, the record of every
//! MILP it solves, the [`Backend`] implementation and [`crate::cegis::Cegis::run_milp`].

use std::time::{Duration, Instant};

use num_traits::Signed;

use super::encoder::Encoder;
use super::{MilpError, MilpOptions, MilpStatus, Model, Solved};
use crate::cegis::{Backend, Claim, EngineCheck, Mode, Proof, Step};
use crate::dynamics::Sequence;
use crate::encode::Lin;
use crate::game::Kind;
use crate::problem::{Norm, Problem};
use crate::rational::{format_rational, Rat};
use crate::relax::Fact;
use crate::stop::EngineName;

/// The record of one MILP solved in the loop (for the certificate).
#[derive(Debug, Clone)]
pub struct Solve {
    /// `synthesis` or `verification`.
    pub step: &'static str,
    /// HiGHS' status.
    pub status: MilpStatus,
    /// The objective HiGHS reports (synthesis: the claimed cost bound).
    pub objective: Option<f64>,
    /// Binary columns.
    pub binaries: usize,
    /// Wall time.
    pub time: Duration,
    /// Synthesis: whether the exact LP over HiGHS' binaries had an optimum (its plan is
    /// the one proposed), `None` when not tried.
    pub exact_lp: Option<bool>,
}

/// How long the MILP engine tries to prove a bound with its exact relaxation.
const PROOF_BUDGET: Duration = Duration::from_secs(3);

/// The MILP backend of the CEGIS loop.
pub struct MilpSynth<'p> {
    pub(super) p: &'p Problem,
    pub(super) kind: Kind,
    pub(super) opts: MilpOptions,
    pub(super) candidates: Vec<Sequence>,
    /// Points of the l2sq tangent cuts added so far (plans).
    pub(super) cuts: Vec<Sequence>,
    /// The exact Z3 relaxation over the same candidates, for "infeasible" claims.
    pub(super) exact: crate::cegis::Synth<'p>,
    /// Every MILP solved, in order.
    pub solves: Vec<Solve>,
    counter: usize,
}

impl std::fmt::Debug for MilpSynth<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MilpSynth({} candidates)", self.candidates.len())
    }
}

impl<'p> MilpSynth<'p> {
    /// The backend for one kind; fails when big-M cannot be derived or options are bad.
    /// Its exact relaxation encodes states as the horizon calls for
    /// ([`crate::cegis::Cegis::with_states`]).
    pub fn new(p: &'p Problem, kind: Kind, opts: MilpOptions) -> Result<MilpSynth<'p>, MilpError> {
        Self::with_states(
            p,
            kind,
            opts,
            crate::encode::StateEncoding::for_horizon(p.horizon),
        )
    }

    /// [`MilpSynth::new`], its exact relaxation's states encoded as `states`.
    pub fn with_states(
        p: &'p Problem,
        kind: Kind,
        opts: MilpOptions,
        states: crate::encode::StateEncoding,
    ) -> Result<MilpSynth<'p>, MilpError> {
        if !opts.epsilon.is_positive() {
            return Err(MilpError::Option(format!(
                "--epsilon must be positive (got {})",
                format_rational(&opts.epsilon)
            )));
        }
        if let Some(m) = &opts.big_m {
            if !m.is_positive() {
                return Err(MilpError::Option(format!(
                    "--big-m must be positive (got {})",
                    format_rational(m)
                )));
            }
        }
        if let Some(d) = &opts.emit_mps {
            std::fs::create_dir_all(d)
                .map_err(|e| MilpError::Write(d.display().to_string(), e.to_string()))?;
        }
        // fail early on unbounded inputs
        let mut m = Model::new(&opts);
        let enc = Encoder::new(p);
        enc.inputs(&mut m, &p.leader_set, "leader")?;
        enc.inputs(&mut m, &p.follower_set, "follower")?;
        Ok(MilpSynth {
            p,
            kind,
            opts,
            candidates: Vec::new(),
            cuts: Vec::new(),
            exact: crate::cegis::Synth::new(p, kind, 5_000_000, states),
            solves: Vec::new(),
            counter: 0,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &MilpOptions {
        &self.opts
    }

    fn name(&mut self, step: &str) -> String {
        self.counter += 1;
        format!("{}-{:03}-{step}", self.kind.as_str(), self.counter)
    }

    /// Solves `m`, names its MPS file after `step`, and records it in [`MilpSynth::solves`].
    pub(super) fn run(
        &mut self,
        m: &Model,
        objective: &Lin,
        deadline: Option<Instant>,
        step: &'static str,
    ) -> Result<Solved, MilpError> {
        let name = self.name(step);
        let t0 = Instant::now();
        let solved = m.solve(objective, deadline, &name)?;
        self.solves.push(Solve {
            step,
            status: solved.status.clone(),
            objective: (solved.status == MilpStatus::Optimal).then_some(solved.objective),
            binaries: m.binaries(),
            time: t0.elapsed(),
            exact_lp: None,
        });
        Ok(solved)
    }
}

impl Backend for MilpSynth<'_> {
    fn engine(&self) -> EngineName {
        EngineName::Milp
    }

    fn add_fact(&mut self, f: &Fact) -> bool {
        match f {
            Fact::Candidate(c) => {
                self.exact.add_candidate(c);
                self.candidates.push(c.clone());
                true
            }
            Fact::TangentCut(plan) => {
                // the exact relaxation proves the bounds: it gets the same cuts
                crate::cegis::Backend::add_fact(&mut self.exact, f);
                self.cuts.push(plan.clone());
                true
            }
            // no moving, KKT, empty-path or response facts: its loop is point-wise
            _ => false,
        }
    }

    fn solve(&mut self, deadline: Option<Instant>) -> Step {
        match self.synthesis(deadline) {
            Ok(s) => s,
            Err(e) => Step::Unknown(e.to_string()),
        }
    }

    fn prove(&self, claim: Claim<'_>, deadline: Option<Instant>) -> Proof {
        // an MILP optimum is not a proof (docs/DESIGN.md §2); the exact Z3 relaxation over
        // the same candidates (and cuts) is one, whoever found the plan — tried for at
        // most PROOF_BUDGET, after which the bound stays HiGHS' claim
        let cap = Instant::now() + PROOF_BUDGET;
        let within = Some(deadline.map_or(cap, |d| d.min(cap)));
        match crate::cegis::Backend::prove(&self.exact, claim, within) {
            Proof::Unknown if !crate::deadline::Deadline(deadline).near() => Proof::Unsupported,
            p => p,
        }
    }

    fn mode(&self) -> Mode {
        Mode {
            refinable: self.p.cost.norm == Norm::L2sq,
            lexicographic: false,
            tracks: false,
            paths: false,
        }
    }

    fn engine_check(
        &mut self,
        plan: &Sequence,
        margin: &Rat,
        deadline: Option<Instant>,
    ) -> EngineCheck {
        match self.verification(plan, margin, deadline) {
            Ok(c) => c,
            Err(e) => EngineCheck::Unknown(e.to_string()),
        }
    }

    fn tolerance(&self, loop_tolerance: &Rat) -> Rat {
        // HiGHS' optimum is within its gap and tolerances anyway; refining the l2sq cuts
        // below 10⁻⁶ buys nothing the exact cost (which is what is reported) does not say
        loop_tolerance
            .clone()
            .max(Rat::new(1.into(), 1_000_000.into()))
    }
}

impl<'p> crate::cegis::Cegis<'p> {
    /// Runs one kind with the MILP synthesis and verification steps (HiGHS), every
    /// plan they accept judged by the exact checker; also returns every MILP solved.
    pub fn run_milp(
        &mut self,
        kind: Kind,
        opts: &MilpOptions,
    ) -> Result<(crate::cegis::Outcome, Vec<Solve>), MilpError> {
        // the kind's time counts from here: building the encoding is part of it
        let start = Instant::now();
        let backend =
            MilpSynth::with_states(self.problem(), kind, opts.clone(), self.state_encoding())?;
        let (out, b) = self.drive(kind, start, backend);
        Ok((out, b.solves))
    }

    /// [`Cegis::run_milp`] for `kinds`, sharing `limit` among them as
    /// [`Cegis::run_shared`] does.
    pub fn run_milp_shared(
        &mut self,
        kinds: &[Kind],
        opts: &MilpOptions,
        limit: Option<Duration>,
    ) -> Result<Vec<(crate::cegis::Outcome, Vec<Solve>)>, MilpError> {
        let build = |c: &crate::cegis::Cegis<'p>, kind| {
            MilpSynth::with_states(c.problem(), kind, opts.clone(), c.state_encoding())
        };
        let runs = self.drive_shared(kinds, limit, EngineName::Milp, build)?;
        Ok(runs
            .into_iter()
            .map(|(o, b)| (o, b.map(|b| b.solves).unwrap_or_default()))
            .collect())
    }
}
