//! Why there is no plan (`synth --explain`, docs/DECISIONS.md "Why there is no plan"):
//! the smallest set of the leader spec's top-level conjuncts that cannot be guaranteed
//! together, found by re-running the same engine on modified problems (the leader spec
//! cut down to some conjuncts, [`Problem::with_leader_conjuncts`]), each answer a proven
//! one carried with its certificate; within each `G` conjunct of it a minimal window that
//! still conflicts; the follower sequences that defeat it; and whether the follower's own
//! task can succeed on any plan at all (one exact query).
//!
//! Every set of conjuncts is judged by a whole synthesis run: "no plan" is the run's
//! proven no-plan, "a plan" its certified plan, anything else undecided (never guessed).
//! Plans are monotone in the spec (a plan of `∧T` is one of `∧S` for `S ⊆ T`, and a
//! shorter `G` window is weaker), which is what lets a few runs stand for many sets.

use std::collections::BTreeMap;

use z3::{SatResult, Solver};

use crate::certificate::{
    self, Certificate, ConflictOut, ExplanationOut, FollowerTaskOut, SubOut, WindowAt, WindowOut,
};
pub use crate::certificate::{answer_of, conjuncts_on, follower_succeeds, subsets, Answer};
use crate::encode::{Encoder, Margin};
use crate::problem::{Problem, Window};
use crate::stl::{Core, Interval};
use crate::synth::{self, SynthError, SynthOptions};

/// Up to this many conjuncts, a minimal conflict is also checked to be minimum (every
/// set of one conjunct fewer judged); above it, only minimality (dropping any one).
pub const MINIMUM_UP_TO: usize = 6;

type Key = (Vec<usize>, Option<WindowAt>);

/// The search: the problem, the options every run uses, and the runs so far.
struct Search<'a> {
    p: &'a Problem,
    opts: &'a SynthOptions,
    runs: BTreeMap<Key, SubOut>,
}

impl Search<'_> {
    /// The modified problem's answer, run once per set.
    fn solve(&mut self, kept: &[usize], window: Option<WindowAt>) -> Result<SubOut, SynthError> {
        let key = (kept.to_vec(), window);
        if let Some(s) = self.runs.get(&key) {
            return Ok(s.clone());
        }
        let q = self.p.with_leader_conjuncts(kept, window.map(window_of));
        let run = synth::run(&q, self.opts, |_| {})?;
        let cert = certificate::from_run(&q, &run);
        let s = SubOut {
            conjuncts: kept.to_vec(),
            window,
            certificate: cert,
        };
        self.runs.insert(key, s.clone());
        Ok(s)
    }

    /// Whether a certified plan of a set already run covers `s` (a superset, no window).
    fn covered(&self, s: &[usize]) -> Option<SubOut> {
        self.runs
            .values()
            .find(|r| {
                r.window.is_none()
                    && answer_of(&r.certificate) == Answer::Plan
                    && s.iter().all(|k| r.conjuncts.contains(k))
            })
            .cloned()
    }

    /// A minimal conflict inside `start` (a proven conflict, `known` its run): each
    /// conjunct in turn dropped, and left out while the rest still has no plan.
    fn minimal(&mut self, start: SubOut) -> Result<(SubOut, Vec<SubOut>), SynthError> {
        let mut conflict = start;
        let mut drops: Vec<SubOut> = Vec::new();
        for x in conflict.conjuncts.clone() {
            let rest: Vec<usize> = conflict
                .conjuncts
                .iter()
                .copied()
                .filter(|&k| k != x)
                .collect();
            let r = self.solve(&rest, None)?;
            if answer_of(&r.certificate) == Answer::NoPlan {
                conflict = r;
            } else {
                drops.push(r);
            }
        }
        Ok((conflict, drops))
    }

    /// A minimal window of the `G` conjunct `x` (window `iv`) of `conflict` that still
    /// conflicts: the earliest end, then the latest start, by bisection; `tight` when
    /// both one-step-shorter windows give certified plans.
    fn window(
        &mut self,
        conflict: &SubOut,
        x: usize,
        iv: Interval,
    ) -> Result<WindowOut, SynthError> {
        let kept = conflict.conjuncts.clone();
        let at = |a, b| WindowAt { conjunct: x, a, b };
        let mut decided = true;
        let (mut lo, mut hi) = (iv.a, iv.b);
        while lo < hi {
            let mid = (lo + hi) / 2;
            match answer_of(&self.solve(&kept, Some(at(iv.a, mid)))?.certificate) {
                Answer::NoPlan => hi = mid,
                Answer::Plan => lo = mid + 1,
                Answer::Undecided => {
                    decided = false;
                    break;
                }
            }
        }
        let b = hi;
        let (mut lo, mut hi) = (iv.a, b);
        while decided && lo < hi {
            let mid = (lo + hi).div_ceil(2);
            match answer_of(&self.solve(&kept, Some(at(mid, b)))?.certificate) {
                Answer::NoPlan => lo = mid,
                Answer::Plan => hi = mid - 1,
                Answer::Undecided => {
                    decided = false;
                    break;
                }
            }
        }
        let a = lo;
        let conflict = if (a, b) == (iv.a, iv.b) {
            SubOut {
                window: Some(at(a, b)),
                ..conflict.clone()
            }
        } else {
            self.solve(&kept, Some(at(a, b)))?
        };
        let mut looser = Vec::new();
        if decided && b > a {
            looser.push(self.solve(&kept, Some(at(a, b - 1)))?);
            looser.push(self.solve(&kept, Some(at(a + 1, b)))?);
        }
        let tight = decided
            && looser
                .iter()
                .all(|s| answer_of(&s.certificate) == Answer::Plan);
        Ok(WindowOut {
            conflict,
            tight,
            looser,
        })
    }
}

