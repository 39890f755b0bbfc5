//! STL + affine dynamics → Z3 terms over exact rational constants.
//!
//! States are *affine functions of the inputs* (the maps of [`crate::dynamics`]): for a
//! fixed leader plan the leader's contribution folds into exact constants on our side,
//! and each atom `μ(x[t]) ⋈ 0` becomes one linear (in)equality over the free input
//! variables. (The alternative, state variables tied by equalities, is what the
//! independent verifier in [`crate::verify`] uses; `stackstl bench` measures both.)
//! Sub-formula-at-time terms are shared through a memo table.
//!
//! Every number reaches Z3 as a `BigRational` numeral; model values come back through
//! [`numeral`], our own exact reader of Z3's numeral text (the crate's `as_rational`
//! stops at `i64`).

use std::collections::{BTreeMap, HashMap};

use num_traits::{One, Zero};
use z3::ast::{Bool, Real};
use z3::Model;

use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::{LinearSet, Problem};
pub use crate::rational::numeral;
use crate::rational::Rat;
use crate::stl::{Affine, Core, Nnf};

/// An affine expression over encoder variables: `Σ cᵢ·vᵢ + k`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Lin {
    /// Coefficient per variable index (never zero).
    pub terms: BTreeMap<usize, Rat>,
    /// The constant.
    pub constant: Rat,
}

impl Lin {
    /// The constant `k`.
    pub fn constant(k: Rat) -> Lin {
        Lin {
            terms: BTreeMap::new(),
            constant: k,
        }
    }
    /// The variable `v`.
    pub fn var(v: usize) -> Lin {
        let mut terms = BTreeMap::new();
        terms.insert(v, Rat::one());
        Lin {
            terms,
            constant: Rat::zero(),
        }
    }
    /// `self += k·other`.
    pub fn add_scaled(&mut self, other: &Lin, k: &Rat) {
        if k.is_zero() {
            return;
        }
        for (v, c) in &other.terms {
            let e = self.terms.entry(*v).or_insert_with(Rat::zero);
            *e += c * k;
            if e.is_zero() {
                self.terms.remove(v);
            }
        }
        self.constant += &other.constant * k;
    }
}

/// One input value: a known rational or an encoder variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    /// Fixed.
    Known(Rat),
    /// Free: the index of an encoder variable.
    Var(usize),
}

impl Input {
    /// The input as a linear expression.
    pub fn lin(&self) -> Lin {
        match self {
            Input::Known(r) => Lin::constant(r.clone()),
            Input::Var(v) => Lin::var(*v),
        }
    }
}

/// A grid of inputs, one row per time step.
pub type Inputs = Vec<Vec<Input>>;

/// A play whose states are affine in the encoder's variables.
#[derive(Debug, Clone)]
pub struct Play {
    /// Leader inputs.
    pub leader: Inputs,
    /// Follower inputs.
    pub follower: Inputs,
    /// `x[t]` per time `0..=N`, per state coordinate.
    pub states: Vec<Vec<Lin>>,
    /// Facts the play needs (the dynamics' equalities, with [`StateEncoding::Variables`]).
    pub facts: Vec<Bool>,
}

/// How states reach the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateEncoding {
    /// States are affine functions of the inputs, substituted into every atom. CEGIS's
    /// choice in both steps: measured faster there (docs/BENCHMARKS.md "Affine substitution or state variables?").
    #[default]
    Affine,
    /// States are variables tied by `x[t+1] = A x[t] + B_L uL[t] + B_F uF[t] + c`. The
    /// default of `stackstl check`: measured faster there (docs/BENCHMARKS.md "Affine substitution or state variables?").
    Variables,
}

/// How atoms are shifted: none (Boolean semantics), or `μ − r ⋈ 0` for a margin `r`.
#[derive(Debug, Clone)]
pub enum Margin {
    /// Each atom keeps its own strictness.
    None,
    /// `μ − r ≥ 0` (`strict = false`) or `μ − r > 0`.
    Shift(Lin, bool),
    /// Robust against every admissible-input follower: on a play whose follower inputs
    /// are zero, each atom `μ(x[t])` is tightened by the follower's worst influence over
    /// `U_F`, `ρ_t(μ) = Σ_{s<t} min_{v∈U_F} aᵀΓᶠ_{t,s} v` (see
    /// [`Encoder::follower_reach`]), and then shifted by `r ≥ 0` non-strictly, or (`None`)
    /// kept at its own strictness. For an NNF formula (monotone in its atoms) the result
    /// implies the formula on the play of *every* follower sequence in `U_F`: a
    /// sufficient condition, never a relaxation. With a [`crate::robust::Tightening`],
    /// an atom it covers may use its Lagrangian bound instead (either bound holds, so
    /// the atom is their disjunction).
    Robust(Option<Lin>, Option<std::rc::Rc<crate::robust::Tightening>>),
}

