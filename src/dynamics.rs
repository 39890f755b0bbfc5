//! Exact dynamics: simulation `x[t+1] = A x[t] + B_L uL[t] + B_F uF[t] + c` in rationals,
//! admissibility against the state and input sets, and the affine maps
//! `x[t] = Φ_t x0 + Σ_{s<t} (Γᴸ_{t,s} uL[s] + Γᶠ_{t,s} uF[s]) + κ_t` used by the encoders
//! (`Φ_t = Aᵗ`, `Γᴸ_{t,s} = A^{t−1−s} B_L`, `Γᶠ_{t,s} = A^{t−1−s} B_F`,
//! `κ_t = Σ_{s<t} A^{t−1−s} c`).

use nalgebra::{DMatrix, DVector};
use num_traits::Zero;
use thiserror::Error;

use crate::problem::{LinearSet, Problem};
use crate::rational::Rat;

/// An input sequence: one vector per time step `0..N`.
pub type Sequence = Vec<Vec<Rat>>;
/// A state trajectory: one vector per time `0..=N`.
pub type Trajectory = Vec<Vec<Rat>>;

/// An input sequence of the wrong shape.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShapeError {
    /// Wrong number of time steps.
    #[error(
        "the {who} sequence has {found} steps, expected {expected} (one per time step 0..{last})"
    )]
    Steps {
        /// `leader` or `follower`.
        who: &'static str,
        /// Steps given.
        found: usize,
        /// Steps expected (the horizon).
        expected: usize,
        /// Last time step.
        last: usize,
    },
    /// A step with the wrong number of inputs.
    #[error("step {t} of the {who} sequence has {found} inputs, expected {expected} ({names})")]
    Width {
        /// `leader` or `follower`.
        who: &'static str,
        /// The time step.
        t: usize,
        /// Inputs given.
        found: usize,
        /// Inputs expected.
        expected: usize,
        /// Their names.
        names: String,
    },
}

/// Where a play leaves its constraints.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// The time (state) or step (input).
    pub t: usize,
    /// What is violated.
    pub what: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {}: {}", self.t, self.what)
    }
}

/// Checks that `seq` has `N` steps of `names.len()` inputs each.
pub fn check_shape(
    p: &Problem,
    seq: &[Vec<Rat>],
    who: &'static str,
    names: &[String],
) -> Result<(), ShapeError> {
    if seq.len() != p.horizon {
        return Err(ShapeError::Steps {
            who,
            found: seq.len(),
            expected: p.horizon,
            last: p.horizon - 1,
        });
    }
    for (t, u) in seq.iter().enumerate() {
        if u.len() != names.len() {
            return Err(ShapeError::Width {
                who,
                t,
                found: u.len(),
                expected: names.len(),
                names: names.join(", "),
            });
        }
    }
    Ok(())
}

fn mat_vec(m: &DMatrix<Rat>, v: &[Rat]) -> Vec<Rat> {
    (0..m.nrows())
        .map(|i| {
            let mut acc = Rat::zero();
            for (j, vj) in v.iter().enumerate() {
                let a = &m[(i, j)];
                if !a.is_zero() && !vj.is_zero() {
                    acc += a * vj;
                }
            }
            acc
        })
        .collect()
}

/// The exact trajectory `x[0..=N]` of a play. Shapes are checked.
pub fn simulate(
    p: &Problem,
    leader: &[Vec<Rat>],
    follower: &[Vec<Rat>],
) -> Result<Trajectory, ShapeError> {
    check_shape(p, leader, "leader", &p.leader_inputs)?;
    check_shape(p, follower, "follower", &p.follower_inputs)?;
    let mut x: Vec<Rat> = p.initial.iter().cloned().collect();
    let mut out = Vec::with_capacity(p.horizon + 1);
    out.push(x.clone());
    for t in 0..p.horizon {
        x = step(p, &x, &leader[t], &follower[t]);
        out.push(x.clone());
    }
    Ok(out)
}

