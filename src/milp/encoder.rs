//! The big-M encoding of the problem: input columns, plays affine in the inputs,
//! admissibility, STL formulas as indicators and robustness as MILP expressions.

use std::collections::HashMap;

use num_traits::{One, Zero};

use super::{Ind, MilpError, Model};
use crate::dynamics::{AffineMaps, Sequence};
use crate::encode::Lin;
use crate::problem::{LinearSet, Problem};
use crate::rational::Rat;
use crate::stl::blocks::{by_blocks, Blocks};
use crate::stl::Core;

/// A robustness value: infinite, or a linear expression with its exact range.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // short-lived, built once per node
pub(super) enum Rob {
    PosInf,
    NegInf,
    Lin(Lin, Rat, Rat),
}

/// The problem-level encoder: plays, formulas, admissibility, effort.
pub(super) struct Encoder<'p> {
    p: &'p Problem,
    maps: AffineMaps,
    memo: HashMap<(usize, usize, usize, usize), Ind>,
    /// The one-way indicators ([`Encoder::positive`]).
    pmemo: HashMap<(usize, usize, usize, usize), Ind>,
    /// The shared nodes required so far (play, node, time, shift): their rows once.
    required: std::collections::HashSet<(usize, usize, usize, usize)>,
    rmemo: HashMap<(usize, usize, usize), Rob>,
    /// The long windows met so far (play, node, shift, one-way): from the second time on,
    /// by blocks ([`Encoder::window`]).
    windows_met: std::collections::HashSet<(usize, usize, usize, bool)>,
    /// A long window's block suffixes and prefixes (play, window node, time, shift,
    /// one-way, prefix).
    wmemo: HashMap<(usize, usize, usize, usize, bool, bool), Ind>,
    /// The same for robustness windows (play, window node, time, prefix).
    rwmemo: HashMap<(usize, usize, usize, bool), Rob>,
}

/// From this width on, a window `F[a,b]`/`G[a,b]` met at a second time is encoded by
/// blocks ([`Encoder::window`]): `O(1)` rows per time instead of `O(b − a)`. No shipped
/// problem has a window this wide (37 at most).
pub(super) const SHARE_FROM: usize = 256;

