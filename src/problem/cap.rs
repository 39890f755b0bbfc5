//! [`Problem::robustness_cap`]: an upper bound on the robustness a formula can have on
//! the state box, by its structure.

use std::collections::HashMap;

use num_traits::Zero;

use super::Problem;
use crate::rational::Rat;
use crate::stl::{self, Core};

impl Problem {
    /// An upper bound on the robustness any trajectory in the state bounds can give `f`
    /// (at least 0), by structure: an atom's largest value on the state box; for a
    /// conjunction, also half the largest value of the sum of any two of its atoms (an
    /// interval's `x ≥ a ∧ x ≤ b` gives `(b − a)/2`); a disjunction's largest; a temporal
    /// operator's operand (the box is the same at every step, and the initial state lies
    /// in it). `None` when no finite bound follows (an atom on an unbounded state under
    /// every branch). Keeps margin optimizations bounded: Z3's `max r` over case 1 at
    /// horizon 50 took 49 s with the loose cap 10 and about 4 s with the cap 1.
    pub fn robustness_cap(&self, f: &Core) -> Option<Rat> {
        self.cap(f).map(|c| c.max(Rat::zero()))
    }

    /// [`Problem::robustness_cap`] without the floor at 0 (`None` = unbounded). `False`
    /// has robustness −∞; it is read as any finite value below its siblings.
    fn cap(&self, f: &Core) -> Option<Rat> {
        let max_on_box = |mu: &stl::Affine| -> Option<Rat> {
            let mut m = mu.constant.clone();
            for (i, c) in mu.coefs.iter().enumerate() {
                if c.is_zero() {
                    continue;
                }
                let end = if c > &Rat::zero() {
                    &self.state_set.upper[i]
                } else {
                    &self.state_set.lower[i]
                };
                m += c * end.as_ref()?;
            }
            Some(m)
        };
        let min = |a: Option<Rat>, b: Option<Rat>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, None) => a,
            (None, b) => b,
        };
        match f {
            Core::Atom { mu, .. } => max_on_box(mu),
            Core::True => None,
            // no trajectory satisfies it: any bound is sound; 0 keeps the floor
            Core::False => Some(Rat::zero()),
            Core::And(fs) => {
                let mut cap: Option<Rat> = None;
                for g in fs {
                    cap = min(cap, self.cap(g));
                }
                // min(μ_i, μ_j) ≤ (μ_i + μ_j)/2 ≤ max over the box of (μ_i + μ_j)/2, over
                // the pairs of atoms of distinct directions, each the one of least constant
                let atoms = least_per_direction(fs);
                for (k, a) in atoms.iter().take(PAIRED_ATOMS).enumerate() {
                    for b in atoms.iter().take(PAIRED_ATOMS).skip(k + 1) {
                        let sum = stl::Affine {
                            coefs: a.coefs.iter().zip(&b.coefs).map(|(x, y)| x + y).collect(),
                            constant: &a.constant + &b.constant,
                        };
                        cap = min(
                            cap,
                            max_on_box(&sum).map(|m| m / Rat::from_integer(2.into())),
                        );
                    }
                }
                cap
            }
            // (empty: `false`, the floor)
            Core::Or(fs) => fs
                .iter()
                .try_fold(Rat::zero(), |cap, g| Some(cap.max(self.cap(g)?))),
            // not in negation normal form; only atoms are bounded here
            Core::Not(g) => match &**g {
                Core::Atom { mu, .. } => max_on_box(&mu.neg()),
                _ => None,
            },
            Core::Eventually(_, g) | Core::Always(_, g) => self.cap(g),
            // ρ(φ U ψ) ≤ ρ(ψ) somewhere; ρ(φ R ψ) ≤ max(ρ(φ), ρ(ψ))
            Core::Until(_, _, b) => self.cap(b),
            Core::Release(_, a, b) => Some(self.cap(a)?.max(self.cap(b)?)),
        }
    }
}

/// How many atoms of a conjunction (of distinct directions) the pairwise bound pairs: the
/// pairs grow quadratically (a 5,000-atom conjunction took minutes), and any subset gives
/// a sound, looser cap.
const PAIRED_ATOMS: usize = 64;

/// A conjunction's atoms, one per coefficient vector: the one of least constant, in the
/// order of first occurrence. Exact for the pairwise bound: of two atoms of the same
/// coefficients, the one of larger constant gives a larger sum with every other atom, and
/// paired with each other they give the larger atom's own bound.
fn least_per_direction(fs: &[Core]) -> Vec<&stl::Affine> {
    let mut at: HashMap<&[Rat], usize> = HashMap::new();
    let mut atoms: Vec<&stl::Affine> = Vec::new();
    for g in fs {
        if let Core::Atom { mu, .. } = g {
            match at.get(mu.coefs.as_slice()) {
                Some(&k) => {
                    if mu.constant < atoms[k].constant {
                        atoms[k] = mu;
                    }
                }
                None => {
                    at.insert(&mu.coefs, atoms.len());
                    atoms.push(mu);
                }
            }
        }
    }
    atoms
}
