//! The independent re-check of a certificate (`stackstl verify`).
//!
//! It shares nothing with the checker but the problem loader and the exact semantics:
//! every witness, counterexample and fallback is replayed in rationals, and every UNSAT
//! claim is re-derived with a fresh Z3 solver and a *different encoding* — states as
//! variables tied by the dynamics' equalities (not affine substitution), formulas
//! encoded straight from the core syntax with negation (not from NNF), and robustness
//! bounds from the recursive definition `ρ(φ) ≥ v` / `ρ(φ) > v` (not from the margin
//! shift of atoms). Optionally each UNSAT query is also written as SMT-LIB2 and handed to
//! `cvc5` for a second opinion.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use num_traits::{Signed, Zero};
use z3::ast::{Bool, Real};
use z3::{SatResult, Solver};

use crate::certificate::{rat_in, seq_in, Certificate, ClaimOut, FORMAT};
use crate::dynamics::{self, Sequence};
use crate::game::{cost, effort};
use crate::problem::{LinearSet, Problem};
use crate::rational::{format_rational, Rat};
use crate::stl::{self, Affine, Core, Ext};

mod affine;
mod bounds;

/// The outcome of one claim's re-check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClaimCheck {
    /// The claim's identifier.
    pub claim: String,
    /// Whether the re-check agrees with the certificate.
    pub ok: bool,
    /// What was found.
    pub note: String,
    /// Second solvers that confirmed it (with `--second-opinion`).
    pub confirmed_by: Vec<String>,
}

/// The outcome of verifying a certificate.
#[derive(Debug, Clone)]
pub struct Verification {
    /// Every claim re-checked, in certificate order.
    pub claims: Vec<ClaimCheck>,
    /// Problems with the certificate as a whole (verdict not supported, values inconsistent).
    pub problems: Vec<String>,
    /// The certificate's verdict.
    pub verdict: String,
    /// Engine annotations present in the certificate that `verify` does not re-derive
    /// (`margin_bracket`, `history`, …): reported, not accepted. (`optimal` and
    /// `cost_bound` are re-derived from `proofs`, and rejected when not backed.)
    pub unchecked: Vec<String>,
}

impl Verification {
    /// Whether the certificate is accepted.
    pub fn accepted(&self) -> bool {
        self.problems.is_empty() && self.claims.iter().all(|c| c.ok)
    }
}

/// Options of a verification.
#[derive(Debug, Clone, Default)]
pub struct VerifyOptions {
    /// Run `cvc5` on every UNSAT claim.
    pub second_opinion: bool,
    /// Where to write the SMT-LIB2 files (default: a temporary folder).
    pub smt2_dir: Option<PathBuf>,
    /// Per-query time limit.
    pub timeout: Option<Duration>,
}

/// The verifier's own encoding of a play: states are variables.
struct Play {
    /// Dynamics equalities and the follower's input bounds (hard facts).
    facts: Vec<Bool>,
    /// States `1..=N` in X.
    admissible: Bool,
    states: Vec<Vec<Real>>,
    /// The play's own variables: fresh follower inputs (if any) and the states `1..=N`.
    vars: Vec<Real>,
}

fn num(r: &Rat) -> Real {
    Real::from_big_rational(r)
}

fn lin(coefs: &[Rat], xs: &[Real], constant: &Rat) -> Real {
    let mut parts: Vec<Real> = coefs
        .iter()
        .zip(xs)
        .filter(|(c, _)| !c.is_zero())
        .map(|(c, x)| Real::mul(&[num(c), x.clone()]))
        .collect();
    parts.push(num(constant));
    sum(parts)
}

/// `Σ parts` (one part alone as itself: SMT-LIB has no unary `+`, which cvc5 rejects).
fn sum(mut parts: Vec<Real>) -> Real {
    match parts.len() {
        0 => num(&Rat::zero()),
        1 => parts.pop().expect("one part"),
        _ => Real::add(&parts),
    }
}

fn and(v: Vec<Bool>) -> Bool {
    if v.is_empty() {
        Bool::from_bool(true)
    } else {
        Bool::and(&v)
    }
}

fn or(v: Vec<Bool>) -> Bool {
    if v.is_empty() {
        Bool::from_bool(false)
    } else {
        Bool::or(&v)
    }
}

fn set_facts(set: &LinearSet, xs: &[Real], out: &mut Vec<Bool>) {
    for (i, x) in xs.iter().enumerate() {
        if let Some(lo) = &set.lower[i] {
            out.push(x.ge(num(lo)));
        }
        if let Some(hi) = &set.upper[i] {
            out.push(x.le(num(hi)));
        }
    }
    for c in &set.constraints {
        let e = lin(&c.coefs, xs, &c.constant);
        out.push(if c.strict {
            e.gt(num(&Rat::zero()))
        } else {
            e.ge(num(&Rat::zero()))
        });
    }
}

/// Leader inputs as terms: constants of a plan, or fresh variables constrained to `U_L`.
fn leader_terms(
    p: &Problem,
    plan: Option<&Sequence>,
    tag: &str,
    facts: &mut Vec<Bool>,
) -> Vec<Vec<Real>> {
    match plan {
        Some(plan) => plan.iter().map(|u| u.iter().map(num).collect()).collect(),
        None => (0..p.horizon)
            .map(|t| {
                let row: Vec<Real> = (0..p.leader_inputs.len())
                    .map(|j| Real::new_const(format!("v{tag}_l{t}_{j}")))
                    .collect();
                set_facts(&p.leader_set, &row, facts);
                row
            })
            .collect(),
    }
}

