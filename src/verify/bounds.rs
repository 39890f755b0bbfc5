//! Re-deriving a certificate's proven bounds (`proofs`, `cost_bound`, `optimal`).
//!
//! A kind's bound is the UNSAT of a relaxation: the certificate lists its facts
//! (`proofs[].facts`, [`crate::relax::Fact`]), and this module rebuilds each one with the
//! verifier's own encoding (states as variables, formulas from the core syntax,
//! robustness by its recursive definition), checks what makes it sound where that is not
//! evident (a path implies a successful response; a KKT fact's polytope is compact), and
//! decides the UNSAT query with a fresh solver. `qe` bounds are exists-forall queries,
//! re-encoded here. Then `cost_bound` and `optimal` must follow from the re-derived
//! bounds of every kind asked for: a claim they do not back is rejected.

use std::collections::HashMap;

use num_traits::{One, Signed, Zero};
use z3::ast::{Ast, Bool, Real};

use super::affine::{known, AffinePlay, Form, Vars};
use super::{and, num, or, set_facts, sum, Enc, Verifier};
use crate::certificate::{
    combined_claims, combined_margin, rat_in, seq_in, Certificate, FactOut, KindBound,
    MovingInputOut, MovingRowOut, PivotOut, ProofOut, RowOut,
};
use crate::dynamics::{self, Sequence};
use crate::problem::{Norm, Problem};
use crate::rational::{format_rational, Rat};
use crate::relax::Row;
use crate::stl::{Affine, Core};

type Checked = (bool, String, Vec<String>);

fn row_in(r: &RowOut) -> Option<Row> {
    Some(Row {
        t: r.t,
        mu: Affine {
            coefs: r.coefs.iter().map(|c| rat_in(c)).collect::<Option<_>>()?,
            constant: rat_in(&r.constant)?,
        },
        strict: r.strict,
    })
}

fn rows_in(p: &crate::problem::Problem, rows: &[RowOut]) -> Result<Vec<Row>, String> {
    rows.iter()
        .map(|r| {
            row_in(r)
                .filter(|row| row.mu.coefs.len() == p.n() && row.t <= p.horizon)
                .ok_or_else(|| {
                    "a recorded row is malformed (numbers, size or time step)".to_string()
                })
        })
        .collect()
}

/// `ρ(f, t) ≥ r` (`> r` when `strict`) for a term `r`, from the recursive definition;
/// each node at each time encoded once (a shared node is one node wherever it is named).
fn rho_at_least(e: &Enc, f: &Core, t: usize, r: &Real, strict: bool) -> Bool {
    let neg_r = r.unary_minus();
    let mut memo = std::collections::HashMap::new();
    rho_go(e, f, t, (r, &neg_r), strict, false, &mut memo)
}

/// [`rho_at_least`] under `flipped` negations: the threshold `−r` and the strictness
/// flipped when odd.
fn rho_go(
    e: &Enc,
    f: &Core,
    t: usize,
    r: (&Real, &Real),
    strict: bool,
    flipped: bool,
    memo: &mut std::collections::HashMap<(usize, usize, bool), Bool>,
) -> Bool {
    let key = (f as *const Core as usize, t, flipped);
    if let Some(b) = memo.get(&key) {
        return b.clone();
    }
    let mut go = |g: &Core, u: usize| rho_go(e, g, u, r, strict, flipped, memo);
    let b = match f {
        Core::True => Bool::from_bool(true),
        Core::False => Bool::from_bool(false),
        Core::Atom { mu, .. } => {
            let m = e.mu(mu, t);
            let (r, strict) = if flipped {
                (r.1, !strict)
            } else {
                (r.0, strict)
            };
            if strict {
                m.gt(r)
            } else {
                m.ge(r)
            }
        }
        Core::Shared(s) => go(s.core(), t),
        // ρ(¬g) ≥ r ⟺ ¬(ρ(g) > −r); ρ(¬g) > r ⟺ ¬(ρ(g) ≥ −r)
        Core::Not(g) => rho_go(e, g, t, r, strict, !flipped, memo).not(),
        Core::And(gs) => and(gs.iter().map(|g| go(g, t)).collect()),
        Core::Or(gs) => or(gs.iter().map(|g| go(g, t)).collect()),
        Core::Eventually(iv, g) => or((t + iv.a..=t + iv.b).map(|u| go(g, u)).collect()),
        Core::Always(iv, g) => and((t + iv.a..=t + iv.b).map(|u| go(g, u)).collect()),
        Core::Until(iv, a, g) => or((t + iv.a..=t + iv.b)
            .map(|u| {
                let mut c = vec![go(g, u)];
                c.extend((t..=u).map(|w| go(a, w)));
                and(c)
            })
            .collect()),
        Core::Release(iv, a, g) => and((t + iv.a..=t + iv.b)
            .map(|u| {
                let mut d = vec![go(g, u)];
                d.extend((t..=u).map(|w| go(a, w)));
                or(d)
            })
            .collect()),
    };
    memo.insert(key, b.clone());
    b
}