impl<'p> Encoder<'p> {
    pub(super) fn new(p: &'p Problem) -> Encoder<'p> {
        Encoder {
            p,
            maps: AffineMaps::new(p),
            memo: HashMap::new(),
            pmemo: HashMap::new(),
            required: std::collections::HashSet::new(),
            rmemo: HashMap::new(),
            windows_met: std::collections::HashSet::new(),
            wmemo: HashMap::new(),
            rwmemo: HashMap::new(),
        }
    }

    /// Whether the window `f` (of width `len`) at another time is encoded by blocks: wide,
    /// and met before on this play and shift.
    fn shares(
        &mut self,
        play: usize,
        f: &Core,
        len: usize,
        shift: Option<&Lin>,
        pos: bool,
    ) -> bool {
        len >= SHARE_FROM
            && !self.windows_met.insert((
                play,
                f as *const Core as usize,
                shift.map_or(0, |s| s as *const Lin as usize),
                pos,
            ))
    }

    /// `⋀` (`conj`) or `⋁` of `g` over `[s, s + len − 1]` ([`by_blocks`]), two-way
    /// ([`Encoder::formula`]) or one-way (`pos`, [`Encoder::positive`]). Exact: a chain of
    /// two-way junctions is the junction (of one-way ones, it implies it).
    #[allow(clippy::too_many_arguments)]
    fn window(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        (f, g, s, base, len): (&Core, &Core, usize, usize, usize),
        conj: bool,
        shift: Option<&Lin>,
        pos: bool,
    ) -> Ind {
        let mut w = Indicators {
            enc: self,
            m,
            play,
            states,
            // by the window's node: another window over the same `g` has its own blocks
            node: f as *const Core as usize,
            g,
            shift,
            conj,
            pos,
        };
        by_blocks(&mut w, s, base, len)
    }

    /// `min` (`G`) or `max` (`F`) of `ρ(g)` over `[s, s + len − 1]` ([`by_blocks`]).
    /// Exact: the pairwise extremum's binaries pick the part it equals.
    fn rwindow(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        (f, g, s, base, len): (&Core, &Core, usize, usize, usize),
        min: bool,
    ) -> Rob {
        let mut w = Robustness {
            enc: self,
            m,
            play,
            states,
            node: f as *const Core as usize,
            g,
            min,
        };
        by_blocks(&mut w, s, base, len)
    }

    /// `ρ = min(parts)` (`max` when `!min`), with a binary per part picking the one it
    /// equals (the paper's min/max encoding, big-M from the exact ranges).
    fn extremum(m: &mut Model, parts: Vec<Rob>, min: bool) -> Rob {
        let (absorb, neutral) = if min {
            (Rob::NegInf, Rob::PosInf)
        } else {
            (Rob::PosInf, Rob::NegInf)
        };
        let mut lins = Vec::new();
        for p in parts {
            match p {
                Rob::Lin(e, lo, hi) => lins.push((e, lo, hi)),
                x if std::mem::discriminant(&x) == std::mem::discriminant(&absorb) => {
                    return absorb
                }
                _ => {}
            }
        }
        if lins.is_empty() {
            return neutral;
        }
        if lins.len() == 1 {
            let (e, lo, hi) = lins.pop().expect("one part");
            return Rob::Lin(e, lo, hi);
        }
        let pick = |a: &Rat, b: &Rat| {
            if min {
                a.min(b).clone()
            } else {
                a.max(b).clone()
            }
        };
        let lo = lins
            .iter()
            .skip(1)
            .fold(lins[0].1.clone(), |a, x| pick(&a, &x.1));
        let hi = lins
            .iter()
            .skip(1)
            .fold(lins[0].2.clone(), |a, x| pick(&a, &x.2));
        let rho = m.column(Some(lo.clone()), Some(hi.clone()));
        let mut sum = Lin::default();
        for (e, elo, ehi) in &lins {
            let b = m.binary();
            sum.add_scaled(&Lin::var(b), &Rat::one());
            // min: ρ ≤ e and ρ ≥ e − M(1 − b), M = ehi − lo
            // max: ρ ≥ e and ρ ≤ e + M(1 − b), M = hi − elo
            let mut d = e.clone();
            d.add_scaled(&Lin::var(rho), &-Rat::one()); // e − ρ
            if min {
                m.row(&d, Some(Rat::zero()), None);
                let big = ehi - &lo;
                // e − ρ − M·b ≤ ... : ρ ≥ e − M + M·b  ⇔  e − ρ + M·b ≤ M
                let mut c = d.clone();
                c.add_scaled(&Lin::var(b), &big);
                m.row(&c, None, Some(big));
            } else {
                m.row(&d, None, Some(Rat::zero()));
                let big = &hi - elo;
                // ρ ≤ e + M − M·b  ⇔  e − ρ − M·b ≥ −M
                let mut c = d.clone();
                c.add_scaled(&Lin::var(b), &-big.clone());
                m.row(&c, Some(-big), None);
            }
        }
        m.row(&sum, Some(Rat::one()), Some(Rat::one()));
        Rob::Lin(Lin::var(rho), lo, hi)
    }

    /// The robustness `ρ(f, x, t)` as an MILP expression (NNF formulas).
    pub(super) fn robustness(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
    ) -> Rob {
        let key = (play, f as *const Core as usize, t);
        if let Some(r) = self.rmemo.get(&key) {
            return r.clone();
        }
        let r = match f {
            // the memo is by node: a shared formula is one node wherever it is named
            Core::Shared(s) => self.robustness(m, play, states, s.core(), t),
            Core::True => Rob::PosInf,
            Core::False => Rob::NegInf,
            Core::Atom { mu, .. } => {
                let mut e = Lin::constant(mu.constant.clone());
                for (k, c) in mu.coefs.iter().enumerate() {
                    e.add_scaled(&states[t][k], c);
                }
                match m.range(&e) {
                    (Some(lo), Some(hi)) => Rob::Lin(e, lo, hi),
                    // unbounded (only with --big-m): clamp to ±M
                    _ => {
                        let big = m.opts.big_m.clone().unwrap_or_else(Rat::one);
                        Rob::Lin(e, -big.clone(), big)
                    }
                }
            }
            Core::Not(g) => match self.robustness(m, play, states, g, t) {
                Rob::PosInf => Rob::NegInf,
                Rob::NegInf => Rob::PosInf,
                Rob::Lin(e, lo, hi) => {
                    let mut n = Lin::default();
                    n.add_scaled(&e, &-Rat::one());
                    Rob::Lin(n, -hi, -lo)
                }
            },
            Core::And(gs) | Core::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.robustness(m, play, states, g, t))
                    .collect();
                Self::extremum(m, parts, matches!(f, Core::And(_)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g)
                if self.shares(play, f, iv.b - iv.a + 1, None, false) =>
            {
                let w = (f, g.as_ref(), t + iv.a, iv.a, iv.b - iv.a + 1);
                self.rwindow(m, play, states, w, matches!(f, Core::Always(..)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                let parts = (t + iv.a..=t + iv.b)
                    .map(|u| self.robustness(m, play, states, g, u))
                    .collect();
                Self::extremum(m, parts, matches!(f, Core::Always(..)))
            }
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                let until = matches!(f, Core::Until(..));
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut inner = vec![self.robustness(m, play, states, g, u)];
                    for v in t..=u {
                        inner.push(self.robustness(m, play, states, a, v));
                    }
                    opts.push(Self::extremum(m, inner, until));
                }
                Self::extremum(m, opts, !until)
            }
        };
        self.rmemo.insert(key, r.clone());
        r
    }

    /// Input columns in a box (bounds required), linear constraints as hard rows.
    pub(super) fn inputs(
        &self,
        m: &mut Model,
        set: &LinearSet,
        who: &str,
    ) -> Result<Vec<Vec<Lin>>, MilpError> {
        let mut out = Vec::new();
        for _ in 0..self.p.horizon {
            let mut row = Vec::new();
            for j in 0..set.names.len() {
                let (lo, hi) = (set.lower[j].clone(), set.upper[j].clone());
                if (lo.is_none() || hi.is_none()) && m.opts.big_m.is_none() {
                    return Err(MilpError::Unbounded(format!(
                        "the {who} input `{}`",
                        set.names[j]
                    )));
                }
                row.push(Lin::var(m.column(lo, hi)));
            }
            self.hard_in(m, set, &row);
            out.push(row);
        }
        Ok(out)
    }

    /// The set's linear constraints on `v`, as hard rows (strict: `≥ ε`).
    fn hard_in(&self, m: &mut Model, set: &LinearSet, v: &[Lin]) {
        for c in &set.constraints {
            let mut e = Lin::constant(c.constant.clone());
            for (a, x) in c.coefs.iter().zip(v) {
                e.add_scaled(x, a);
            }
            let lo = if c.strict {
                m.opts.epsilon.clone()
            } else {
                Rat::zero()
            };
            m.row(&e, Some(lo), None);
        }
    }

    pub(super) fn known(seq: &Sequence) -> Vec<Vec<Lin>> {
        seq.iter()
            .map(|row| row.iter().map(|v| Lin::constant(v.clone())).collect())
            .collect()
    }

    /// States `x[0..=N]`, affine in the inputs.
    pub(super) fn play(&self, leader: &[Vec<Lin>], follower: &[Vec<Lin>]) -> Vec<Vec<Lin>> {
        let n = self.p.n();
        (0..=self.p.horizon)
            .map(|t| {
                let mut x: Vec<Lin> = (0..n)
                    .map(|i| Lin::constant(self.maps.free[t][i].clone()))
                    .collect();
                for s in 0..t {
                    let gl = self.maps.gamma_leader(t, s);
                    let gf = self.maps.gamma_follower(t, s);
                    for (i, xi) in x.iter_mut().enumerate() {
                        for (j, u) in leader[s].iter().enumerate() {
                            xi.add_scaled(u, &gl[(i, j)]);
                        }
                        for (j, u) in follower[s].iter().enumerate() {
                            xi.add_scaled(u, &gf[(i, j)]);
                        }
                    }
                }
                x
            })
            .collect()
    }

    /// States `1..=N` in X.
    pub(super) fn admissible(&mut self, m: &mut Model, states: &[Vec<Lin>]) -> Ind {
        let parts = states
            .iter()
            .skip(1)
            .flat_map(|x| crate::encode::set_rows(&self.p.state_set, x))
            .map(|(e, strict)| m.atom(&e, strict))
            .collect();
        m.and(parts)
    }

    /// `(x, t) ⊨ f` with every atom shifted by `shift` (`μ − r ≥ 0`, docs/DESIGN.md §3) —
    /// `play` tags the memo (one per call site's state grid).
    pub(super) fn formula(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
        shift: Option<&Lin>,
    ) -> Ind {
        let key = (
            play,
            f as *const Core as usize,
            t,
            shift.map_or(0, |s| s as *const Lin as usize),
        );
        if let Some(i) = self.memo.get(&key) {
            return *i;
        }
        let i = match f {
            Core::Shared(s) => self.formula(m, play, states, s.core(), t, shift),
            Core::True => Ind::Const(true),
            Core::False => Ind::Const(false),
            Core::Atom { mu, strict } => {
                let mut e = Lin::constant(mu.constant.clone());
                for (k, c) in mu.coefs.iter().enumerate() {
                    e.add_scaled(&states[t][k], c);
                }
                match shift {
                    None => m.atom(&e, *strict),
                    Some(r) => {
                        e.add_scaled(r, &-Rat::one());
                        m.atom(&e, false)
                    }
                }
            }
            // NNF: no negation below the top
            Core::Not(g) => {
                let inner = self.formula(m, play, states, g, t, shift);
                match inner {
                    Ind::Const(b) => Ind::Const(!b),
                    Ind::Col(c) => {
                        let z = m.column(Some(Rat::zero()), Some(Rat::one()));
                        let mut e = Lin::var(z);
                        e.add_scaled(&Lin::var(c), &Rat::one());
                        m.row(&e, Some(Rat::one()), Some(Rat::one()));
                        Ind::Col(z)
                    }
                }
            }
            Core::And(gs) | Core::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.formula(m, play, states, g, t, shift))
                    .collect();
                m.junction(parts, matches!(f, Core::And(_)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g)
                if self.shares(play, f, iv.b - iv.a + 1, shift, false) =>
            {
                let w = (f, g.as_ref(), t + iv.a, iv.a, iv.b - iv.a + 1);
                let conj = matches!(f, Core::Always(..));
                self.window(m, play, states, w, conj, shift, false)
            }
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                let parts = (t + iv.a..=t + iv.b)
                    .map(|u| self.formula(m, play, states, g, u, shift))
                    .collect();
                m.junction(parts, matches!(f, Core::Always(..)))
            }
            // a U b: some u with b at u and a on [t, u]; a R b, its dual
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                let until = matches!(f, Core::Until(..));
                let mut outer = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut inner = vec![self.formula(m, play, states, g, u, shift)];
                    for v in t..=u {
                        inner.push(self.formula(m, play, states, a, v, shift));
                    }
                    outer.push(m.junction(inner, until));
                }
                m.junction(outer, !until)
            }
        };
        self.memo.insert(key, i);
        i
    }
}