/// A play with state variables tied by the dynamics; the follower's inputs are fresh
/// variables in `U_F` (or the given sequence). Admissibility is returned apart.
fn encode_play(p: &Problem, leader: &[Vec<Real>], follower: Option<&Sequence>, tag: &str) -> Play {
    encode_play_with(p, leader, follower, None, tag)
}

/// [`encode_play`], or with the follower's inputs given as terms (`terms`, no `U_F`
/// facts: the caller states them where they belong).
fn encode_play_with(
    p: &Problem,
    leader: &[Vec<Real>],
    follower: Option<&Sequence>,
    terms: Option<&[Vec<Real>]>,
    tag: &str,
) -> Play {
    let n = p.n();
    let mut facts = Vec::new();
    let uf: Vec<Vec<Real>> = match (follower, terms) {
        (_, Some(ts)) => ts.to_vec(),
        (Some(seq), None) => seq.iter().map(|u| u.iter().map(num).collect()).collect(),
        (None, None) => (0..p.horizon)
            .map(|t| {
                let row: Vec<Real> = (0..p.follower_inputs.len())
                    .map(|j| Real::new_const(format!("v{tag}_w{t}_{j}")))
                    .collect();
                set_facts(&p.follower_set, &row, &mut facts);
                row
            })
            .collect(),
    };
    let states: Vec<Vec<Real>> = (0..=p.horizon)
        .map(|t| {
            (0..n)
                .map(|i| Real::new_const(format!("v{tag}_x{t}_{i}")))
                .collect()
        })
        .collect();
    for (x, x0) in states[0].iter().zip(p.initial.iter()) {
        facts.push(x.eq(num(x0)));
    }
    for t in 0..p.horizon {
        for (i, next) in states[t + 1].iter().enumerate() {
            let mut parts: Vec<Real> = vec![num(&p.c[i])];
            for (j, x) in states[t].iter().enumerate() {
                if !p.a[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.a[(i, j)]), x.clone()]));
                }
            }
            for (j, u) in leader[t].iter().enumerate() {
                if !p.b_leader[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.b_leader[(i, j)]), u.clone()]));
                }
            }
            for (j, w) in uf[t].iter().enumerate() {
                if !p.b_follower[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.b_follower[(i, j)]), w.clone()]));
                }
            }
            facts.push(next.eq(sum(parts)));
        }
    }
    let mut adm = Vec::new();
    for x in &states[1..] {
        set_facts(&p.state_set, x, &mut adm);
    }
    let mut vars: Vec<Real> = if follower.is_none() && terms.is_none() {
        uf.iter().flatten().cloned().collect()
    } else {
        Vec::new()
    };
    vars.extend(states.iter().flatten().cloned());
    Play {
        facts,
        admissible: and(adm),
        states,
        vars,
    }
}

/// Encodes truth and robustness bounds straight from the definitions.
struct Enc<'a> {
    states: &'a [Vec<Real>],
    memo: HashMap<(usize, usize, u8, Rat), Bool>,
}

impl<'a> Enc<'a> {
    fn new(states: &'a [Vec<Real>]) -> Enc<'a> {
        Enc {
            states,
            memo: HashMap::new(),
        }
    }

    /// `(x, 0) ⊨ f`, with a memo of its own.
    fn sat_ref(&self, f: &Core) -> Bool {
        Enc::new(self.states).sat(f, 0)
    }

    fn mu(&self, mu: &Affine, t: usize) -> Real {
        lin(&mu.coefs, &self.states[t], &mu.constant)
    }

    /// `(x, t) ⊨ f`.
    fn sat(&mut self, f: &Core, t: usize) -> Bool {
        self.go(f, t, 0, &Rat::zero())
    }

    /// mode 0: truth; 1: `ρ(f, t) ≥ v`; 2: `ρ(f, t) > v`.
    fn go(&mut self, f: &Core, t: usize, mode: u8, v: &Rat) -> Bool {
        let key = (f as *const Core as usize, t, mode, v.clone());
        if let Some(b) = self.memo.get(&key) {
            return b.clone();
        }
        let b = match f {
            Core::True => Bool::from_bool(true),
            Core::False => Bool::from_bool(false),
            Core::Atom { mu, strict } => {
                let m = self.mu(mu, t);
                match mode {
                    0 if *strict => m.gt(num(&Rat::zero())),
                    0 => m.ge(num(&Rat::zero())),
                    1 => m.ge(num(v)),
                    _ => m.gt(num(v)),
                }
            }
            Core::Not(g) => match mode {
                0 => self.go(g, t, 0, v).not(),
                // ρ(¬g) ≥ v ⟺ ρ(g) ≤ −v ⟺ ¬(ρ(g) > −v)
                1 => self.go(g, t, 2, &-v.clone()).not(),
                // ρ(¬g) > v ⟺ ρ(g) < −v ⟺ ¬(ρ(g) ≥ −v)
                _ => self.go(g, t, 1, &-v.clone()).not(),
            },
            Core::And(gs) => {
                let bs = gs.iter().map(|g| self.go(g, t, mode, v)).collect();
                and(bs)
            }
            Core::Or(gs) => {
                let bs = gs.iter().map(|g| self.go(g, t, mode, v)).collect();
                or(bs)
            }
            Core::Eventually(iv, g) => {
                let bs = (t + iv.a..=t + iv.b)
                    .map(|u| self.go(g, u, mode, v))
                    .collect();
                or(bs)
            }
            Core::Always(iv, g) => {
                let bs = (t + iv.a..=t + iv.b)
                    .map(|u| self.go(g, u, mode, v))
                    .collect();
                and(bs)
            }
            Core::Until(iv, a, g) => {
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut c = vec![self.go(g, u, mode, v)];
                    for w in t..=u {
                        c.push(self.go(a, w, mode, v));
                    }
                    opts.push(and(c));
                }
                or(opts)
            }
            Core::Release(iv, a, g) => {
                let mut conds = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut d = vec![self.go(g, u, mode, v)];
                    for w in t..=u {
                        d.push(self.go(a, w, mode, v));
                    }
                    conds.push(or(d));
                }
                and(conds)
            }
        };
        self.memo.insert(key, b.clone());
        b
    }
}