/// The relaxation of one kind over recorded facts, in the verifier's encoding.
struct Relaxation {
    facts: Vec<Bool>,
    /// The effort's own facts (kept apart: a margin query needs none of them).
    effort_facts: Vec<Bool>,
    /// The margin `r`.
    r: Real,
    /// `w_e·effort − w_r·r` (effort by its exact linear form, or the `l2sq` tangents).
    cost: Real,
}

/// What the facts of one relaxation share: the problem, the plan's variables, the
/// margin, the witness (cooperative).
struct Builder<'p> {
    p: &'p Problem,
    vars: Vars,
    leader: Vec<Vec<Form>>,
    r: Real,
    witness: Option<AffinePlay>,
    tag: String,
}

impl Builder<'_> {
    /// φL holds on the play, with robustness ≥ r.
    fn leader_ok(&self, play: &AffinePlay) -> Bool {
        let e = Enc::new(&play.states);
        let lead = &self.p.leader.core;
        Bool::and(&[e.sat_ref(lead), rho_at_least(&e, lead, 0, &self.r, false)])
    }

    /// Admissible and φF holds.
    fn succeeds(&self, play: &AffinePlay) -> Bool {
        let e = Enc::new(&play.states);
        Bool::and(&[play.admissible.clone(), e.sat_ref(&self.p.follower.core)])
    }

    fn row(&self, play: &AffinePlay, r: &Row) -> (Form, Bool) {
        let f = Form::of(&r.mu, &play.forms[r.t]);
        let t = self.vars.term(&f);
        let zero = num(&Rat::zero());
        (f, if r.strict { t.gt(&zero) } else { t.ge(&zero) })
    }

    /// The KKT candidate: a fresh follower sequence `v`, the minimizer of `objective`
    /// over the path's polytope (its rows, closed, and `U_F`) when the witness meets the
    /// path (by the LP's KKT conditions), and "if `v` is a successful response in `U_F`,
    /// φL holds with margin r".
    fn kkt(&mut self, rows: &[Row], objective: &Row, tag: &str) -> Result<Vec<Bool>, String> {
        let p = self.p;
        let m = p.follower_inputs.len();
        let bounded =
            (0..m).all(|j| p.follower_set.lower[j].is_some() && p.follower_set.upper[j].is_some());
        if !bounded {
            return Err("a KKT candidate needs U_F bounded in every input".into());
        }
        let v = self.vars.grid(&format!("v{tag}_w"), p.horizon, m);
        let vids: Vec<usize> = v
            .iter()
            .flatten()
            .map(|f| *f.terms.keys().next().expect("a variable"))
            .collect();
        let play = self.vars.play(p, &self.leader, &v);
        // the rows g ≥ 0: the path's, then U_F's box and inequalities
        let mut gs: Vec<Form> = rows
            .iter()
            .map(|r| Form::of(&r.mu, &play.forms[r.t]))
            .collect();
        for row in &v {
            for (j, x) in row.iter().enumerate() {
                let (lo, hi) = (
                    p.follower_set.lower[j].clone().expect("bounded"),
                    p.follower_set.upper[j].clone().expect("bounded"),
                );
                let mut g = x.clone();
                g.k -= lo;
                gs.push(g);
                let mut g = Form::constant(hi);
                g.add(x, &-Rat::one());
                gs.push(g);
            }
            for c in &p.follower_set.constraints {
                let mut g = Form::constant(c.constant.clone());
                for (a, x) in c.coefs.iter().zip(row) {
                    g.add(x, a);
                }
                gs.push(g);
            }
        }
        let obj = Form::of(&objective.mu, &play.forms[objective.t]);
        let zero = num(&Rat::zero());
        let mut block = Vec::new();
        let mut stationarity: Vec<Vec<Real>> = vec![Vec::new(); vids.len()];
        for (i, g) in gs.iter().enumerate() {
            let l = Real::new_const(format!("v{tag}_l{i}"));
            let gt = self.vars.term(g);
            block.push(gt.ge(&zero));
            block.push(l.ge(&zero));
            block.push(Bool::or(&[l.eq(&zero), gt.eq(&zero)]));
            for (k, vid) in vids.iter().enumerate() {
                if let Some(c) = g.terms.get(vid) {
                    stationarity[k].push(Real::mul(&[num(c), l.clone()]));
                }
            }
        }
        for (k, vid) in vids.iter().enumerate() {
            let c = obj.terms.get(vid).cloned().unwrap_or_else(Rat::zero);
            let terms = std::mem::take(&mut stationarity[k]);
            block.push(sum(terms).eq(num(&c)));
        }
        let witness = self
            .witness
            .as_ref()
            .ok_or("a KKT candidate needs the witness")?;
        let guard = and(rows
            .iter()
            .map(|r| {
                self.row(
                    witness,
                    &Row {
                        strict: false,
                        ..r.clone()
                    },
                )
                .1
            })
            .collect());
        let premise = Bool::and(&[self.vars_in_uf(&v), self.succeeds(&play)]);
        Ok(vec![
            guard.implies(and(block)),
            premise.implies(self.leader_ok(&play)),
        ])
    }

    fn vars_in_uf(&self, grid: &[Vec<Form>]) -> Bool {
        self.vars.in_follower_set(self.p, grid)
    }

    /// "No follower sequence in `U_F` meets `rows`" as a quantifier-free formula over the
    /// plan (Z3's `qe2` tactic, model-based projection in another mode than synthesis'
    /// `qe_rec`; Z3's `qe` took over 20 s where both take 0.1 s), after checking that
    /// the rows imply a successful response (`check` decides that UNSAT claim).
    fn empty_path(
        &mut self,
        rows: &[Row],
        tag: &str,
        check: &mut dyn FnMut(&[Bool]) -> Checked,
    ) -> Result<Bool, String> {
        let p = self.p;
        let v = self
            .vars
            .grid(&format!("v{tag}_w"), p.horizon, p.follower_inputs.len());
        let meets = self.meets_succeed(&v, rows, check, "a recorded path")?;
        let bound: Vec<Real> = v
            .iter()
            .flatten()
            .map(|f| self.vars.reals[*f.terms.keys().next().expect("a variable")].clone())
            .collect();
        let refs: Vec<&dyn Ast> = bound.iter().map(|x| x as &dyn Ast).collect();
        let goal = z3::Goal::new(false, false, false);
        goal.assert(&z3::ast::exists_const(&refs, &[], &and(meets)));
        let projected = z3::Tactic::new("qe2")
            .try_for(std::time::Duration::from_secs(30))
            .apply(&goal, None)
            .map_err(|e| format!("the path's projection failed: {e}"))?;
        let parts: Vec<Bool> = projected
            .list_subgoals()
            .map(|g| and(g.get_formulas()))
            .collect();
        // (a projection cut short keeps its quantifier: then nothing is re-derived)
        if parts.iter().any(quantified) {
            return Err("the path's projection did not eliminate its quantifier".into());
        }
        Ok(or(parts).not())
    }

    /// A response-map fact (antagonistic): the follower sequence affine in the plan
    /// (`offset` plus the moving inputs' gains on the leader's inputs) in `U_F` does not
    /// meet `rows` on its play, after checking that on the map's plays the rows imply a
    /// successful response (`check` decides that UNSAT claim; then the fact holds on
    /// every antagonistic plan, whatever the map).
    fn response(
        &mut self,
        offset: &[Vec<String>],
        moving: &[MovingInputOut],
        rows: &[Row],
        check: &mut dyn FnMut(&[Bool]) -> Checked,
    ) -> Result<Bool, String> {
        let p = self.p;
        let offset = seq_in(offset)
            .filter(|s| dynamics::check_shape(p, s, "follower", &p.follower_inputs).is_ok())
            .ok_or("a response map's offset is malformed")?;
        let mut v = known(&offset);
        for m in moving {
            if m.t >= p.horizon || m.input >= p.follower_inputs.len() {
                return Err("a response map's moving input is malformed".into());
            }
            for g in &m.gains {
                if g.t >= p.horizon || g.input >= p.leader_inputs.len() {
                    return Err("a response map's gain is on no leader input".into());
                }
                let k = rat_in(&g.gain).ok_or("a response map's gain is malformed")?;
                let lead = self.leader[g.t][g.input].clone();
                v[m.t][m.input].add(&lead, &k);
            }
        }
        let meets = self.meets_succeed(&v, rows, check, "a recorded response map's path")?;
        Ok(and(meets).not())
    }

    /// "The follower's `v` in `U_F` meets `rows` on its play", one formula per row and
    /// `U_F`, after checking that it implies a successful response there: U_L ∧ U_F ∧
    /// rows ∧ ¬(admissible ∧ φF) is UNSAT (`check` decides it; `what` names the rows in
    /// the error).
    fn meets_succeed(
        &mut self,
        v: &[Vec<Form>],
        rows: &[Row],
        check: &mut dyn FnMut(&[Bool]) -> Checked,
        what: &str,
    ) -> Result<Vec<Bool>, String> {
        let play = self.vars.play(self.p, &self.leader, v);
        let mut meets: Vec<Bool> = rows.iter().map(|r| self.row(&play, r).1).collect();
        meets.push(self.vars_in_uf(v));
        let mut query = vec![self.in_leader_set()];
        query.extend(meets.iter().cloned());
        query.push(self.succeeds(&play).not());
        let (holds, note, _) = check(&query);
        if !holds {
            return Err(format!(
                "{what} does not imply a successful response ({note})"
            ));
        }
        Ok(meets)
    }

    fn in_leader_set(&self) -> Bool {
        let mut out = Vec::new();
        for row in &self.leader {
            let terms: Vec<Real> = row.iter().map(|f| self.vars.term(f)).collect();
            set_facts(&self.p.leader_set, &terms, &mut out);
        }
        and(out)
    }
}

