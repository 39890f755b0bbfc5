//! The atom occurrences of a formula: every one, or the skeleton that decides its
//! robustness on a trace.

use std::collections::HashSet;

use crate::rational::Rat;
use crate::stl::{Affine, Core};

/// Every atom occurrence `(t, μ)` of a formula evaluated at time `t`.
pub fn occurrences(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
    walk(f, t, out, &mut HashSet::new())
}

/// [`occurrences`], a shared node at a time looked into once (`seen`).
fn walk(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>, seen: &mut HashSet<(usize, usize)>) {
    match f {
        Core::True | Core::False => {}
        Core::Atom { mu, .. } => {
            if !out.iter().any(|(u, m)| *u == t && m == mu) {
                out.push((t, mu.clone()));
            }
        }
        Core::Shared(s) => {
            if seen.insert((s.id(), t)) {
                walk(s.core(), t, out, seen)
            }
        }
        Core::Not(g) => walk(g, t, out, seen),
        Core::And(gs) | Core::Or(gs) => gs.iter().for_each(|g| walk(g, t, out, seen)),
        Core::Eventually(iv, g) | Core::Always(iv, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| walk(g, u, out, seen))
        }
        Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| walk(g, u, out, seen));
            (t..=t + iv.b).for_each(|u| walk(a, u, out, seen));
        }
    }
}

/// The atom occurrences of `f` at `t` that decide its robustness on `trace`: every
/// conjunct, and of each disjunction (`∨`, `F`) only the disjunct of the largest
/// robustness there (the first of equals); `U` and `R` whole, as [`occurrences`] does.
/// A subset of [`occurrences`]: where it is too many to bound them all, the robust step's
/// first try bounds these (DECISIONS "The robust step's local search").
pub fn skeleton(f: &Core, trace: &[Vec<Rat>], t: usize, out: &mut Vec<(usize, Affine)>) {
    bones(f, trace, t, out, &mut HashSet::new())
}

/// [`skeleton`], a shared node at a time looked into once (`seen`).
fn bones(
    f: &Core,
    trace: &[Vec<Rat>],
    t: usize,
    out: &mut Vec<(usize, Affine)>,
    seen: &mut HashSet<(usize, usize)>,
) {
    fn best<'f>(trace: &[Vec<Rat>], options: Vec<(&'f Core, usize)>) -> Option<(&'f Core, usize)> {
        options
            .into_iter()
            .map(|(g, u)| (crate::stl::robustness(g, trace, u).ok(), g, u))
            .reduce(|a, b| if b.0 > a.0 { b } else { a })
            .map(|(_, g, u)| (g, u))
    }
    match f {
        Core::True | Core::False => {}
        Core::Shared(s) => {
            if seen.insert((s.id(), t)) {
                bones(s.core(), trace, t, out, seen);
            }
        }
        Core::Atom { .. } | Core::Not(_) | Core::Until(..) | Core::Release(..) => {
            occurrences(f, t, out)
        }
        Core::And(gs) => gs.iter().for_each(|g| bones(g, trace, t, out, seen)),
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| bones(g, trace, u, out, seen)),
        Core::Or(gs) => {
            if let Some((g, u)) = best(trace, gs.iter().map(|g| (g, t)).collect()) {
                bones(g, trace, u, out, seen)
            }
        }
        Core::Eventually(iv, g) => {
            if let Some((g, u)) = best(trace, (t + iv.a..=t + iv.b).map(|u| (&**g, u)).collect()) {
                bones(g, trace, u, out, seen)
            }
        }
    }
}
