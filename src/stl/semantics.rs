//! Exact semantics of [`Core`] formulas on a finite state trace `x[0..L)`: Boolean
//! satisfaction and Donzé–Maler robustness, both computed in rationals, bottom-up, one
//! signal per sub-formula.
//!
//! The two answers are separate: at robustness 0, the Boolean semantics decides
//! (`μ ≥ 0` holds at `μ = 0`, `μ > 0` does not).

use std::fmt;

use thiserror::Error;

use super::core::{Core, Memo};
use crate::rational::{format_rational, Rat};

/// A robustness value: a rational, or ±∞ (the robustness of `true` / `false`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Ext {
    /// −∞
    NegInf,
    /// A finite value.
    Fin(Rat),
    /// +∞
    PosInf,
}

impl Ext {
    fn neg(self) -> Ext {
        match self {
            Ext::NegInf => Ext::PosInf,
            Ext::PosInf => Ext::NegInf,
            Ext::Fin(r) => Ext::Fin(-r),
        }
    }
    /// The finite value, if any.
    pub fn finite(&self) -> Option<&Rat> {
        match self {
            Ext::Fin(r) => Some(r),
            _ => None,
        }
    }
}

impl fmt::Display for Ext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ext::NegInf => write!(f, "-inf"),
            Ext::PosInf => write!(f, "inf"),
            Ext::Fin(r) => write!(f, "{}", format_rational(r)),
        }
    }
}

/// The trace is too short to evaluate the formula at the requested time.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the trace has {len} states (times 0..{last}), but evaluating at time {t} needs states up to time {needed}")]
pub struct TraceTooShort {
    /// States in the trace.
    pub len: usize,
    /// Its last time index.
    pub last: usize,
    /// The requested time.
    pub t: usize,
    /// The last time the formula looks at.
    pub needed: usize,
}

pub(super) fn check_len(f: &Core, trace: &[Vec<Rat>], t: usize) -> Result<usize, TraceTooShort> {
    let needed = t.saturating_add(f.horizon());
    if needed >= trace.len() {
        return Err(TraceTooShort {
            len: trace.len(),
            last: trace.len().saturating_sub(1),
            t,
            needed,
        });
    }
    Ok(trace.len())
}

/// Whether `(x, t) ⊨ f`.
pub fn satisfied(f: &Core, trace: &[Vec<Rat>], t: usize) -> Result<bool, TraceTooShort> {
    check_len(f, trace, t)?;
    Ok(bool_signal(f, trace)[t])
}

/// `ρ(f, x, t)`, exactly.
pub fn robustness(f: &Core, trace: &[Vec<Rat>], t: usize) -> Result<Ext, TraceTooShort> {
    check_len(f, trace, t)?;
    Ok(rob_signal(f, trace).swap_remove(t))
}

/// `ρ(f, x, t)` at every `t` the trace is long enough for (`t + horizon < len`), exactly.
pub fn robustness_signal(f: &Core, trace: &[Vec<Rat>]) -> Vec<Ext> {
    rob_signal(f, trace)
}

/// Number of times `t` at which `f` can be evaluated on a trace of length `len`.
fn valid(f: &Core, len: usize) -> usize {
    len.saturating_sub(f.horizon())
}

fn bool_signal(f: &Core, x: &[Vec<Rat>]) -> Vec<bool> {
    bools(f, x, &mut Memo::new())
}