impl<'p> Builder<'p> {
    /// The variables of a relaxation of `kind` (the plan, the margin) and the facts every
    /// relaxation of the kind has: the plan in `U_L`, the fallback play admissible (where
    /// the problem's `fallback_admissibility` requires it of the kind), the
    /// kind's own (cooperative: a successful witness keeping φL; antagonistic: the
    /// fallback play keeps φL) and the cap on the margin.
    fn for_kind(p: &'p Problem, kind: &str, tag: &str) -> Result<(Self, Vec<Bool>), String> {
        let mut vars = Vars::default();
        let leader = vars.grid(&format!("v{tag}_l"), p.horizon, p.leader_inputs.len());
        let r = Real::new_const(format!("v{tag}_r"));
        let mut b = Builder {
            p,
            vars,
            leader,
            r,
            witness: None,
            tag: tag.to_string(),
        };
        let mut out = vec![b.in_leader_set()];
        let fb = b.vars.play(p, &b.leader, &known(&p.fallback));
        if super::fallback_required(p, kind) {
            out.push(fb.admissible.clone());
        }
        match kind {
            "cooperative" => {
                let w = b
                    .vars
                    .grid(&format!("v{tag}_w"), p.horizon, p.follower_inputs.len());
                let play = b.vars.play(p, &b.leader, &w);
                out.push(b.vars_in_uf(&w));
                out.push(b.succeeds(&play));
                out.push(b.leader_ok(&play));
                b.witness = Some(play);
            }
            "antagonistic" => out.push(b.leader_ok(&fb)),
            "adversarial" => {}
            other => return Err(format!("unknown plan kind `{other}`")),
        }
        if let Some(cap) = p.robustness_cap(p.leader.nnf.core()) {
            out.push(b.r.le(num(&cap)));
        }
        Ok((b, out))
    }