/// The Z3 encoder of one problem.
pub struct Encoder<'p> {
    p: &'p Problem,
    maps: AffineMaps,
    vars: Vec<Real>,
    names: Vec<String>,
    states: StateEncoding,
    plays: usize,
    /// Every (in)equality built so far, for [`Encoder::atoms`].
    atoms: std::cell::RefCell<Vec<Bool>>,
    /// Each (in)equality built so far with its linear expression and strictness, for
    /// [`Encoder::linear_rows`].
    linear: std::cell::RefCell<AstMap<Bool, (Lin, bool)>>,
    /// `min_{v∈U_F} cᵀv` per coefficient vector `c` (`None`: unbounded below).
    reach: std::cell::RefCell<HashMap<Vec<Rat>, Option<Rat>>>,
}

impl std::fmt::Debug for Encoder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Encoder({} vars)", self.vars.len())
    }
}

impl<'p> Encoder<'p> {
    /// An encoder for `p` (computes the affine maps once).
    pub fn new(p: &'p Problem) -> Encoder<'p> {
        Encoder {
            p,
            maps: AffineMaps::new(p),
            vars: Vec::new(),
            names: Vec::new(),
            states: StateEncoding::Affine,
            plays: 0,
            atoms: std::cell::RefCell::new(Vec::new()),
            linear: std::cell::RefCell::new(AstMap::default()),
            reach: std::cell::RefCell::new(HashMap::new()),
        }
    }

    /// Chooses how states are encoded (default [`StateEncoding::Affine`]).
    pub fn with_states(mut self, s: StateEncoding) -> Self {
        self.states = s;
        self
    }

    /// The problem.
    pub fn problem(&self) -> &Problem {
        self.p
    }

    /// A fresh real variable named `name` (names must be unique per encoder).
    pub fn fresh(&mut self, name: String) -> usize {
        self.vars.push(Real::new_const(name.as_str()));
        self.names.push(name);
        self.vars.len() - 1
    }

    /// The Z3 term of variable `v`.
    pub fn var_term(&self, v: usize) -> &Real {
        &self.vars[v]
    }

    /// A fresh follower sequence `prefix_t_j`.
    pub fn fresh_follower(&mut self, prefix: &str) -> Inputs {
        let names = self.p.follower_inputs.clone();
        self.fresh_grid(prefix, &names)
    }

    /// A fresh leader sequence `prefix_t_j`.
    pub fn fresh_leader(&mut self, prefix: &str) -> Inputs {
        let names = self.p.leader_inputs.clone();
        self.fresh_grid(prefix, &names)
    }

    fn fresh_grid(&mut self, prefix: &str, names: &[String]) -> Inputs {
        (0..self.p.horizon)
            .map(|t| {
                names
                    .iter()
                    .map(|n| Input::Var(self.fresh(format!("{prefix}_{n}_{t}"))))
                    .collect()
            })
            .collect()
    }

    /// A known sequence as inputs.
    pub fn known(seq: &Sequence) -> Inputs {
        seq.iter()
            .map(|u| u.iter().cloned().map(Input::Known).collect())
            .collect()
    }

    /// The play of two input grids, its states affine in the variables (or, with
    /// [`StateEncoding::Variables`], fresh state variables and the dynamics as facts).
    pub fn play(&mut self, leader: Inputs, follower: Inputs) -> Play {
        let n = self.p.n();
        let lin = Input::lin;
        self.plays += 1;
        if self.states == StateEncoding::Variables {
            let tag = self.plays;
            let mut states: Vec<Vec<Lin>> = vec![(0..n)
                .map(|i| Lin::constant(self.p.initial[i].clone()))
                .collect()];
            let mut facts = Vec::new();
            for t in 0..self.p.horizon {
                let mut next = Vec::with_capacity(n);
                for i in 0..n {
                    let mut rhs = Lin::constant(self.p.c[i].clone());
                    for (j, x) in states[t].iter().enumerate() {
                        rhs.add_scaled(x, &self.p.a[(i, j)]);
                    }
                    for (j, u) in leader[t].iter().enumerate() {
                        rhs.add_scaled(&lin(u), &self.p.b_leader[(i, j)]);
                    }
                    for (j, u) in follower[t].iter().enumerate() {
                        rhs.add_scaled(&lin(u), &self.p.b_follower[(i, j)]);
                    }
                    let v = self.fresh(format!("x{tag}_{}_{}", self.p.state[i], t + 1));
                    let mut eq = Lin::var(v);
                    eq.add_scaled(&rhs, &-Rat::one());
                    facts.push(self.term(&eq).eq(Real::from_big_rational(&Rat::zero())));
                    next.push(Lin::var(v));
                }
                states.push(next);
            }
            return Play {
                leader,
                follower,
                states,
                facts,
            };
        }
        let mut states = Vec::with_capacity(self.p.horizon + 1);
        for t in 0..=self.p.horizon {
            let mut x: Vec<Lin> = (0..n)
                .map(|i| Lin::constant(self.maps.free[t][i].clone()))
                .collect();
            for s in 0..t {
                let gl = self.maps.gamma_leader(t, s);
                let gf = self.maps.gamma_follower(t, s);
                for (i, xi) in x.iter_mut().enumerate() {
                    for (j, u) in leader[s].iter().enumerate() {
                        xi.add_scaled(&lin(u), &gl[(i, j)]);
                    }
                    for (j, u) in follower[s].iter().enumerate() {
                        xi.add_scaled(&lin(u), &gf[(i, j)]);
                    }
                }
            }
            states.push(x);
        }
        Play {
            leader,
            follower,
            states,
            facts: Vec::new(),
        }
    }

    /// `μ(x[t])` as a linear expression.
    pub fn atom_lin(&self, play: &Play, mu: &Affine, t: usize) -> Lin {
        let mut out = Lin::constant(mu.constant.clone());
        for (i, c) in mu.coefs.iter().enumerate() {
            out.add_scaled(&play.states[t][i], c);
        }
        out
    }

    /// The Z3 term of a linear expression.
    pub fn term(&self, e: &Lin) -> Real {
        let mut parts: Vec<Real> = e
            .terms
            .iter()
            .map(|(v, c)| {
                if c.is_one() {
                    self.vars[*v].clone()
                } else {
                    Real::mul(&[Real::from_big_rational(c), self.vars[*v].clone()])
                }
            })
            .collect();
        if !e.constant.is_zero() || parts.is_empty() {
            parts.push(Real::from_big_rational(&e.constant));
        }
        if parts.len() == 1 {
            parts
                .pop()
                .unwrap_or_else(|| Real::from_big_rational(&Rat::zero()))
        } else {
            Real::add(&parts)
        }
    }

    /// `e ≥ 0` (or `e > 0`), decided on our side when `e` is constant.
    pub fn compare(&self, e: &Lin, strict: bool) -> Bool {
        if e.terms.is_empty() {
            let holds = if strict {
                e.constant > Rat::zero()
            } else {
                e.constant >= Rat::zero()
            };
            return Bool::from_bool(holds);
        }
        let mut lhs = e.clone();
        let k = std::mem::take(&mut lhs.constant);
        let rhs = Real::from_big_rational(&-k);
        let l = self.term(&lhs);
        let b = if strict { l.gt(&rhs) } else { l.ge(&rhs) };
        self.atoms.borrow_mut().push(b.clone());
        self.linear
            .borrow_mut()
            .insert(b.clone(), (e.clone(), strict));
        b
    }

    /// The comparisons `e ≥ 0` / `e > 0` (the flag) that `lits` are, as this encoder
    /// built them ([`Encoder::compare`]); `None` if any literal is something else.
    pub fn linear_rows(&self, lits: &[Bool]) -> Option<Vec<(Lin, bool)>> {
        let linear = self.linear.borrow();
        lits.iter().map(|b| linear.get(b).cloned()).collect()
    }

    /// How many variables the encoder has made (indices `0..n`).
    pub fn var_count(&self) -> usize {
        self.vars.len()
    }

    /// Every linear (in)equality the encoder has built. Fixing each to its truth value
    /// in a model confines the variables to that model's polyhedral cell, inside which
    /// every formula built from these atoms keeps its truth value.
    pub fn atoms(&self) -> Vec<Bool> {
        self.atoms.borrow().clone()
    }

    /// `(x, t) ⊨ f` (with atoms shifted by `margin`) as a Z3 formula.
    pub fn formula(&self, play: &Play, f: &Nnf, t: usize, margin: &Margin) -> Bool {
        let mut memo = HashMap::new();
        self.go(play, f.core(), t, margin, &mut memo)
    }

    fn go(
        &self,
        play: &Play,
        f: &Core,
        t: usize,
        margin: &Margin,
        memo: &mut HashMap<(usize, usize), Bool>,
    ) -> Bool {
        let key = (f as *const Core as usize, t);
        if let Some(b) = memo.get(&key) {
            return b.clone();
        }
        let all = conjunction;
        let any = disjunction;
        let b = match f {
            Core::True => Bool::from_bool(true),
            Core::False => Bool::from_bool(false),
            Core::Atom { mu, strict } => {
                let mut e = self.atom_lin(play, mu, t);
                match margin {
                    Margin::None => self.compare(&e, *strict),
                    Margin::Shift(r, s) => {
                        e.add_scaled(r, &-Rat::one());
                        self.compare(&e, *s)
                    }
                    Margin::Robust(r, tight) => {
                        let shifted = |mut e: Lin| match r {
                            None => self.compare(&e, *strict),
                            Some(r) => {
                                e.add_scaled(r, &-Rat::one());
                                self.compare(&e, false)
                            }
                        };
                        let mut options = Vec::new();
                        if let Some(d) = self.follower_reach(mu, t) {
                            let mut e = e.clone();
                            e.constant += d;
                            options.push(shifted(e));
                        }
                        if let Some((tg, per)) = tight
                            .as_ref()
                            .and_then(|tg| tg.bounds.get(&(mu.clone(), t)).map(|b| (tg, b)))
                        {
                            // every path: one of its bounds, or a proof nobody follows it
                            let lin = |l: &crate::robust::Lagrange| {
                                let mut e = Lin::constant(l.constant.clone());
                                for (row, lambda) in &l.multipliers {
                                    e.add_scaled(
                                        &self.atom_lin(play, &row.mu, row.t),
                                        &-lambda.clone(),
                                    );
                                }
                                e
                            };
                            let paths = per
                                .iter()
                                .zip(&tg.empty)
                                .map(|(bounds, empty)| {
                                    let mut alts: Vec<Bool> = bounds
                                        .iter()
                                        .map(|l| {
                                            let mut x = e.clone();
                                            x.add_scaled(&lin(l), &Rat::one());
                                            shifted(x)
                                        })
                                        .collect();
                                    alts.extend(empty.iter().map(|l| self.compare(&lin(l), true)));
                                    disjunction(alts)
                                })
                                .collect();
                            options.push(conjunction(paths));
                        }
                        disjunction(options)
                    }
                }
            }
            Core::Not(g) => self.go(play, g, t, margin, memo).not(),
            Core::And(gs) => all(gs
                .iter()
                .map(|g| self.go(play, g, t, margin, memo))
                .collect()),
            Core::Or(gs) => any(gs
                .iter()
                .map(|g| self.go(play, g, t, margin, memo))
                .collect()),
            Core::Eventually(iv, g) => any((t + iv.a..=t + iv.b)
                .map(|u| self.go(play, g, u, margin, memo))
                .collect()),
            Core::Always(iv, g) => all((t + iv.a..=t + iv.b)
                .map(|u| self.go(play, g, u, margin, memo))
                .collect()),
            Core::Until(iv, a, g) => {
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut conj = vec![self.go(play, g, u, margin, memo)];
                    conj.extend((t..=u).map(|v| self.go(play, a, v, margin, memo)));
                    opts.push(all(conj));
                }
                any(opts)
            }
            Core::Release(iv, a, g) => {
                let mut conds = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut disj = vec![self.go(play, g, u, margin, memo)];
                    disj.extend((t..=u).map(|v| self.go(play, a, v, margin, memo)));
                    conds.push(any(disj));
                }
                all(conds)
            }
        };
        memo.insert(key, b.clone());
        b
    }

    /// The follower's worst influence on `μ(x[t])` over its input set:
    /// `Σ_{s<t} min_{v∈U_F} aᵀΓᶠ_{t,s} v` where `a` are `μ`'s coefficients (the
    /// dynamics are affine, so the follower's part of `x[t]` is `Σ_s Γᶠ_{t,s} uF[s]`
    /// and its minimum separates by step). Exact: a box in closed form, extra
    /// constraints by an exact LP over their closure (an infimum bounds from below
    /// all the same). `None` when the follower can push `μ` without bound.
    pub fn follower_reach(&self, mu: &Affine, t: usize) -> Option<Rat> {
        let p = self.p;
        let mut total = Rat::zero();
        for c in crate::robust::influence(&self.maps, mu, t) {
            if c.iter().all(Zero::is_zero) {
                continue;
            }
            let hit = self.reach.borrow().get(&c).cloned();
            let m = match hit {
                Some(m) => m,
                None => {
                    let m = set_min(&p.follower_set, &c);
                    self.reach.borrow_mut().insert(c, m.clone());
                    m
                }
            };
            total += m?;
        }
        Some(total)
    }

    /// `v ∈ set` for one vector of linear expressions.
    fn in_set(&self, set: &LinearSet, v: &[Lin]) -> Vec<Bool> {
        set_rows(set, v)
            .iter()
            .map(|(e, strict)| self.compare(e, *strict))
            .collect()
    }

    /// Every input of a grid lies in its set.
    pub fn inputs_in(&self, set: &LinearSet, grid: &Inputs) -> Bool {
        let lin = Input::lin;
        conjunction(
            grid.iter()
                .flat_map(|row| self.in_set(set, &row.iter().map(lin).collect::<Vec<_>>()))
                .collect(),
        )
    }

    /// The play is admissible: states `1..=N` in X (inputs are constrained separately).
    pub fn admissible(&self, play: &Play) -> Bool {
        conjunction(
            (1..=self.p.horizon)
                .flat_map(|t| self.in_set(&self.p.state_set, &play.states[t]))
                .collect(),
        )
    }

    /// The exact values of a grid in a model (variables the model leaves free read as 0).
    pub fn values(&self, model: &Model, grid: &Inputs) -> Result<Sequence, String> {
        grid.iter()
            .map(|row| {
                row.iter()
                    .map(|i| match i {
                        Input::Known(r) => Ok(r.clone()),
                        Input::Var(v) => self.value(model, *v),
                    })
                    .collect()
            })
            .collect()
    }

    /// The exact value of one variable in a model.
    pub fn value(&self, model: &Model, v: usize) -> Result<Rat, String> {
        let t = model
            .eval(&self.vars[v], true)
            .ok_or_else(|| format!("the model has no value for {}", self.names[v]))?;
        numeral(&t.to_string()).ok_or_else(|| {
            format!(
                "cannot read Z3's value `{t}` for {} as a rational",
                self.names[v]
            )
        })
    }
}

