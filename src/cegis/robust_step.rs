//! The robust step: a plan proposer whose plans are judged like any other (a restriction
//! of the problem, never a bound), its budgets, and its local search.

use super::*;

/// `max x_objective` subject to `e ≥ LOCAL_SLACK` for every row (`e ≥ 0` / `e > 0` rows
/// alike; with `strict_only`, `e ≥ 0` for the non-strict ones), over variables `0..n`
/// (free), by HiGHS: the values, `None` unless optimal. Floating point only proposes
/// here: the plan read from it is judged by the exact checker.
pub(super) fn lp_max(
    rows: &[(Lin, bool)],
    equations: &[Lin],
    n: usize,
    objective: usize,
    deadline: Option<Instant>,
    strict_only: bool,
) -> Option<Vec<f64>> {
    let f = crate::rational::to_f64;
    let mut pb = highs::RowProblem::default();
    let cols: Vec<highs::Col> = (0..n)
        .map(|v| {
            let cost = if v == objective { 1.0 } else { 0.0 };
            pb.add_column(cost, f64::NEG_INFINITY..=f64::INFINITY)
        })
        .collect();
    for (e, strict) in rows {
        let coefs: Vec<(highs::Col, f64)> = e.terms.iter().map(|(v, c)| (cols[*v], f(c))).collect();
        let slack = if *strict || !strict_only {
            LOCAL_SLACK
        } else {
            0.0
        };
        pb.add_row((slack - f(&e.constant))..=f64::INFINITY, &coefs);
    }
    // the dynamics' equalities (state variables), exact: `e = 0`
    for e in equations {
        let coefs: Vec<(highs::Col, f64)> = e.terms.iter().map(|(v, c)| (cols[*v], f(c))).collect();
        let k = -f(&e.constant);
        pb.add_row(k..=k, &coefs);
    }
    let mut model = highs::Model::try_new(pb).ok()?;
    model.make_quiet();
    model.set_sense(highs::Sense::Maximise);
    model.try_set_option("threads", 1).ok()?;
    if let Some(left) = Deadline(deadline).highs_seconds() {
        model.try_set_option("time_limit", left).ok()?;
    }
    let solved = model.try_solve().ok()?;
    if solved.status() != highs::HighsModelStatus::Optimal {
        return None;
    }
    Some(solved.get_solution().columns().to_vec())
}

/// The robust step's first budget, relative to the margin step before it (Z3 resource
/// units), with a floor. Measured: case 1 needs 0.8× (2.3·10⁶ units), horizon 50 0.3×
/// (2.5·10⁷); horizon 100 more than 25× (1.9·10⁸ in 220 s without an answer). Past
/// it the step waits for a certified plan ([`RobustStep::Deferred`]).
pub(super) const ROBUST_BUDGET_FACTOR: u64 = 2;

pub(super) const ROBUST_BUDGET_FLOOR: u64 = 10_000_000;

/// Most Lagrangian LPs (binding atoms × follower paths) the robust step's first try
/// builds: case 1 needs 180, horizon 50 836, horizon 100 4,368 (about 40 s of LPs).
pub(super) const EXPANSION_BUDGET: usize = 2_000;

/// Most threads for the robust step's Lagrangian LPs (HiGHS, one model each).
pub(super) const LP_WORKERS: usize = 4;

/// The robust step's local search ([`Synth::robust_local`]): its LP's rows hold with
/// this slack (so its floating-point answer, rounded to the 2^-`LOCAL_GRID` grid, stays
/// inside them: at h100 a row sums about 10³ inputs' coefficients).
pub(super) const LOCAL_SLACK: f64 = 1e-6;

pub(super) const LOCAL_GRID: u32 = 36;

/// The budgets of the margin step's first order and of the robust step's first try.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Budgets {
    /// [`MARGIN_BUDGET`].
    pub(crate) margin: u32,
    /// [`EXPANSION_BUDGET`].
    pub(crate) expansion: usize,
    /// [`ROBUST_BUDGET_FACTOR`].
    pub(crate) robust_factor: u64,
    /// [`ROBUST_BUDGET_FLOOR`].
    pub(crate) robust_floor: u64,
}