    /// A candidate fact: the recorded follower sequence (in `U_F`) against the plan, as
    /// the kind needs it.
    fn candidate(&mut self, kind: &str, follower: &[Vec<String>]) -> Result<Bool, String> {
        let p = self.p;
        let c = seq_in(follower)
            .filter(|c| {
                dynamics::check_shape(p, c, "follower", &p.follower_inputs).is_ok()
                    && dynamics::input_violation(&p.follower_set, c).is_none()
            })
            .ok_or("a recorded candidate is not a follower sequence in U_F")?;
        let play = self.vars.play(p, &self.leader, &known(&c));
        Ok(match kind {
            "cooperative" => self.succeeds(&play).implies(self.leader_ok(&play)),
            "antagonistic" => self.succeeds(&play).not(),
            _ => play.admissible.implies(self.leader_ok(&play)),
        })
    }

    /// A moving candidate fact (cooperative): the base sequence moved along its pivots
    /// by the rows' deltas from their nominal values; if that is a successful response
    /// in `U_F`, φL holds with margin r.
    fn moving(
        &mut self,
        base: &[Vec<String>],
        rows: &[MovingRowOut],
        pivots: &[PivotOut],
    ) -> Result<Bool, String> {
        let p = self.p;
        let base = seq_in(base)
            .filter(|s| dynamics::check_shape(p, s, "follower", &p.follower_inputs).is_ok())
            .ok_or("a moving candidate's base is malformed")?;
        let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
        let nominal = self.vars.play(p, &self.leader, &known(&zeros));
        let mut deltas = Vec::new();
        for mr in rows {
            let row = rows_in(p, std::slice::from_ref(&mr.row))?.remove(0);
            let n = rat_in(&mr.nominal).ok_or("a moving row's value is malformed")?;
            let mut d = Form::of(&row.mu, &nominal.forms[row.t]);
            d.k -= n;
            deltas.push(d);
        }
        let mut v = known(&base);
        for pv in pivots {
            if pv.t >= p.horizon
                || pv.input >= p.follower_inputs.len()
                || pv.coefs.len() != deltas.len()
            {
                return Err("a moving input is malformed".into());
            }
            for (c, d) in pv.coefs.iter().zip(&deltas) {
                let c = rat_in(c).ok_or("a moving coefficient is malformed")?;
                v[pv.t][pv.input].add(d, &c);
            }
        }
        let play = self.vars.play(p, &self.leader, &v);
        let premise = Bool::and(&[self.vars_in_uf(&v), self.succeeds(&play)]);
        Ok(premise.implies(self.leader_ok(&play)))
    }
}