/// `v ∈ set` as linear rows `e ≥ 0` (`e > 0` when the flag is set): the box ends, then
/// the set's inequalities. Shared by the Z3 and the MILP encoders.
pub fn set_rows(set: &LinearSet, v: &[Lin]) -> Vec<(Lin, bool)> {
    let mut out = Vec::new();
    for (i, x) in v.iter().enumerate() {
        if let Some(lo) = &set.lower[i] {
            let mut e = x.clone();
            e.constant -= lo;
            out.push((e, false));
        }
        if let Some(hi) = &set.upper[i] {
            let mut e = Lin::constant(hi.clone());
            e.add_scaled(x, &-Rat::one());
            out.push((e, false));
        }
    }
    for c in &set.constraints {
        let mut e = Lin::constant(c.constant.clone());
        for (a, x) in c.coefs.iter().zip(v) {
            e.add_scaled(x, a);
        }
        out.push((e, c.strict));
    }
    out
}

/// `min_{v∈set} cᵀv` over the set's closure, exactly; `None` when unbounded below (or,
/// for an empty set, when Z3 cannot tell: the caller then assumes nothing).
pub fn set_min(set: &LinearSet, c: &[Rat]) -> Option<Rat> {
    if set.constraints.is_empty() {
        let mut m = Rat::zero();
        for (j, cj) in c.iter().enumerate() {
            let end = if cj > &Rat::zero() {
                &set.lower[j]
            } else if cj < &Rat::zero() {
                &set.upper[j]
            } else {
                continue;
            };
            m += cj * end.as_ref()?;
        }
        return Some(m);
    }
    let opt = z3::Optimize::new();
    let vars: Vec<Real> = (0..c.len())
        .map(|j| Real::new_const(format!("reach_v{j}")))
        .collect();
    let lins: Vec<Lin> = (0..c.len()).map(Lin::var).collect();
    let term = |e: &Lin| {
        let mut parts: Vec<Real> = e
            .terms
            .iter()
            .map(|(v, k)| Real::mul(&[Real::from_big_rational(k), vars[*v].clone()]))
            .collect();
        parts.push(Real::from_big_rational(&e.constant));
        Real::add(&parts)
    };
    for (e, _) in set_rows(set, &lins) {
        opt.assert(term(&e).ge(Real::from_big_rational(&Rat::zero())));
    }
    let mut obj = Lin::default();
    for (j, cj) in c.iter().enumerate() {
        obj.add_scaled(&Lin::var(j), cj);
    }
    opt.minimize(&term(&obj));
    if opt.check(&[]) != z3::SatResult::Sat {
        return None;
    }
    // The objective's proven lower end (`-oo` when unbounded: not a numeral, `None`).
    let lower = opt.get_lower(0)?;
    numeral(&lower.to_string())
}