/// What one UNSAT claim asserts is impossible.
enum Query {
    /// successful ∧ ¬φL
    SuccessfulBreaks,
    /// successful ∧ ρ(φL) < v
    SuccessfulBelow(Rat),
    /// successful ∧ ρ(φL) ≤ v
    SuccessfulAtMost(Rat),
    /// successful
    Successful,
    /// admissible ∧ ¬φL
    AdmissibleBreaks,
    /// admissible ∧ ρ(φL) < v
    AdmissibleBelow(Rat),
    /// admissible ∧ ρ(φL) ≤ v
    AdmissibleAtMost(Rat),
}

struct Verifier<'a> {
    p: &'a Problem,
    plan: Sequence,
    opts: &'a VerifyOptions,
    smt2_dir: PathBuf,
    count: usize,
    /// The certificate's proofs (a no-plan claim is re-derived from its kind's facts).
    proofs: &'a [crate::certificate::ProofOut],
}

impl Verifier<'_> {
    /// Re-derives an UNSAT claim; returns (holds, note, confirmations).
    fn unsat(&mut self, q: Query) -> (bool, String, Vec<String>) {
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(self.p, Some(&self.plan), &tag, &mut facts);
        let play = encode_play(self.p, &leader, None, &tag);
        let mut enc = Enc {
            states: &play.states,
            memo: HashMap::new(),
        };
        facts.extend(play.facts.iter().cloned());
        facts.push(play.admissible.clone());
        let successful = matches!(
            q,
            Query::SuccessfulBreaks
                | Query::SuccessfulBelow(_)
                | Query::SuccessfulAtMost(_)
                | Query::Successful
        );
        if successful {
            facts.push(enc.sat(&self.p.follower.core, 0));
        }
        let leader = &self.p.leader.core;
        match &q {
            Query::SuccessfulBreaks | Query::AdmissibleBreaks => {
                facts.push(enc.sat(leader, 0).not())
            }
            Query::SuccessfulBelow(v) | Query::AdmissibleBelow(v) => {
                facts.push(enc.go(leader, 0, 1, v).not())
            }
            Query::SuccessfulAtMost(v) | Query::AdmissibleAtMost(v) => {
                facts.push(enc.go(leader, 0, 2, v).not())
            }
            Query::Successful => {}
        }
        self.decide(&facts, &tag)
    }

    /// Re-derives "no plan of this kind exists": the Boolean synthesis relaxation over
    /// the recorded candidates is infeasible (every candidate must lie in `U_F`).
    fn no_plan(&mut self, kind: &str, candidates: &[Sequence]) -> (bool, String, Vec<String>) {
        let p = self.p;
        if let Some(pr) = self
            .proofs
            .iter()
            .find(|pr| pr.kind == kind && pr.claim == "no-plan")
        {
            // the relaxation of the kind's own facts (points, paths, …)
            let pr = pr.clone();
            let mut v = Verifier {
                p,
                plan: self.plan.clone(),
                opts: self.opts,
                smt2_dir: self.smt2_dir.clone(),
                count: self.count + 1000,
                proofs: &[],
            };
            return v.proof(&pr).0;
        }
        for c in candidates {
            if dynamics::check_shape(p, c, "follower", &p.follower_inputs).is_err()
                || dynamics::input_violation(&p.follower_set, c).is_some()
            {
                return (
                    false,
                    "a recorded candidate is not a follower sequence in U_F".into(),
                    Vec::new(),
                );
            }
        }
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(p, None, &tag, &mut facts);
        let fb = encode_play(p, &leader, Some(&p.fallback), &format!("{tag}f"));
        facts.extend(fb.facts.iter().cloned());
        facts.push(fb.admissible.clone());
        let lead = &p.leader.core;
        let fol = &p.follower.core;
        match kind {
            "cooperative" => {
                let w = encode_play(p, &leader, None, &format!("{tag}w"));
                let mut e = Enc {
                    states: &w.states,
                    memo: HashMap::new(),
                };
                facts.extend(w.facts.iter().cloned());
                facts.push(w.admissible.clone());
                facts.push(e.sat(fol, 0));
                facts.push(e.sat(lead, 0));
            }
            "antagonistic" => {
                let mut e = Enc {
                    states: &fb.states,
                    memo: HashMap::new(),
                };
                facts.push(e.sat(lead, 0));
            }
            "adversarial" => {
                let mut e = Enc {
                    states: &fb.states,
                    memo: HashMap::new(),
                };
                facts.push(e.sat(lead, 0));
            }
            other => return (false, format!("unknown plan kind `{other}`"), Vec::new()),
        }
        for (k, c) in candidates.iter().enumerate() {
            let play = encode_play(p, &leader, Some(c), &format!("{tag}c{k}"));
            let mut e = Enc {
                states: &play.states,
                memo: HashMap::new(),
            };
            facts.extend(play.facts.iter().cloned());
            let succeeds = Bool::and(&[play.admissible.clone(), e.sat(fol, 0)]);
            facts.push(match kind {
                "cooperative" => succeeds.implies(e.sat(lead, 0)),
                "antagonistic" => succeeds.not(),
                _ => play.admissible.implies(e.sat(lead, 0)),
            });
        }
        self.decide(&facts, &tag)
    }

    /// Re-derives "no plan of this kind exists" from the exists-forall formula, encoded
    /// here from scratch (state variables quantified with the follower's inputs) and
    /// decided by Z3's default solver (MBQI — a different procedure from the engine's).
    fn no_plan_quantified(&mut self, kind: &str) -> (bool, String, Vec<String>) {
        self.quantified(kind, None)
    }

    /// Re-derives "no plan of this kind has a worst-case margin `≥ m`" (`> m` when
    /// strict) from the exists-forall formula, as [`Verifier::no_plan_quantified`].
    fn margin_quantified(
        &mut self,
        kind: &str,
        m: &Rat,
        strict: bool,
    ) -> (bool, String, Vec<String>) {
        self.quantified(kind, Some((m.clone(), strict)))
    }

    fn quantified(
        &mut self,
        kind: &str,
        margin: Option<(Rat, bool)>,
    ) -> (bool, String, Vec<String>) {
        let p = self.p;
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(p, None, &tag, &mut facts);
        let fb = encode_play(p, &leader, Some(&p.fallback), &format!("{tag}f"));
        facts.extend(fb.facts.iter().cloned());
        facts.push(fb.admissible.clone());
        let lead = &p.leader.core;
        let fol = &p.follower.core;
        let inner = encode_play(p, &leader, None, &format!("{tag}q"));
        let mut e = Enc {
            states: &inner.states,
            memo: HashMap::new(),
        };
        let succ = Bool::and(&[inner.admissible.clone(), e.sat(fol, 0)]);
        // φL, and with a margin, ρ(φL) ≥ m (> m when strict)
        let ok = |e: &mut Enc| match &margin {
            None => e.sat(lead, 0),
            Some((m, strict)) => Bool::and(&[
                e.sat(lead, 0),
                e.go(lead, 0, if *strict { 2 } else { 1 }, m),
            ]),
        };
        let body = match kind {
            "cooperative" => {
                let w = encode_play(p, &leader, None, &format!("{tag}w"));
                let mut ew = Enc::new(&w.states);
                facts.extend(w.facts.iter().cloned());
                facts.push(w.admissible.clone());
                facts.push(ew.sat(fol, 0));
                facts.push(ok(&mut ew));
                succ.implies(ok(&mut e))
            }
            "antagonistic" => {
                let mut ef = Enc::new(&fb.states);
                facts.push(ok(&mut ef));
                succ.not()
            }
            "adversarial" => inner.admissible.implies(ok(&mut e)),
            other => return (false, format!("unknown plan kind `{other}`"), Vec::new()),
        };
        let bound: Vec<&dyn z3::ast::Ast> =
            inner.vars.iter().map(|r| r as &dyn z3::ast::Ast).collect();
        facts.push(z3::ast::forall_const(
            &bound,
            &[],
            &and(inner.facts.clone()).implies(&body),
        ));
        self.decide_logic(&facts, &tag, "LRA")
    }

    /// Checks that `facts` are UNSAT with a fresh solver (and cvc5 when asked).
    fn decide(&self, facts: &[Bool], tag: &str) -> (bool, String, Vec<String>) {
        self.decide_logic(facts, tag, "QF_LRA")
    }

    fn decide_logic(&self, facts: &[Bool], tag: &str, logic: &str) -> (bool, String, Vec<String>) {
        let s = Solver::new();
        if let Some(t) = self.opts.timeout {
            let mut prm = z3::Params::new();
            prm.set_u32("timeout", crate::deadline::z3_ms(t));
            s.set_params(&prm);
        }
        for f in facts {
            s.assert(f);
        }
        let (holds, note) = match s.check() {
            SatResult::Unsat => (
                true,
                "re-derived: fresh Z3 solver, state-variable encoding, UNSAT".to_string(),
            ),
            SatResult::Sat => (
                false,
                "a fresh solver finds the query SATISFIABLE: the claim is false".to_string(),
            ),
            SatResult::Unknown => (
                false,
                format!(
                    "a fresh solver could not decide the query ({})",
                    s.get_reason_unknown().unwrap_or_default()
                ),
            ),
        };
        let mut confirmed = Vec::new();
        if holds && self.opts.second_opinion {
            match self.cvc5(&s, tag, logic) {
                Ok(Some(v)) => confirmed.push(v),
                Ok(None) => return (false, "cvc5 does not confirm UNSAT".into(), confirmed),
                Err(e) => return (false, format!("cvc5 could not be run: {e}"), confirmed),
            }
        }
        (holds, note, confirmed)
    }

    fn cvc5(&self, s: &Solver, tag: &str, logic: &str) -> Result<Option<String>, String> {
        std::fs::create_dir_all(&self.smt2_dir).map_err(|e| e.to_string())?;
        let path = self.smt2_dir.join(format!("claim-{tag}.smt2"));
        let script = format!("(set-logic {logic})\n{}", s.to_smt2());
        std::fs::write(&path, &script).map_err(|e| e.to_string())?;
        match crate::cvc5::check(&script, Duration::from_secs(600))? {
            crate::cvc5::Cvc5Answer::Unsat => Ok(Some(format!("cvc5 {}", cvc5_version()))),
            _ => Ok(None),
        }
    }
}

