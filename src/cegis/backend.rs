//! The synthesis backend trait (docs/CONVENTIONS.md §8) and the Z3 relaxation's
//! implementation of it; the MILP backend is `milp/backend.rs`.

use super::*;

/// The answer of a synthesis step.
pub(crate) enum Step {
    /// A plan of the relaxation, its margin and objective value (the engine's bound).
    Plan {
        plan: Sequence,
        margin: Rat,
        bound: Rat,
    },
    /// The relaxation is infeasible (proven by Z3).
    Infeasible,
    /// No answer.
    Unknown(String),
    /// The engine says infeasible, the exact relaxation disagrees.
    Disputed(String),
}

/// An engine's own verification step, run before the exact checker.
pub(crate) enum EngineCheck {
    /// None: the exact checker is the verification step (the Z3 engine).
    Exact,
    /// The engine found no counterexample (a claim the exact checker then judges).
    Valid,
    /// The engine's counterexample.
    Counterexample(Sequence),
    /// No answer.
    Unknown(String),
}

/// The answer to "prove this bound".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Proof {
    Proven,
    Refuted,
    Unknown,
    /// Not proven within the engine's proof budget (the MILP engine's exact relaxation):
    /// the bound stays the engine's claim.
    Unsupported,
}

/// A claim about the relaxation that a backend is asked to prove (by UNSAT).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Claim<'a> {
    /// UNSAT(relaxation ∧ objective < bound): every plan of the kind costs at least this.
    CostAtLeast(&'a Rat),
    /// UNSAT(relaxation ∧ r > margin): no plan of the kind has a larger margin.
    MarginAtMost(&'a Rat),
}

/// Where the last step's objective tends when its model does not attain it: an open
/// infimum or supremum (a strict atom of the relaxation), whose model stops short of it
/// by a finite amount. Only a candidate: a claim of it is proven like any other.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Limit {
    /// The step's bound at the limit.
    pub bound: Rat,
    /// Its margin (a margin-first step's supremum; the model's margin otherwise).
    pub margin: Rat,
}

/// Where a backend's relaxation stands now (the loop asks before it acts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Mode {
    /// Only the effort approximation separates bound and value: a
    /// [`Fact::TangentCut`] at the plan tightens it.
    pub refinable: bool,
    /// The steps are margin-first (the bound is then `−w_r·r`).
    pub lexicographic: bool,
    /// The backend takes [`Fact::Moving`] now (else the loop does not compute them).
    pub tracks: bool,
    /// The backend takes the antagonistic paths' facts, [`Fact::EmptyPath`] and
    /// [`Fact::Response`] (else the loop does not compute them).
    pub paths: bool,
}