/// A map keyed by Z3 terms that holds them in a `Vec`, so they are released in a fixed
/// order: Z3 reuses the ids of released terms, and its search follows term ids, so a
/// `HashMap<Bool, _>` (released in a random order per process) made the margin steps
/// after it differ from run to run. The index is a `HashMap` of plain numbers (Z3's hash
/// of the term through a fixed-key hasher).
pub struct AstMap<K, V> {
    entries: Vec<(K, V)>,
    index: HashMap<u64, Vec<usize>>,
}

impl<K, V> Default for AstMap<K, V> {
    fn default() -> Self {
        AstMap {
            entries: Vec::new(),
            index: HashMap::new(),
        }
    }
}

impl<K: z3::ast::Ast + std::hash::Hash + PartialEq, V> AstMap<K, V> {
    fn key(k: &K) -> u64 {
        use std::hash::Hasher;
        // `DefaultHasher::new()`: the same keys in every process
        let mut h = std::collections::hash_map::DefaultHasher::new();
        k.hash(&mut h);
        h.finish()
    }
    /// The value of `k`.
    pub fn get(&self, k: &K) -> Option<&V> {
        self.index
            .get(&Self::key(k))?
            .iter()
            .map(|&i| &self.entries[i])
            .find(|(e, _)| e == k)
            .map(|(_, v)| v)
    }
    /// Sets the value of `k` (keeps the first one).
    pub fn insert(&mut self, k: K, v: V) {
        if self.get(&k).is_some() {
            return;
        }
        let i = self.entries.len();
        self.index.entry(Self::key(&k)).or_default().push(i);
        self.entries.push((k, v));
    }
}