impl Verifier<'_> {
    /// The relaxation of `kind` over `facts`; an error when a fact is malformed, does not
    /// belong to the kind, or is not sound as recorded.
    fn relaxation(&mut self, kind: &str, facts: &[FactOut]) -> Result<Relaxation, String> {
        let p = self.p;
        self.count += 1;
        let tag = format!("b{}", self.count);
        let (mut b, mut out) = Builder::for_kind(p, kind, &tag)?;
        let mut tangents: Vec<Sequence> = Vec::new();
        for (k, f) in facts.iter().enumerate() {
            let ftag = format!("{}c{k}", b.tag);
            self.fact(&mut b, kind, f, &ftag, &mut out, &mut tangents)?;
        }
        let leader: Vec<Vec<Real>> = b
            .leader
            .iter()
            .map(|row| row.iter().map(|f| b.vars.term(f)).collect())
            .collect();
        let mut effort_facts = Vec::new();
        let effort = effort_terms(p, &leader, &tangents, &tag, &mut effort_facts);
        let cost = Real::sub(&[
            Real::mul(&[num(&p.cost.effort_weight), effort]),
            Real::mul(&[num(&p.cost.robustness_weight), b.r.clone()]),
        ]);
        Ok(Relaxation {
            facts: out,
            effort_facts,
            r: b.r,
            cost,
        })
    }

    /// One recorded fact of a relaxation of `kind`, rebuilt into `out` (a tangent cut's
    /// plan into `tangents`, for the effort); an error when it is malformed, does not
    /// belong to the kind, or is not sound as recorded.
    fn fact(
        &mut self,
        b: &mut Builder,
        kind: &str,
        f: &FactOut,
        ftag: &str,
        out: &mut Vec<Bool>,
        tangents: &mut Vec<Sequence>,
    ) -> Result<(), String> {
        let p = self.p;
        // a path's soundness query (empty paths, response maps), decided here
        let mut check = |q: &[Bool]| {
            self.count += 1;
            let tag = format!("s{}", self.count);
            self.decide(q, &tag)
        };
        match f {
            FactOut::Candidate { follower } => out.push(b.candidate(kind, follower)?),
            FactOut::Moving { base, rows, pivots } => {
                if kind != "cooperative" {
                    return Err("a moving candidate in a non-cooperative relaxation".into());
                }
                out.push(b.moving(base, rows, pivots)?);
            }
            FactOut::Kkt { rows, objective } => {
                if kind != "cooperative" {
                    return Err("a KKT candidate in a non-cooperative relaxation".into());
                }
                let rows = rows_in(p, rows)?;
                let objective = rows_in(p, std::slice::from_ref(objective))?.remove(0);
                out.extend(b.kkt(&rows, &objective, ftag)?);
            }
            FactOut::EmptyPath { rows } => {
                if kind != "antagonistic" {
                    return Err("an empty path in a non-antagonistic relaxation".into());
                }
                let rows = rows_in(p, rows)?;
                out.push(b.empty_path(&rows, ftag, &mut check)?);
            }
            FactOut::Response {
                rows,
                offset,
                moving,
            } => {
                if kind != "antagonistic" {
                    return Err("a response map in a non-antagonistic relaxation".into());
                }
                let rows = rows_in(p, rows)?;
                out.push(b.response(offset, moving, &rows, &mut check)?);
            }
            FactOut::TangentCut { plan } => {
                let plan = seq_in(plan)
                    .filter(|s| dynamics::check_shape(p, s, "leader", &p.leader_inputs).is_ok())
                    .ok_or("a tangent cut's plan is malformed")?;
                tangents.push(plan);
            }
        }
        Ok(())
    }

    /// Re-derives one kind's proof: what it proves, the kind's cost bound and (when
    /// proven through the margin) its margin bound.
    pub(super) fn proof(&mut self, pr: &ProofOut) -> (Checked, KindBound, Option<Rat>) {
        let p = self.p;
        let bound = pr.bound.as_deref().and_then(rat_in);
        let fail = |why: String| ((false, why, Vec::new()), KindBound::Open, None);
        match pr.claim.as_str() {
            "no-plan" | "cost-at-least" => {
                let relax = match self.relaxation(pr.kind.as_str(), &pr.facts) {
                    Ok(r) => r,
                    Err(e) => return fail(e),
                };
                let mut facts = relax.facts;
                if pr.claim == "no-plan" {
                    self.count += 1;
                    let (ok, note, confirmed) = self.decide(&facts, &format!("p{}", self.count));
                    let note = if ok {
                        format!(
                            "re-derived: fresh Z3 solver, the verifier's encoding of {} facts, UNSAT",
                            pr.facts.len()
                        )
                    } else {
                        note
                    };
                    let proven = if ok {
                        KindBound::NoPlan
                    } else {
                        KindBound::Open
                    };
                    return ((ok, note, confirmed), proven, None);
                }
                let Some(b) = bound else {
                    return fail("a cost-at-least proof needs its bound".into());
                };
                // First through the margin: with effort ≥ 0 and w_r > 0, "no plan of the
                // relaxation has r > −b/w_r" gives cost ≥ b (the bound of a margin-first
                // step); the effort's facts stay out of that query. Else the cost itself.
                let (we, wr) = (&p.cost.effort_weight, &p.cost.robustness_weight);
                if !we.is_negative() && wr.is_positive() {
                    let mut q = facts.clone();
                    q.push(relax.r.gt(num(&(-&b / wr))));
                    self.count += 1;
                    let checked = self.decide(&q, &format!("p{}", self.count));
                    if checked.0 {
                        let note = format!(
                            "re-derived: fresh Z3 solver, the verifier's encoding of {} facts, UNSAT through the margin (r ≤ {}, effort ≥ 0)",
                            pr.facts.len(),
                            format_rational(&(-&b / wr))
                        );
                        let m = -&b / wr;
                        return ((true, note, checked.2), KindBound::AtLeast(b), Some(m));
                    }
                }
                facts.extend(relax.effort_facts);
                facts.push(relax.cost.lt(num(&b)));
                self.count += 1;
                let checked = self.decide(&facts, &format!("p{}", self.count));
                let ok = checked.0;
                (
                    checked,
                    if ok {
                        KindBound::AtLeast(b)
                    } else {
                        KindBound::Open
                    },
                    None,
                )
            }
            "no-plan-quantified" => {
                let checked = self.no_plan_quantified(pr.kind.as_str());
                let ok = checked.0;
                (
                    checked,
                    if ok {
                        KindBound::NoPlan
                    } else {
                        KindBound::Open
                    },
                    None,
                )
            }
            "margin-at-most-quantified" => {
                let margin = pr.margin.as_deref().and_then(|m| {
                    m.strip_prefix('>')
                        .map(|rest| match rest.strip_prefix('=') {
                            Some(v) => (v, false),
                            None => (rest, true),
                        })
                        .and_then(|(v, strict)| Some((rat_in(v)?, strict)))
                });
                let (Some((m, strict)), Some(b)) = (margin, bound) else {
                    return fail("a margin proof needs its margin and bound".into());
                };
                if p.cost.effort_weight.is_negative() || b != -(&p.cost.robustness_weight * &m) {
                    return fail(format!(
                        "the bound {} does not follow from the margin {}",
                        format_rational(&b),
                        format_rational(&m)
                    ));
                }
                let checked = self.margin_quantified(pr.kind.as_str(), &m, strict);
                let ok = checked.0;
                if ok {
                    (checked, KindBound::AtLeast(b), Some(m))
                } else {
                    (checked, KindBound::Open, None)
                }
            }
            other => fail(format!("unknown proof `{other}`")),
        }
    }
}

