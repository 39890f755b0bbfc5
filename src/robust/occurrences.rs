//! The atom occurrences of a formula: every one, or the skeleton that decides its
//! robustness on a trace.

use crate::rational::Rat;
use crate::stl::{Affine, Core};

/// Every atom occurrence `(t, μ)` of a formula evaluated at time `t`.
pub fn occurrences(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
    match f {
        Core::True | Core::False => {}
        Core::Atom { mu, .. } => {
            if !out.iter().any(|(u, m)| *u == t && m == mu) {
                out.push((t, mu.clone()));
            }
        }
        Core::Not(g) => occurrences(g, t, out),
        Core::And(gs) | Core::Or(gs) => gs.iter().for_each(|g| occurrences(g, t, out)),
        Core::Eventually(iv, g) | Core::Always(iv, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out))
        }
        Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out));
            (t..=t + iv.b).for_each(|u| occurrences(a, u, out));
        }
    }
}

/// The atom occurrences of `f` at `t` that decide its robustness on `trace`: every
/// conjunct, and of each disjunction (`∨`, `F`) only the disjunct of the largest
/// robustness there (the first of equals); `U` and `R` whole, as [`occurrences`] does.
/// A subset of [`occurrences`]: where it is too many to bound them all, the robust step's
/// first try bounds these (DECISIONS "The robust step's local search").
pub fn skeleton(f: &Core, trace: &[Vec<Rat>], t: usize, out: &mut Vec<(usize, Affine)>) {
    fn best<'f>(trace: &[Vec<Rat>], options: Vec<(&'f Core, usize)>) -> Option<(&'f Core, usize)> {
        options
            .into_iter()
            .map(|(g, u)| (crate::stl::robustness(g, trace, u).ok(), g, u))
            .reduce(|a, b| if b.0 > a.0 { b } else { a })
            .map(|(_, g, u)| (g, u))
    }
    match f {
        Core::True | Core::False => {}
        Core::Atom { .. } | Core::Not(_) | Core::Until(..) | Core::Release(..) => {
            occurrences(f, t, out)
        }
        Core::And(gs) => gs.iter().for_each(|g| skeleton(g, trace, t, out)),
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| skeleton(g, trace, u, out)),
        Core::Or(gs) => {
            if let Some((g, u)) = best(trace, gs.iter().map(|g| (g, t)).collect()) {
                skeleton(g, trace, u, out)
            }
        }
        Core::Eventually(iv, g) => {
            if let Some((g, u)) = best(trace, (t + iv.a..=t + iv.b).map(|u| (&**g, u)).collect()) {
                skeleton(g, trace, u, out)
            }
        }
    }
}
