//! The facts of a synthesis relaxation, as data.
//!
//! A synthesis step is a relaxation of the true ∃∀ problem: the "for every best
//! response" is replaced by finitely many instances, one per fact below. Every fact is
//! sound on its own (it holds for every valid plan of its kind), so the relaxation's
//! infeasibility, or its bound on the cost, holds for the true problem. The list is the
//! proof of a bound: a certificate records it, and `verify` rebuilds each fact with its
//! own encoding and re-derives the UNSAT claim (DECISIONS "Bounds as proofs").

use num_traits::Zero;

use crate::dynamics::{Sequence, Trajectory};
use crate::problem::{LinearSet, Problem};
use crate::rational::Rat;
use crate::stl::{self, Affine, Core};

mod response;
pub use response::{response_map, AffineResponse};

/// `μ(x[t]) ≥ 0` (or `> 0` when `strict`): one linear row of a play.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// The time step.
    pub t: usize,
    /// The affine function of the state.
    pub mu: Affine,
    /// Strict comparison.
    pub strict: bool,
}

impl Row {
    /// Whether the row holds on a trajectory.
    pub fn holds(&self, traj: &Trajectory) -> bool {
        let v = self.mu.eval(&traj[self.t]);
        if self.strict {
            v > Rat::zero()
        } else {
            v >= Rat::zero()
        }
    }
}

/// One fact of a relaxation: an instance of "for every best response".
#[derive(Debug, Clone, PartialEq)]
pub enum Fact {
    /// A fixed follower sequence `c` in `U_F`: cooperative, "if `c` is a successful
    /// response, φL holds on its play with margin r"; antagonistic, "`c` is not a
    /// successful response"; adversarial, "if `c` is admissible, φL holds with margin r".
    Candidate(Sequence),
    /// A follower sequence that moves with the plan (cooperative):
    /// `uF[s][j] = base[s][j] + Σ_k coefs[k]·(rows[k].μ(x[t_k]) − nominal[k])` on the
    /// nominal play `(uL, 0)`; the same implication as a candidate, with `U_F` in the
    /// premise. Sound for any such map.
    Moving {
        /// The counterexample it started from.
        base: Sequence,
        /// The rows kept tight, each with its value at the plan it was found for.
        rows: Vec<(Row, Rat)>,
        /// Per moving input `(s, j)`, its coefficient per row.
        pivots: Vec<((usize, usize), Vec<Rat>)>,
    },
    /// The minimizer `v` of `objective` over the polytope of `rows` (closed) and `U_F`,
    /// defined by its KKT conditions, asserted when the witness meets `rows` (then the
    /// polytope is non-empty and compact, and the minimizer exists); the same
    /// implication as a candidate for `v` (cooperative).
    Kkt {
        /// The path's rows (non-strict).
        rows: Vec<Row>,
        /// The leader atom minimized, at its time step.
        objective: Row,
    },
    /// No follower sequence in `U_F` meets every row on its play (antagonistic). Sound
    /// because the rows imply a successful response (they are a path of the follower
    /// spec plus the admissibility rows), and an antagonistic plan has none.
    EmptyPath(Vec<Row>),
    /// A follower sequence affine in the plan and a path (antagonistic): "`v(uL)` in
    /// `U_F` does not meet the path's rows on its play". Sound for any such map, as an
    /// empty path is: the rows imply a successful response, and an antagonistic plan
    /// has none. The map comes from a model-based projection of a counterexample's path
    /// ([`response_map`]), where the exact projection is past its budget.
    Response(AffineResponse),
    /// The `l2sq` effort's tangent cuts at a plan (`s ≥ 2·a·u − a²` at each of its
    /// entries `a`).
    TangentCut(Sequence),
}

impl Fact {
    /// The certificate's name of the fact's kind.
    pub fn name(&self) -> &'static str {
        match self {
            Fact::Candidate(_) => "candidate",
            Fact::Moving { .. } => "moving",
            Fact::Kkt { .. } => "kkt",
            Fact::EmptyPath(_) => "empty-path",
            Fact::Response(_) => "response",
            Fact::TangentCut(_) => "tangent-cut",
        }
    }
}

/// The rows of a set over the state at time `t`: its box ends and its inequalities.
pub fn set_rows(set: &LinearSet, t: usize) -> Vec<Row> {
    let n = set.names.len();
    let unit = |i: usize, sign: i64, k: &Rat| {
        let mut coefs = vec![Rat::zero(); n];
        coefs[i] = Rat::from_integer(sign.into());
        Affine {
            coefs,
            constant: k.clone(),
        }
    };
    let mut rows = Vec::new();
    for i in 0..n {
        if let Some(lo) = &set.lower[i] {
            rows.push(Row {
                t,
                mu: unit(i, 1, &-lo.clone()),
                strict: false,
            });
        }
        if let Some(hi) = &set.upper[i] {
            rows.push(Row {
                t,
                mu: unit(i, -1, hi),
                strict: false,
            });
        }
    }
    for c in &set.constraints {
        rows.push(Row {
            t,
            mu: Affine {
                coefs: c.coefs.clone(),
                constant: c.constant.clone(),
            },
            strict: c.strict,
        });
    }
    rows
}

/// The admissibility rows: `x[t] ∈ X` for `t = 1..N`.
pub fn admissibility_rows(p: &Problem) -> Vec<Row> {
    (1..=p.horizon)
        .flat_map(|t| set_rows(&p.state_set, t))
        .collect()
}