/// The Boolean signal of `f`, each shared node's computed once (in `memo`).
fn bools(f: &Core, x: &[Vec<Rat>], memo: &mut Memo<(), Vec<bool>>) -> Vec<bool> {
    let n = valid(f, x.len());
    let mut bool_signal = |g: &Core, x: &[Vec<Rat>]| bools(g, x, memo);
    match f {
        Core::Shared(s) => memo.cached(s, (), |memo| bools(s.core(), x, memo)),
        Core::True => vec![true; n],
        Core::False => vec![false; n],
        Core::Atom { mu, strict } => (0..n)
            .map(|t| {
                let v = mu.eval(&x[t]);
                if *strict {
                    v > Rat::default()
                } else {
                    v >= Rat::default()
                }
            })
            .collect(),
        Core::Not(g) => bool_signal(g, x).into_iter().take(n).map(|b| !b).collect(),
        Core::And(gs) => {
            let sigs: Vec<_> = gs.iter().map(|g| bool_signal(g, x)).collect();
            (0..n).map(|t| sigs.iter().all(|s| s[t])).collect()
        }
        Core::Or(gs) => {
            let sigs: Vec<_> = gs.iter().map(|g| bool_signal(g, x)).collect();
            (0..n).map(|t| sigs.iter().any(|s| s[t])).collect()
        }
        Core::Eventually(iv, g) => {
            let c = counts(&bool_signal(g, x));
            (0..n).map(|t| c[t + iv.b + 1] > c[t + iv.a]).collect()
        }
        Core::Always(iv, g) => {
            let c = counts(&bool_signal(g, x));
            (0..n)
                .map(|t| c[t + iv.b + 1] - c[t + iv.a] == iv.b - iv.a + 1)
                .collect()
        }
        Core::Until(iv, a, b) => {
            // some u in [t+a, t+b] has b, and a holds on [t, u]: u before a's first
            // failure from t
            let (sa, sb) = (bool_signal(a, x), bool_signal(b, x));
            let fails = next_where(&sa, false);
            let cb = counts(&sb);
            (0..n)
                .map(|t| {
                    let hi = (t + iv.b).min(fails[t].saturating_sub(1));
                    fails[t] > t + iv.a && cb[hi + 1] > cb[t + iv.a]
                })
                .collect()
        }
        Core::Release(iv, a, b) => {
            // every u in [t+a, t+b] has b, or a somewhere on [t, u]: b needed only before
            // a's first success from t
            let (sa, sb) = (bool_signal(a, x), bool_signal(b, x));
            let holds = next_where(&sa, true);
            let cb = counts(&sb);
            (0..n)
                .map(|t| {
                    if holds[t] <= t + iv.a {
                        return true;
                    }
                    let hi = (t + iv.b).min(holds[t] - 1);
                    cb[hi + 1] - cb[t + iv.a] == hi + 1 - (t + iv.a)
                })
                .collect()
        }
    }
}

/// `c[k]` = how many of `s[..k]` are true (window counts in constant time).
fn counts(s: &[bool]) -> Vec<usize> {
    let mut c = Vec::with_capacity(s.len() + 1);
    c.push(0);
    for &b in s {
        c.push(c[c.len() - 1] + usize::from(b));
    }
    c
}

/// `r[t]` = the first `u ≥ t` with `s[u] == value`, or `s.len()`.
fn next_where(s: &[bool], value: bool) -> Vec<usize> {
    let mut r = vec![s.len(); s.len() + 1];
    for t in (0..s.len()).rev() {
        r[t] = if s[t] == value { t } else { r[t + 1] };
    }
    r
}

/// The extreme (`max`: the largest, else the smallest) of `s` over every window
/// `[t+a, t+b]`, `t = 0..n`, in one pass (a monotone deque of indices, Lemire's
/// streaming min/max): linear in the trace, whatever the window's length.
fn window_extreme(s: &[Ext], a: usize, b: usize, n: usize, max: bool) -> Vec<Ext> {
    let worse = |old: &Ext, new: &Ext| if max { old <= new } else { old >= new };
    let mut out = Vec::with_capacity(n);
    let mut dq: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    if n == 0 {
        return out;
    }
    for j in a..n + b {
        while dq.back().is_some_and(|&k| worse(&s[k], &s[j])) {
            dq.pop_back();
        }
        dq.push_back(j);
        if j >= b {
            let t = j - b;
            while dq.front().is_some_and(|&k| k < t + a) {
                dq.pop_front();
            }
            out.push(s[dq[0]].clone());
        }
    }
    out
}

fn min_of(it: impl Iterator<Item = Ext>) -> Ext {
    it.min().unwrap_or(Ext::PosInf)
}

fn max_of(it: impl Iterator<Item = Ext>) -> Ext {
    it.max().unwrap_or(Ext::NegInf)
}

pub(super) fn rob_signal(f: &Core, x: &[Vec<Rat>]) -> Vec<Ext> {
    robs(f, x, &mut Memo::new())
}