/// A synthesis backend of the CEGIS loop (docs/CONVENTIONS.md §8): the loop is written
/// once. Five methods make a backend: a relaxation that takes facts, solves, proves
/// claims about itself and says its mode. The rest are abilities a backend may have
/// (each default is its absence): its own verification step, a least-effort polish, a
/// rebuild, the robust step's plans, the end-game's KKT candidate, a looser tolerance.
pub(crate) trait Backend: Sized {
    /// The certificate's engine name.
    fn engine(&self) -> EngineName;
    /// Adds a fact of the loop's one list ([`Outcome::facts`]; after a rebuild, the
    /// same list replayed by this same code): `false` where the backend does not take
    /// its kind (the fact is then not part of the relaxation, nor of its proof).
    fn add_fact(&mut self, f: &Fact) -> bool;
    /// One synthesis step.
    fn solve(&mut self, deadline: Option<Instant>) -> Step;
    /// Proves a claim about the relaxation.
    fn prove(&self, claim: Claim<'_>, deadline: Option<Instant>) -> Proof;
    /// Proves a claim about the relaxation that the loop's `facts` make, in a context of
    /// its own: the backend's own context, and so its later search, stays as it was
    /// (default: unsupported).
    fn prove_isolated(
        &self,
        _claim: Claim<'_>,
        _facts: &[Fact],
        _deadline: Option<Instant>,
    ) -> Proof {
        Proof::Unsupported
    }
    /// The relaxation's mode now.
    fn mode(&self) -> Mode;
    /// The last step's limit, when the step's optimizer reports one its model does not
    /// attain (default: none).
    fn limit(&self) -> Option<Limit> {
        None
    }
    /// A plan nearer the last step's open limit than the step's own (default: none).
    fn approach(&self, _deadline: Option<Instant>) -> Option<Sequence> {
        None
    }

    /// The engine's own verification step, run before the exact checker (default: none,
    /// the exact checker is the verification step).
    fn engine_check(&mut self, _plan: &Sequence, _margin: &Rat, _: Option<Instant>) -> EngineCheck {
        EngineCheck::Exact
    }
    /// The least-effort plan of the last step's cell at the margin (lexicographic steps).
    fn polish(&self, _margin: &Rat, _deadline: Option<Instant>) -> Option<Sequence> {
        None
    }
    /// A fresh backend (non-incremental runs), if rebuilding means anything.
    fn rebuilt(&self) -> Option<Self> {
        None
    }
    /// A plan from a restriction of the problem (a sufficient condition, so never a
    /// bound), judged by the exact checker: the first try ([`Attempt`]), or the full
    /// optimization within a given budget.
    fn restricted(
        &mut self,
        _seeds: &[(Sequence, Rat)],
        _deadline: Option<Instant>,
        _attempt: Attempt,
    ) -> Restricted {
        Restricted::Nothing
    }
    /// Adds the KKT candidate of a worst response ([`Synth::add_kkt`]), which this method
    /// chooses, unless its block would have more than `max_rows` rows: the fact added,
    /// `None` when nothing was.
    fn add_kkt(
        &mut self,
        _plan: &Sequence,
        _response: &Sequence,
        _robustness: &Rat,
        _max_rows: Option<usize>,
    ) -> Option<Fact> {
        None
    }
    /// How close value and bound must be to stop refining (given the loop's own).
    fn tolerance(&self, loop_tolerance: &Rat) -> Rat {
        loop_tolerance.clone()
    }
}

impl Backend for Synth<'_> {
    fn engine(&self) -> EngineName {
        EngineName::Cegis
    }
    fn add_fact(&mut self, f: &Fact) -> bool {
        match f {
            Fact::Candidate(c) => {
                Synth::add_candidate(self, c);
                true
            }
            Fact::TangentCut(plan) => {
                Synth::refine_effort(self, plan);
                true
            }
            Fact::Moving { .. } => match super::driver::tracking_of(f) {
                Some(tr) => {
                    Synth::add_tracking(self, &tr);
                    true
                }
                None => false,
            },
            Fact::EmptyPath(rows) => Synth::add_empty_path(self, rows),
            Fact::Response(map) => Synth::add_response(self, map),
            Fact::Kkt { .. } => false,
        }
    }
    fn solve(&mut self, deadline: Option<Instant>) -> Step {
        Synth::solve(self, deadline)
    }
    fn prove(&self, claim: Claim<'_>, deadline: Option<Instant>) -> Proof {
        proof(match claim {
            Claim::CostAtLeast(b) => Synth::prove_bound(self, b, deadline),
            Claim::MarginAtMost(m) => Synth::prove_margin(self, m, deadline),
        })
    }
    fn prove_isolated(&self, claim: Claim<'_>, facts: &[Fact], deadline: Option<Instant>) -> Proof {
        let (p, kind, rlimit) = (self.p, self.kind, self.rlimit);
        let states = self.enc.state_encoding();
        z3::with_z3_config(&z3::Config::new(), move || {
            crate::interrupt::watching(|| {
                let mut s = Synth::new(p, kind, rlimit, states);
                for f in facts {
                    Backend::add_fact(&mut s, f);
                }
                Backend::prove(&s, claim, deadline)
            })
        })
    }
    fn mode(&self) -> Mode {
        Mode {
            refinable: self.combined && !self.squares.is_empty(),
            lexicographic: !self.combined,
            tracks: self.kind == Kind::Cooperative && self.order != Order::Untracked,
            paths: self.kind == Kind::Antagonistic,
        }
    }
    fn polish(&self, margin: &Rat, deadline: Option<Instant>) -> Option<Sequence> {
        Synth::polish(self, margin, deadline)
    }
    fn limit(&self) -> Option<Limit> {
        Synth::limit(self)
    }
    fn approach(&self, deadline: Option<Instant>) -> Option<Sequence> {
        Synth::approach(self, deadline)
    }
    fn rebuilt(&self) -> Option<Self> {
        let mut fresh = Synth::new(self.p, self.kind, self.rlimit, self.enc.state_encoding());
        fresh.budgets = self.budgets;
        if self.order == Order::Untracked {
            // the way it was given up stays given up (`--no-incremental` measures the
            // rebuild, not the budget)
            fresh.untrack();
        }
        Some(fresh)
    }
    fn restricted(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        attempt: Attempt,
    ) -> Restricted {
        let (budget, local) = match attempt {
            Attempt::First { local } => (self.robust_budget(), local),
            Attempt::Full(b) => (b, false),
        };
        if local {
            // past the LP budget, the skeleton's atoms only, and the full step later
            match self.expanded(seeds, deadline, Some(budget), true) {
                Err(OutOfBudget) => return Restricted::OutOfBudget(budget),
                Ok(None) => return Restricted::Nothing,
                Ok(Some((rc, skeleton))) => {
                    let seed = &seeds[0].0;
                    let found = self.isolated(&rc, |s, rc| {
                        s.robust_local(rc, seed, deadline, budget.rlimit)
                    });
                    match (found, skeleton) {
                        (Some((plan, _)), false) => {
                            return Restricted::Plan(plan, Then::Full(budget))
                        }
                        (Some((plan, _)), true) => {
                            return Restricted::Plan(plan, Then::Later(budget))
                        }
                        (None, true) => return Restricted::OutOfBudget(budget),
                        // the full optimization at once, on the cached bounds
                        (None, false) => {}
                    }
                }
            }
        }
        match self.robust(seeds, deadline, Some(budget)) {
            Ok(Some((plan, _))) => Restricted::Plan(plan, Then::Done),
            Ok(None) => Restricted::Nothing,
            Err(OutOfBudget) => Restricted::OutOfBudget(budget),
        }
    }
    fn add_kkt(
        &mut self,
        plan: &Sequence,
        response: &Sequence,
        robustness: &Rat,
        max_rows: Option<usize>,
    ) -> Option<Fact> {
        Synth::add_kkt(self, plan, response, robustness, max_rows)
    }
}

pub(super) fn proof(o: Option<bool>) -> Proof {
    match o {
        Some(true) => Proof::Proven,
        Some(false) => Proof::Refuted,
        None => Proof::Unknown,
    }
}