/// `l1`/`linf` effort by its linear form over fresh variables (exact at the least
/// value), `l2sq` by tangents at nine points of each input's range and at the recorded
/// plans; returns the effort term.
fn effort_terms(
    p: &crate::problem::Problem,
    leader: &[Vec<Real>],
    tangents: &[Sequence],
    tag: &str,
    out: &mut Vec<Bool>,
) -> Real {
    let mut parts = vec![num(&Rat::zero())];
    let two = Rat::from_integer(2.into());
    for (t, row) in leader.iter().enumerate() {
        match p.cost.norm {
            Norm::L1 => {
                for (j, u) in row.iter().enumerate() {
                    let a = Real::new_const(format!("v{tag}_abs{t}_{j}"));
                    out.push(a.ge(u));
                    out.push(a.ge(u.unary_minus()));
                    parts.push(a);
                }
            }
            Norm::Linf => {
                let m = Real::new_const(format!("v{tag}_max{t}"));
                out.push(m.ge(num(&Rat::zero())));
                for u in row {
                    out.push(m.ge(u));
                    out.push(m.ge(u.unary_minus()));
                }
                parts.push(m);
            }
            Norm::L2sq => {
                for (j, u) in row.iter().enumerate() {
                    let s = Real::new_const(format!("v{tag}_sq{t}_{j}"));
                    out.push(s.ge(num(&Rat::zero())));
                    let mut points: Vec<Rat> = tangents.iter().map(|pl| pl[t][j].clone()).collect();
                    if let (Some(lo), Some(hi)) = (&p.leader_set.lower[j], &p.leader_set.upper[j]) {
                        for k in 0..=8 {
                            points.push(lo + (hi - lo) * Rat::new(k.into(), 8.into()));
                        }
                    }
                    for a in points {
                        // s ≥ 2·a·u − a²
                        out.push(s.ge(Real::sub(&[
                            Real::mul(&[num(&(&two * &a)), u.clone()]),
                            num(&(&a * &a)),
                        ])));
                    }
                    parts.push(s);
                }
            }
        }
    }
    sum(parts)
}

/// The kinds a certificate's `cost_bound` and `optimal` are about.
fn asked_kinds(cert: &Certificate) -> Vec<&'static str> {
    if cert.follower_model == crate::game::FollowerModel::Adversarial {
        return vec!["adversarial"];
    }
    match cert.solution.as_deref() {
        Some("cooperative") | Some("plain") => vec!["cooperative"],
        Some("antagonistic") => vec!["antagonistic"],
        Some("adversarial") => vec!["adversarial"],
        _ => vec!["cooperative", "antagonistic"],
    }
}