/// The installed cvc5's version (`1.0.3`), or `unknown`.
pub fn cvc5_version() -> String {
    crate::cvc5::version()
}

/// Replays a follower sequence: in U_F and admissible; the trajectory.
fn admissible(p: &Problem, plan: &Sequence, uf: &Sequence) -> Result<dynamics::Trajectory, String> {
    dynamics::check_shape(p, uf, "follower", &p.follower_inputs).map_err(|e| e.to_string())?;
    if let Some(v) = dynamics::input_violation(&p.follower_set, uf) {
        return Err(format!("follower input leaves U_F {v}"));
    }
    let traj = dynamics::simulate(p, plan, uf).map_err(|e| e.to_string())?;
    if let Some(v) = dynamics::state_violation(p, &traj) {
        return Err(format!("the play leaves X {v}"));
    }
    Ok(traj)
}

fn sat(f: &Core, traj: &dynamics::Trajectory) -> bool {
    stl::satisfied(f, traj, 0).unwrap_or(false)
}

fn rho(f: &Core, traj: &dynamics::Trajectory) -> Option<Rat> {
    match stl::robustness(f, traj, 0) {
        Ok(Ext::Fin(r)) => Some(r),
        _ => None,
    }
}

/// Where the SMT-LIB2 files of `--second-opinion` go.
fn smt2_dir(opts: &VerifyOptions) -> PathBuf {
    opts.smt2_dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("stackstl-verify-{}", std::process::id()))
    })
}