impl Budgets {
    pub(crate) const DEFAULT: Budgets = Budgets {
        margin: MARGIN_BUDGET,
        expansion: EXPANSION_BUDGET,
        robust_factor: ROBUST_BUDGET_FACTOR,
        robust_floor: ROBUST_BUDGET_FLOOR,
    };
}

/// The robust step's budget: Z3 resource units for its optimization, and its LPs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RobustBudget {
    pub(super) rlimit: u32,
    pub(super) lps: usize,
}

impl RobustBudget {
    /// Twice this budget; `None` once it cannot grow (a retry would repeat a try).
    pub(super) fn doubled(self) -> Option<RobustBudget> {
        let next = RobustBudget {
            rlimit: self.rlimit.saturating_mul(2),
            lps: self.lps.saturating_mul(2),
        };
        (next != self).then_some(next)
    }
}

/// The robust step's resource budget ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct OutOfBudget;

/// What is left of the robust step after a plan ([`Restricted::Plan`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Then {
    /// Nothing.
    Done,
    /// The full optimization within this budget, right after the plan is checked and
    /// kept (the plan was the local search's).
    Full(RobustBudget),
    /// The full expansion ran out of this budget (the local search's plan was made on
    /// the skeleton's bounds): as [`Restricted::OutOfBudget`].
    Later(RobustBudget),
}

/// Which try of the robust step [`Backend::restricted`] makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Attempt {
    /// The first: the expansion within the first budget, then (with `local`) the local
    /// search ([`Synth::robust_local`]) and, after its plan is checked, the full
    /// optimization within the same budget; without `local`, or when it finds nothing,
    /// the full optimization at once. With `local`, an expansion past the LP budget is
    /// made for the leader spec's skeleton at the seed only ([`robust::skeleton`]), for
    /// the local search, and the full step waits as after running out of its budget.
    First { local: bool },
    /// The full optimization within this budget (the expansion is cached).
    Full(RobustBudget),
}

/// What [`Backend::restricted`] gives.
pub(crate) enum Restricted {
    /// A plan, and what is left of the step.
    Plan(Sequence, Then),
    Nothing,
    /// Out of this budget.
    OutOfBudget(RobustBudget),
}

/// Where the run is with the robust step.
pub(super) enum RobustStep {
    Pending,
    /// The full optimization at this seed, within this budget (twice the one that ran
    /// out), on the next iteration with a certified plan; doubled again each time, until
    /// the budget cannot grow.
    Deferred((Sequence, Rat), RobustBudget),
    Done,
}

impl RobustStep {
    /// After the full step ran out of `used` at `seed`: again at twice the budget, until
    /// it cannot grow.
    pub(super) fn after(seed: (Sequence, Rat), used: RobustBudget) -> RobustStep {
        used.doubled()
            .map_or(RobustStep::Done, |next| RobustStep::Deferred(seed, next))
    }
}

/// The robust step's seeds and the multipliers expanded at them.
pub(super) type RobustCache = (Vec<(Sequence, Rat)>, std::rc::Rc<robust::Tightening>);
impl<'p> Synth<'p> {
    /// The robust step, a *restriction* (never a bound): the best plan whose leader spec
    /// holds, atoms tightened by the follower's worst influence over `U_F`
    /// ([`Margin::Robust`]), on the play of every follower sequence in `U_F`, with (for
    /// the cooperative kind) a witness that succeeds. One quantifier-free optimization;
    /// its plan is judged by the exact checker like any other. `None` for the
    /// antagonistic kind or when infeasible; `Err` when the budget runs out.
    pub(crate) fn robust(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        match self.expanded(seeds, deadline, budget, false)? {
            Some((rc, _)) => self.robust_solve(&rc, deadline, budget),
            None => Ok(None),
        }
    }

