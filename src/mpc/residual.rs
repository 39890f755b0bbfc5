//! The game of a closed-loop step (docs/DESIGN.md §9): the past fixed, what is left a
//! problem of its own. A spec read over the whole trajectory `x[0..=N]` at time 0 becomes
//! a spec over the remaining trajectory `x[k..=N]` (shifted to start at 0) with the same
//! truth value and the same robustness on every continuation: each sub-formula evaluated
//! at a past time `t < k` is expanded over its window, an atom at a past time becomes the
//! constant atom of its value (`0 >= −v`, robustness `v`, its strictness kept), and a
//! window's part at or after `k` stays one operator with its window shifted by `k`.
//!
//! Exactness, operator by operator (`A = max(t+a, k)`, `B = t+b`, shifted by `k`):
//! `F[a,b] φ @t = ⋁_{u<k} φ@u ∨ F[A−k,B−k] φ`; `G` dually; the inclusive until
//! `φ U[a,b] ψ @t = ⋁_{u<k} (ψ@u ∧ ⋀_{s∈[t,u]} φ@s) ∨ (⋀_{s∈[t,k)} φ@s ∧ φ U[A−k,B−k] ψ)`,
//! since `φ` must hold on `[t,u]` and the part `[t,k)` is common to every `u ≥ k`
//! (min and max distribute, so robustness is kept too); release is its dual. A chain
//! of constant atoms of one strictness folds to its min (∧) or max (∨): the same truth
//! and robustness.

use num_traits::Zero;

use crate::stl::{Affine, Core, Memo};
use crate::stl::{Formula, Interval, Kind, LinExpr};

use crate::rational::Rat;

/// `f` at time 0 of the whole trajectory, as a formula over `x[k..]` shifted to 0;
/// `past` holds the states `x[0..k]` (at least `k` of them).
pub fn residual(f: &Core, past: &[Vec<Rat>], k: usize) -> Core {
    if k == 0 {
        return f.clone();
    }
    simplify(at(f, 0, past, k, &mut Memo::new()))
}

/// `f` evaluated at absolute time `t`, as a formula at shifted time 0; a shared node at a
/// past time expanded once (`memo`, by time), and shared again.
fn at(f: &Core, t: usize, past: &[Vec<Rat>], k: usize, memo: &mut Memo<usize, Core>) -> Core {
    if t >= k {
        // only states at or after t: the operator itself, delayed by t − k
        return if t == k {
            f.clone()
        } else {
            let d = t - k;
            Core::Eventually(Interval { a: d, b: d }, Box::new(f.clone()))
        };
    }
    let mut sub = |g: &Core, u: usize| at(g, u, past, k, memo);
    match f {
        Core::Shared(s) => {
            memo.cached(s, t, |memo| s.map(simplify(at(s.core(), t, past, k, memo))))
        }
        Core::True | Core::False => f.clone(),
        Core::Atom { mu, strict } => constant(mu.eval(&past[t]), *strict, mu.coefs.len()),
        Core::Not(g) => Core::Not(Box::new(sub(g, t))),
        Core::And(gs) => Core::And(gs.iter().map(|g| sub(g, t)).collect()),
        Core::Or(gs) => Core::Or(gs.iter().map(|g| sub(g, t)).collect()),
        Core::Eventually(iv, g) | Core::Always(iv, g) => {
            let (lo, hi) = (t + iv.a, t + iv.b);
            let mut parts: Vec<Core> = (lo..=hi.min(k - 1)).map(|u| sub(g, u)).collect();
            if hi >= k {
                let w = Interval {
                    a: lo.max(k) - k,
                    b: hi - k,
                };
                parts.push(match f {
                    Core::Eventually(..) => Core::Eventually(w, g.clone()),
                    _ => Core::Always(w, g.clone()),
                });
            }
            match f {
                Core::Eventually(..) => Core::Or(parts),
                _ => Core::And(parts),
            }
        }
        Core::Until(iv, p, q) | Core::Release(iv, p, q) => {
            let until = matches!(f, Core::Until(..));
            // until: ⋁_u (ψ@u ∧ ⋀_{s≤u} φ@s); release: ⋀_u (ψ@u ∨ ⋁_{s≤u} φ@s)
            let inner = |v: Vec<Core>| if until { Core::And(v) } else { Core::Or(v) };
            let (lo, hi) = (t + iv.a, t + iv.b);
            let mut parts = Vec::new();
            for u in lo..=hi.min(k - 1) {
                let mut v = vec![sub(q, u)];
                v.extend((t..=u).map(|s| sub(p, s)));
                parts.push(inner(v));
            }
            if hi >= k {
                let w = Interval {
                    a: lo.max(k) - k,
                    b: hi - k,
                };
                let mut v: Vec<Core> = (t..k).map(|s| sub(p, s)).collect();
                v.push(if until {
                    Core::Until(w, p.clone(), q.clone())
                } else {
                    Core::Release(w, p.clone(), q.clone())
                });
                parts.push(inner(v));
            }
            if until {
                Core::Or(parts)
            } else {
                Core::And(parts)
            }
        }
    }
}