/// Verifies a certificate against a problem.
pub fn verify(p: &Problem, cert: &Certificate, opts: &VerifyOptions) -> Verification {
    let mut v = verify_claims(p, cert, opts);
    let mut bv = Verifier {
        p,
        plan: vec![vec![Rat::zero(); p.leader_inputs.len()]; p.horizon],
        opts,
        smt2_dir: smt2_dir(opts),
        count: 10_000,
        proofs: &cert.proofs,
    };
    let (claims, problems) = bounds::check_bounds(&mut bv, cert);
    v.claims.extend(claims);
    v.problems.extend(problems);
    let mut unchecked = Vec::new();
    let mut note = |present: bool, name: &str| {
        if present {
            unchecked.push(name.to_string());
        }
    };
    note(cert.margin_bracket.is_some(), "margin_bracket");
    note(!cert.history.is_empty(), "history");
    note(!cert.bisection.is_empty(), "bisection");
    note(cert.alternatives.is_some(), "alternatives");
    note(cert.milp.is_some(), "milp");
    v.unchecked = unchecked;
    v
}

fn verify_claims(p: &Problem, cert: &Certificate, opts: &VerifyOptions) -> Verification {
    let mut problems = Vec::new();
    let mut claims = Vec::new();
    if cert.format != FORMAT {
        problems.push(format!(
            "unknown format `{}` (expected `{FORMAT}`)",
            cert.format
        ));
    }
    if cert.problem.sha256 != p.source.sha256 {
        problems.push(format!(
            "the problem file's SHA-256 is {}, the certificate was made for {}",
            p.source.sha256, cert.problem.sha256
        ));
    }
    let plan = match cert.leader_plan.as_deref().map(seq_in) {
        Some(Some(s)) if dynamics::check_shape(p, &s, "leader", &p.leader_inputs).is_ok() => {
            Some(s)
        }
        Some(_) => {
            problems.push("the leader plan is malformed (shape or numbers)".into());
            None
        }
        None => None,
    };
    let fallback_ok = seq_in(&cert.fallback).is_some_and(|f| f == p.fallback);
    if !fallback_ok {
        problems.push("the certificate's fallback is not the problem's".into());
    }
    let candidates: Vec<Sequence> = cert
        .counterexamples
        .iter()
        .filter_map(|c| seq_in(&c.follower))
        .collect();
    if candidates.len() != cert.counterexamples.len() {
        problems.push("a recorded counterexample has a malformed number".into());
    }
    structure(p, cert, &candidates, &mut problems);
    let dir = smt2_dir(opts);
    let Some(plan) = plan else {
        match cert.verdict.as_str() {
            "no-plan" => {
                verify_no_plan(p, cert, opts, dir, &candidates, &mut claims, &mut problems)
            }
            "unknown" => {}
            other => problems.push(format!("a `{other}` certificate needs a leader plan")),
        }
        return Verification {
            claims,
            problems,
            verdict: cert.verdict.clone(),
            unchecked: Vec::new(),
        };
    };
    let mut v = Verifier {
        p,
        plan: plan.clone(),
        opts,
        smt2_dir: dir,
        count: 0,
        proofs: &cert.proofs,
    };
    let seq = |s: &Option<Vec<Vec<String>>>| s.as_deref().and_then(seq_in);
    let witness = seq(&cert.follower_witness);
    let cx = seq(&cert.counterexample);
    let worst_resp = cert.worst_case.as_ref().and_then(|w| seq(&w.response));
    let fallback_traj = dynamics::simulate(p, &plan, &p.fallback).ok();

    for c in &cert.claims {
        let value = c.value.as_deref().and_then(rat_in);
        let (ok, note, confirmed) = check_claim(
            &mut v,
            c,
            value,
            &plan,
            &witness,
            &cx,
            &worst_resp,
            &fallback_traj,
            &candidates,
        );
        let agrees = ok == c.holds;
        claims.push(ClaimCheck {
            claim: c.claim.clone(),
            ok: agrees,
            note,
            confirmed_by: confirmed,
        });
    }
    let has = |id: &str| cert.claims.iter().any(|c| c.claim == id && c.holds);
    let fails = |id: &str| cert.claims.iter().any(|c| c.claim == id && !c.holds);
    let supported = match cert.verdict.as_str() {
        "cooperative" => {
            cert.follower_model == "rational"
                && has("plan-in-bounds")
                && has("fallback-admissible")
                && has("witness-successful")
                && witness.is_some()
                && has("no-successful-response-breaks-leader")
        }
        "antagonistic" => {
            cert.follower_model == "rational"
                && has("plan-in-bounds")
                && has("fallback-admissible")
                && has("no-successful-response")
                && has("fallback-satisfies-leader")
        }
        "adversarial" => {
            cert.follower_model == "adversarial"
                && has("plan-in-bounds")
                && has("fallback-admissible")
                && has("no-admissible-response-breaks-leader")
        }
        "refuted" => {
            let rational = cert.follower_model == "rational";
            fails("plan-in-bounds")
                || fails("fallback-admissible")
                || (rational && has("counterexample-breaks-leader") && cx.is_some())
                || (!rational && has("counterexample-admissible-breaks-leader") && cx.is_some())
                || (rational && has("no-successful-response") && has("fallback-breaks-leader"))
        }
        "unknown" => true,
        other => {
            problems.push(format!("unknown verdict `{other}`"));
            true
        }
    };
    if !supported {
        problems.push(format!(
            "the claims do not support the verdict `{}`",
            cert.verdict
        ));
    }
    if matches!(
        cert.verdict.as_str(),
        "cooperative" | "antagonistic" | "adversarial"
    ) {
        check_worst_case(p, cert, &plan, &mut problems);
    } else if cert.verdict == "refuted" && cert.worst_case.is_some() {
        problems.push("a refuted plan has no worst case".into());
    }
    Verification {
        claims,
        problems,
        verdict: cert.verdict.clone(),
        unchecked: Vec::new(),
    }
}

