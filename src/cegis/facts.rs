//! The relaxation facts beyond fixed candidates: moving counterexamples, the KKT
//! candidate and the antagonistic empty paths (`crate::relax::Fact`).

use super::*;

/// The time one projection may take ([`project`]).
pub(super) const PROJECTION_LIMIT: Duration = Duration::from_secs(5);

/// The most variables a projection eliminates; past it the path's cell stands for the
/// path (a response map, [`relax::response_map`]). Multi-agent's paths (100 follower
/// inputs) never fit the 5 s budget, and a projection cut at its limit leaves Z3's
/// context in a state that depends on the time it got: its antagonistic kind certified a
/// plan in 3 of 5 runs after such a first projection, in 7 of 7 (the same plan each time,
/// 12–17 s) with the maps from the first path on. Larger ones also overran their limit:
/// Z3's `qe` tactic (the projection's tactic then) checks neither its limit nor an
/// interrupt often enough (at horizon 1,200 with state variables, 2,400 to eliminate,
/// one grew to 5.8 GB over 15 s). Below it: case 1's paths (50 follower inputs) and the
/// small problems'.
pub(super) const PROJECTION_MAX_VARS: usize = 64;

/// The tactic that projects: Z3's `qe_rec`, quantifier elimination by model-based
/// projection (QSAT), exact for linear real arithmetic. Z3's `qe` tactic (virtual
/// substitution) took its whole 5 s budget and failed on an 8-variable path of a
/// horizon-4 corridor that `qe_rec` projects in 0.12 s; on every shipped problem's paths
/// `qe_rec` was as fast or faster (`why_push_1d`: 0.64 s → 0.04 s). Past about 20
/// variables both run out of the budget (DECISIONS "The projection's tactic").
pub(super) const PROJECTION_TACTIC: &str = "qe_rec";

/// `∃ bound: body` as a quantifier-free formula over the other constants, by
/// [`PROJECTION_TACTIC`] (exact for linear real arithmetic); `None` past [`PROJECTION_LIMIT`] (or the
/// run's deadline, if sooner), for more than [`PROJECTION_MAX_VARS`] variables, or when a
/// quantifier is left.
pub(crate) fn project(bound: &[z3::ast::Real], body: &Bool) -> Option<Bool> {
    use z3::ast::Ast;
    if bound.len() > PROJECTION_MAX_VARS {
        return None;
    }
    let limit = crate::deadline::Deadline(crate::interrupt::current_deadline())
        .left()
        .map_or(PROJECTION_LIMIT, |left| left.min(PROJECTION_LIMIT));
    if limit.is_zero() {
        return None;
    }
    let refs: Vec<&dyn Ast> = bound.iter().map(|v| v as &dyn Ast).collect();
    let goal = z3::Goal::new(false, false, false);
    goal.assert(&z3::ast::exists_const(&refs, &[], body));
    let result = z3::Tactic::new(PROJECTION_TACTIC)
        .try_for(limit)
        .apply(&goal, None)
        .ok()?;
    let mut disjuncts = Vec::new();
    for g in result.list_subgoals() {
        let parts: Vec<Bool> = g.get_formulas();
        if parts.iter().any(has_quantifier) {
            return None;
        }
        disjuncts.push(conjunction(parts));
    }
    Some(crate::encode::disjunction(disjuncts))
}