/// The path of the follower spec that `traj` follows, with the admissibility rows: a
/// conjunction of rows that holds on `traj` and implies "admissible and the follower
/// spec holds" on every play that meets it (for each disjunction, the first disjunct
/// that holds; for each window, the first time that works). `None` when `traj` does not
/// satisfy the spec or is not admissible.
pub fn followed_path(p: &Problem, traj: &Trajectory) -> Option<Vec<Row>> {
    let mut rows = Vec::new();
    if !path(p.follower.nnf.core(), traj, 0, &mut rows) {
        return None;
    }
    let adm = admissibility_rows(p);
    if !adm.iter().all(|r| r.holds(traj)) {
        return None;
    }
    rows.extend(adm);
    let mut unique: Vec<Row> = Vec::with_capacity(rows.len());
    for r in rows {
        if !unique.contains(&r) {
            unique.push(r);
        }
    }
    Some(unique)
}

/// Appends to `out` rows that hold on `traj` and imply `f` at `t`; `false` (with `out`
/// in any state) when `f` does not hold.
fn path(f: &Core, traj: &Trajectory, t: usize, out: &mut Vec<Row>) -> bool {
    path_in(f, traj, t, out, &mut std::collections::HashMap::new())
}

/// [`path`], a shared node at a time walked once (`seen`: whether it held; its rows are
/// in `out` from then on).
fn path_in(
    f: &Core,
    traj: &Trajectory,
    t: usize,
    out: &mut Vec<Row>,
    seen: &mut std::collections::HashMap<(usize, usize), bool>,
) -> bool {
    let holds = |g: &Core, u: usize| stl::satisfied(g, traj, u).unwrap_or(false);
    match f {
        Core::Shared(s) => {
            if let Some(&held) = seen.get(&(s.id(), t)) {
                return held;
            }
            let held = path_in(s.core(), traj, t, out, seen);
            seen.insert((s.id(), t), held);
            held
        }
        Core::True => true,
        Core::False => false,
        Core::Atom { mu, strict } => {
            let r = Row {
                t,
                mu: mu.clone(),
                strict: *strict,
            };
            let ok = r.holds(traj);
            out.push(r);
            ok
        }
        Core::Not(g) => match g.as_ref() {
            // ¬(μ ≥ 0) is −μ > 0; ¬(μ > 0) is −μ ≥ 0
            Core::Atom { mu, strict } => path(
                &Core::Atom {
                    mu: Affine {
                        coefs: mu.coefs.iter().map(|c| -c.clone()).collect(),
                        constant: -mu.constant.clone(),
                    },
                    strict: !strict,
                },
                traj,
                t,
                out,
            ),
            Core::True => false,
            Core::False => true,
            // not in negation normal form
            _ => false,
        },
        Core::And(gs) => gs.iter().all(|g| path_in(g, traj, t, out, seen)),
        Core::Or(gs) => match gs.iter().find(|g| holds(g, t)) {
            Some(g) => path_in(g, traj, t, out, seen),
            None => false,
        },
        Core::Eventually(iv, g) => match (t + iv.a..=t + iv.b).find(|&u| holds(g, u)) {
            Some(u) => path_in(g, traj, u, out, seen),
            None => false,
        },
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).all(|u| path_in(g, traj, u, out, seen)),
        Core::Until(iv, a, g) => {
            let switch =
                (t + iv.a..=t + iv.b).find(|&u| holds(g, u) && (t..=u).all(|w| holds(a, w)));
            match switch {
                Some(u) => {
                    path_in(g, traj, u, out, seen)
                        && (t..=u).all(|w| path_in(a, traj, w, out, seen))
                }
                None => false,
            }
        }
        Core::Release(iv, a, g) => (t + iv.a..=t + iv.b).all(|u| {
            // the dual of until: at each u, g holds at u or a held at some w ≤ u
            if holds(g, u) {
                path_in(g, traj, u, out, seen)
            } else {
                match (t..=u).find(|&w| holds(a, w)) {
                    Some(w) => path_in(a, traj, w, out, seen),
                    None => false,
                }
            }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem() -> Problem {
        Problem::from_toml(
            "path.toml",
            r#"
name = "path"
horizon = 3
[system]
state = ["x"]
leader_inputs = ["u"]
follower_inputs = ["w"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1]]
initial = [0]
[bounds]
state = { x = [-5, 5] }
leader = { u = [-1, 1] }
follower = { w = [-1, 1] }
[leader]
spec = "G[1,3] x <= 4"
[follower]
spec = "F[1,3] x >= 1 | G[1,3] x < -1/2"
"#,
        )
        .expect("valid problem")
    }

    fn traj(xs: &[i64]) -> Trajectory {
        xs.iter()
            .map(|&x| vec![Rat::from_integer(x.into())])
            .collect()
    }

    #[test]
    fn the_followed_path_holds_and_implies_the_spec() {
        let p = problem();
        let tr = traj(&[0, 0, 1, 2]);
        let rows = followed_path(&p, &tr).expect("the spec holds");
        assert!(rows.iter().all(|r| r.holds(&tr)));
        // the first disjunct, at its first time (t = 2), then X at t = 1..3
        assert_eq!(rows[0].t, 2);
        assert!(!rows[0].strict);
        assert_eq!(rows.len(), 1 + 2 * 3);
        // a trajectory meeting every row satisfies the spec
        let other = traj(&[0, -4, 3, 5]);
        assert!(rows.iter().all(|r| r.holds(&other)));
        assert!(stl::satisfied(p.follower.nnf.core(), &other, 0).unwrap());
    }

    #[test]
    fn the_path_keeps_strict_atoms_strict() {
        let p = problem();
        let tr = traj(&[0, -1, -1, -1]);
        let rows = followed_path(&p, &tr).expect("the second disjunct holds");
        assert_eq!(rows.iter().filter(|r| r.strict).count(), 3);
        assert!(followed_path(&p, &traj(&[0, 0, 0, 0])).is_none());
    }
}