impl Encoder<'_> {
    /// [`Encoder::play`] with a column per state `x[t]`, `t ≥ 1`, tied to the one before by
    /// the dynamics (`x[t+1] − A x[t] − B_L uL[t] − B_F uF[t] = c`): sparse rows, as in
    /// stlpy's encoding, where the affine form's rows each read every earlier input (HiGHS
    /// measured faster on these, docs/BENCHMARKS.md "stlpy's benchmarks"). Each column's
    /// bounds are the exact range of its affine form, so big-M values are unchanged.
    pub(super) fn play_sparse(
        &self,
        m: &mut Model,
        leader: &[Vec<Lin>],
        follower: &[Vec<Lin>],
    ) -> Vec<Vec<Lin>> {
        let dense = self.play(leader, follower);
        let p = self.p;
        let n = p.n();
        let mut out: Vec<Vec<Lin>> = vec![dense[0].clone()];
        for t in 0..p.horizon {
            let mut next = Vec::with_capacity(n);
            for (i, affine) in dense[t + 1].iter().enumerate() {
                let mut e = Lin::constant(p.c[i].clone());
                for (j, x) in out[t].iter().enumerate() {
                    e.add_scaled(x, &p.a[(i, j)]);
                }
                for (j, u) in leader[t].iter().enumerate() {
                    e.add_scaled(u, &p.b_leader[(i, j)]);
                }
                for (j, u) in follower[t].iter().enumerate() {
                    e.add_scaled(u, &p.b_follower[(i, j)]);
                }
                if e.terms.len() <= 1 {
                    next.push(e);
                    continue;
                }
                let (lo, hi) = m.range(affine);
                let x = m.column(lo, hi);
                let mut row = Lin::var(x);
                row.add_scaled(&e, &-Rat::one());
                m.row(&row, Some(Rat::zero()), Some(Rat::zero()));
                next.push(Lin::var(x));
            }
            out.push(next);
        }
        out
    }

    /// States `1..=N` in X, required: hard rows, no binaries.
    pub(super) fn require_admissible(&mut self, m: &mut Model, states: &[Vec<Lin>]) {
        let rows: Vec<(Lin, bool)> = states
            .iter()
            .skip(1)
            .flat_map(|x| crate::encode::set_rows(&self.p.state_set, x))
            .collect();
        for (e, strict) in rows {
            m.hard_atom(&e, strict);
        }
    }

    /// The atom `μ ⋈ 0` of `f` at `t` on `states`, shifted by `shift`: its expression and
    /// strictness (a shifted atom is non-strict, docs/DESIGN.md §3).
    fn atom_at(
        states: &[Vec<Lin>],
        mu: &crate::stl::Affine,
        strict: bool,
        t: usize,
        shift: Option<&Lin>,
    ) -> (Lin, bool) {
        let mut e = Lin::constant(mu.constant.clone());
        for (k, c) in mu.coefs.iter().enumerate() {
            e.add_scaled(&states[t][k], c);
        }
        match shift {
            None => (e, strict),
            Some(r) => {
                e.add_scaled(r, &-Rat::one());
                (e, false)
            }
        }
    }

    /// `(x, t) ⊨ f` required (NNF `f`, atoms shifted by `shift`): conjunctions pushed
    /// down to hard rows, the rest as one-way indicators ([`Encoder::positive`]) fixed
    /// at 1.
    pub(super) fn require(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
        shift: Option<&Lin>,
    ) {
        match f {
            Core::Shared(s) => {
                let key = (
                    play,
                    s.id(),
                    t,
                    shift.map_or(0, |s| s as *const Lin as usize),
                );
                if self.required.insert(key) {
                    self.require(m, play, states, s.core(), t, shift);
                }
            }
            Core::True => {}
            Core::False => m.require(Ind::Const(false), true),
            Core::Atom { mu, strict } => {
                let (e, strict) = Self::atom_at(states, mu, *strict, t, shift);
                m.hard_atom(&e, strict);
            }
            Core::And(gs) => {
                for g in gs {
                    self.require(m, play, states, g, t, shift);
                }
            }
            Core::Always(iv, g) => {
                for u in t + iv.a..=t + iv.b {
                    self.require(m, play, states, g, u, shift);
                }
            }
            _ => {
                let i = self.positive(m, play, states, f, t, shift);
                m.require(i, true);
            }
        }
    }

    /// A one-way indicator of `(x, t) ⊨ f` (NNF): `z = 1 ⇒ f holds`, `z = 0` says
    /// nothing. Sound where `f` occurs positively — required true, or implied by a
    /// required implication — and about half the rows of [`Encoder::formula`].
    pub(super) fn positive(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
        shift: Option<&Lin>,
    ) -> Ind {
        let key = (
            play,
            f as *const Core as usize,
            t,
            shift.map_or(0, |s| s as *const Lin as usize),
        );
        if let Some(i) = self.pmemo.get(&key) {
            return *i;
        }
        let i = match f {
            Core::Shared(s) => self.positive(m, play, states, s.core(), t, shift),
            Core::True => Ind::Const(true),
            Core::False => Ind::Const(false),
            Core::Atom { mu, strict } => {
                let (e, strict) = Self::atom_at(states, mu, *strict, t, shift);
                m.atom_pos(&e, strict)
            }
            // NNF: no negation below the top; the two-way encoding is sound anywhere
            Core::Not(_) => self.formula(m, play, states, f, t, shift),
            Core::And(gs) | Core::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.positive(m, play, states, g, t, shift))
                    .collect();
                m.junction_pos(parts, matches!(f, Core::And(_)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g)
                if self.shares(play, f, iv.b - iv.a + 1, shift, true) =>
            {
                let w = (f, g.as_ref(), t + iv.a, iv.a, iv.b - iv.a + 1);
                let conj = matches!(f, Core::Always(..));
                self.window(m, play, states, w, conj, shift, true)
            }
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                let parts = (t + iv.a..=t + iv.b)
                    .map(|u| self.positive(m, play, states, g, u, shift))
                    .collect();
                m.junction_pos(parts, matches!(f, Core::Always(..)))
            }
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                let until = matches!(f, Core::Until(..));
                let mut outer = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut inner = vec![self.positive(m, play, states, g, u, shift)];
                    for v in t..=u {
                        inner.push(self.positive(m, play, states, a, v, shift));
                    }
                    outer.push(m.junction_pos(inner, until));
                }
                m.junction_pos(outer, !until)
            }
        };
        self.pmemo.insert(key, i);
        i
    }
}