fn window_of(w: WindowAt) -> Window {
    Window {
        conjunct: w.conjunct,
        interval: Interval { a: w.a, b: w.b },
    }
}

/// Why `p` has no plan (`cert`: its no-plan certificate, made with `opts`): a minimal (or
/// minimum) conflict of the leader spec's conjuncts with its proofs, minimal windows of
/// its `G` conjuncts, the follower sequences that defeat it, and whether the follower's
/// task can succeed at all. Every run uses `opts` (each its own time limit).
pub fn explain(
    p: &Problem,
    cert: &Certificate,
    opts: &SynthOptions,
) -> Result<ExplanationOut, SynthError> {
    let conjuncts = p.leader_conjuncts();
    let n = conjuncts.len();
    let mut s = Search {
        p,
        opts,
        runs: BTreeMap::new(),
    };
    let all: Vec<usize> = (0..n).collect();
    let mut start = SubOut {
        conjuncts: all.clone(),
        window: None,
        certificate: cert.clone(),
    };
    start.certificate.explanation = None;
    start.certificate.least_violating = None;
    s.runs.insert((all, None), start.clone());
    let (mut conflict, mut drops) = s.minimal(start)?;
    // minimum: every set one smaller than the conflict has a plan (monotone: so does
    // every smaller set); a smaller conflict found starts the search again from it
    let mut smaller = Vec::new();
    let mut size = if drops
        .iter()
        .all(|d| answer_of(&d.certificate) == Answer::Plan)
    {
        "minimal"
    } else {
        "not-shown-minimal"
    };
    while size == "minimal" && n <= MINIMUM_UP_TO {
        let k = conflict.conjuncts.len();
        let mut restart = None;
        let mut undecided = false;
        smaller.clear();
        for sub in subsets(n, k.saturating_sub(1)) {
            if k == 0 {
                break;
            }
            if let Some(c) = s.covered(&sub) {
                if !drops.contains(&c) && !smaller.contains(&c) {
                    smaller.push(c);
                }
                continue;
            }
            let r = s.solve(&sub, None)?;
            match answer_of(&r.certificate) {
                Answer::Plan => smaller.push(r),
                Answer::NoPlan => {
                    restart = Some(r);
                    break;
                }
                Answer::Undecided => undecided = true,
            }
        }
        match restart {
            Some(r) => {
                (conflict, drops) = s.minimal(r)?;
                if !drops
                    .iter()
                    .all(|d| answer_of(&d.certificate) == Answer::Plan)
                {
                    size = "not-shown-minimal";
                    smaller.clear();
                }
            }
            None if undecided => {
                smaller.clear();
                break;
            }
            None => {
                size = "minimum";
                break;
            }
        }
    }
    if size != "minimum" {
        smaller.clear();
    }
    let mut windows = Vec::new();
    for &x in &conflict.conjuncts.clone() {
        if let Some((_, Core::Always(iv, _))) = conjuncts.get(x) {
            if iv.a < iv.b {
                windows.push(s.window(&conflict, x, *iv)?);
            }
        }
    }
    let mut defeated_by: Vec<Vec<Vec<String>>> = Vec::new();
    for c in &conflict.certificate.counterexamples {
        if !defeated_by.contains(&c.follower) {
            defeated_by.push(c.follower.clone());
        }
    }
    Ok(ExplanationOut {
        conjuncts: conjuncts.into_iter().map(|(t, _)| t).collect(),
        under_counterexample: Vec::new(),
        conflict: Some(ConflictOut {
            conflict,
            size: size.into(),
            drops,
            smaller,
            windows,
            defeated_by,
        }),
        follower_task: (!p.is_plain()).then(|| follower_task(p, opts.timeout)),
    })
}