pub(super) fn has_quantifier(b: &Bool) -> bool {
    use z3::ast::{Ast, AstKind, Dynamic};
    fn go(d: &Dynamic) -> bool {
        d.kind() == AstKind::Quantifier || (d.is_app() && d.children().iter().any(go))
    }
    go(&Dynamic::from_ast(b))
}
impl<'p> Synth<'p> {
    /// Adds a counterexample that moves with the plan ([`robust::Tracking`]): "if it is
    /// a best response, the leader spec holds with margin r on its play". Cooperative
    /// only (elsewhere a no-op: the antagonistic relaxation needs fixed candidates).
    pub(crate) fn add_tracking(&mut self, tr: &robust::Tracking) {
        if self.kind != Kind::Cooperative || self.order == Order::Untracked {
            return;
        }
        let deltas: Vec<Lin> = tr
            .rows
            .iter()
            .map(|(row, n)| {
                let mut e = self.enc.atom_lin(&self.nominal, &row.mu, row.t);
                e.constant -= n;
                e
            })
            .collect();
        self.trackings += 1;
        let moving = tr.pivots.iter().map(|((s, j), coefs)| {
            let mut e = Lin::constant(tr.base[*s][*j].clone());
            for (d, k) in deltas.iter().zip(coefs) {
                e.add_scaled(d, k);
            }
            ((*s, *j), e)
        });
        let name = format!("track{}", self.trackings);
        let (grid, ties) = self.tied_grid(&tr.base, moving.collect(), &name);
        for f in &ties {
            self.assert_fact(f, true);
        }
        self.add_grid(grid, true, true);
    }