/// [`Blocks`] of a window's indicators ([`Encoder::window`]).
struct Indicators<'e, 'p, 'a> {
    enc: &'e mut Encoder<'p>,
    m: &'a mut Model,
    play: usize,
    states: &'a [Vec<Lin>],
    node: usize,
    g: &'a Core,
    shift: Option<&'a Lin>,
    conj: bool,
    pos: bool,
}

impl Indicators<'_, '_, '_> {
    fn key(&self, u: usize, prefix: bool) -> (usize, usize, usize, usize, bool, bool) {
        let sk = self.shift.map_or(0, |s| s as *const Lin as usize);
        (self.play, self.node, u, sk, self.pos, prefix)
    }
}

impl Blocks for Indicators<'_, '_, '_> {
    type Part = Ind;
    fn built(&self, u: usize, prefix: bool) -> Option<Ind> {
        self.enc.wmemo.get(&self.key(u, prefix)).copied()
    }
    fn keep(&mut self, u: usize, prefix: bool, part: Ind) {
        let k = self.key(u, prefix);
        self.enc.wmemo.insert(k, part);
    }
    fn at(&mut self, u: usize) -> Ind {
        let (play, states, g, shift) = (self.play, self.states, self.g, self.shift);
        if self.pos {
            self.enc.positive(self.m, play, states, g, u, shift)
        } else {
            self.enc.formula(self.m, play, states, g, u, shift)
        }
    }
    fn join(&mut self, a: Ind, b: Ind) -> Ind {
        if self.pos {
            self.m.junction_pos(vec![a, b], self.conj)
        } else {
            self.m.junction(vec![a, b], self.conj)
        }
    }
}