/// Consistency of the certificate's parts, whatever its claims: a known follower model;
/// a witness only in cooperative (or refuted) certificates, a counterexample only in
/// refuted ones; every recorded counterexample a follower sequence in `U_F`; an
/// antagonistic worst case is the fallback play's, attained.
fn structure(p: &Problem, cert: &Certificate, candidates: &[Sequence], problems: &mut Vec<String>) {
    if !matches!(cert.follower_model.as_str(), "rational" | "adversarial") {
        problems.push(format!("unknown follower model `{}`", cert.follower_model));
    }
    if !matches!(cert.verdict.as_str(), "cooperative" | "refuted" | "unknown")
        && cert.follower_witness.is_some()
    {
        problems.push("only cooperative (or refuted) certificates carry a follower witness".into());
    }
    if !matches!(cert.verdict.as_str(), "refuted" | "unknown") && cert.counterexample.is_some() {
        problems.push("only refuted certificates carry a counterexample".into());
    }
    for s in candidates {
        let bad = dynamics::check_shape(p, s, "follower", &p.follower_inputs)
            .err()
            .map(|e| e.to_string())
            .or_else(|| dynamics::input_violation(&p.follower_set, s).map(|v| format!("{v}")));
        if let Some(why) = bad {
            problems.push(format!(
                "a recorded counterexample is not a follower sequence in U_F: {why}"
            ));
            break;
        }
    }
    if cert.verdict == "antagonistic" {
        if let Some(w) = &cert.worst_case {
            let fallback = w.response.as_deref().and_then(seq_in);
            if !w.attained || fallback.as_ref() != Some(&p.fallback) || w.upper.is_some() {
                problems.push(
                    "an antagonistic worst case is the fallback play's: attained, with the fallback as its response"
                        .into(),
                );
            }
        }
    }
}

fn verify_no_plan(
    p: &Problem,
    cert: &Certificate,
    opts: &VerifyOptions,
    dir: PathBuf,
    candidates: &[Sequence],
    claims: &mut Vec<ClaimCheck>,
    problems: &mut Vec<String>,
) {
    let mut v = Verifier {
        p,
        plan: vec![vec![Rat::zero(); p.leader_inputs.len()]; p.horizon],
        opts,
        smt2_dir: dir,
        count: 0,
        proofs: &cert.proofs,
    };
    for c in &cert.claims {
        let quantified = c
            .claim
            .strip_prefix("no-")
            .and_then(|k| k.strip_suffix("-plan-quantified"));
        let is_no_plan =
            c.method == "z3-unsat" && c.claim.starts_with("no-") && c.claim.ends_with("-plan");
        let (ok, note, confirmed) =
            if let (Some(kind), "z3-unsat") = (quantified, c.method.as_str()) {
                v.no_plan_quantified(kind)
            } else if is_no_plan {
                let kind = c
                    .claim
                    .trim_start_matches("no-")
                    .trim_end_matches("-plan")
                    .to_string();
                v.no_plan(&kind, candidates)
            } else {
                (
                    !c.holds,
                    format!(
                        "claim `{}` does not belong in a no-plan certificate",
                        c.claim
                    ),
                    Vec::new(),
                )
            };
        claims.push(ClaimCheck {
            claim: c.claim.clone(),
            ok: ok == c.holds,
            note,
            confirmed_by: confirmed,
        });
    }
    let kinds: Vec<&str> = cert
        .claims
        .iter()
        .filter(|c| c.holds)
        .map(|c| c.claim.trim_end_matches("-quantified"))
        .collect();
    let need: &[&str] = match (cert.follower_model.as_str(), cert.solution.as_deref()) {
        ("adversarial", _) => &["no-adversarial-plan"],
        (_, Some("cooperative")) => &["no-cooperative-plan"],
        (_, Some("antagonistic")) => &["no-antagonistic-plan"],
        _ => &["no-cooperative-plan", "no-antagonistic-plan"],
    };
    if !need.iter().all(|k| kinds.iter().any(|c| c == k)) {
        problems.push(format!(
            "a no-plan certificate needs the claims {}",
            need.join(" and ")
        ));
    }
    if cert.worst_case.is_some() {
        problems.push("a no-plan certificate has no worst case".into());
    }
}

