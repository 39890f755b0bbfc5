//! The atom occurrences of a formula: every one, or the skeleton that decides its
//! robustness on a trace.

use std::collections::{HashMap, HashSet};

use crate::rational::Rat;
use crate::stl::{Affine, Core, Ext};

/// Every atom occurrence `(t, μ)` of a formula evaluated at time `t` (appended to `out`
/// in the order first met, those already in `out` left out).
pub fn occurrences(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
    let mut have: HashSet<(usize, Affine)> = out.iter().cloned().collect();
    walk(f, t, out, &mut have, &mut HashSet::new())
}

/// A node's address: its identity while the formula is borrowed for a walk.
fn addr(f: &Core) -> usize {
    f as *const Core as usize
}

/// The memo key of a node at a time.
fn key(f: &Core, t: usize) -> (usize, usize) {
    (addr(f), t)
}

/// [`occurrences`], each node at a time looked into once (`seen`): a window nested in a
/// window reads each inner node at each time once, where reading it once per enclosing
/// step made `G[0,w] F[0,w] G[0,w]` cost `w³` visits (48 % of a 1,500-step run's first
/// iteration, each visit also scanning `out`).
fn walk(
    f: &Core,
    t: usize,
    out: &mut Vec<(usize, Affine)>,
    have: &mut HashSet<(usize, Affine)>,
    seen: &mut HashSet<(usize, usize)>,
) {
    match f {
        Core::True | Core::False => {}
        Core::Atom { mu, .. } => {
            if have.insert((t, mu.clone())) {
                out.push((t, mu.clone()));
            }
        }
        _ if !seen.insert(key(f, t)) => {}
        Core::Shared(s) => walk(s.core(), t, out, have, seen),
        Core::Not(g) => walk(g, t, out, have, seen),
        Core::And(gs) | Core::Or(gs) => gs.iter().for_each(|g| walk(g, t, out, have, seen)),
        Core::Eventually(iv, g) | Core::Always(iv, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| walk(g, u, out, have, seen))
        }
        Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| walk(g, u, out, have, seen));
            (t..=t + iv.b).for_each(|u| walk(a, u, out, have, seen));
        }
    }
}

/// The atom occurrences of `f` at `t` that decide its robustness on `trace`: every
/// conjunct, and of each disjunction (`∨`, `F`) only the disjunct of the largest
/// robustness there (the first of equals); `U` and `R` whole, as [`occurrences`] does.
/// A subset of [`occurrences`]: where it is too many to bound them all, the robust step's
/// first try bounds these (DECISIONS "The robust step's local search").
pub fn skeleton(f: &Core, trace: &[Vec<Rat>], t: usize, out: &mut Vec<(usize, Affine)>) {
    let mut at = Bones {
        trace,
        signals: HashMap::new(),
        seen: HashSet::new(),
        have: out.iter().cloned().collect(),
        walked: HashSet::new(),
    };
    at.bones(f, t, out)
}

/// [`skeleton`]'s walk: each node at a time looked into once (`seen`), and each
/// disjunct's robustness signal computed once (`signals`, by node), where computing it
/// per option and per enclosing step made nested windows cubic. Where it takes every
/// occurrence it walks as [`occurrences`] does, with the same memo throughout (`have`,
/// `walked`).
struct Bones<'t> {
    trace: &'t [Vec<Rat>],
    signals: HashMap<usize, Vec<Ext>>,
    seen: HashSet<(usize, usize)>,
    have: HashSet<(usize, Affine)>,
    walked: HashSet<(usize, usize)>,
}

impl Bones<'_> {
    /// `ρ(g, trace, u)`, `None` where the trace is too short for it.
    fn robustness(&mut self, g: &Core, u: usize) -> Option<Ext> {
        let trace = self.trace;
        let s = self
            .signals
            .entry(addr(g))
            .or_insert_with(|| crate::stl::robustness_signal(g, trace));
        s.get(u).cloned()
    }

    /// Of the options, the first of the largest robustness.
    fn best<'f>(&mut self, options: Vec<(&'f Core, usize)>) -> Option<(&'f Core, usize)> {
        options
            .into_iter()
            .map(|(g, u)| (self.robustness(g, u), g, u))
            .reduce(|a, b| if b.0 > a.0 { b } else { a })
            .map(|(_, g, u)| (g, u))
    }

    fn bones(&mut self, f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
        match f {
            Core::True | Core::False => {}
            Core::Atom { .. } => walk(f, t, out, &mut self.have, &mut self.walked),
            _ if !self.seen.insert(key(f, t)) => {}
            Core::Shared(s) => self.bones(s.core(), t, out),
            Core::Not(_) | Core::Until(..) | Core::Release(..) => {
                walk(f, t, out, &mut self.have, &mut self.walked)
            }
            Core::And(gs) => gs.iter().for_each(|g| self.bones(g, t, out)),
            Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| self.bones(g, u, out)),
            Core::Or(gs) => {
                if let Some((g, u)) = self.best(gs.iter().map(|g| (g, t)).collect()) {
                    self.bones(g, u, out)
                }
            }
            Core::Eventually(iv, g) => {
                if let Some((g, u)) = self.best((t + iv.a..=t + iv.b).map(|u| (&**g, u)).collect())
                {
                    self.bones(g, u, out)
                }
            }
        }
    }
}