/// How much a formula holds by in a model: `False` when it is false there; the least
/// gap of its comparisons otherwise (min over a conjunction, max over a disjunction;
/// `+∞` for `true`). A true literal that is not a comparison ranks below every gap: a
/// disjunct made of comparisons is preferred, since only those become LP rows.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Slack {
    False,
    Opaque,
    Finite(Rat),
    Infinite,
}

impl Slack {
    fn rank(&self) -> (u8, Option<&Rat>) {
        match self {
            Slack::False => (0, None),
            Slack::Opaque => (1, None),
            Slack::Finite(r) => (2, Some(r)),
            Slack::Infinite => (3, None),
        }
    }
    fn better(&self, other: &Slack) -> bool {
        self.rank() > other.rank()
    }
}

/// Literals of `f` that hold in the model `m` and whose conjunction implies `f`: every
/// conjunct kept, one disjunct per disjunction (the one that holds by the most in `m`,
/// the first of equals), any other sub-formula kept whole as a literal. With `f` built
/// from linear comparisons by ∧ and ∨, the literals are linear comparisons: the
/// polyhedron they cut out contains `m`'s point and lies inside `f`'s set, so an LP
/// over it moves `m` without leaving `f` (the robust step's local search). Empty when
/// `f` is false in `m` — then nothing implies it through `m`.
pub fn implicant(f: &Bool, m: &Model) -> Vec<Bool> {
    use z3::ast::{Ast, Dynamic};
    use z3::DeclKind;
    fn holds(m: &Model, d: &Dynamic) -> bool {
        d.as_bool()
            .and_then(|b| m.eval(&b, true))
            .and_then(|b| b.as_bool())
            .unwrap_or(false)
    }
    fn value(m: &Model, d: &Dynamic) -> Option<Rat> {
        let r = d.as_real()?;
        numeral(&m.eval(&r, true)?.to_string())
    }
    fn slack(m: &Model, d: &Dynamic, memo: &mut AstMap<Dynamic, Slack>) -> Slack {
        if let Some(s) = memo.get(d) {
            return s.clone();
        }
        let kind = d.safe_decl().map(|f| f.kind()).ok();
        let kids = d.children();
        let s = match kind {
            Some(DeclKind::True) => Slack::Infinite,
            Some(DeclKind::False) => Slack::False,
            Some(DeclKind::And) => {
                let mut out = Slack::Infinite;
                for k in &kids {
                    let sk = slack(m, k, memo);
                    if out.better(&sk) {
                        out = sk;
                    }
                    if out == Slack::False {
                        break;
                    }
                }
                out
            }
            Some(DeclKind::Or) => {
                let mut out = Slack::False;
                for k in &kids {
                    let sk = slack(m, k, memo);
                    if sk.better(&out) {
                        out = sk;
                    }
                }
                out
            }
            _ if !holds(m, d) => Slack::False,
            Some(k @ (DeclKind::Ge | DeclKind::Gt | DeclKind::Le | DeclKind::Lt))
                if kids.len() == 2 =>
            {
                match (value(m, &kids[0]), value(m, &kids[1])) {
                    (Some(a), Some(b)) => Slack::Finite(match k {
                        DeclKind::Ge | DeclKind::Gt => a - b,
                        _ => b - a,
                    }),
                    _ => Slack::Opaque,
                }
            }
            _ => Slack::Opaque,
        };
        memo.insert(d.clone(), s.clone());
        s
    }
    fn walk(
        m: &Model,
        d: &Dynamic,
        memo: &mut AstMap<Dynamic, Slack>,
        seen: &mut AstMap<Dynamic, ()>,
        out: &mut Vec<Bool>,
    ) {
        if seen.get(d).is_some() {
            return;
        }
        seen.insert(d.clone(), ());
        match d.safe_decl().map(|f| f.kind()).ok() {
            Some(DeclKind::True) => {}
            Some(DeclKind::And) => {
                for k in d.children() {
                    walk(m, &k, memo, seen, out);
                }
            }
            Some(DeclKind::Or) => {
                let mut best: Option<(Slack, Dynamic)> = None;
                for k in d.children() {
                    let sk = slack(m, &k, memo);
                    if best.as_ref().is_none_or(|(b, _)| sk.better(b)) {
                        best = Some((sk, k));
                    }
                }
                if let Some((s, k)) = best {
                    if s != Slack::False {
                        walk(m, &k, memo, seen, out);
                    }
                }
            }
            _ => {
                if let Some(b) = d.as_bool() {
                    out.push(b);
                }
            }
        }
    }
    let mut memo = AstMap::default();
    let root = Dynamic::from_ast(f);
    if slack(m, &root, &mut memo) == Slack::False {
        return Vec::new();
    }
    let mut out = Vec::new();
    walk(m, &root, &mut memo, &mut Default::default(), &mut out);
    out
}