fn check_worst_case(p: &Problem, cert: &Certificate, plan: &Sequence, problems: &mut Vec<String>) {
    let Some(w) = &cert.worst_case else {
        problems.push("a certified plan needs its worst case".into());
        return;
    };
    let (Some(r), Some(c), Some(e)) = (
        rat_in(&w.leader_robustness),
        rat_in(&w.cost),
        rat_in(&w.effort),
    ) else {
        problems.push("the worst case has a malformed number".into());
        return;
    };
    if e != effort(p.cost.norm, plan) {
        problems.push(format!(
            "the effort is {}, not {}",
            format_rational(&effort(p.cost.norm, plan)),
            w.effort
        ));
    }
    if c != cost(p, plan, &r) {
        problems.push(format!(
            "the cost of robustness {} is {}, not {}",
            w.leader_robustness,
            format_rational(&cost(p, plan, &r)),
            w.cost
        ));
    }
    let value_claim = |ids: &[&str]| {
        cert.claims.iter().any(|cl| {
            ids.contains(&cl.claim.as_str())
                && cl.holds
                && cl.value.as_deref().and_then(rat_in) == Some(r.clone())
        })
    };
    // An unattained worst case must come with its bracket: a replayed best response
    // (the response claim's value) strictly above r and within 10⁻⁶·(1 + |r|) of it.
    let bracketed = |id: &str| {
        let Some(upper) = w.upper.as_deref().and_then(rat_in) else {
            return false;
        };
        let delta = Rat::new(1.into(), 1_000_000.into()) * (Rat::from_integer(1.into()) + r.abs());
        upper > r
            && upper < &r + delta
            && w.response.is_some()
            && cert.claims.iter().any(|cl| {
                cl.claim == id
                    && cl.holds
                    && cl.value.as_deref().and_then(rat_in) == Some(upper.clone())
            })
    };
    let backed = match cert.verdict.as_str() {
        "antagonistic" => value_claim(&["fallback-satisfies-leader"]),
        "cooperative" => {
            value_claim(&["successful-robustness-at-least"])
                && if w.attained {
                    value_claim(&["worst-response-robustness"])
                } else {
                    value_claim(&["successful-robustness-above"])
                        && bracketed("worst-response-robustness")
                }
        }
        _ => {
            value_claim(&["admissible-robustness-at-least"])
                && if w.attained {
                    value_claim(&["worst-admissible-response-robustness"])
                } else {
                    value_claim(&["admissible-robustness-above"])
                        && bracketed("worst-admissible-response-robustness")
                }
        }
    };
    if !backed {
        problems.push(format!(
            "the worst-case robustness {} is not backed by matching claims",
            w.leader_robustness
        ));
    }
}