    /// Runs `f` on a fresh encoding of the problem in a fresh Z3 context: the robust
    /// step's local search. Z3's search depends on everything its context holds: with
    /// the local search's terms in the loop's context, the full optimization after it
    /// took from 14 s to past 45 s at h50. Isolated, the local search leaves the loop's
    /// context as it was, and depends on the problem, the bounds and the seed alone.
    pub(super) fn isolated<R: Send + Sync>(
        &self,
        tight: &robust::Tightening,
        f: impl FnOnce(&mut Synth<'_>, &std::rc::Rc<robust::Tightening>) -> R + Send + Sync,
    ) -> R {
        let (p, kind, rlimit) = (self.p, self.kind, self.rlimit);
        let states = self.enc.state_encoding();
        z3::with_z3_config(&z3::Config::new(), move || {
            crate::interrupt::watching(|| {
                let mut s = Synth::new(p, kind, rlimit, states);
                let rc = std::rc::Rc::new(tight.clone());
                f(&mut s, &rc)
            })
        })
    }

    /// The robust step's bounds at the seeds (cached for a retry at the same seeds), and
    /// whether they are the skeleton's only: `None` for the antagonistic kind or past the
    /// deadline. With `skeleton`, an expansion past the budget's LPs is made for the
    /// binding atoms of the leader spec's skeleton at each seed ([`robust::skeleton`];
    /// not cached), if those fit.
    pub(super) fn expanded(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
        skeleton: bool,
    ) -> Result<Option<(std::rc::Rc<robust::Tightening>, bool)>, OutOfBudget> {
        let p = self.p;
        if self.kind == Kind::Antagonistic {
            return Ok(None);
        }
        if let Some((at, rc)) = &self.robust_cache {
            if at.as_slice() == seeds {
                return Ok(Some((rc.clone(), false)));
            }
        }
        // The reach bounds, and (cooperative, finite-box U_F) Lagrangian bounds with
        // multipliers from the LP duals at the seeds (the relaxation's plans).
        let lagrangian = self.kind == Kind::Cooperative && robust::supported(&p.follower_set);
        let paths = robust::Paths::new(p);
        let maps = crate::dynamics::AffineMaps::new(p);
        let mut atoms = Vec::new();
        robust::occurrences(p.leader.nnf.core(), 0, &mut atoms);
        let mut tight = robust::Tightening::new(paths.paths.len());
        let mut on_skeleton = false;
        let binding = |at: &robust::AtPlan, r: &Rat| binding_atoms(p, &maps, &atoms, at, r);
        if lagrangian {
            let mut points: Vec<_> = seeds
                .iter()
                .map(|(seed, r)| {
                    let at = robust::AtPlan::new(p, &maps, seed);
                    let b = binding(&at, r);
                    (seed, at, b)
                })
                .collect();
            if let Some(budget) = &budget {
                // Within a budget, the expansion's size too: its LPs, one per binding
                // atom and path ([`EXPANSION_BUDGET`]).
                let lps = |points: &[(_, robust::AtPlan, Vec<(usize, _, _)>)]| {
                    points.iter().map(|(_, _, b)| b.len()).sum::<usize>() * paths.paths.len()
                };
                if lps(&points) > budget.lps && skeleton {
                    for (_, at, b) in &mut points {
                        let mut keep = Vec::new();
                        robust::skeleton(p.leader.nnf.core(), at.states(), 0, &mut keep);
                        // (looked up by reference: no atom cloned per lookup)
                        let keep: std::collections::HashSet<(usize, &crate::stl::Affine)> =
                            keep.iter().map(|(t, mu)| (*t, mu)).collect();
                        b.retain(|(t, mu, _)| keep.contains(&(*t, *mu)));
                    }
                    on_skeleton = true;
                }
                if lps(&points) > budget.lps {
                    return Err(OutOfBudget);
                }
            }
            for (seed, at, b) in points {
                expand(p, &maps, &paths, &mut tight, seed, at, &b, deadline);
            }
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(None);
        }
        let rc = std::rc::Rc::new(tight);
        if !on_skeleton {
            self.robust_cache = Some((seeds.to_vec(), rc.clone()));
        }
        Ok(Some((rc, on_skeleton)))
    }

    /// The robust step's optimization and its effort polish. One optimization:
    /// refinement rounds (expanding at this step's plan, re-solving) gained nothing on
    /// case 1, h50 or the pursuit and cost their time (DECISIONS "Robust step", tried
    /// and not kept).
    pub(super) fn robust_solve(
        &mut self,
        rc: &std::rc::Rc<robust::Tightening>,
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        let p = self.p;
        let rlimit = budget.map(|b| b.rlimit);
        let Some((mut plan, r)) = self.robust_step(rc, None, deadline, rlimit)? else {
            return Ok(None);
        };
        if !self.effort.terms.is_empty() && !p.cost.effort_weight.is_zero() {
            if let Ok(Some((polished, _))) = self.robust_step(rc, Some(&r), deadline, None) {
                plan = polished;
            }
        }
        Ok(Some((plan, r)))
    }

    /// The robust step's first budget: [`ROBUST_BUDGET_FACTOR`] times the last margin
    /// step's resources (at least [`ROBUST_BUDGET_FLOOR`]; the floor alone when the
    /// combined objective answered, since only the margin step is measured) and
    /// [`EXPANSION_BUDGET`] LPs.
    pub(super) fn robust_budget(&self) -> RobustBudget {
        let rlimit = self
            .margin_usage
            .saturating_mul(self.budgets.robust_factor)
            .max(self.budgets.robust_floor);
        RobustBudget {
            rlimit: rlimit.try_into().unwrap_or(u32::MAX),
            lps: self.budgets.expansion,
        }
    }

    /// The robust restriction's facts: `uL ∈ U_L`, the fallback play, the cap, the leader
    /// spec on the nominal play with every atom robust at margin `r` (and, with `strict`,
    /// at margin 0 with the atoms' own strictness: implied when `r > 0`), and for the
    /// cooperative kind a fresh witness that succeeds.
    pub(super) fn robust_facts(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        strict: bool,
        witness: &str,
    ) -> Vec<Bool> {
        let p = self.p;
        let nominal = self.nominal.clone();
        let rlin = Lin::var(self.r);
        let mut facts = self.common.clone();
        facts.extend(self.cap.iter().cloned());
        facts.extend(nominal.facts.iter().cloned());
        let t = Some(tight.clone());
        if strict {
            facts.push(self.enc.formula(
                &nominal,
                &p.leader.nnf,
                0,
                &Margin::Robust(None, t.clone()),
            ));
        }
        facts.push(
            self.enc
                .formula(&nominal, &p.leader.nnf, 0, &Margin::Robust(Some(rlin), t)),
        );
        if self.kind == Kind::Cooperative {
            let w = self.enc.fresh_follower(witness);
            let play = self.enc.play(self.ul.clone(), w.clone());
            facts.extend(play.facts.iter().cloned());
            facts.push(self.enc.inputs_in(&p.follower_set, &w));
            facts.push(self.enc.admissible(&play));
            facts.push(self.enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        }
        facts
    }

    /// The robust restriction by local search from a seed plan, without a disjunction
    /// for Z3 to search: the seed's best margin (its plan fixed, Z3), an implicant of the
    /// restriction at that model ([`crate::encode::implicant`]: every conjunct, one
    /// disjunct per disjunction, the one with the most slack), and one LP over it,
    /// `max r` ([`lp_max`], HiGHS). Any point of the implicant's polyhedron satisfies the
    /// restriction; the LP's floating-point optimum, with every row held at a slack and
    /// rounded to a fine grid, is only a proposal: the loop judges the plan exactly.
    /// Z3's own `max r` over the same implicant took 2 s at h50 and ran out of its budget
    /// (37 s) at h100; more rounds (re-choosing the disjuncts at the LP's optimum) gained
    /// nothing on case 1 or h50. No effort polish: the full optimization that follows
    /// ([`Attempt::First`]) polishes its own plan. `None` when the seed gives no model,
    /// some literal is not a linear comparison, the LP has no optimum, or the margin is
    /// not positive (the margin-0 facts with the atoms' own strictness are left out:
    /// `r > 0` implies them).
    pub(super) fn robust_local(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        seed: &Sequence,
        deadline: Option<Instant>,
        rlimit: u32,
    ) -> Option<(Sequence, Rat)> {
        let facts = self.robust_facts(tight, false, "lw");
        let f = conjunction(facts.clone());
        let o = crate::z3opt::optimizer();
        o.set_params(&Self::params(deadline, Some(rlimit)));
        for x in &facts {
            o.assert(x);
        }
        for (row, vals) in self.ul.iter().zip(seed) {
            for (i, v) in row.iter().zip(vals) {
                if let Input::Var(x) = i {
                    // x = v, as x − v ≥ 0 and v − x ≥ 0
                    let mut e = Lin::var(*x);
                    e.constant -= v;
                    o.assert(self.enc.compare(&e, false));
                    let mut neg = Lin::constant(v.clone());
                    neg.add_scaled(&Lin::var(*x), &-Rat::one());
                    o.assert(self.enc.compare(&neg, false));
                }
            }
        }
        o.maximize(&self.enc.term(&Lin::var(self.r)));
        if o.check(&[]) != SatResult::Sat {
            return None;
        }
        let model = o.get_model()?;
        // (with state variables, the implicant's dynamics equalities are the LP's equality
        // rows)
        let mut lits = Vec::new();
        let mut eqs = Vec::new();
        for b in crate::encode::implicant(&f, &model) {
            match self.enc.equation(&b) {
                Some(e) => eqs.push(e),
                None => lits.push(b),
            }
        }
        let rows = self.enc.linear_rows(&lits)?;
        let n = self.enc.var_count();
        // every row at the slack; if that is empty (an equality among the rows, e.g. a
        // box of zero width), the strict rows only
        let values = lp_max(&rows, &eqs, n, self.r, deadline, false)
            .or_else(|| lp_max(&rows, &eqs, n, self.r, deadline, true))?;
        let grid = Rat::from_integer(num_bigint::BigInt::from(1u64 << LOCAL_GRID));
        let read = |v: usize| {
            let x = crate::rational::rational_from_f64(
                (values[v] * 2f64.powi(LOCAL_GRID as i32)).round(),
            )?;
            Some(x / &grid)
        };
        let plan: Option<Sequence> = self
            .ul
            .iter()
            .map(|row| {
                row.iter()
                    .map(|i| match i {
                        Input::Known(k) => Some(k.clone()),
                        Input::Var(v) => read(*v),
                    })
                    .collect()
            })
            .collect();
        let r = read(self.r)?;
        plan.filter(|_| r > Rat::zero()).map(|plan| (plan, r))
    }

    /// One robust optimization: `max r` (or, given `at_least`, the least effort at
    /// margin ≥ `at_least`) subject to the leader spec on the nominal play with every
    /// atom robust ([`Margin::Robust`]) and, for the cooperative kind, a witness.
    pub(super) fn robust_step(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        at_least: Option<&Rat>,
        deadline: Option<Instant>,
        budget: Option<u32>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        self.robust_calls += 1;
        let facts = self.robust_facts(tight, true, &format!("rw{}", self.robust_calls));
        let o = crate::z3opt::optimizer();
        match at_least {
            None => {
                // The margin alone (the combined objective tends to exhaust its budget,
                // as in the relaxation).
                o.set_params(&Self::params(deadline, budget));
                for f in &facts {
                    o.assert(f);
                }
                o.maximize(&self.enc.term(&Lin::var(self.r)));
            }
            Some(r) => {
                o.set_params(&Self::params(deadline, Some(self.rlimit)));
                for f in facts.iter().chain(&self.effort_facts) {
                    o.assert(f);
                }
                let mut e = Lin::var(self.r);
                e.constant -= r;
                o.assert(self.enc.compare(&e, false));
                o.minimize(&self.enc.term(&self.effort));
            }
        }
        let res = o.check(&[]);
        if res == SatResult::Unknown && budget.is_some() && !expired(deadline) {
            return Err(OutOfBudget);
        }
        if res != SatResult::Sat {
            return Ok(None);
        }
        let read = || {
            let m = o.get_model()?;
            let plan = self.enc.values(&m, &self.ul).ok()?;
            let r = self.enc.value(&m, self.r).ok()?;
            Some((plan, r))
        };
        Ok(read())
    }
}

/// An atom occurrence that can bind (time step, the atom's affine function), with its
/// influence: the follower's effect on the atom's value.
type Binding<'a> = (usize, &'a crate::stl::Affine, Vec<Vec<Rat>>);

/// The atoms that can bind near margin `r` at a plan (the others keep the reach bound),
/// with their influences.
fn binding_atoms<'a>(
    p: &Problem,
    maps: &crate::dynamics::AffineMaps,
    atoms: &'a [(usize, crate::stl::Affine)],
    at: &robust::AtPlan,
    r: &Rat,
) -> Vec<Binding<'a>> {
    let mut out = Vec::new();
    for (t, mu) in atoms {
        let c = robust::influence(maps, mu, *t);
        let (lo, hi) = robust::box_range(&p.follower_set, &c);
        if lo == hi {
            continue;
        }
        let v = mu.eval(at.state(*t));
        let range = &hi - &lo;
        if &v + &hi < r - &range || &v + &lo > r + &range {
            continue;
        }
        out.push((*t, mu, c));
    }
    out
}