/// `⋀ bs` (true when empty).
pub fn conjunction(mut bs: Vec<Bool>) -> Bool {
    match bs.len() {
        0 => Bool::from_bool(true),
        1 => bs.pop().unwrap_or_else(|| Bool::from_bool(true)),
        _ => Bool::and(&bs),
    }
}

/// `⋁ bs` (false when empty).
pub fn disjunction(mut bs: Vec<Bool>) -> Bool {
    match bs.len() {
        0 => Bool::from_bool(false),
        1 => bs.pop().unwrap_or_else(|| Bool::from_bool(false)),
        _ => Bool::or(&bs),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, parse_rational, rat};
    use z3::{SatResult, Solver};

    #[test]
    fn an_implicant_keeps_conjuncts_and_the_roomiest_disjunct() {
        let p = crate::problem::tests::case1();
        let mut enc = Encoder::new(&p);
        let (x, y) = (enc.fresh("x".into()), enc.fresh("y".into()));
        let at_least = |v: usize, k: i64| {
            let mut e = Lin::var(v);
            e.constant -= int(k);
            e
        };
        let (x1, x5, y0) = (
            enc.compare(&at_least(x, 1), false),
            enc.compare(&at_least(x, 5), true),
            enc.compare(&at_least(y, 0), false),
        );
        let f = conjunction(vec![disjunction(vec![x5.clone(), x1.clone()]), y0.clone()]);
        let model = |xv: i64, yv: i64| {
            let s = Solver::new();
            s.assert(enc.var_term(x).eq(Real::from_big_rational(&int(xv))));
            s.assert(enc.var_term(y).eq(Real::from_big_rational(&int(yv))));
            assert_eq!(s.check(), SatResult::Sat);
            s.get_model().unwrap()
        };
        // x = 6: x ≥ 1 holds by 5, x > 5 by 1 — the roomier one, and every conjunct
        let lits = implicant(&f, &model(6, 1));
        assert_eq!(lits, vec![x1.clone(), y0.clone()]);
        // x = 3: only x ≥ 1 holds
        assert_eq!(implicant(&f, &model(3, 0)), vec![x1.clone(), y0.clone()]);
        // false in the model: nothing implies it through the model
        assert!(implicant(&f, &model(0, 1)).is_empty());
        // the literals are the encoder's comparisons, read back as rows
        let rows = enc.linear_rows(&lits).unwrap();
        assert_eq!(rows, vec![(at_least(x, 1), false), (at_least(y, 0), false)]);
        assert_eq!(enc.linear_rows(&[f]), None);
    }

    #[test]
    fn set_minimum_box_constraints_and_unbounded() {
        let set = |constraints: Vec<crate::problem::LinearConstraint>, hi: Option<Rat>| LinearSet {
            names: vec!["a".into(), "b".into()],
            lower: vec![Some(int(-1)), Some(int(-1))],
            upper: vec![Some(int(2)), hi],
            constraints,
        };
        // box: min (-a - b) = -4 at (2, 2)
        assert_eq!(
            set_min(&set(vec![], Some(int(2))), &[int(-1), int(-1)]),
            Some(int(-4))
        );
        // with 1 - a - b >= 0: min (-a - b) = -1, by the exact LP
        let c = crate::problem::LinearConstraint {
            coefs: vec![int(-1), int(-1)],
            constant: int(1),
            strict: true,
            text: "a + b < 1".into(),
        };
        assert_eq!(
            set_min(&set(vec![c.clone()], Some(int(2))), &[int(-1), int(-1)]),
            Some(int(-1))
        );
        // b unbounded above: -b has no minimum over the box; with a + b < 1 and a >= -1,
        // b < 2: the infimum -2 over the closure
        assert_eq!(set_min(&set(vec![], None), &[int(0), int(-1)]), None);
        assert_eq!(
            set_min(&set(vec![c], None), &[int(0), int(-1)]),
            Some(int(-2))
        );
    }

    #[test]
    fn numerals_by_hand() {
        assert_eq!(numeral("3.0"), Some(int(3)));
        assert_eq!(numeral("(- 3.0)"), Some(int(-3)));
        assert_eq!(numeral("(/ 1.0 3.0)"), Some(rat(1, 3)));
        assert_eq!(numeral("(- (/ 1.0 3.0))"), Some(rat(-1, 3)));
        assert_eq!(numeral("(/ (- 1.0) 3.0)"), Some(rat(-1, 3)));
        assert_eq!(numeral("0.25"), Some(rat(1, 4)));
        assert_eq!(numeral("(root-obj (+ (^ x 2) (- 2)) 2)"), None);
        assert_eq!(numeral("x"), None);
        assert_eq!(numeral("(/ 1.0 0.0)"), None);
    }

    #[test]
    fn model_values_beyond_i64_are_exact() {
        let big =
            parse_rational("123456789012345678901234567890123/98765432109876543210987").unwrap();
        let tiny = parse_rational("-1/340282366920938463463374607431768211457").unwrap();
        for value in [big, tiny, rat(7, 3), int(0)] {
            let x = Real::new_const("x");
            let s = Solver::new();
            s.assert(x.eq(Real::from_big_rational(&value)));
            assert_eq!(s.check(), SatResult::Sat);
            let m = s.get_model().unwrap();
            let got = numeral(&m.eval(&x, true).unwrap().to_string()).unwrap();
            assert_eq!(got, value);
        }
        // and values Z3 computes itself: x = 1/3 * 10^30 / 7
        let x = Real::new_const("y");
        let s = Solver::new();
        let k = Rat::from_integer(num_traits::pow(num_bigint::BigInt::from(10), 30));
        s.assert(
            Real::mul(&[Real::from_big_rational(&int(21)), x.clone()])
                .eq(Real::from_big_rational(&k)),
        );
        assert_eq!(s.check(), SatResult::Sat);
        let got = numeral(&s.get_model().unwrap().eval(&x, true).unwrap().to_string()).unwrap();
        assert_eq!(got, k / int(21));
    }
}
