//! The synthesis step's Z3 relaxation: its construction, the candidates' facts, the
//! margin and combined steps, and the UNSAT proofs of its bounds.

use super::*;

/// Z3's resource counter (`rlimit count`), shared by every solver of the context
/// (read as 32 bits by the z3 crate: see [`units_between`]).
pub(super) fn rlimit_count(o: &Optimize) -> u64 {
    match o.get_statistics().value("rlimit count") {
        Some(z3::StatisticsValue::UInt(v)) => v.into(),
        Some(z3::StatisticsValue::Double(v)) => v as u64,
        None => 0,
    }
}

/// The units spent between two readings of [`rlimit_count`]: the 32-bit reading wraps
/// after 4.3·10⁹ units of the whole process (about two minutes of Z3 at h100), exact
/// for any one check below that.
pub(super) fn units_between(before: u64, after: u64) -> u64 {
    if after >= before {
        after - before
    } else if before <= u64::from(u32::MAX) {
        after + (1u64 << 32) - before
    } else {
        0
    }
}
impl<'p> Synth<'p> {
    pub(crate) fn new(
        p: &'p Problem,
        kind: Kind,
        rlimit: u32,
        states: crate::encode::StateEncoding,
    ) -> Synth<'p> {
        // (states as variables past the horizon where substitution's quadratic size costs
        // more than it saves: `Cegis::state_encoding`)
        let mut enc = Encoder::new(p).with_states(states);
        let ul = enc.fresh_leader("uL");
        let r = enc.fresh("r".into());
        let mut facts = vec![enc.inputs_in(&p.leader_set, &ul)];
        let fb = enc.play(ul.clone(), Encoder::known(&p.fallback));
        facts.extend(fb.facts.iter().cloned());
        if kind.needs_admissible_fallback(p) {
            facts.push(enc.admissible(&fb));
        }
        let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
        let nominal = enc.play(ul.clone(), Encoder::known(&zeros));
        // (with state variables, its states are tied to the plan here: moving
        // counterexamples are expressions in them)
        facts.extend(nominal.facts.iter().cloned());
        let common = facts.clone();
        let rlin = Lin::var(r);
        let leader_ok = |enc: &Encoder, play: &crate::encode::Play| {
            conjunction(vec![
                enc.formula(play, &p.leader.nnf, 0, &Margin::None),
                enc.formula(play, &p.leader.nnf, 0, &Margin::Shift(rlin.clone(), false)),
            ])
        };
        let mut witness = None;
        match kind {
            Kind::Cooperative => {
                let w = enc.fresh_follower("w");
                let play = enc.play(ul.clone(), w.clone());
                facts.extend(play.facts.iter().cloned());
                facts.push(enc.inputs_in(&p.follower_set, &w));
                facts.push(enc.admissible(&play));
                facts.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
                facts.push(leader_ok(&enc, &play));
                witness = Some(play);
            }
            Kind::Antagonistic => facts.push(leader_ok(&enc, &fb)),
            Kind::Adversarial => {}
        }
        let cap = p.robustness_cap(p.leader.nnf.core()).map(|bound| {
            enc.compare(
                &{
                    let mut e = Lin::constant(bound);
                    e.add_scaled(&rlin, &-Rat::one());
                    e
                },
                false,
            )
        });
        facts.extend(cap.iter().cloned());
        // Effort (its facts are kept out of the margin-only optimizer).
        let core_facts = facts.len();
        let (effort, squares) = effort_terms(p, &mut enc, &ul, &mut facts);
        let mut objective = Lin::default();
        objective.add_scaled(&effort, &p.cost.effort_weight);
        objective.add_scaled(&rlin, &-p.cost.robustness_weight.clone());
        let opt = crate::z3opt::optimizer();
        let margin_opt = crate::z3opt::optimizer();
        for (k, f) in facts.iter().enumerate() {
            opt.assert(f);
            if k < core_facts {
                margin_opt.assert(f);
            }
        }
        let margin_facts = facts[..core_facts]
            .iter()
            .map(|f| (f.clone(), false))
            .collect();
        opt.minimize(&enc.term(&objective));
        margin_opt.maximize(&enc.term(&rlin));
        let effort_facts = facts[core_facts..].to_vec();
        Synth {
            common,
            cap,
            effort_facts,
            robust_calls: 0,
            robust_cache: None,
            trackings: 0,
            kkts: 0,
            kkt_facts: Vec::new(),
            empty_paths: 0,
            responses: 0,
            witness,
            nominal,
            p,
            kind,
            enc,
            ul,
            r,
            squares,
            facts,
            opt,
            margin_opt,
            margin_facts,
            core_facts,
            budgets: Budgets::DEFAULT,
            order: Order::Construction,
            margin_usage: 0,
            objective,
            effort,
            combined: true,
            rlimit,
            candidates: 0,
            last_margin_model: None,
            last_value: None,
            last_margin: None,
        }
    }

    /// Adds a candidate follower sequence to the relaxation.
    pub(crate) fn add_candidate(&mut self, c: &Sequence) {
        self.add_grid(Encoder::known(c), false, false);
    }

    /// The candidate "if `grid` is a best response, φL holds on its play with margin r";
    /// `free` when `grid` has variables (then "in `U_F`" is part of the premise), `moving`
    /// when the fact is dropped past `Order::Untracked`.
    pub(super) fn add_grid(&mut self, grid: Inputs, free: bool, moving: bool) {
        let p = self.p;
        self.candidates += 1;
        let play = self.enc.play(self.ul.clone(), grid.clone());
        let mut premise = vec![
            self.enc.admissible(&play),
            self.enc.formula(&play, &p.follower.nnf, 0, &Margin::None),
        ];
        if free {
            premise.push(self.enc.inputs_in(&p.follower_set, &grid));
        }
        let succeeds = conjunction(premise);
        let rlin = Lin::var(self.r);
        let leader_ok = conjunction(vec![
            self.enc.formula(&play, &p.leader.nnf, 0, &Margin::None),
            self.enc
                .formula(&play, &p.leader.nnf, 0, &Margin::Shift(rlin, false)),
        ]);
        let fact = match self.kind {
            Kind::Cooperative => succeeds.implies(&leader_ok),
            Kind::Antagonistic => succeeds.not(),
            Kind::Adversarial => self.enc.admissible(&play).implies(&leader_ok),
        };
        for f in play.facts.iter().chain(std::iter::once(&fact)) {
            self.assert_fact(f, moving);
        }
    }

    /// A fact of the relaxation, in both optimizers and the proofs' list; `moving` when it
    /// is dropped past `Order::Untracked`.
    pub(super) fn assert_fact(&mut self, f: &Bool, moving: bool) {
        self.opt.assert(f);
        self.margin_opt.assert(f);
        self.margin_facts.push((f.clone(), moving));
        self.facts.push(f.clone());
    }

    pub(super) fn params(deadline: Option<Instant>, rlimit: Option<u32>) -> Params {
        let mut prm = Params::new();
        if let Some(ms) = Deadline(deadline).z3_ms() {
            prm.set_u32("timeout", ms);
        }
        if let Some(r) = rlimit {
            prm.set_u32("rlimit", r);
        }
        prm
    }

    /// Rebuilds the margin optimizer as [`Order::Untracked`]: construction facts reversed,
    /// the moving counterexamples left out (and no more added).
    pub(super) fn untrack(&mut self) {
        self.order = Order::Untracked;
        let o = crate::z3opt::optimizer();
        let (core, added) = self.margin_facts.split_at(self.core_facts);
        for (f, _) in core.iter().rev() {
            o.assert(f);
        }
        for (f, _) in added.iter().filter(|(_, moving)| !moving) {
            o.assert(f);
        }
        o.maximize(&self.enc.term(&Lin::var(self.r)));
        self.margin_opt = o;
    }

    /// `max r` over the relaxation: the model and `r`; `None` when infeasible.
    pub(super) fn margin_step(
        &mut self,
        deadline: Option<Instant>,
    ) -> Result<Option<(z3::Model, Rat)>, Step> {
        let res = loop {
            let budget = (self.order == Order::Construction).then_some(self.budgets.margin);
            self.margin_opt.set_params(&Self::params(deadline, budget));
            let before = rlimit_count(&self.margin_opt);
            let res = self.margin_opt.check(&[]);
            if res != SatResult::Unknown || self.order == Order::Untracked || expired(deadline) {
                self.margin_usage = units_between(before, rlimit_count(&self.margin_opt));
                break res;
            }
            // The other way, for the rest of the run (see MARGIN_BUDGET).
            self.untrack();
        };
        let o = &self.margin_opt;
        match res {
            SatResult::Unsat => Ok(None),
            SatResult::Unknown => Err(Step::Unknown(
                o.get_reason_unknown().unwrap_or_else(|| "unknown".into()),
            )),
            SatResult::Sat => {
                let m = o
                    .get_model()
                    .ok_or_else(|| Step::Unknown("no model".into()))?;
                let r = self.enc.value(&m, self.r).map_err(Step::Unknown)?;
                Ok(Some((m, r)))
            }
        }
    }

    pub(super) fn infeasible(&self, deadline: Option<Instant>) -> Step {
        // Confirm with a plain solver: infeasibility is a proof claim.
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        match s.check() {
            SatResult::Unsat => Step::Infeasible,
            SatResult::Unknown => {
                Step::Unknown(s.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
            SatResult::Sat => {
                Step::Unknown("the optimizer and the solver disagree on feasibility".into())
            }
        }
    }

    pub(super) fn read(&self, m: &z3::Model, e: &Lin) -> Result<Rat, String> {
        let mut v = e.constant.clone();
        for (x, c) in &e.terms {
            v += c * self.enc.value(m, *x)?;
        }
        Ok(v)
    }

    /// One synthesis step. First the combined objective (exact optimum of the
    /// relaxation) within a deterministic resource budget; once that budget is exceeded,
    /// lexicographically: maximize the margin, then minimize the effort at that margin
    /// (the bound is then `−w_r·r_max`, valid since effort ≥ 0).
    pub(crate) fn solve(&mut self, deadline: Option<Instant>) -> Step {
        self.last_value = None;
        self.last_margin = None;
        if self.combined {
            self.opt
                .set_params(&Self::params(deadline, Some(self.rlimit)));
            let res = self.opt.check(&[]);
            match res {
                SatResult::Unsat => return self.infeasible(deadline),
                SatResult::Sat => {
                    let Some(m) = self.opt.get_model() else {
                        return Step::Unknown("no model".into());
                    };
                    return match (
                        self.enc.values(&m, &self.ul),
                        self.enc.value(&m, self.r),
                        self.read(&m, &self.objective),
                    ) {
                        (Ok(plan), Ok(margin), Ok(bound)) => {
                            self.last_value = Some(bound.clone());
                            self.last_margin = Some(margin.clone());
                            Step::Plan {
                                plan,
                                margin,
                                bound,
                            }
                        }
                        (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => Step::Unknown(e),
                    };
                }
                SatResult::Unknown => {
                    if expired(deadline) {
                        return Step::Unknown("timeout".into());
                    }
                    self.combined = false;
                }
            }
        }
        let (m, margin) = match self.margin_step(deadline) {
            Ok(Some(x)) => x,
            Ok(None) => return self.infeasible(deadline),
            Err(step) => return step,
        };
        self.last_value = Some(margin.clone());
        let plan = match self.enc.values(&m, &self.ul) {
            Ok(p) => p,
            Err(e) => return Step::Unknown(e),
        };
        self.last_margin_model = Some(m);
        let bound = -(&self.p.cost.robustness_weight * &margin);
        Step::Plan {
            plan,
            margin,
            bound,
        }
    }

    /// The last step's open limit, read from its optimizer after the fact (reading it at
    /// every step builds terms in Z3's context, and they changed later searches: a
    /// user's 2-D problem went margin-first at iteration 11 and lost its proven optimum)
    /// with the objective (minimized) it bounds and the model's value.
    fn open_limit(&self) -> Option<(Limit, Lin, Rat, Rat)> {
        let value = self.last_value.as_ref()?;
        if self.combined {
            let v = beyond(self.opt.get_lower(0), value, true)?;
            let l = Limit {
                bound: v.clone(),
                margin: self.last_margin.clone()?,
            };
            return Some((l, self.objective.clone(), v, value.clone()));
        }
        let v = beyond(self.margin_opt.get_upper(0), value, false)?;
        let mut minus_r = Lin::default();
        minus_r.add_scaled(&Lin::var(self.r), &-Rat::one());
        let l = Limit {
            bound: -(&self.p.cost.robustness_weight * &v),
            margin: v.clone(),
        };
        Some((l, minus_r, -v, -value))
    }

    /// [`Backend::limit`].
    pub(super) fn limit(&self) -> Option<Limit> {
        self.open_limit().map(|(l, ..)| l)
    }

    /// A plan of the relaxation nearer the last step's open limit than the step's model
    /// ([`Backend::approach`]): its objective `e` (minimized) at most `limit + (value −
    /// limit)/2²⁰`, where `value` is the model's, by a plain solver over the facts the
    /// step's optimizer holds, within the step's budget. An optimizer's model stops short
    /// of an open infimum by a finite amount (on a user's corridor problem its plan cost
    /// −19.5025 against the infimum −19.75), and the optimizer itself, with that bound
    /// added in a scope of its own, returned a model violating it. `None` when the step
    /// had no open limit or no such plan is found within the budget.
    pub(super) fn approach(&self, deadline: Option<Instant>) -> Option<Sequence> {
        let (_, e, limit, value) = self.open_limit()?;
        let target = &limit + (&value - &limit) / Rat::from_integer((1u32 << 20).into());
        let mut below = Lin::constant(target);
        below.add_scaled(&e, &-Rat::one());
        let s = Solver::new();
        s.set_params(&Self::params(deadline, Some(self.rlimit)));
        for f in self.step_facts() {
            s.assert(f);
        }
        // (a query's own atom: not recorded as the encoder's, which polish fixes)
        s.assert(
            self.enc
                .term(&below)
                .ge(z3::ast::Real::from_big_rational(&Rat::zero())),
        );
        if s.check() != SatResult::Sat {
            return None;
        }
        self.enc.values(&s.get_model()?, &self.ul).ok()
    }

    /// The facts the last step's optimizer holds: all of them, or once the margin
    /// optimizer left the moving counterexamples out, the others with the effort's.
    fn step_facts(&self) -> Vec<&Bool> {
        if self.combined || self.order != Order::Untracked {
            return self.facts.iter().collect();
        }
        let kept = self.margin_facts.iter().filter(|(_, moving)| !moving);
        kept.map(|(f, _)| f).chain(&self.effort_facts).collect()
    }

    /// The least effort inside the last margin model's polyhedral cell (every atom keeps
    /// its truth value, so every constraint stays satisfied) at margin ≥ `margin`: a
    /// linear program. `None` when there is no margin model or the budget runs out.
    pub(super) fn polish(&self, margin: &Rat, deadline: Option<Instant>) -> Option<Sequence> {
        let m = self.last_margin_model.as_ref()?;
        let polish = crate::z3opt::optimizer();
        polish.set_params(&Self::params(deadline, Some(self.rlimit)));
        // the facts the margin model satisfies: without the moving counterexamples once
        // the margin optimizer left them out
        for f in self.step_facts() {
            polish.assert(f);
        }
        for a in self.enc.atoms() {
            match m.eval(&a, true).and_then(|v| v.as_bool()) {
                Some(true) => polish.assert(&a),
                Some(false) => polish.assert(a.not()),
                None => {}
            }
        }
        let mut at_margin = Lin::var(self.r);
        at_margin.constant -= margin;
        polish.assert(self.enc.compare(&at_margin, false));
        polish.minimize(&self.enc.term(&self.effort));
        match polish.check(&[]) {
            SatResult::Sat => polish
                .get_model()
                .and_then(|pm| self.enc.values(&pm, &self.ul).ok()),
            _ => None,
        }
    }

    /// `Some(true)` when UNSAT(relaxation ∧ r > margin) — no plan of the relaxation has
    /// a larger margin — by a fresh solver's query (an optimizer's own bound is not a
    /// proof: DECISIONS "A step's attained optimum is not a proof").
    pub(super) fn prove_margin(&self, margin: &Rat, deadline: Option<Instant>) -> Option<bool> {
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        let mut e = Lin::var(self.r);
        e.constant -= margin;
        s.assert(self.enc.compare(&e, true));
        match s.check() {
            SatResult::Unsat => Some(true),
            SatResult::Sat => Some(false),
            SatResult::Unknown => None,
        }
    }

    /// Whether the relaxation admits the plan `plan` at margin `r` (its facts with the
    /// plan's inputs and the margin fixed): a valid plan at its true worst-case margin
    /// must be admitted, whatever facts were added.
    #[cfg(test)]
    pub(super) fn admits(&self, plan: &Sequence, r: &Rat) -> SatResult {
        let s = Solver::new();
        for f in &self.facts {
            s.assert(f);
        }
        for (row, values) in self.ul.iter().zip(plan) {
            for (input, value) in row.iter().zip(values) {
                if let Input::Var(v) = input {
                    s.assert(
                        self.enc
                            .var_term(*v)
                            .eq(z3::ast::Real::from_big_rational(value)),
                    );
                }
            }
        }
        s.assert(
            self.enc
                .var_term(self.r)
                .eq(z3::ast::Real::from_big_rational(r)),
        );
        s.check()
    }

    /// `Some(true)` when UNSAT(relaxation ∧ objective < bound) — the bound is proven — by
    /// a fresh solver's query.
    pub(super) fn prove_bound(&self, bound: &Rat, deadline: Option<Instant>) -> Option<bool> {
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        let mut e = Lin::constant(bound.clone());
        e.add_scaled(&self.objective, &-Rat::one());
        s.assert(self.enc.compare(&e, true));
        match s.check() {
            SatResult::Unsat => Some(true),
            SatResult::Sat => Some(false),
            SatResult::Unknown => None,
        }
    }
}

/// The standard part of an optimizer's bound on its objective after a SAT `check`
/// (`get_lower` of a minimized one, `get_upper` of a maximized one) when it lies beyond
/// `value`, the model's, on the objective's side: an open infimum `v + c·ε` (`c > 0`) or
/// supremum `v − c·ε` that the model stops short of. Only a candidate bound (DECISIONS
/// "A step's attained optimum is not a proof"): the loop proves it by a fresh query.
pub(super) fn beyond(bound: Option<z3::ast::Dynamic>, value: &Rat, minimized: bool) -> Option<Rat> {
    let (v, eps) = crate::rational::infinitesimal(&bound?.to_string())?;
    let toward = if minimized {
        eps > Rat::zero() && &v < value
    } else {
        eps < Rat::zero() && &v > value
    };
    toward.then_some(v)
}

/// The effort term `Σ |u|`, `Σ max |u|` or `Σ u²` of the plan `ul` as a linear term over
/// auxiliary variables, its defining facts pushed to `facts` (`l2sq`: an outer
/// approximation by tangents, refined later); with the `(input, square)` pairs of `l2sq`.
fn effort_terms(
    p: &Problem,
    enc: &mut Encoder,
    ul: &Inputs,
    facts: &mut Vec<Bool>,
) -> (Lin, Vec<(usize, usize)>) {
    let mut effort = Lin::default();
    let mut squares = Vec::new();
    let step_vars: Vec<Vec<usize>> = ul
        .iter()
        .map(|row| {
            row.iter()
                .map(|i| {
                    if let Input::Var(v) = i {
                        *v
                    } else {
                        usize::MAX
                    }
                })
                .collect()
        })
        .collect();
    for (t, row) in step_vars.iter().enumerate() {
        match p.cost.norm {
            Norm::L1 => {
                for (j, &u) in row.iter().enumerate() {
                    let a = enc.fresh(format!("abs_{t}_{j}"));
                    facts.push(ge(enc, a, u, true));
                    facts.push(ge(enc, a, u, false));
                    effort.add_scaled(&Lin::var(a), &Rat::one());
                }
            }
            Norm::Linf => {
                let m = enc.fresh(format!("max_{t}"));
                for &u in row {
                    facts.push(ge(enc, m, u, true));
                    facts.push(ge(enc, m, u, false));
                }
                facts.push(enc.compare(&Lin::var(m), false));
                effort.add_scaled(&Lin::var(m), &Rat::one());
            }
            Norm::L2sq => {
                for (j, &u) in row.iter().enumerate() {
                    let s = enc.fresh(format!("sq_{t}_{j}"));
                    facts.push(enc.compare(&Lin::var(s), false));
                    squares.push((u, s));
                    effort.add_scaled(&Lin::var(s), &Rat::one());
                    let (lo, hi) = (
                        p.leader_set.lower[j].clone().unwrap_or_else(Rat::zero),
                        p.leader_set.upper[j].clone().unwrap_or_else(Rat::zero),
                    );
                    for k in 0..=8 {
                        let at = &lo
                            + (&hi - &lo) * Rat::from_integer(k.into())
                                / Rat::from_integer(8.into());
                        facts.push(tangent(enc, u, s, &at));
                    }
                }
            }
        }
    }
    (effort, squares)
}