    /// A KKT candidate, the end-game of a stalled run (DECISIONS "Case 1's optimality,
    /// proven"): the follower sequence `v` that minimizes one leader atom over one path of
    /// the follower spec (its rows, admissibility, `U_F`), tied to the plan by the LP's KKT
    /// conditions (primal rows, multipliers ≥ 0, stationarity, `λ_i = 0 ∨ g_i = 0`), asserted
    /// only when the witness follows that path. Then the path's polytope is non-empty and
    /// compact, the minimizer exists, and it is a candidate like any other: if it is a best
    /// response, φL holds on its play with margin r. So the bound stays a bound for any
    /// path and atom; they are chosen from the best plan's worst response (the path it
    /// follows, the atom its robustness comes from), which no fixed or moving
    /// counterexample stands for on every plan. `false` when nothing was added.
    pub(crate) fn add_kkt(
        &mut self,
        plan: &Sequence,
        response: &Sequence,
        robustness: &Rat,
        max_rows: Option<usize>,
    ) -> Option<Fact> {
        let p = self.p;
        // (the block's stationarity is in the follower's inputs, which an atom's
        // expression holds only with affine states: none with state variables)
        if self.kind != Kind::Cooperative
            || self.kkts >= KKT_BLOCKS
            || !robust::supported(&p.follower_set)
            || self.enc.state_encoding() != crate::encode::StateEncoding::Affine
        {
            return None;
        }
        let witness = self.witness.clone()?;
        let states = dynamics::simulate(p, plan, response).ok()?;
        let paths = robust::Paths::new(p);
        let rows = paths
            .paths
            .iter()
            .find(|rows| rows.iter().all(|r| r.mu.eval(&states[r.t]) >= Rat::zero()))?;
        // the block's rows: the path's and U_F's box ends, one complementarity each
        let bounded = |b: &[Option<Rat>]| b.iter().filter(|x| x.is_some()).count();
        let box_rows =
            p.horizon * (bounded(&p.follower_set.lower) + bounded(&p.follower_set.upper));
        if max_rows.is_some_and(|m| rows.len() + box_rows > m) {
            return None;
        }
        let mut atoms = Vec::new();
        robust::occurrences(p.leader.nnf.core(), 0, &mut atoms);
        let tag = self.kkts + 1;
        let grid = self.enc.fresh_follower(&format!("kkt{tag}"));
        let vs: Vec<usize> = crate::encode::free_vars(&grid).collect();
        let play = self.enc.play(self.ul.clone(), grid.clone());
        // the atom the worst response's robustness comes from, with the follower's
        // influence on it (its gradient in v)
        let (objective, chosen) = atoms
            .iter()
            .filter(|(t, mu)| &mu.eval(&states[*t]) == robustness)
            .map(|(t, mu)| (self.enc.atom_lin(&play, mu, *t), (*t, mu.clone())))
            .find(|(e, _)| vs.iter().any(|v| e.terms.contains_key(v)))?;
        let row = |t: usize, mu: &crate::stl::Affine| relax::Row {
            t,
            mu: mu.clone(),
            strict: false,
        };
        let fact = Fact::Kkt {
            rows: rows.iter().map(|r| row(r.t, &r.mu)).collect(),
            objective: row(chosen.0, &chosen.1),
        };
        // one block per path and atom: a second is the same minimizer
        if self.kkt_facts.contains(&fact) {
            return None;
        }
        self.kkt_facts.push(fact.clone());
        self.kkts = tag;
        // the rows g ≥ 0: the path's (strict ones as ≥, their closure) and U_F's box
        let mut gs: Vec<Lin> = rows
            .iter()
            .map(|r| self.enc.atom_lin(&play, &r.mu, r.t))
            .collect();
        for u in &grid {
            for (j, input) in u.iter().enumerate() {
                let x = input.lin();
                if let Some(lo) = &p.follower_set.lower[j] {
                    let mut e = x.clone();
                    e.constant -= lo;
                    gs.push(e);
                }
                if let Some(hi) = &p.follower_set.upper[j] {
                    let mut e = Lin::constant(hi.clone());
                    e.add_scaled(&x, &-Rat::one());
                    gs.push(e);
                }
            }
        }
        let zero = z3::ast::Real::from_big_rational(&Rat::zero());
        let mut block = play.facts.clone();
        let mut gradient: Vec<Lin> = vs.iter().map(|_| Lin::default()).collect();
        for (i, g) in gs.iter().enumerate() {
            let l = self.enc.fresh(format!("kkt{tag}_l{i}"));
            let lt = self.enc.var_term(l).clone();
            let gt = self.enc.term(g);
            block.push(gt.ge(&zero));
            block.push(lt.ge(&zero));
            block.push(Bool::or(&[lt.eq(&zero), gt.eq(&zero)]));
            for (k, v) in vs.iter().enumerate() {
                if let Some(c) = g.terms.get(v) {
                    gradient[k].add_scaled(&Lin::var(l), c);
                }
            }
        }
        for (k, v) in vs.iter().enumerate() {
            let c = objective.terms.get(v).cloned().unwrap_or_else(Rat::zero);
            let mut e = gradient[k].clone();
            e.constant -= c;
            block.push(self.enc.term(&e).eq(&zero));
        }
        // the guard: the witness follows the path
        let guard: Vec<Bool> = rows
            .iter()
            .map(|r| {
                self.enc
                    .compare(&self.enc.atom_lin(&witness, &r.mu, r.t), false)
            })
            .collect();
        // not moving facts: the end-game's bound rests on them, so they stay past
        // `Order::Untracked`
        self.assert_fact(&Bool::and(&guard).implies(Bool::and(&block)), false);
        self.add_grid(grid, true, false);
        Some(fact)
    }