/// Whether the follower's task can succeed on some plan: one exact query for a leader
/// sequence in `U_L` and a follower sequence in `U_F` whose play stays in X and meets
/// the follower spec; a model is replayed exactly before it is believed.
pub fn follower_task(p: &Problem, timeout: Option<std::time::Duration>) -> FollowerTaskOut {
    let mut enc = Encoder::new(p);
    let ul = enc.fresh_leader("uL");
    let uf = enc.fresh_follower("uF");
    let play = enc.play(ul.clone(), uf.clone());
    let s = Solver::new();
    if let Some(t) = timeout {
        let mut prm = z3::Params::new();
        prm.set_u32("timeout", crate::deadline::z3_ms(t));
        s.set_params(&prm);
    }
    for f in play.facts.iter().cloned().chain([
        enc.inputs_in(&p.leader_set, &ul),
        enc.inputs_in(&p.follower_set, &uf),
        enc.admissible(&play),
        enc.formula(&play, &p.follower.nnf, 0, &Margin::None),
    ]) {
        s.assert(&f);
    }
    let unknown = FollowerTaskOut {
        answer: "unknown".into(),
        leader: None,
        follower: None,
    };
    match s.check() {
        SatResult::Unsat => FollowerTaskOut {
            answer: "infeasible".into(),
            leader: None,
            follower: None,
        },
        SatResult::Sat => {
            let Some(m) = s.get_model() else {
                return unknown;
            };
            let (Ok(l), Ok(f)) = (enc.values(&m, &ul), enc.values(&m, &uf)) else {
                return unknown;
            };
            if follower_succeeds(p, &l, &f) {
                FollowerTaskOut {
                    answer: "feasible".into(),
                    leader: Some(certificate::seq_out(&l)),
                    follower: Some(certificate::seq_out(&f)),
                }
            } else {
                unknown
            }
        }
        SatResult::Unknown => unknown,
    }
}

/// The `explanation` of a refuted `check` certificate with a counterexample: each
/// conjunct on the counterexample's play.
pub fn refuted(p: &Problem, cert: &Certificate) -> Option<ExplanationOut> {
    let leader = certificate::seq_in(cert.leader_plan.as_ref()?)?;
    let cx = certificate::seq_in(cert.counterexample.as_ref()?)?;
    Some(ExplanationOut {
        conjuncts: p.leader_conjuncts().into_iter().map(|(t, _)| t).collect(),
        under_counterexample: conjuncts_on(p, &leader, &cx)?,
        conflict: None,
        follower_task: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_enumerated() {
        assert_eq!(subsets(3, 2), vec![vec![0, 1], vec![0, 2], vec![1, 2]]);
        assert_eq!(subsets(3, 0), vec![Vec::<usize>::new()]);
        assert_eq!(subsets(6, 3).len(), 20);
    }
}