/// Re-derives every proof of `cert` and checks `cost_bound`, `optimal` and the
/// alternatives' bounds against them: the claims (one per proof) and the problems.
pub(super) fn check_bounds(
    v: &mut Verifier,
    cert: &Certificate,
) -> (Vec<super::ClaimCheck>, Vec<String>) {
    let mut claims = Vec::new();
    let mut problems = Vec::new();
    let mut proven: HashMap<String, KindBound> = HashMap::new();
    let mut margins: HashMap<String, Rat> = HashMap::new();
    for pr in &cert.proofs {
        let ((ok, note, confirmed), b, m) = v.proof(pr);
        if let (true, Some(m)) = (ok, m) {
            margins.insert(pr.kind.as_str().to_string(), m);
        }
        claims.push(super::ClaimCheck {
            claim: format!("{}-{}", pr.kind.as_str(), pr.claim),
            ok,
            note,
            confirmed_by: confirmed,
        });
        if ok {
            proven.insert(pr.kind.as_str().to_string(), b);
        }
    }
    let kind_bound = |k: &str| proven.get(k).cloned().unwrap_or(KindBound::Open);
    let cost = cert.worst_case.as_ref().and_then(|w| rat_in(&w.cost));
    let certified = cert.certified == Some(true) || cert.solution.is_none();
    let bounds: Vec<KindBound> = asked_kinds(cert).iter().map(|k| kind_bound(k)).collect();
    let (least, optimal) = combined_claims(&bounds, cost.as_ref().filter(|_| certified));
    if let Some(b) = cert.cost_bound.as_deref() {
        match (rat_in(b), &least) {
            (Some(b), Some(l)) if &b <= l => {}
            _ => problems.push(format!(
                "cost_bound {b} is not backed by re-derived proofs for every kind asked for ({})",
                asked_kinds(cert).join(", ")
            )),
        }
    }
    if cert.optimal == Some(true) && !optimal {
        problems.push(format!(
            "`optimal` is not backed: the re-derived bound over {} is {}",
            asked_kinds(cert).join(" and "),
            least
                .as_ref()
                .map_or("none (a kind is open)".into(), format_rational)
        ));
    }
    check_margin(
        cert,
        &asked_kinds(cert),
        &kind_bound,
        &margins,
        &mut problems,
    );
    if let Some(alt) = &cert.alternatives {
        for (k, a) in [
            ("cooperative", &alt.cooperative),
            ("antagonistic", &alt.antagonistic),
        ] {
            let own = a.worst_case.as_ref().and_then(|w| rat_in(&w.cost));
            let backed = match (a.cost_bound.as_deref().map(rat_in), kind_bound(k)) {
                (None, _) => true,
                (Some(Some(b)), KindBound::AtLeast(l)) => b <= l,
                _ => false,
            };
            if !backed {
                problems.push(format!(
                    "the {k} alternative's cost_bound is not backed by a re-derived proof"
                ));
            }
            let opt_backed =
                matches!((kind_bound(k), &own), (KindBound::AtLeast(l), Some(c)) if &l == c);
            if a.optimal && !opt_backed {
                problems.push(format!(
                    "the {k} alternative's `optimal` is not backed by a re-derived proof"
                ));
            }
        }
    }
    (claims, problems)
}

/// `margin_bound` and `margin_optimal` against the re-derived proofs: the claimed bound
/// no lower than the largest re-derived margin bound over the kinds asked for (each kind
/// decided, every bound proven through the margin), and optimality only when the plan's
/// worst-case robustness meets it.
fn check_margin(
    cert: &Certificate,
    kinds: &[&str],
    kind_bound: &dyn Fn(&str) -> KindBound,
    margins: &HashMap<String, Rat>,
    problems: &mut Vec<String>,
) {
    if cert.margin_bound.is_none() && cert.margin_optimal != Some(true) {
        return;
    }
    let bounds: Vec<(KindBound, Option<Rat>)> = kinds
        .iter()
        .map(|k| (kind_bound(k), margins.get(*k).cloned()))
        .collect();
    let certified = cert.certified == Some(true);
    let robustness = cert
        .worst_case
        .as_ref()
        .and_then(|w| rat_in(&w.leader_robustness))
        .filter(|_| certified);
    let (largest, optimal) = combined_margin(&bounds, robustness.as_ref());
    let backed =
        |claimed: &str| matches!((rat_in(claimed), &largest), (Some(c), Some(l)) if &c >= l);
    match cert.margin_bound.as_deref() {
        Some(m) if !backed(m) => problems.push(format!(
            "margin_bound {m} is not backed by proofs through the margin for every kind asked for ({})",
            kinds.join(", ")
        )),
        None => problems.push("`margin_optimal` without a margin_bound".into()),
        _ => {}
    }
    let stated = cert.margin_bound.as_deref().and_then(rat_in);
    if cert.margin_optimal == Some(true) && (!optimal || stated != robustness) {
        problems.push(format!(
            "`margin_optimal` is not backed: the plan's worst-case robustness is {}, the margin_bound {}, the re-derived margin bound {}",
            robustness.as_ref().map_or("none".into(), format_rational),
            stated.as_ref().map_or("none".into(), format_rational),
            largest.as_ref().map_or("none".into(), format_rational)
        ));
    }
}