    /// The fact "no follower sequence in `U_F` meets every row of `rows` on its play"
    /// (antagonistic; [`Fact::EmptyPath`]): the rows' polytope projected onto the plan
    /// by [`PROJECTION_TACTIC`] (exact for linear real arithmetic), and its complement
    /// asserted. `false` when the projection does not finish within its budget (the
    /// point candidate then stands alone).
    pub(crate) fn add_empty_path(&mut self, rows: &[relax::Row]) -> bool {
        let p = self.p;
        if self.kind != Kind::Antagonistic {
            return false;
        }
        // past the size, nothing is built: terms made and left unused changed Z3's later
        // searches (multi-agent's antagonistic kind: certified in 5 iterations without
        // them, unknown after 8 with them, 2 runs each)
        let states = match self.enc.state_encoding() {
            crate::encode::StateEncoding::Variables => p.horizon * p.n(),
            crate::encode::StateEncoding::Affine => 0,
        };
        if p.horizon * p.follower_inputs.len() + states > PROJECTION_MAX_VARS {
            return false;
        }
        let (bound, body) = self.path_body(rows);
        let Some(projected) = project(&bound, &body) else {
            return false;
        };
        self.assert_fact(&projected.not(), false);
        true
    }
    /// "A follower sequence in `U_F` meets `rows` on its play" over a fresh grid, and the
    /// variables to project out: the follower's inputs and, with state variables, the
    /// play's states (the projection is onto the plan alone).
    pub(super) fn path_body(&mut self, rows: &[relax::Row]) -> (Vec<z3::ast::Real>, Bool) {
        self.empty_paths += 1;
        let grid = self
            .enc
            .fresh_follower(&format!("path{}", self.empty_paths));
        let play = self.enc.play(self.ul.clone(), grid.clone());
        let mut body = play.facts.clone();
        body.push(self.enc.inputs_in(&self.p.follower_set, &grid));
        for r in rows {
            body.push(
                self.enc
                    .compare(&self.enc.atom_lin(&play, &r.mu, r.t), r.strict),
            );
        }
        (self.enc.response_vars(&play), conjunction(body))
    }

    /// A follower grid at `base` whose `moving` inputs are fresh variables
    /// (`{name}_{s}_{j}`), each tied to its expression: the ties come back to be asserted
    /// (the plays' atoms stay sparse: substituting the expressions made h50's synthesis
    /// steps 10× slower).
    fn tied_grid(
        &mut self,
        base: &Sequence,
        moving: Vec<((usize, usize), Lin)>,
        name: &str,
    ) -> (Inputs, Vec<Bool>) {
        let mut grid = Encoder::known(base);
        let mut ties = Vec::new();
        for ((s, j), mut e) in moving {
            let v = self.enc.fresh(format!("{name}_{s}_{j}"));
            e.add_scaled(&Lin::var(v), &-Rat::one());
            ties.push(
                self.enc
                    .term(&e)
                    .eq(z3::ast::Real::from_big_rational(&Rat::zero())),
            );
            grid[s][j] = Input::Var(v);
        }
        (grid, ties)
    }

    /// The fact "the follower sequence `v(uL)` in `U_F` does not meet the rows of its
    /// path" (antagonistic; [`Fact::Response`]), each moving input a fresh variable tied
    /// to its affine term in the plan, as a moving counterexample's are. The path's rows
    /// rather than the whole follower spec: one clause of the rows' negations, where the
    /// spec on a play that moves with the plan made multi-agent's synthesis steps grow
    /// from 1 s to 140 s in 13 iterations. `false` (nothing added) in the other kinds.
    pub(crate) fn add_response(&mut self, map: &relax::AffineResponse) -> bool {
        if self.kind != Kind::Antagonistic {
            return false;
        }
        self.responses += 1;
        let moving = map.gains.iter().map(|((s, j), gains)| {
            let mut e = Lin::constant(map.offset[*s][*j].clone());
            for ((t, i), k) in gains {
                e.add_scaled(&self.ul[*t][*i].lin(), k);
            }
            ((*s, *j), e)
        });
        let name = format!("reply{}", self.responses);
        let (grid, ties) = self.tied_grid(&map.offset, moving.collect(), &name);
        for f in &ties {
            self.assert_fact(f, false);
        }
        // the play's own facts (its dynamics, with state variables) hold outright
        let p = self.p;
        let play = self.enc.play(self.ul.clone(), grid.clone());
        for f in &play.facts {
            self.assert_fact(f, false);
        }
        let mut meets = vec![self.enc.inputs_in(&p.follower_set, &grid)];
        for r in &map.rows {
            meets.push(
                self.enc
                    .compare(&self.enc.atom_lin(&play, &r.mu, r.t), r.strict),
            );
        }
        self.assert_fact(&conjunction(meets).not(), false);
        true
    }
}
