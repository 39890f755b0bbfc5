//! A counterexample tracked as the plan moves: the rows of its path that were tight stay
//! tight ([`Tracking`]).

use num_traits::{One, Zero};

use super::at_plan::influence;
use super::{Paths, Row};
use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::Problem;
use crate::rational::Rat;

/// A counterexample generalized to the follower sequences it stands for: the response
/// `base` to the plan it refuted, moved with the leader's plan so that the rows of its
/// path that were tight stay tight. For a plan `uL`,
/// `c(uL)[s][j] = base[s][j] + Σ_r D[(s,j)][r] · (μ_r(x̄[t_r]) − n_r)` on the pivot inputs
/// (`x̄` the play of `(uL, 0)`, `n_r` its value at `at`), `base` elsewhere. The follower
/// keeps pushing where it pushed, and re-aims where its task forced it to aim. Any
/// function of the plan is a follower sequence, so "if `c(uL)` is a best response, the
/// leader spec holds on its play" is a valid constraint of the relaxation; the premise
/// (in `U_F`, admissible, the follower spec) is encoded with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The counterexample.
    pub base: Sequence,
    /// The rows kept tight, with their nominal values at the plan.
    pub rows: Vec<(Row, Rat)>,
    /// Per pivot input `(s, j)`, its coefficient per row.
    pub pivots: Vec<((usize, usize), Vec<Rat>)>,
}

/// The [`Tracking`] of a counterexample `response` to `plan`: the path it follows with
/// the fewest tight rows, a maximal independent set of those rows, and as many pivot
/// inputs (inputs strictly inside `U_F` first, then those at a bound), by exact
/// Gauss–Jordan elimination. `None` when no row is tight (the response is then as
/// good as a fixed candidate) or the path is not found.
pub fn tracking(
    p: &Problem,
    maps: &AffineMaps,
    paths: &Paths,
    plan: &Sequence,
    response: &Sequence,
) -> Option<Tracking> {
    let m = p.follower_inputs.len();
    let zeros = vec![vec![Rat::zero(); m]; p.horizon];
    let value = |row: &Row, uf: &Sequence| row.mu.eval(&maps.state(row.t, plan, uf));
    // the followed path with the fewest tight rows
    let mut chosen: Option<Vec<&Row>> = None;
    for rows in &paths.paths {
        let mut tight = Vec::new();
        let mut holds = true;
        for row in rows {
            let v = value(row, response);
            if v < Rat::zero() {
                holds = false;
                break;
            }
            if v.is_zero() {
                tight.push(row);
            }
        }
        if holds && chosen.as_ref().is_none_or(|c| tight.len() < c.len()) {
            chosen = Some(tight);
        }
    }
    let tight = chosen?;
    if tight.is_empty() {
        return None;
    }
    // columns: inputs strictly inside their box first
    let set = &p.follower_set;
    let inside = |s: usize, j: usize| {
        let v = &response[s][j];
        set.lower[j].as_ref().is_none_or(|lo| v > lo)
            && set.upper[j].as_ref().is_none_or(|hi| v < hi)
    };
    let mut cols: Vec<(usize, usize)> = Vec::new();
    for pass in [true, false] {
        for s in 0..p.horizon {
            for j in 0..m {
                if inside(s, j) == pass {
                    cols.push((s, j));
                }
            }
        }
    }
    // the rows' influence on the columns, then elimination choosing pivots in order
    let infl: Vec<Vec<Vec<Rat>>> = tight.iter().map(|r| influence(maps, &r.mu, r.t)).collect();
    let entry =
        |i: usize, (s, j): (usize, usize)| infl[i].get(s).map_or_else(Rat::zero, |r| r[j].clone());
    let mut a: Vec<Vec<Rat>> = (0..tight.len())
        .map(|i| cols.iter().map(|&c| entry(i, c)).collect())
        .collect();
    // track row operations to keep only independent rows: an identity block
    let k = tight.len();
    let mut ops: Vec<Vec<Rat>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|l| if i == l { Rat::one() } else { Rat::zero() })
                .collect()
        })
        .collect();
    let mut pivots: Vec<(usize, usize)> = Vec::new(); // (row in a, column index)
    let mut used = vec![false; k];
    for c in 0..cols.len() {
        let Some(r) = (0..k).find(|&r| !used[r] && !a[r][c].is_zero()) else {
            continue;
        };
        used[r] = true;
        let inv = Rat::one() / a[r][c].clone();
        for x in a[r].iter_mut() {
            *x *= &inv;
        }
        for x in ops[r].iter_mut() {
            *x *= &inv;
        }
        for r2 in 0..k {
            if r2 != r && !a[r2][c].is_zero() {
                let f = a[r2][c].clone();
                let (row_r, row_o) = (a[r].clone(), ops[r].clone());
                for (x, y) in a[r2].iter_mut().zip(&row_r) {
                    *x -= &f * y;
                }
                for (x, y) in ops[r2].iter_mut().zip(&row_o) {
                    *x -= &f * y;
                }
            }
        }
        pivots.push((r, c));
        if pivots.len() == k {
            break;
        }
    }
    if pivots.is_empty() {
        return None;
    }
    // Rows reduced to zero (dependent) are dropped; for each pivot (row r, column c),
    // δ_c = −Σ_l ops[r][l]·Δn_l − Σ_{non-pivot c'} a[r][c']·δ_c' with δ_c' = 0: the
    // reduced system's solution, coefficients on the original rows' Δn.
    let rows: Vec<(Row, Rat)> = tight
        .iter()
        .map(|r| ((*r).clone(), r.mu.eval(&maps.state(r.t, plan, &zeros))))
        .collect();
    let pivots = pivots
        .into_iter()
        .map(|(r, c)| (cols[c], ops[r].iter().map(|x| -x.clone()).collect()))
        .collect();
    Some(Tracking {
        base: response.clone(),
        rows,
        pivots,
    })
}