/// Whether `b` holds a quantifier anywhere.
fn quantified(b: &Bool) -> bool {
    fn go(d: &z3::ast::Dynamic) -> bool {
        d.kind() == z3::AstKind::Quantifier || (d.is_app() && d.children().iter().any(go))
    }
    go(&z3::ast::Dynamic::from_ast(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use z3::{SatResult, Solver};

    fn decide(q: &[Bool]) -> SatResult {
        let s = Solver::new();
        for f in q {
            s.assert(f);
        }
        s.check()
    }

    /// `verify`'s own projection of an empty path (`qe2`), point by point: at every plan of
    /// a grid over U_L, the projected formula ("no follower sequence in U_F meets the
    /// rows") holds exactly when a satisfiability query of its own, the plan fixed, finds
    /// no follower sequence meeting them. The paths are those a grid of plays follows.
    #[test]
    fn verifys_projection_of_a_path_is_exact_at_every_plan_of_a_grid() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/tiny/antagonistic_paths_1d.toml"
        );
        let p = Problem::load(std::path::Path::new(path)).expect("it loads");
        let q = |n: i64, d: i64| Rat::new(n.into(), d.into());
        let cube = |vals: &[Rat]| -> Vec<Sequence> {
            let mut out: Vec<Sequence> = vec![Vec::new()];
            for _ in 0..p.horizon {
                out = out
                    .into_iter()
                    .flat_map(|s| {
                        vals.iter().map(move |v| {
                            let mut s = s.clone();
                            s.push(vec![v.clone()]);
                            s
                        })
                    })
                    .collect();
            }
            out
        };
        let plans = cube(&[q(-2, 1), q(0, 1), q(1, 1), q(2, 1)]);
        let responses = cube(&[q(-1, 1), q(0, 1), q(1, 1)]);
        let mut paths: Vec<Vec<Row>> = Vec::new();
        for plan in &plans {
            for c in &responses {
                let traj = dynamics::simulate(&p, plan, c).expect("a play");
                if let Some(rows) = crate::relax::followed_path(&p, &traj) {
                    if !paths.contains(&rows) {
                        paths.push(rows);
                    }
                }
            }
        }
        assert!(paths.len() >= 3, "{} paths", paths.len());
        let (mut b, _) = Builder::for_kind(&p, "antagonistic", "t").expect("a relaxation");
        let mut check = |query: &[Bool]| -> Checked {
            (decide(query) == SatResult::Unsat, String::new(), Vec::new())
        };
        let probes = cube(&[q(-2, 1), q(-1, 2), q(0, 1), q(3, 4), q(1, 1), q(2, 1)]);
        let (mut empty, mut met) = (0, 0);
        for (k, rows) in paths.iter().enumerate() {
            let projected = b
                .empty_path(rows, &format!("t{k}"), &mut check)
                .expect("projected");
            assert!(!quantified(&projected));
            let v = b
                .vars
                .grid(&format!("q{k}"), p.horizon, p.follower_inputs.len());
            let meets = b
                .meets_succeed(&v, rows, &mut check, "the path")
                .expect("a path implies success");
            for probe in &probes {
                let mut fixed: Vec<Bool> = b
                    .leader
                    .iter()
                    .flatten()
                    .zip(probe.iter().flatten())
                    .map(|(f, x)| b.vars.term(f).eq(num(x)))
                    .collect();
                let holds = decide(&[fixed.clone(), vec![projected.clone()]].concat());
                fixed.extend(meets.iter().cloned());
                let someone = decide(&fixed);
                assert_ne!(holds, SatResult::Unknown);
                assert_eq!(
                    holds == SatResult::Sat,
                    someone == SatResult::Unsat,
                    "path {k} at the plan {}",
                    probe
                        .iter()
                        .map(|row| format_rational(&row[0]))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                if holds == SatResult::Sat {
                    empty += 1;
                } else {
                    met += 1;
                }
            }
        }
        assert!(
            empty > 0 && met > 0,
            "{empty} plans empty a path, {met} do not"
        );
    }

    #[test]
    fn a_play_unrolls_the_dynamics_as_forms() {
        let p = crate::problem::tests::case1();
        let mut vars = Vars::default();
        let u = vars.grid("u", p.horizon, 2);
        let zeros = vec![vec![Rat::zero(); 2]; p.horizon];
        let play = vars.play(&p, &u, &known(&zeros));
        // x = x + vx/2, vx = vx + u/2, x gets u/8: ∂x[2]/∂u[0][0] = 1/8 + 1/2·1/2
        let x2 = &play.forms[2][0];
        let u00 = *u[0][0].terms.keys().next().unwrap();
        assert_eq!(x2.terms[&u00], Rat::new(3.into(), 8.into()));
        assert_eq!(x2.k, p.initial[0]);
        assert!(
            !play.forms[2][1].terms.contains_key(&u00)
                || play.forms[2][1].terms[&u00] == Rat::new(1.into(), 2.into())
        );
    }
}
