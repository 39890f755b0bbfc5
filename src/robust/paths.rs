//! The follower spec's paths: the terms of its disjunctive normal form, as rows, each
//! with the admissibility rows (X at every step).

use num_traits::{One, Zero};

use super::Row;
use crate::problem::Problem;
use crate::rational::Rat;
use crate::stl::{Affine, Core};

/// Most follower paths enumerated; beyond it, one path: the spec's conjunctive
/// skeleton (the rows every satisfying play meets).
pub const MAX_PATHS: usize = 64;

/// The follower spec's paths, each with the admissibility rows (X at every step).
#[derive(Debug, Clone, Default)]
pub struct Paths {
    /// Rows per path (deduplicated), admissibility rows last.
    pub paths: Vec<Vec<Row>>,
    /// Whether `paths` is the DNF (false: the skeleton stands for every path); the
    /// loop treats both alike, the unit tests read it.
    #[cfg_attr(not(test), allow(dead_code))]
    pub exact: bool,
}

impl Paths {
    /// The paths of `p`'s follower spec.
    pub fn new(p: &Problem) -> Paths {
        let admissible = admissibility(p);
        let (mut paths, exact) = match dnf(p.follower.nnf.core(), 0) {
            Some(ps) if !ps.is_empty() => (ps, true),
            _ => {
                let mut rows = Vec::new();
                necessary(p.follower.nnf.core(), 0, &mut rows);
                (vec![rows], false)
            }
        };
        for path in &mut paths {
            path.extend(admissible.iter().cloned());
            let mut seen = std::collections::HashSet::new();
            path.retain(|r| r.t > 0 && seen.insert(r.clone()));
        }
        Paths { paths, exact }
    }
}

/// The rows of admissibility: every bound and constraint of X at every step `1..=N`.
fn admissibility(p: &Problem) -> Vec<Row> {
    let n = p.n();
    let mut rows = Vec::new();
    for t in 1..=p.horizon {
        for (i, (lo, hi)) in p.state_set.lower.iter().zip(&p.state_set.upper).enumerate() {
            let unit = |k: Rat| {
                let mut coefs = vec![Rat::zero(); n];
                coefs[i] = k;
                coefs
            };
            if let Some(lo) = lo {
                rows.push(Row {
                    mu: Affine {
                        coefs: unit(Rat::one()),
                        constant: -lo.clone(),
                    },
                    t,
                });
            }
            if let Some(hi) = hi {
                rows.push(Row {
                    mu: Affine {
                        coefs: unit(-Rat::one()),
                        constant: hi.clone(),
                    },
                    t,
                });
            }
        }
        for c in &p.state_set.constraints {
            rows.push(Row {
                mu: Affine {
                    coefs: c.coefs.clone(),
                    constant: c.constant.clone(),
                },
                t,
            });
        }
    }
    rows
}

/// Row sets per shared node and time.
type DnfMemo = std::collections::HashMap<(usize, usize), Option<Vec<Vec<Row>>>>;

/// The DNF of an NNF formula at time `t`, as row sets; `None` past [`MAX_PATHS`].
fn dnf(f: &Core, t: usize) -> Option<Vec<Vec<Row>>> {
    dnf_in(f, t, &mut std::collections::HashMap::new())
}

/// [`dnf`], each shared node at a time expanded once (`memo`).
fn dnf_in(f: &Core, t: usize, memo: &mut DnfMemo) -> Option<Vec<Vec<Row>>> {
    let all = |parts: Vec<Vec<Vec<Row>>>| -> Option<Vec<Vec<Row>>> {
        let mut acc: Vec<Vec<Row>> = vec![Vec::new()];
        for part in parts {
            let mut next = Vec::new();
            for a in &acc {
                for b in &part {
                    let mut c = a.clone();
                    c.extend(b.iter().cloned());
                    next.push(c);
                }
            }
            if next.len() > MAX_PATHS {
                return None;
            }
            acc = next;
        }
        Some(acc)
    };
    let any = |parts: Vec<Vec<Vec<Row>>>| -> Option<Vec<Vec<Row>>> {
        let out: Vec<Vec<Row>> = parts.into_iter().flatten().collect();
        (out.len() <= MAX_PATHS).then_some(out)
    };
    match f {
        Core::Shared(s) => {
            if let Some(done) = memo.get(&(s.id(), t)) {
                return done.clone();
            }
            let out = dnf_in(s.core(), t, memo);
            memo.insert((s.id(), t), out.clone());
            out
        }
        Core::True => Some(vec![Vec::new()]),
        Core::False => Some(Vec::new()),
        Core::Atom { mu, .. } => Some(vec![vec![Row { mu: mu.clone(), t }]]),
        // not in NNF: no paths to offer
        Core::Not(_) => None,
        Core::And(gs) => all(gs
            .iter()
            .map(|g| dnf_in(g, t, memo))
            .collect::<Option<_>>()?),
        Core::Or(gs) => any(gs
            .iter()
            .map(|g| dnf_in(g, t, memo))
            .collect::<Option<_>>()?),
        Core::Always(iv, g) => all((t + iv.a..=t + iv.b)
            .map(|u| dnf_in(g, u, memo))
            .collect::<Option<_>>()?),
        Core::Eventually(iv, g) => any((t + iv.a..=t + iv.b)
            .map(|u| dnf_in(g, u, memo))
            .collect::<Option<_>>()?),
        Core::Until(iv, a, g) => {
            let mut opts = Vec::new();
            for u in t + iv.a..=t + iv.b {
                let mut parts = vec![dnf_in(g, u, memo)?];
                for v in t..=u {
                    parts.push(dnf_in(a, v, memo)?);
                }
                opts.push(all(parts)?);
            }
            any(opts)
        }
        Core::Release(iv, a, g) => {
            let mut conds = Vec::new();
            for u in t + iv.a..=t + iv.b {
                let mut parts = vec![dnf_in(g, u, memo)?];
                for v in t..=u {
                    parts.push(dnf_in(a, v, memo)?);
                }
                conds.push(any(parts)?);
            }
            all(conds)
        }
    }
}

fn necessary(f: &Core, t: usize, out: &mut Vec<Row>) {
    necessary_in(f, t, out, &mut std::collections::HashSet::new())
}

/// [`necessary`], a shared node at a time looked into once (`seen`): every place it is
/// named asks for the same rows.
fn necessary_in(
    f: &Core,
    t: usize,
    out: &mut Vec<Row>,
    seen: &mut std::collections::HashSet<(usize, usize)>,
) {
    match f {
        Core::Shared(s) if seen.insert((s.id(), t)) => necessary_in(s.core(), t, out, seen),
        Core::Atom { mu, .. } => out.push(Row { mu: mu.clone(), t }),
        Core::And(gs) => gs.iter().for_each(|g| necessary_in(g, t, out, seen)),
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| necessary_in(g, u, out, seen)),
        Core::Eventually(iv, g) if iv.a == iv.b => necessary_in(g, t + iv.a, out, seen),
        Core::Until(iv, a, _) => (t..=t + iv.a).for_each(|u| necessary_in(a, u, out, seen)),
        _ => {}
    }
}
