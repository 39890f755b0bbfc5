//! The verifier's own encoding of a play: leader inputs as terms, states as variables
//! tied by the dynamics' equalities, admissibility apart.

use num_traits::Zero;
use z3::ast::{Bool, Real};

use super::{and, num, set_facts, sum};
use crate::dynamics::Sequence;
use crate::problem::Problem;

/// The verifier's own encoding of a play: states are variables.
pub(super) struct Play {
    /// Dynamics equalities and the follower's input bounds (hard facts).
    pub(super) facts: Vec<Bool>,
    /// States `1..=N` in X.
    pub(super) admissible: Bool,
    pub(super) states: Vec<Vec<Real>>,
    /// The play's own variables: fresh follower inputs (if any) and the states `1..=N`.
    pub(super) vars: Vec<Real>,
}

/// Leader inputs as terms: constants of a plan, or fresh variables constrained to `U_L`.
pub(super) fn leader_terms(
    p: &Problem,
    plan: Option<&Sequence>,
    tag: &str,
    facts: &mut Vec<Bool>,
) -> Vec<Vec<Real>> {
    match plan {
        Some(plan) => plan.iter().map(|u| u.iter().map(num).collect()).collect(),
        None => (0..p.horizon)
            .map(|t| {
                let row: Vec<Real> = (0..p.leader_inputs.len())
                    .map(|j| Real::new_const(format!("v{tag}_l{t}_{j}")))
                    .collect();
                set_facts(&p.leader_set, &row, facts);
                row
            })
            .collect(),
    }
}

/// A play with state variables tied by the dynamics; the follower's inputs are fresh
/// variables in `U_F` (or the given sequence). Admissibility is returned apart.
pub(super) fn encode_play(
    p: &Problem,
    leader: &[Vec<Real>],
    follower: Option<&Sequence>,
    tag: &str,
) -> Play {
    encode_play_with(p, leader, follower, None, tag)
}

/// [`encode_play`], or with the follower's inputs given as terms (`terms`, no `U_F`
/// facts: the caller states them where they belong).
pub(super) fn encode_play_with(
    p: &Problem,
    leader: &[Vec<Real>],
    follower: Option<&Sequence>,
    terms: Option<&[Vec<Real>]>,
    tag: &str,
) -> Play {
    let n = p.n();
    let mut facts = Vec::new();
    let uf: Vec<Vec<Real>> = match (follower, terms) {
        (_, Some(ts)) => ts.to_vec(),
        (Some(seq), None) => seq.iter().map(|u| u.iter().map(num).collect()).collect(),
        (None, None) => (0..p.horizon)
            .map(|t| {
                let row: Vec<Real> = (0..p.follower_inputs.len())
                    .map(|j| Real::new_const(format!("v{tag}_w{t}_{j}")))
                    .collect();
                set_facts(&p.follower_set, &row, &mut facts);
                row
            })
            .collect(),
    };
    let states: Vec<Vec<Real>> = (0..=p.horizon)
        .map(|t| {
            (0..n)
                .map(|i| Real::new_const(format!("v{tag}_x{t}_{i}")))
                .collect()
        })
        .collect();
    for (x, x0) in states[0].iter().zip(p.initial.iter()) {
        facts.push(x.eq(num(x0)));
    }
    for t in 0..p.horizon {
        for (i, next) in states[t + 1].iter().enumerate() {
            let mut parts: Vec<Real> = vec![num(&p.c[i])];
            for (j, x) in states[t].iter().enumerate() {
                if !p.a[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.a[(i, j)]), x.clone()]));
                }
            }
            for (j, u) in leader[t].iter().enumerate() {
                if !p.b_leader[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.b_leader[(i, j)]), u.clone()]));
                }
            }
            for (j, w) in uf[t].iter().enumerate() {
                if !p.b_follower[(i, j)].is_zero() {
                    parts.push(Real::mul(&[num(&p.b_follower[(i, j)]), w.clone()]));
                }
            }
            facts.push(next.eq(sum(parts)));
        }
    }
    let mut adm = Vec::new();
    for x in &states[1..] {
        set_facts(&p.state_set, x, &mut adm);
    }
    let mut vars: Vec<Real> = if follower.is_none() && terms.is_none() {
        uf.iter().flatten().cloned().collect()
    } else {
        Vec::new()
    };
    vars.extend(states.iter().flatten().cloned());
    Play {
        facts,
        admissible: and(adm),
        states,
        vars,
    }
}