/// The robustness signal of `f`, each shared node's computed once (in `memo`).
pub(super) fn robs(f: &Core, x: &[Vec<Rat>], memo: &mut Memo<(), Vec<Ext>>) -> Vec<Ext> {
    let n = valid(f, x.len());
    let mut rob_signal = |g: &Core, x: &[Vec<Rat>]| robs(g, x, memo);
    match f {
        Core::Shared(s) => memo.cached(s, (), |memo| robs(s.core(), x, memo)),
        Core::True => vec![Ext::PosInf; n],
        Core::False => vec![Ext::NegInf; n],
        Core::Atom { mu, .. } => (0..n).map(|t| Ext::Fin(mu.eval(&x[t]))).collect(),
        Core::Not(g) => rob_signal(g, x).into_iter().take(n).map(Ext::neg).collect(),
        Core::And(gs) => {
            let sigs: Vec<_> = gs.iter().map(|g| rob_signal(g, x)).collect();
            (0..n)
                .map(|t| min_of(sigs.iter().map(|s| s[t].clone())))
                .collect()
        }
        Core::Or(gs) => {
            let sigs: Vec<_> = gs.iter().map(|g| rob_signal(g, x)).collect();
            (0..n)
                .map(|t| max_of(sigs.iter().map(|s| s[t].clone())))
                .collect()
        }
        Core::Eventually(iv, g) => window_extreme(&rob_signal(g, x), iv.a, iv.b, n, true),
        Core::Always(iv, g) => window_extreme(&rob_signal(g, x), iv.a, iv.b, n, false),
        Core::Until(iv, a, b) => until_signal(&rob_signal(a, x), &rob_signal(b, x), iv.a, iv.b, n),
        Core::Release(iv, a, b) => {
            // the dual: −ρ(¬a U ¬b)
            let neg = |v: Vec<Ext>| v.into_iter().map(Ext::neg).collect::<Vec<_>>();
            let (sa, sb) = (neg(rob_signal(a, x)), neg(rob_signal(b, x)));
            neg(until_signal(&sa, &sb, iv.a, iv.b, n))
        }
    }
}