/// The constant atom of value `v`: `0 + v ≥ 0` (or `> 0`), robustness `v`.
fn constant(v: Rat, strict: bool, n: usize) -> Core {
    Core::Atom {
        mu: Affine {
            coefs: vec![Rat::zero(); n],
            constant: v,
        },
        strict,
    }
}

/// Flattens nested chains, drops `true` from ∧ (`false` from ∨), folds constant atoms of
/// one strictness to their min (∧) or max (∨), a negated constant atom to its NNF
/// (`¬(v ≥ 0) ≡ −v > 0`): every step keeps truth and robustness.
fn simplify(f: Core) -> Core {
    match f {
        Core::Not(g) => match simplify(*g) {
            Core::Atom { mu, strict } if mu.is_constant() => Core::Atom {
                mu: mu.neg(),
                strict: !strict,
            },
            Core::True => Core::False,
            Core::False => Core::True,
            g => Core::Not(Box::new(g)),
        },
        Core::And(gs) => chain(gs, true),
        Core::Or(gs) => chain(gs, false),
        Core::Eventually(iv, g) => Core::Eventually(iv, Box::new(simplify(*g))),
        Core::Always(iv, g) => Core::Always(iv, Box::new(simplify(*g))),
        Core::Until(iv, p, q) => Core::Until(iv, Box::new(simplify(*p)), Box::new(simplify(*q))),
        Core::Release(iv, p, q) => {
            Core::Release(iv, Box::new(simplify(*p)), Box::new(simplify(*q)))
        }
        other => other,
    }
}

/// A simplified ∧ (`and`) or ∨ chain.
fn chain(gs: Vec<Core>, and: bool) -> Core {
    let mut flat = Vec::new();
    let mut work: Vec<Core> = gs.into_iter().rev().collect();
    while let Some(g) = work.pop() {
        match simplify(g) {
            Core::And(hs) if and => work.extend(hs.into_iter().rev()),
            Core::Or(hs) if !and => work.extend(hs.into_iter().rev()),
            g => flat.push(g),
        }
    }
    // the absorbing element decides; the neutral one drops out
    let (absorbing, neutral) = if and {
        (Core::False, Core::True)
    } else {
        (Core::True, Core::False)
    };
    if flat.contains(&absorbing) {
        return absorbing;
    }
    let mut folded: [Option<Core>; 2] = [None, None];
    let mut out = Vec::new();
    for g in flat {
        match g {
            Core::Atom { ref mu, strict } if mu.is_constant() => {
                let slot = &mut folded[usize::from(strict)];
                let keep = match slot {
                    Some(Core::Atom { mu: m, .. }) => {
                        if and {
                            mu.constant < m.constant
                        } else {
                            mu.constant > m.constant
                        }
                    }
                    _ => true,
                };
                if keep {
                    *slot = Some(g);
                }
            }
            g if g == neutral => {}
            g => out.push(g),
        }
    }
    let mut all: Vec<Core> = folded.into_iter().flatten().collect();
    all.extend(out);
    match all.len() {
        0 => neutral,
        1 => all.pop().unwrap_or(neutral),
        _ => {
            if and {
                Core::And(all)
            } else {
                Core::Or(all)
            }
        }
    }
}

/// Shared nodes written as regions of their own: the regions so far (name, formula, in
/// the order they are needed: each one's regions before it), the name each node got,
/// and the names that are taken.
#[derive(Debug, Default)]
pub struct Regions {
    /// `(name, formula)`, every region named in a formula before it.
    pub written: Vec<(String, Formula)>,
    named: std::collections::HashMap<usize, String>,
    taken: std::collections::HashSet<String>,
    prefix: String,
}

impl Regions {
    /// None written yet; new names start with `prefix` and avoid `taken` (the problem's
    /// regions and variables).
    pub fn new(taken: impl IntoIterator<Item = String>, prefix: &str) -> Regions {
        Regions {
            taken: taken.into_iter().collect(),
            prefix: prefix.to_string(),
            ..Regions::default()
        }
    }
}

