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
        let (lower, upper) = self.cap_box();
        self.cap_in(f, &lower, &upper, &mut HashMap::new())
    }

    /// The box the cap is taken over: the state bounds, and where a state has none, the
    /// hull of what the dynamics can reach from the initial state with inputs in their
    /// boxes within the horizon (`None`: no bound either way). A state without bounds
    /// that the leader spec mentions is still bounded by the dynamics when the inputs
    /// are: its cap then keeps the margin bisection of `--engine qe` going.
    fn cap_box(&self) -> (Vec<Option<Rat>>, Vec<Option<Rat>>) {
        let x = &self.state_set;
        if x.lower.iter().chain(&x.upper).all(Option::is_some) {
            return (x.lower.clone(), x.upper.clone());
        }
        let (lo, hi) = self.reach_hull();
        let pick = |own: &[Option<Rat>], reach: Vec<Option<Rat>>| -> Vec<Option<Rat>> {
            own.iter()
                .zip(reach)
                .map(|(o, r)| o.clone().or(r))
                .collect()
        };
        (pick(&x.lower, lo), pick(&x.upper, hi))
    }

    /// Per state, the least and the greatest value it takes over steps `0..=N` by
    /// interval arithmetic on `x[t+1] = A x[t] + B_L uL[t] + B_F uF[t] + c` (the inputs in
    /// their boxes; `None`: unbounded that way).
    fn reach_hull(&self) -> (Vec<Option<Rat>>, Vec<Option<Rat>>) {
        type End = Option<Rat>;
        // `k·[lo, hi]` as an interval
        let scale = |k: &Rat, lo: &End, hi: &End| -> (End, End) {
            if k.is_zero() {
                return (Some(Rat::zero()), Some(Rat::zero()));
            }
            let (a, b) = (lo.as_ref().map(|v| k * v), hi.as_ref().map(|v| k * v));
            if k > &Rat::zero() {
                (a, b)
            } else {
                (b, a)
            }
        };
        let add = |a: End, b: End| Some(a? + b?);
        let n = self.state.len();
        let mut lo: Vec<End> = self.initial.iter().cloned().map(Some).collect();
        let mut hi = lo.clone();
        let (mut least, mut most) = (lo.clone(), hi.clone());
        for _ in 0..self.horizon {
            let mut next_lo = Vec::with_capacity(n);
            let mut next_hi = Vec::with_capacity(n);
            for i in 0..n {
                let (mut l, mut h) = (Some(self.c[i].clone()), Some(self.c[i].clone()));
                let mut term = |k: &Rat, a: &End, b: &End| {
                    let (tl, th) = scale(k, a, b);
                    l = add(l.take(), tl);
                    h = add(h.take(), th);
                };
                for j in 0..n {
                    term(&self.a[(i, j)], &lo[j], &hi[j]);
                }
                for (j, _) in self.leader_inputs.iter().enumerate() {
                    let s = &self.leader_set;
                    term(&self.b_leader[(i, j)], &s.lower[j], &s.upper[j]);
                }
                for (j, _) in self.follower_inputs.iter().enumerate() {
                    let s = &self.follower_set;
                    term(&self.b_follower[(i, j)], &s.lower[j], &s.upper[j]);
                }
                next_lo.push(l);
                next_hi.push(h);
            }
            lo = next_lo;
            hi = next_hi;
            for i in 0..n {
                least[i] = match (&least[i], &lo[i]) {
                    (Some(a), Some(b)) => Some(a.clone().min(b.clone())),
                    _ => None,
                };
                most[i] = match (&most[i], &hi[i]) {
                    (Some(a), Some(b)) => Some(a.clone().max(b.clone())),
                    _ => None,
                };
            }
        }
        (least, most)
    }

    /// [`Problem::cap`] over the box `[lower, upper]`, each shared node's once (`memo`).
    fn cap_in(
        &self,
        f: &Core,
        lower: &[Option<Rat>],
        upper: &[Option<Rat>],
        memo: &mut HashMap<usize, Option<Rat>>,
    ) -> Option<Rat> {
        let max_on_box = |mu: &stl::Affine| -> Option<Rat> {
            let mut m = mu.constant.clone();
            for (i, c) in mu.coefs.iter().enumerate() {
                if c.is_zero() {
                    continue;
                }
                let end = if c > &Rat::zero() {
                    &upper[i]
                } else {
                    &lower[i]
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
            Core::Shared(s) => {
                if let Some(done) = memo.get(&s.id()) {
                    return done.clone();
                }
                let cap = self.cap_in(s.core(), lower, upper, memo);
                memo.insert(s.id(), cap.clone());
                cap
            }
            Core::Atom { mu, .. } => max_on_box(mu),
            Core::True => None,
            // no trajectory satisfies it: any bound is sound; 0 keeps the floor
            Core::False => Some(Rat::zero()),
            Core::And(fs) => {
                let mut cap: Option<Rat> = None;
                for g in fs {
                    cap = min(cap, self.cap_in(g, lower, upper, memo));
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
            Core::Or(fs) => fs.iter().try_fold(Rat::zero(), |cap, g| {
                Some(cap.max(self.cap_in(g, lower, upper, memo)?))
            }),
            // not in negation normal form; only atoms are bounded here
            Core::Not(g) => match &**g {
                Core::Atom { mu, .. } => max_on_box(&mu.neg()),
                _ => None,
            },
            Core::Eventually(_, g) | Core::Always(_, g) => self.cap_in(g, lower, upper, memo),
            // ρ(φ U ψ) ≤ ρ(ψ) somewhere; ρ(φ R ψ) ≤ max(ρ(φ), ρ(ψ))
            Core::Until(_, _, b) => self.cap_in(b, lower, upper, memo),
            Core::Release(_, a, b) => Some(
                self.cap_in(a, lower, upper, memo)?
                    .max(self.cap_in(b, lower, upper, memo)?),
            ),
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