/// The tightening at one plan: each path's emptiness certificate, or the Lagrangian
/// bound of each binding atom on each open path. The LPs are independent: on every
/// core, each worker taking every `workers`-th atom, then added in the sequential order
/// (the restriction's formula, and so Z3's search, is the same on any machine).
#[allow(clippy::too_many_arguments)]
fn expand(
    p: &Problem,
    maps: &crate::dynamics::AffineMaps,
    paths: &robust::Paths,
    tight: &mut robust::Tightening,
    plan: &Sequence,
    mut at: robust::AtPlan,
    binding: &[Binding<'_>],
    deadline: Option<Instant>,
) {
    let mut open = Vec::new();
    for (k, rows) in paths.paths.iter().enumerate() {
        let live = at.live(p, rows);
        match robust::emptiness(p, maps, &live, plan) {
            Some(l) => tight.add_empty(k, l),
            None => open.push((k, live)),
        }
    }
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, LP_WORKERS);
    let one = |i: usize| -> Vec<(usize, Vec<(usize, robust::Lagrange)>)> {
        let mut out = Vec::new();
        for (j, (t, mu, c)) in binding.iter().enumerate().skip(i).step_by(workers) {
            if crate::interrupt::requested() || deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            let found = open
                .iter()
                .filter_map(|(k, live)| robust::bound(p, live, (mu, *t), c).map(|l| (*k, l)))
                .collect();
            out.push((j, found));
        }
        out
    };
    let mut done: Vec<(usize, Vec<(usize, robust::Lagrange)>)> = if workers == 1 {
        one(0)
    } else {
        std::thread::scope(|sc| {
            let hs: Vec<_> = (0..workers).map(|i| sc.spawn(move || one(i))).collect();
            hs.into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        })
    };
    done.sort_by_key(|(j, _)| *j);
    // past the deadline (or at a SIGINT) a worker stops early: keep the atoms before the first gap
    for (n, (j, found)) in done.into_iter().enumerate() {
        if j != n {
            break;
        }
        let (t, mu, _) = &binding[j];
        for (k, l) in found {
            tight.add_bound(mu, *t, k, l);
        }
    }
}
