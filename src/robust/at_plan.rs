//! The rows read at a plan: the follower's influence on each, its nominal value on the
//! play of `(uL, 0)`, and the follower's reach over a box `U_F`.

use std::collections::HashMap;

use num_traits::Zero;

use super::Row;
use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::{LinearSet, Problem};
use crate::rational::Rat;
use crate::stl::Affine;

/// The follower's influence on `μ(x[t])`: per step `s < t`, per follower input,
/// `(aᵀΓᶠ_{t,s})_j`.
pub fn influence(maps: &AffineMaps, mu: &Affine, t: usize) -> Vec<Vec<Rat>> {
    (0..t)
        .map(|s| {
            let g = maps.gamma_follower(t, s);
            (0..g.ncols())
                .map(|j| {
                    let mut v = Rat::zero();
                    for (i, a) in mu.coefs.iter().enumerate() {
                        v += a * &g[(i, j)];
                    }
                    v
                })
                .collect()
        })
        .collect()
}
/// Whether the Lagrangian bounds support `U_F`: a box with finite ends and no extra
/// constraints (the inner minimum is then separable in closed form).
pub fn supported(set: &LinearSet) -> bool {
    set.constraints.is_empty()
        && set.lower.iter().all(Option::is_some)
        && set.upper.iter().all(Option::is_some)
}

/// `min_{uF∈U_F} cᵀuF` over a finite box (steps past `c`'s end count as zero).
pub fn box_min(set: &LinearSet, c: &[Vec<Rat>]) -> Rat {
    box_range(set, c).0
}

/// `(min, max)` of `cᵀuF` over a finite box `U_F` (per step, separable).
pub fn box_range(set: &LinearSet, c: &[Vec<Rat>]) -> (Rat, Rat) {
    let (mut lo, mut hi) = (Rat::zero(), Rat::zero());
    for row in c {
        for (j, k) in row.iter().enumerate() {
            if let (Some(a), Some(b)) = (&set.lower[j], &set.upper[j]) {
                let (x, y) = (k * a, k * b);
                if x < y {
                    lo += x;
                    hi += y;
                } else {
                    lo += y;
                    hi += x;
                }
            }
        }
    }
    (lo, hi)
}

/// A row at a plan: the row, its nominal value, the follower's influence on it.
pub type Live<'r> = (&'r Row, Rat, Influence);

/// A row's influence, per step and follower input (shared between the paths).
pub type Influence = std::sync::Arc<Vec<Vec<Rat>>>;

/// The follower's influence and nominal value of each row at `plan`, for the rows the
/// follower can push below zero from `U_F` (the others never bind).
#[cfg(test)]
pub fn live<'r>(p: &Problem, maps: &AffineMaps, rows: &'r [Row], plan: &Sequence) -> Vec<Live<'r>> {
    AtPlan::new(p, maps, plan).live(p, rows)
}

/// The rows of the follower's paths read at one plan: the play of `(uL, 0)` computed
/// once, and each row's influence once (the admissibility rows repeat on every path;
/// reading them per path and per step took 11 s of h100's robust step).
pub struct AtPlan<'m> {
    maps: &'m AffineMaps,
    /// `x̄[0..=N]`, the play of `(uL, 0)`.
    states: Vec<Vec<Rat>>,
    /// Per row, its influence and the least value of it over `U_F`.
    influence: HashMap<Row, (Influence, Rat)>,
}

impl<'m> AtPlan<'m> {
    /// The play of `(plan, 0)`.
    pub fn new(p: &Problem, maps: &'m AffineMaps, plan: &Sequence) -> AtPlan<'m> {
        let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
        let states = crate::dynamics::simulate(p, plan, &zeros).unwrap_or_else(|_| {
            (0..=p.horizon)
                .map(|t| maps.state(t, plan, &zeros))
                .collect()
        });
        AtPlan {
            maps,
            states,
            influence: HashMap::new(),
        }
    }

    /// `x̄[t]`, the state of the play of `(uL, 0)` at `t`.
    pub fn state(&self, t: usize) -> &[Rat] {
        &self.states[t]
    }

    /// `x̄[0..=N]`.
    pub fn states(&self) -> &[Vec<Rat>] {
        &self.states
    }

    /// [`live`], with the influences cached.
    pub fn live<'r>(&mut self, p: &Problem, rows: &'r [Row]) -> Vec<Live<'r>> {
        rows.iter()
            .filter_map(|row| {
                let maps = self.maps;
                let (f, least) = self.influence.entry(row.clone()).or_insert_with(|| {
                    let f = influence(maps, &row.mu, row.t);
                    let least = box_min(&p.follower_set, &f);
                    (std::sync::Arc::new(f), least)
                });
                let nominal = row.mu.eval(&self.states[row.t]);
                (&nominal + &*least < Rat::zero()).then(|| (row, nominal, f.clone()))
            })
            .collect()
    }
}