/// One step of the dynamics, `A·x + B_L·uL + B_F·uF + c`, exactly (shapes unchecked).
pub fn step(p: &Problem, x: &[Rat], ul: &[Rat], uf: &[Rat]) -> Vec<Rat> {
    let ax = mat_vec(&p.a, x);
    let bl = mat_vec(&p.b_leader, ul);
    let bf = mat_vec(&p.b_follower, uf);
    (0..p.n())
        .map(|i| &ax[i] + &bl[i] + &bf[i] + &p.c[i])
        .collect()
}

/// A sequence with each entry replaced by the simplest rational within `tol` of it
/// ([`crate::rational::simplest_within`]: what `check --snap` judges), the largest change
/// and where it is (step, entry).
pub fn snapped(seq: &[Vec<Rat>], tol: &Rat) -> (Sequence, Rat, Option<(usize, usize)>) {
    let mut largest = (Rat::zero(), None);
    let out = seq
        .iter()
        .enumerate()
        .map(|(t, u)| {
            u.iter()
                .enumerate()
                .map(|(k, v)| {
                    let s = crate::rational::simplest_within(v, tol);
                    let change = num_traits::Signed::abs(&(&s - v));
                    if change > largest.0 {
                        largest = (change, Some((t, k)));
                    }
                    s
                })
                .collect()
        })
        .collect();
    (out, largest.0, largest.1)
}

/// The first time `t ∈ 1..=N` at which the trajectory leaves `X`, if any.
pub fn state_violation(p: &Problem, traj: &[Vec<Rat>]) -> Option<Violation> {
    traj.iter()
        .enumerate()
        .skip(1)
        .find_map(|(t, x)| p.state_set.violation(x).map(|what| Violation { t, what }))
}

/// The first step at which an input sequence leaves its set, if any.
pub fn input_violation(set: &LinearSet, seq: &[Vec<Rat>]) -> Option<Violation> {
    seq.iter()
        .enumerate()
        .find_map(|(t, u)| set.violation(u).map(|what| Violation { t, what }))
}

/// The affine maps from inputs to states (see the module docs).
#[derive(Debug, Clone)]
pub struct AffineMaps {
    /// `Φ_t = Aᵗ`, `t = 0..=N`.
    pub phi: Vec<DMatrix<Rat>>,
    /// `Aᵏ B_L`, `k = 0..N`; `Γᴸ_{t,s} = leader_gain[t−1−s]`.
    pub leader_gain: Vec<DMatrix<Rat>>,
    /// `Aᵏ B_F`, `k = 0..N`; `Γᶠ_{t,s} = follower_gain[t−1−s]`.
    pub follower_gain: Vec<DMatrix<Rat>>,
    /// `κ_t`, `t = 0..=N`.
    pub kappa: Vec<DVector<Rat>>,
    /// `Φ_t x0 + κ_t`: the state at `t` under zero inputs.
    pub free: Vec<DVector<Rat>>,
}

impl AffineMaps {
    /// Computes the maps for `t = 0..=N`, exactly.
    pub fn new(p: &Problem) -> AffineMaps {
        let n = p.n();
        let mut phi = vec![DMatrix::identity(n, n)];
        let mut kappa = vec![DVector::from_element(n, Rat::zero())];
        for t in 1..=p.horizon {
            phi.push(&p.a * &phi[t - 1]);
            kappa.push(&p.a * &kappa[t - 1] + &p.c);
        }
        let leader_gain = (0..p.horizon).map(|k| &phi[k] * &p.b_leader).collect();
        let follower_gain = (0..p.horizon).map(|k| &phi[k] * &p.b_follower).collect();
        let free = (0..=p.horizon)
            .map(|t| &phi[t] * &p.initial + &kappa[t])
            .collect();
        AffineMaps {
            phi,
            leader_gain,
            follower_gain,
            kappa,
            free,
        }
    }

    /// `Γᴸ_{t,s}` for `s < t`.
    pub fn gamma_leader(&self, t: usize, s: usize) -> &DMatrix<Rat> {
        &self.leader_gain[t - 1 - s]
    }