/// The robust until `ρ(t) = max_{u ∈ [t+a, t+b]} min(sb[u], min sa[t..=u])`, `t = 0..n`,
/// in one backward pass. The part `min sa[t..t+a)` is a window minimum; for the rest, with
/// `s = t + a`, a deque holds the candidates `u ∈ [s, s+b−a]` with their values
/// `min(sb[u], min sa[s..=u])`, strictly increasing from the newest (front, smallest `u`)
/// to the oldest: a new `u` drops every newer-valued one it matches (they leave the window
/// first and every later cap keeps them no better), and the cap `sa[s]` that every older
/// candidate takes merges the ones it reaches into the youngest of them. Linear in the trace.
fn until_signal(sa: &[Ext], sb: &[Ext], a: usize, b: usize, n: usize) -> Vec<Ext> {
    if n == 0 {
        return Vec::new();
    }
    let prefix = if a == 0 {
        vec![Ext::PosInf; n]
    } else {
        window_extreme(sa, 0, a - 1, n, false)
    };
    let w = b - a;
    let mut tail = vec![Ext::NegInf; n];
    let mut dq: std::collections::VecDeque<(usize, Ext)> = std::collections::VecDeque::new();
    for s in (a..n + b).rev() {
        while dq.back().is_some_and(|(u, _)| *u > s + w) {
            dq.pop_back();
        }
        // every candidate u > s now needs sa[s] too
        let mut merged = None;
        while dq.back().is_some_and(|(_, e)| *e >= sa[s]) {
            merged = dq.pop_back().map(|(u, _)| u);
        }
        if let Some(u) = merged {
            dq.push_back((u, sa[s].clone()));
        }
        let e = sb[s].clone().min(sa[s].clone());
        while dq.front().is_some_and(|(_, f)| *f <= e) {
            dq.pop_front();
        }
        dq.push_front((s, e));
        if s < n + a {
            tail[s - a] = dq.back().map(|(_, e)| e.clone()).unwrap_or(Ext::NegInf);
        }
    }
    prefix
        .into_iter()
        .zip(tail)
        .map(|(p, f)| p.min(f))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::{nnf, parse, resolve, Scope};
    use super::*;
    use crate::rational::{int, rat};

    fn core(text: &str) -> Core {
        let scope = Scope {
            vars: vec!["x".into(), "y".into()],
            ..Scope::default()
        };
        resolve(&parse(text).unwrap(), &scope).unwrap()
    }

    /// A 1-D trace (y = 0) from integers.
    fn tr(xs: &[i64]) -> Vec<Vec<Rat>> {
        xs.iter().map(|&v| vec![int(v), int(0)]).collect()
    }

    fn rob(text: &str, xs: &[i64], t: usize) -> Ext {
        robustness(&core(text), &tr(xs), t).unwrap()
    }
    fn sat(text: &str, xs: &[i64], t: usize) -> bool {
        satisfied(&core(text), &tr(xs), t).unwrap()
    }
    fn fin(n: i64) -> Ext {
        Ext::Fin(int(n))
    }

    #[test]
    fn atoms_and_strictness_at_zero() {
        assert_eq!(rob("x >= 2", &[2], 0), fin(0));
        assert!(sat("x >= 2", &[2], 0));
        assert!(!sat("x > 2", &[2], 0));
        assert_eq!(rob("x > 2", &[2], 0), fin(0));
        assert!(sat("!(x > 2)", &[2], 0));
        assert!(!sat("!(x >= 2)", &[2], 0));
        assert_eq!(rob("!(x >= 2)", &[5], 0), fin(-3));
        assert_eq!(
            robustness(&core("x/3 >= 0"), &tr(&[1]), 0).unwrap(),
            Ext::Fin(rat(1, 3))
        );
        assert!(sat("x in [1, 2]", &[2], 0));
        assert!(!sat("x in [1, 2)", &[2], 0));
        assert_eq!(rob("x in [1, 3]", &[2], 0), fin(1));
    }

    #[test]
    fn eventually_always() {
        let xs = [0, 3, 1, 5, -2];
        // F[1,3] x >= 2: max(3,1,5) - 2 = 3
        assert_eq!(rob("F[1,3] x >= 2", &xs, 0), fin(3));
        // G[0,2] x >= 1: min(0,3,1) - 1 = -1
        assert_eq!(rob("G[0,2] x >= 1", &xs, 0), fin(-1));
        assert_eq!(rob("G[1,2] x >= 1", &xs, 0), fin(0));
        assert!(sat("G[1,2] x >= 1", &xs, 0));
        assert!(!sat("G[1,2] x > 1", &xs, 0));
        // evaluated later in the trace
        assert_eq!(rob("F[0,1] x >= 0", &xs, 3), fin(5));
        // G F nested: t=0: min over t' in {0,1} of max over [t', t'+2]
        // t'=0: max(0,3,1)=3; t'=1: max(3,1,5)=5 -> 3
        assert_eq!(rob("G[0,1] F[0,2] x >= 0", &xs, 0), fin(3));
    }

    #[test]
    fn inclusive_until() {
        // a = x >= 1, b = x >= 4; trace 2, 3, 5, 0
        let xs = [2, 3, 5, 0];
        // t'=2: b holds (5>=4) and a holds on [0,2] (2,3,5 >= 1): true
        assert!(sat("x >= 1 U[0,3] x >= 4", &xs, 0));
        // robustness: max over t' of min(ρb(t'), min ρa[0..t'])
        // t'=0: min(-2, 1) = -2; t'=1: min(-1, 1, 2) = -1;
        // t'=2: min(1, 1, 2, 4) = 1; t'=3: min(-4, ...,-1) = -4  -> 1
        assert_eq!(rob("x >= 1 U[0,3] x >= 4", &xs, 0), fin(1));
        // inclusive: a must hold at t' too. b at t'=1 needs a at 1: x=0 fails a.
        let ys = [1, 4, 0];
        assert!(sat("x >= 1 U[1,1] x >= 4", &ys, 0));
        assert!(!sat("x >= 5 U[1,1] x >= 4", &ys, 0));
        let zs = [1, 0, 0];
        assert!(
            !sat("x >= 1 U[1,1] x >= 0", &zs, 0),
            "φ1 must hold at t' as well"
        );
    }

    #[test]
    fn release_is_dual() {
        let xs = [2, 3, 5, 0];
        let a = rob("x >= 1 R[0,3] x >= 4", &xs, 0);
        let b = rob("!(!(x >= 1) U[0,3] !(x >= 4))", &xs, 0);
        assert_eq!(a, b);
        // by hand: min over t' of max(ρb(t'), max ρa[0..t'])
        // t'=0: max(-2, 1) = 1; t'=1: max(-1, 1, 2) = 2; t'=2: max(1, 4)=4; t'=3: max(-4, 4)=4
        assert_eq!(a, fin(1));
    }

    #[test]
    fn true_false_and_infinities() {
        assert_eq!(rob("true", &[0], 0), Ext::PosInf);
        assert_eq!(rob("false | x >= 1", &[3], 0), fin(2));
        assert_eq!(rob("true & x >= 1", &[3], 0), fin(2));
        assert!(Ext::NegInf < fin(-1000) && fin(1000) < Ext::PosInf);
    }

    #[test]
    fn short_trace_is_an_error() {
        let e = robustness(&core("F[0,5] x >= 0"), &tr(&[1, 2]), 0).unwrap_err();
        assert_eq!(e.needed, 5);
        assert!(satisfied(&core("x >= 0"), &tr(&[1]), 1).is_err());
    }

    #[test]
    fn nnf_preserves_both_semantics() {
        let xs = [2, 3, 5, 0, -1, 4];
        for f in [
            "!(x >= 1 U[0,3] x >= 4)",
            "!G[0,2] (x > 1 -> F[0,2] x < 0)",
            "(x >= 1) <-> !(x > 3)",
            "!(x in [0, 3] R[1,2] x >= 2)",
        ] {
            let c = core(f);
            let n = nnf(&c);
            for t in 0..xs.len() - c.horizon() {
                assert_eq!(
                    rob_signal(&c, &tr(&xs))[t],
                    rob_signal(n.core(), &tr(&xs))[t],
                    "{f}"
                );
                assert_eq!(
                    bool_signal(&c, &tr(&xs))[t],
                    bool_signal(n.core(), &tr(&xs))[t],
                    "{f}"
                );
            }
        }
    }

    #[test]
    fn margin_form_matches_robustness() {
        let xs = [2, 3, 5, 0, -1, 4];
        let c = core("G[0,2] (x >= 1 | F[0,2] x > 4)");
        let n = nnf(&c);
        let r = robustness(&c, &tr(&xs), 0).unwrap();
        assert_eq!(r, fin(1));
        for m in [rat(-1, 2), int(0), rat(1, 2), int(1), rat(3, 2)] {
            let ge = satisfied(n.with_margin(&m).core(), &tr(&xs), 0).unwrap();
            let gt = satisfied(n.with_strict_margin(&m).core(), &tr(&xs), 0).unwrap();
            assert_eq!(ge, r >= Ext::Fin(m.clone()), "margin {m}");
            assert_eq!(gt, r > Ext::Fin(m.clone()), "strict margin {m}");
        }
    }

    /// The windowed operators (sliding extremes, window counts, the running prefix of
    /// until/release) against their definitions, on every window of pseudo-random traces.
    #[test]
    fn windows_match_their_definitions() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % 7) as i64 - 3
        };
        for _ in 0..40 {
            let xs: Vec<i64> = (0..24).map(|_| next()).collect();
            let x = tr(&xs);
            for (a, b) in [
                (0, 0),
                (0, 3),
                (1, 4),
                (2, 2),
                (0, 9),
                (3, 7),
                (1, 1),
                (5, 12),
            ] {
                for text in [
                    format!("F[{a},{b}] x >= 0"),
                    format!("G[{a},{b}] x > 0"),
                    format!("(x >= -1) U[{a},{b}] (x >= 2)"),
                    format!("(x >= 1) R[{a},{b}] (x > -2)"),
                ] {
                    let f = core(&text);
                    let fast_rob = rob_signal(&f, &x);
                    let fast_sat = bool_signal(&f, &x);
                    let (p, q) = match &f {
                        Core::Until(_, p, q) | Core::Release(_, p, q) => {
                            ((**p).clone(), (**q).clone())
                        }
                        Core::Eventually(_, g) | Core::Always(_, g) => {
                            ((**g).clone(), (**g).clone())
                        }
                        _ => unreachable!(),
                    };
                    let (ra, rb) = (rob_signal(&p, &x), rob_signal(&q, &x));
                    let (ba, bb) = (bool_signal(&p, &x), bool_signal(&q, &x));
                    for t in 0..fast_rob.len() {
                        let w = t + a..=t + b;
                        let (rob, sat) = match &f {
                            Core::Eventually(..) => (
                                w.clone().map(|u| ra[u].clone()).max().unwrap(),
                                w.clone().any(|u| ba[u]),
                            ),
                            Core::Always(..) => (
                                w.clone().map(|u| ra[u].clone()).min().unwrap(),
                                w.clone().all(|u| ba[u]),
                            ),
                            Core::Until(..) => (
                                w.clone()
                                    .map(|u| {
                                        let pre = (t..=u).map(|v| ra[v].clone()).min().unwrap();
                                        rb[u].clone().min(pre)
                                    })
                                    .max()
                                    .unwrap(),
                                w.clone().any(|u| bb[u] && (t..=u).all(|v| ba[v])),
                            ),
                            _ => (
                                w.clone()
                                    .map(|u| {
                                        let pre = (t..=u).map(|v| ra[v].clone()).max().unwrap();
                                        rb[u].clone().max(pre)
                                    })
                                    .min()
                                    .unwrap(),
                                w.clone().all(|u| bb[u] || (t..=u).any(|v| ba[v])),
                            ),
                        };
                        assert_eq!(fast_rob[t], rob, "{text} at {t} on {xs:?}");
                        assert_eq!(fast_sat[t], sat, "{text} at {t} on {xs:?}");
                    }
                }
            }
        }
    }
}