/// [`Blocks`] of a window's robustness ([`Encoder::rwindow`]).
struct Robustness<'e, 'p, 'a> {
    enc: &'e mut Encoder<'p>,
    m: &'a mut Model,
    play: usize,
    states: &'a [Vec<Lin>],
    node: usize,
    g: &'a Core,
    min: bool,
}

impl Blocks for Robustness<'_, '_, '_> {
    type Part = Rob;
    fn built(&self, u: usize, prefix: bool) -> Option<Rob> {
        self.enc
            .rwmemo
            .get(&(self.play, self.node, u, prefix))
            .cloned()
    }
    fn keep(&mut self, u: usize, prefix: bool, part: Rob) {
        self.enc
            .rwmemo
            .insert((self.play, self.node, u, prefix), part);
    }
    fn at(&mut self, u: usize) -> Rob {
        self.enc
            .robustness(self.m, self.play, self.states, self.g, u)
    }
    fn join(&mut self, a: Rob, b: Rob) -> Rob {
        Encoder::extremum(self.m, vec![a, b], self.min)
    }
}

/// `φL` itself required, where the margin copy does not already imply it (`r ≥ 0`, no
/// strict atom).
pub(super) fn require_boolean(
    enc: &mut Encoder,
    m: &mut Model,
    play: usize,
    states: &[Vec<Lin>],
    leader: &Core,
) {
    if needs_boolean_copy(leader) {
        enc.require(m, play, states, leader, 0, None);
    }
}

/// `φL` itself as a one-way indicator ([`Encoder::positive`]), where the margin copy does
/// not already imply it (`r ≥ 0`, no strict atom).
pub(super) fn boolean_pos(
    enc: &mut Encoder,
    m: &mut Model,
    play: usize,
    states: &[Vec<Lin>],
    leader: &Core,
) -> Ind {
    if needs_boolean_copy(leader) {
        enc.positive(m, play, states, leader, 0, None)
    } else {
        Ind::Const(true)
    }
}

/// Whether `f` has a strict atom (then `ρ ≥ 0` does not imply `f`).
pub(super) fn needs_boolean_copy(f: &Core) -> bool {
    f.any_atom(&|_, strict| strict)
}