    /// `Γᶠ_{t,s}` for `s < t`.
    pub fn gamma_follower(&self, t: usize, s: usize) -> &DMatrix<Rat> {
        &self.follower_gain[t - 1 - s]
    }

    /// `x[t]` from the maps (equal to simulation; used to test them).
    pub fn state(&self, t: usize, leader: &[Vec<Rat>], follower: &[Vec<Rat>]) -> Vec<Rat> {
        let mut x: Vec<Rat> = self.free[t].iter().cloned().collect();
        for s in 0..t {
            let l = mat_vec(self.gamma_leader(t, s), &leader[s]);
            let f = mat_vec(self.gamma_follower(t, s), &follower[s]);
            for i in 0..x.len() {
                x[i] += &l[i] + &f[i];
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, rat};

    const DI: &str = r#"
name = "di"
horizon = 4
[system]
state = ["x", "v"]
leader_inputs = ["u"]
follower_inputs = ["w"]
A = [[1, "1/2"], [0, 1]]
B_leader = [["1/8"], ["1/2"]]
B_follower = [["1/8"], ["1/2"]]
c = [0, "-1/10"]
initial = [2, 0]
[bounds]
state = { x = [0, 10], v = [-1, 1] }
leader = { u = [-3, 3] }
follower = { w = ["-0.01", "0.01"] }
[leader]
spec = "F[1,4] x >= 3"
[follower]
spec = "G[0,1] v <= 1"
"#;

    fn problem() -> Problem {
        Problem::from_toml("di.toml", DI).unwrap()
    }

    #[test]
    fn simulation_by_hand() {
        let p = problem();
        let ul = vec![vec![int(1)], vec![int(0)], vec![int(-1)], vec![int(0)]];
        let uf = vec![vec![rat(1, 100)]; 4];
        let x = simulate(&p, &ul, &uf).unwrap();
        // x1 = 2 + 0 + (1 + 1/100)/8 = 2 + 101/800; v1 = (1 + 1/100)/2 - 1/10 = 101/200 - 1/10 = 81/200
        assert_eq!(x[1], vec![int(2) + rat(101, 800), rat(81, 200)]);
        assert_eq!(x.len(), 5);
    }

    #[test]
    fn affine_maps_match_simulation() {
        let p = problem();
        let maps = AffineMaps::new(&p);
        let seqs = [
            (vec![vec![int(3)]; 4], vec![vec![rat(-1, 100)]; 4]),
            (
                vec![
                    vec![rat(1, 3)],
                    vec![int(-2)],
                    vec![rat(7, 5)],
                    vec![int(0)],
                ],
                vec![
                    vec![rat(1, 200)],
                    vec![int(0)],
                    vec![rat(-1, 100)],
                    vec![rat(1, 100)],
                ],
            ),
        ];
        for (ul, uf) in seqs {
            let x = simulate(&p, &ul, &uf).unwrap();
            for (t, xt) in x.iter().enumerate() {
                assert_eq!(&maps.state(t, &ul, &uf), xt, "t = {t}");
            }
        }
    }

    #[test]
    fn admissibility_and_shapes() {
        let p = problem();
        let ul = vec![vec![int(3)]; 4];
        let uf = vec![vec![int(0)]; 4];
        let x = simulate(&p, &ul, &uf).unwrap();
        let v = state_violation(&p, &x).expect("v leaves [-1, 1]");
        assert_eq!(v.t, 1);
        assert!(v.what.contains("v = 7/5"), "{}", v.what);
        assert!(input_violation(&p.leader_set, &vec![vec![int(4)]; 4]).is_some());
        assert!(matches!(
            simulate(&p, &ul[..3], &uf),
            Err(ShapeError::Steps { found: 3, .. })
        ));
        assert!(matches!(
            simulate(&p, &ul, &vec![vec![int(0), int(0)]; 4]),
            Err(ShapeError::Width { t: 0, .. })
        ));
    }
}