#[allow(clippy::too_many_arguments)]
fn check_claim(
    v: &mut Verifier,
    c: &ClaimOut,
    value: Option<Rat>,
    plan: &Sequence,
    witness: &Option<Sequence>,
    cx: &Option<Sequence>,
    worst: &Option<Sequence>,
    fallback_traj: &Option<dynamics::Trajectory>,
    candidates: &[Sequence],
) -> (bool, String, Vec<String>) {
    let p = v.p;
    let needs_value = || {
        (
            false,
            "the claim has no (valid) value".to_string(),
            Vec::new(),
        )
    };
    let replay = |ok: bool, note: String| (ok, note, Vec::new());
    let expect_method = |m: &str| c.method == m;
    let id = c.claim.as_str();
    let unsat_ids = [
        "no-successful-response-breaks-leader",
        "no-cooperative-plan",
        "no-antagonistic-plan",
        "no-adversarial-plan",
        "successful-robustness-at-least",
        "successful-robustness-above",
        "no-successful-response",
        "no-admissible-response-breaks-leader",
        "admissible-robustness-at-least",
        "admissible-robustness-above",
    ];
    let method_ok = if unsat_ids.contains(&id) {
        expect_method("z3-unsat")
    } else {
        expect_method("exact-replay")
    };
    if !method_ok {
        return (
            !c.holds,
            format!("claim `{id}` cannot be backed by `{}`", c.method),
            Vec::new(),
        );
    }
    match id {
        "plan-in-bounds" => {
            let bad = dynamics::input_violation(&p.leader_set, plan);
            replay(
                bad.is_none(),
                bad.map_or("replayed: the plan lies in U_L".into(), |b| {
                    format!("the plan leaves U_L {b}")
                }),
            )
        }
        "fallback-admissible" => match fallback_traj {
            Some(t) => {
                let bad = dynamics::state_violation(p, t);
                replay(
                    bad.is_none(),
                    bad.map_or("replayed: the fallback play stays in X".into(), |b| {
                        format!("the fallback play leaves X {b}")
                    }),
                )
            }
            None => replay(false, "the fallback play cannot be simulated".into()),
        },
        "witness-successful" => match witness {
            Some(w) => match admissible(p, plan, w) {
                Ok(t) if sat(&p.follower.core, &t) => {
                    replay(true, "replayed: admissible, follower spec holds".into())
                }
                Ok(_) => replay(
                    false,
                    "the witness does not satisfy the follower spec".into(),
                ),
                Err(e) => replay(false, format!("the witness is not admissible: {e}")),
            },
            None => replay(false, "no witness in the certificate".into()),
        },
        "counterexample-breaks-leader" | "counterexample-admissible-breaks-leader" => match cx {
            Some(s) => match admissible(p, plan, s) {
                Ok(t) => {
                    let succ = id == "counterexample-admissible-breaks-leader"
                        || sat(&p.follower.core, &t);
                    let breaks = !sat(&p.leader.core, &t);
                    replay(
                        succ && breaks,
                        format!(
                            "replayed: follower spec {}, leader spec {}",
                            if succ { "holds" } else { "fails" },
                            if breaks { "fails" } else { "holds" }
                        ),
                    )
                }
                Err(e) => replay(false, format!("the counterexample is not admissible: {e}")),
            },
            None => replay(false, "no counterexample in the certificate".into()),
        },
        "worst-response-robustness" | "worst-admissible-response-robustness" => {
            let Some(val) = value else {
                return needs_value();
            };
            match worst {
                Some(s) => match admissible(p, plan, s) {
                    Ok(t) => {
                        let member = id == "worst-admissible-response-robustness"
                            || sat(&p.follower.core, &t);
                        let r = rho(&p.leader.core, &t);
                        replay(
                            member && r.as_ref() == Some(&val),
                            format!(
                                "replayed: {} response, leader robustness {}",
                                if member {
                                    "a successful"
                                } else {
                                    "NOT a successful"
                                },
                                r.map_or("undefined".into(), |r| format_rational(&r))
                            ),
                        )
                    }
                    Err(e) => replay(
                        false,
                        format!("the worst-case response is not admissible: {e}"),
                    ),
                },
                None => replay(false, "no worst-case response in the certificate".into()),
            }
        }
        "fallback-satisfies-leader" | "fallback-breaks-leader" => match fallback_traj {
            Some(t) => {
                let s = sat(&p.leader.core, t);
                if id == "fallback-breaks-leader" {
                    replay(
                        !s,
                        format!(
                            "replayed: the leader spec {}",
                            if s { "holds" } else { "fails" }
                        ),
                    )
                } else {
                    let Some(val) = value else {
                        return needs_value();
                    };
                    let r = rho(&p.leader.core, t);
                    replay(
                        s && r.as_ref() == Some(&val),
                        format!(
                            "replayed: leader spec {}, robustness {}",
                            if s { "holds" } else { "fails" },
                            r.map_or("undefined".into(), |r| format_rational(&r))
                        ),
                    )
                }
            }
            None => replay(false, "the fallback play cannot be simulated".into()),
        },
        "no-successful-response-breaks-leader" => v.unsat(Query::SuccessfulBreaks),
        "no-successful-response" => v.unsat(Query::Successful),
        "no-admissible-response-breaks-leader" => v.unsat(Query::AdmissibleBreaks),
        "successful-robustness-at-least" => match value {
            Some(val) => v.unsat(Query::SuccessfulBelow(val)),
            None => needs_value(),
        },
        "successful-robustness-above" => match value {
            Some(val) => v.unsat(Query::SuccessfulAtMost(val)),
            None => needs_value(),
        },
        "admissible-robustness-at-least" => match value {
            Some(val) => v.unsat(Query::AdmissibleBelow(val)),
            None => needs_value(),
        },
        "admissible-robustness-above" => match value {
            Some(val) => v.unsat(Query::AdmissibleAtMost(val)),
            None => needs_value(),
        },
        "no-cooperative-plan" | "no-antagonistic-plan" | "no-adversarial-plan" => {
            let kind = id
                .trim_start_matches("no-")
                .trim_end_matches("-plan")
                .to_string();
            v.no_plan(&kind, candidates)
        }
        other => (!c.holds, format!("unknown claim `{other}`"), Vec::new()),
    }
}

/// Reads a certificate file (within [`crate::io::read_input`]'s size limit, duplicate keys
/// refused). A JSON or shape error is located (line, column, caret).
pub fn load_certificate(path: &Path) -> Result<Certificate, String> {
    // the size limit and the duplicate-key check of every JSON input
    let text = crate::io::read_input(path).map_err(|e| e.to_string())?;
    crate::io::check_unique_keys(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| {
        let name = path.display().to_string();
        let at = if e.line() == 0 {
            crate::diag::Location::file_only(&name)
        } else {
            let line_text = text.lines().nth(e.line() - 1).unwrap_or("").to_string();
            let column = e.column().clamp(1, line_text.chars().count() + 1);
            crate::diag::Location {
                file: name.clone(),
                line: e.line(),
                column,
                line_text,
                width: 1,
            }
        };
        crate::diag::render(
            &format!("{name} is not a stackstl certificate: {e}"),
            &at,
            Some("expected a certificate written by `stackstl synth` or `stackstl check` (README \"Certificates\")"),
        )
    })
}