/// A core formula as surface text's tree over the state's names (`names[i]` for the
/// i-th coefficient): what [`crate::stl::print`] writes into a problem file. Each shared
/// node is written once, as a region of `regions`, and named where it occurs, so the text
/// is as large as the formula's DAG, not its expansion.
pub fn surface(f: &Core, names: &[String], regions: &mut Regions) -> Formula {
    let node = |k: Kind| Formula::new(k);
    let mut boxed = |g: &Core| Box::new(surface(g, names, regions));
    match f {
        Core::Shared(s) => {
            if let Some(n) = regions.named.get(&s.id()) {
                return node(Kind::Region(n.clone()));
            }
            let body = surface(s.core(), names, regions);
            let mut name = format!("{}{}", regions.prefix, s.name());
            let mut k = 1;
            while regions.taken.contains(&name) {
                name = format!("{}{}_{k}", regions.prefix, s.name());
                k += 1;
            }
            regions.taken.insert(name.clone());
            regions.named.insert(s.id(), name.clone());
            regions.written.push((name.clone(), body));
            node(Kind::Region(name))
        }
        Core::True => node(Kind::True),
        Core::False => node(Kind::False),
        Core::Atom { mu, strict } => {
            let mut e = LinExpr::constant(mu.constant.clone());
            for (c, n) in mu.coefs.iter().zip(names) {
                if !c.is_zero() {
                    e.terms.insert(n.clone(), c.clone());
                }
            }
            node(Kind::Atom {
                expr: e,
                strict: *strict,
            })
        }
        Core::Not(g) => node(Kind::Not(boxed(g))),
        Core::And(gs) | Core::Or(gs) => {
            let and = matches!(f, Core::And(_));
            let mut it = gs.iter();
            let Some(first) = it.next() else {
                return node(if and { Kind::True } else { Kind::False });
            };
            let mut acc = surface(first, names, regions);
            for g in it {
                let (a, b) = (Box::new(acc), Box::new(surface(g, names, regions)));
                acc = node(if and { Kind::And(a, b) } else { Kind::Or(a, b) });
            }
            acc
        }
        Core::Eventually(iv, g) => node(Kind::Eventually(*iv, boxed(g))),
        Core::Always(iv, g) => node(Kind::Always(*iv, boxed(g))),
        Core::Until(iv, p, q) => node(Kind::Until(*iv, boxed(p), boxed(q))),
        Core::Release(iv, p, q) => node(Kind::Release(*iv, boxed(p), boxed(q))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::int;
    use crate::stl::{robustness, satisfied};

    fn atom(c: i64, k: i64) -> Core {
        // c·x + k ≥ 0
        Core::Atom {
            mu: Affine {
                coefs: vec![int(c)],
                constant: int(k),
            },
            strict: false,
        }
    }
    fn iv(a: usize, b: usize) -> Interval {
        Interval { a, b }
    }

    /// Every operator, nested, on pseudo-random traces: the residual at every k has the
    /// robustness and truth value of the formula on the whole trace.
    #[test]
    fn residual_keeps_robustness_and_truth() {
        let p = atom(1, -2); // x >= 2
        let q = atom(-1, 1); // x <= 1
        let strict = Core::Atom {
            mu: Affine {
                coefs: vec![int(1)],
                constant: int(0),
            },
            strict: true,
        };
        let formulas = vec![
            Core::Eventually(iv(1, 4), Box::new(p.clone())),
            Core::Always(iv(0, 3), Box::new(Core::Or(vec![p.clone(), q.clone()]))),
            Core::Until(iv(1, 4), Box::new(strict.clone()), Box::new(p.clone())),
            Core::Release(iv(0, 3), Box::new(q.clone()), Box::new(p.clone())),
            Core::Not(Box::new(Core::Always(
                iv(1, 2),
                Box::new(Core::Eventually(iv(0, 2), Box::new(q.clone()))),
            ))),
            Core::And(vec![
                Core::Eventually(iv(0, 5), Box::new(strict.clone())),
                Core::Until(
                    iv(0, 2),
                    Box::new(p.clone()),
                    Box::new(Core::Always(iv(0, 1), Box::new(q.clone()))),
                ),
            ]),
        ];
        let mut seed = 7u64;
        for trial in 0..40 {
            let trace: Vec<Vec<Rat>> = (0..=8)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    vec![int(((seed >> 33) % 7) as i64 - 2)]
                })
                .collect();
            for f in &formulas {
                let whole = robustness(f, &trace, 0).unwrap();
                let truth = satisfied(f, &trace, 0).unwrap();
                for k in 0..=4 {
                    let r = residual(f, &trace[..k], k);
                    let rest = &trace[k..];
                    assert_eq!(
                        robustness(&r, rest, 0).unwrap(),
                        whole,
                        "trial {trial}, k {k}: {f:?} -> {r:?}"
                    );
                    assert_eq!(
                        satisfied(&r, rest, 0).unwrap(),
                        truth,
                        "trial {trial}, k {k}"
                    );
                    assert!(r.horizon() + k <= f.horizon().max(k), "k {k}: {r:?}");
                }
            }
        }
    }

    #[test]
    fn constant_chains_fold() {
        let c = |v: i64| constant(int(v), false, 1);
        let f = Core::And(vec![
            c(3),
            Core::And(vec![c(1), atom(1, 0)]),
            Core::True,
            c(2),
        ]);
        assert_eq!(simplify(f), Core::And(vec![c(1), atom(1, 0)]));
        assert_eq!(simplify(Core::Or(vec![c(-3), c(-1), Core::False])), c(-1));
        assert_eq!(simplify(Core::Or(vec![c(-3), Core::True])), Core::True);
    }

    #[test]
    fn surface_prints_what_parses_back() {
        let f = Core::And(vec![
            constant(int(-1) / int(2), true, 1),
            Core::Eventually(iv(0, 2), Box::new(atom(2, -3))),
        ]);
        let text = crate::stl::print(&surface(&f, &["x".into()], &mut Regions::default()));
        assert_eq!(text, "0 > 1/2 & F[0,2] 2*x >= 3");
    }
}
