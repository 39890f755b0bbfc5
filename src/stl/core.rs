//! Resolution and desugaring: a surface [`Formula`] becomes a [`Core`] formula over
//! indexed state variables (regions inlined; `->`, `<->`, `in` rewritten), and
//! [`nnf`] pushes negations into the atoms.
//!
//! Desugaring choices (they fix the robustness of the sugar):
//! `a -> b ≡ ¬a ∨ b`, `a <-> b ≡ (¬a ∨ b) ∧ (¬b ∨ a)`,
//! `x in [lo, hi] ≡ x − lo ≥ 0 ∧ hi − x ≥ 0` (strict at a round bracket).
//! Negation in NNF: `¬(μ ≥ 0) ≡ −μ > 0`, `¬(μ > 0) ≡ −μ ≥ 0`, De Morgan for ∧/∨,
//! `¬F ≡ G¬`, `¬(a U b) ≡ ¬a R ¬b` — each preserves Boolean truth and robustness exactly.

use std::collections::{BTreeMap, HashMap};
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use num_traits::Zero;
use thiserror::Error;

use super::ast::{Formula, Interval, Kind, LinExpr};
use crate::diag::Span;
use crate::rational::Rat;

/// An affine function of the state, `μ(x) = c·x + k`, dense over the state variables.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Affine {
    /// One coefficient per state variable, in the problem's order.
    pub coefs: Vec<Rat>,
    /// The constant `k`.
    pub constant: Rat,
}

impl Affine {
    /// `μ(x)`, exactly.
    pub fn eval(&self, x: &[Rat]) -> Rat {
        let mut v = self.constant.clone();
        for (c, xi) in self.coefs.iter().zip(x) {
            if !c.is_zero() {
                v += c * xi;
            }
        }
        v
    }
    /// `−μ`.
    pub fn neg(&self) -> Affine {
        Affine {
            coefs: self.coefs.iter().map(|c| -c).collect(),
            constant: -&self.constant,
        }
    }
    /// `μ − r` (the margin shift of docs/DESIGN.md §3).
    pub fn shifted(&self, r: &Rat) -> Affine {
        Affine {
            coefs: self.coefs.clone(),
            constant: &self.constant - r,
        }
    }
    /// Whether every coefficient is zero.
    pub fn is_constant(&self) -> bool {
        self.coefs.iter().all(Zero::is_zero)
    }
}

/// A formula over indexed state variables, with the core operators only.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Core {
    /// Always true (robustness +∞).
    True,
    /// Always false (robustness −∞).
    False,
    /// `μ ≥ 0`, or `μ > 0` when `strict`.
    Atom {
        /// The affine function compared with zero.
        mu: Affine,
        /// Strict comparison.
        strict: bool,
    },
    /// Negation.
    Not(Box<Core>),
    /// Conjunction (empty = true).
    And(Vec<Core>),
    /// Disjunction (empty = false).
    Or(Vec<Core>),
    /// `F[a,b]`
    Eventually(Interval, Box<Core>),
    /// `G[a,b]`
    Always(Interval, Box<Core>),
    /// `φ U[a,b] ψ` (the paper's inclusive until).
    Until(Interval, Box<Core>, Box<Core>),
    /// `φ R[a,b] ψ`, the dual of until.
    Release(Interval, Box<Core>, Box<Core>),
    /// A region's formula where the region is named more than once: one node that every
    /// place naming it shares (so a formula is a DAG whose size follows the file, not
    /// its expansion). It means what its formula means.
    Shared(Shared),
}

/// One formula shared by every place that names it, with what the passes ask of it
/// (horizon, expanded size, whether it mentions the state) computed once. Equality is
/// structural (identity first); the hash is computed once.
#[derive(Clone)]
pub struct Shared(Arc<SharedNode>);

struct SharedNode {
    name: String,
    core: Core,
    horizon: usize,
    size: usize,
    mentions_state: bool,
    hash: u64,
}

impl Shared {
    /// `core`, shared, under the region's `name` (for messages).
    pub fn new(name: impl Into<String>, core: Core) -> Shared {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        core.hash(&mut h);
        Shared(Arc::new(SharedNode {
            name: name.into(),
            horizon: core.horizon(),
            size: core.size(),
            mentions_state: core.mentions_state(),
            hash: h.finish(),
            core,
        }))
    }
    /// The shared formula.
    pub fn core(&self) -> &Core {
        &self.0.core
    }
    /// The region's name.
    pub fn name(&self) -> &str {
        &self.0.name
    }
    /// The node's identity, for the passes' memo tables: equal for every place that
    /// shares this node, distinct between live nodes.
    pub fn id(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }
    /// A node over `core` (a pass's image of this one), under the same name.
    pub fn map(&self, core: Core) -> Core {
        match core {
            c @ (Core::True | Core::False | Core::Atom { .. } | Core::Shared(_)) => c,
            c => Core::Shared(Shared::new(self.name(), c)),
        }
    }
}

impl PartialEq for Shared {
    fn eq(&self, other: &Shared) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || (self.0.hash == other.0.hash && self.0.core == other.0.core)
    }
}
impl Eq for Shared {}
impl Hash for Shared {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0.hash);
    }
}
impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Shared")
            .field(&self.0.name)
            .field(&self.0.core)
            .finish()
    }
}

/// A pass's results per shared node (and key: a time, a sign), so that each is computed
/// once ([`Memo::cached`]).
pub struct Memo<K, V> {
    done: HashMap<(usize, K), V>,
}

impl<K: Eq + Hash + Clone, V: Clone> Memo<K, V> {
    /// An empty table.
    pub fn new() -> Memo<K, V> {
        Memo {
            done: HashMap::new(),
        }
    }
    /// The result for `s` under `key`: computed by `f` (handed the table, for the nodes
    /// below) the first time, read back after.
    pub fn cached(&mut self, s: &Shared, key: K, f: impl FnOnce(&mut Self) -> V) -> V {
        if let Some(v) = self.done.get(&(s.id(), key.clone())) {
            return v.clone();
        }
        let v = f(self);
        self.done.insert((s.id(), key), v.clone());
        v
    }
}

impl<K: Eq + Hash + Clone, V: Clone> Default for Memo<K, V> {
    fn default() -> Self {
        Memo::new()
    }
}

impl Core {
    /// Whether some atom has a non-zero coefficient on a state variable (a formula without
    /// one is a constant no plan changes).
    pub fn mentions_state(&self) -> bool {
        match self {
            Core::Shared(s) => s.0.mentions_state,
            Core::True | Core::False => false,
            Core::Atom { mu, .. } => !mu.is_constant(),
            Core::Not(f) | Core::Eventually(_, f) | Core::Always(_, f) => f.mentions_state(),
            Core::And(fs) | Core::Or(fs) => fs.iter().any(Core::mentions_state),
            Core::Until(_, f, g) | Core::Release(_, f, g) => {
                f.mentions_state() || g.mentions_state()
            }
        }
    }

    /// The formula's horizon: how many steps past `t` its truth at `t` depends on.
    pub fn horizon(&self) -> usize {
        match self {
            Core::Shared(s) => s.0.horizon,
            Core::True | Core::False | Core::Atom { .. } => 0,
            Core::Not(f) => f.horizon(),
            Core::And(fs) | Core::Or(fs) => fs.iter().map(Core::horizon).max().unwrap_or(0),
            Core::Eventually(iv, f) | Core::Always(iv, f) => iv.b + f.horizon(),
            Core::Until(iv, f, g) | Core::Release(iv, f, g) => iv.b + f.horizon().max(g.horizon()),
        }
    }

    /// Number of nodes the formula has written out, every shared node copied where it
    /// is named (saturating: a size measure for reports and limits; a shared node counts
    /// as its formula).
    pub fn size(&self) -> usize {
        match self {
            Core::Shared(s) => s.0.size,
            Core::True | Core::False | Core::Atom { .. } => 1,
            Core::Not(f) | Core::Eventually(_, f) | Core::Always(_, f) => {
                f.size().saturating_add(1)
            }
            Core::And(fs) | Core::Or(fs) => {
                fs.iter().fold(1usize, |n, f| n.saturating_add(f.size()))
            }
            Core::Until(_, f, g) | Core::Release(_, f, g) => {
                f.size().saturating_add(g.size()).saturating_add(1)
            }
        }
    }

    /// Whether some atom `μ ⋈ 0` (`strict` for `>`) has `p(μ, strict)`, each shared node
    /// looked into once.
    pub fn any_atom(&self, p: &dyn Fn(&Affine, bool) -> bool) -> bool {
        fn go(
            f: &Core,
            p: &dyn Fn(&Affine, bool) -> bool,
            seen: &mut std::collections::HashSet<usize>,
        ) -> bool {
            match f {
                Core::True | Core::False => false,
                Core::Atom { mu, strict } => p(mu, *strict),
                Core::Shared(s) => seen.insert(s.id()) && go(s.core(), p, seen),
                Core::Not(g) | Core::Eventually(_, g) | Core::Always(_, g) => go(g, p, seen),
                Core::And(gs) | Core::Or(gs) => gs.iter().any(|g| go(g, p, seen)),
                Core::Until(_, a, b) | Core::Release(_, a, b) => go(a, p, seen) || go(b, p, seen),
            }
        }
        go(self, p, &mut std::collections::HashSet::new())
    }

    /// The shared regions that make the formula large, outermost first: from the top,
    /// on down the shared node of the largest written-out size each one holds (`R15 ->
    /// R14 -> … -> R0`), for messages about the written-out size.
    pub fn region_chain(&self) -> String {
        fn largest(f: &Core) -> Option<&Shared> {
            let mut best: Option<&Shared> = None;
            let mut work = vec![f];
            while let Some(g) = work.pop() {
                match g {
                    Core::Shared(s) => {
                        if best.is_none_or(|b| s.0.size > b.0.size) {
                            best = Some(s);
                        }
                    }
                    Core::True | Core::False | Core::Atom { .. } => {}
                    Core::Not(h) | Core::Eventually(_, h) | Core::Always(_, h) => work.push(h),
                    Core::And(hs) | Core::Or(hs) => work.extend(hs),
                    Core::Until(_, a, b) | Core::Release(_, a, b) => work.extend([&**a, &**b]),
                }
            }
            best
        }
        let mut chain = Vec::new();
        let mut at = largest(self);
        while let Some(s) = at {
            if chain.len() > MAX_REGION_DEPTH {
                break;
            }
            chain.push(s.name().to_string());
            at = largest(s.core());
        }
        chain.join(" -> ")
    }

    /// The formula itself, through any shared node at its top.
    pub fn unshared(&self) -> &Core {
        let mut f = self;
        while let Core::Shared(s) = f {
            f = s.core();
        }
        f
    }

    /// Number of distinct nodes: a shared node counted once however often it is named
    /// (what the formula takes in memory).
    pub fn dag_size(&self) -> usize {
        fn go(f: &Core, seen: &mut std::collections::HashSet<usize>) -> usize {
            1 + match f {
                Core::Shared(s) => {
                    if !seen.insert(s.id()) {
                        return 1;
                    }
                    go(s.core(), seen)
                }
                Core::True | Core::False | Core::Atom { .. } => 0,
                Core::Not(f) | Core::Eventually(_, f) | Core::Always(_, f) => go(f, seen),
                Core::And(fs) | Core::Or(fs) => fs.iter().map(|f| go(f, seen)).sum(),
                Core::Until(_, f, g) | Core::Release(_, f, g) => go(f, seen) + go(g, seen),
            }
        }
        go(self, &mut std::collections::HashSet::new())
    }

    /// The formula written out, every shared node copied where it is named (for tests
    /// that compare a shared formula with its tree; exponential on a deep DAG).
    pub fn expanded(&self) -> Core {
        match self {
            Core::Shared(s) => s.core().expanded(),
            Core::True | Core::False | Core::Atom { .. } => self.clone(),
            Core::Not(f) => Core::Not(Box::new(f.expanded())),
            Core::And(fs) => Core::And(fs.iter().map(Core::expanded).collect()),
            Core::Or(fs) => Core::Or(fs.iter().map(Core::expanded).collect()),
            Core::Eventually(iv, f) => Core::Eventually(*iv, Box::new(f.expanded())),
            Core::Always(iv, f) => Core::Always(*iv, Box::new(f.expanded())),
            Core::Until(iv, f, g) => {
                Core::Until(*iv, Box::new(f.expanded()), Box::new(g.expanded()))
            }
            Core::Release(iv, f, g) => {
                Core::Release(*iv, Box::new(f.expanded()), Box::new(g.expanded()))
            }
        }
    }
}

/// A [`Core`] formula in negation normal form: no `Not` anywhere. Only [`nnf`] builds one.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Nnf(Core);

impl Nnf {
    /// The formula.
    pub fn core(&self) -> &Core {
        &self.0
    }
    /// Whether the formula is `true` or `false` (it then constrains nothing).
    pub fn is_constant(&self) -> bool {
        matches!(self.0, Core::True | Core::False)
    }
    /// `ρ(φ) ≥ r` as a Boolean formula: every atom `μ ⋈ 0` becomes `μ − r ≥ 0` —
    /// exact for NNF (docs/DESIGN.md §3), whatever the atom's own strictness.
    pub fn with_margin(&self, r: &Rat) -> Nnf {
        Nnf(shift(&self.0, r, false))
    }
    /// `ρ(φ) > r` as a Boolean formula: every atom becomes `μ − r > 0`.
    pub fn with_strict_margin(&self, r: &Rat) -> Nnf {
        Nnf(shift(&self.0, r, true))
    }
}

fn shift(f: &Core, r: &Rat, strict: bool) -> Core {
    map_atoms(f, &|mu, _, _| Core::Atom {
        mu: mu.shifted(r),
        strict,
    })
}

/// `f` with its robustness raised by `c`: every atom `μ ⋈ 0` read positively becomes
/// `μ + c ⋈ 0` (under a negation, `μ − c`), its strictness kept, so that
/// `ρ(raised(f, c)) = ρ(f) + c` at every time (min, max and negation commute with the
/// shift). What `synth --least-violating` solves (docs/DECISIONS.md "Least-violating plans").
pub fn raised(f: &Core, c: &Rat) -> Core {
    map_atoms(f, &|mu, strict, negated| Core::Atom {
        mu: if negated {
            mu.shifted(c)
        } else {
            mu.shifted(&-c.clone())
        },
        strict,
    })
}

/// `f` with every atom `μ ⋈ 0` replaced by `atom(μ, strict, negated)` (`negated`: under
/// an odd number of negations), the rest of its structure kept; each shared node mapped
/// once per sign, and shared again.
fn map_atoms(f: &Core, atom: &dyn Fn(&Affine, bool, bool) -> Core) -> Core {
    fn go(
        f: &Core,
        atom: &dyn Fn(&Affine, bool, bool) -> Core,
        neg: bool,
        memo: &mut Memo<bool, Core>,
    ) -> Core {
        let mut sub = |g: &Core| go(g, atom, neg, memo);
        match f {
            Core::True | Core::False => f.clone(),
            Core::Atom { mu, strict } => atom(mu, *strict, neg),
            Core::Not(g) => Core::Not(Box::new(go(g, atom, !neg, memo))),
            Core::And(fs) => Core::And(fs.iter().map(sub).collect()),
            Core::Or(fs) => Core::Or(fs.iter().map(sub).collect()),
            Core::Eventually(iv, g) => Core::Eventually(*iv, Box::new(sub(g))),
            Core::Always(iv, g) => Core::Always(*iv, Box::new(sub(g))),
            Core::Until(iv, a, b) => {
                let a = sub(a);
                Core::Until(*iv, Box::new(a), Box::new(sub(b)))
            }
            Core::Release(iv, a, b) => {
                let a = sub(a);
                Core::Release(*iv, Box::new(a), Box::new(sub(b)))
            }
            Core::Shared(s) => memo.cached(s, neg, |memo| s.map(go(s.core(), atom, neg, memo))),
        }
    }
    go(f, atom, false, &mut Memo::new())
}

impl std::ops::Deref for Nnf {
    type Target = Core;
    fn deref(&self) -> &Core {
        &self.0
    }
}

/// Negation normal form of a core formula, with constants propagated away: the result
/// is `True`, `False`, or a formula with no `True`/`False` inside (so its robustness is
/// always finite). Both steps preserve Boolean truth and robustness exactly.
pub fn nnf(f: &Core) -> Nnf {
    let pushed = push(f, false, &mut Memo::new());
    Nnf(simplify(pushed, &mut Memo::new()))
}

/// Constant propagation on an NNF formula. Besides the ∧/∨ and F/G identities it uses
/// the inclusive until's: `a U[i,j] true ≡ G[0,i] a`, `a U false ≡ false`,
/// `true U[i,j] b ≡ F[i,j] b`, `false U b ≡ false`, and their release duals
/// `a R true ≡ true`, `a R[i,j] false ≡ F[0,i] a`, `true R b ≡ true`,
/// `false R[i,j] b ≡ G[i,j] b`.
fn simplify(f: Core, memo: &mut Memo<(), Core>) -> Core {
    match f {
        Core::And(fs) => {
            let mut out = Vec::new();
            for g in fs.into_iter().map(|g| simplify(g, memo)) {
                match g {
                    Core::True => {}
                    Core::False => return Core::False,
                    Core::And(inner) => out.extend(inner),
                    g => out.push(g),
                }
            }
            let mut out = dominant(out, true);
            match out.len() {
                0 => Core::True,
                1 => out.pop().unwrap_or(Core::True),
                _ => Core::And(out),
            }
        }
        Core::Or(fs) => {
            let mut out = Vec::new();
            for g in fs.into_iter().map(|g| simplify(g, memo)) {
                match g {
                    Core::False => {}
                    Core::True => return Core::True,
                    Core::Or(inner) => out.extend(inner),
                    g => out.push(g),
                }
            }
            let mut out = dominant(out, false);
            match out.len() {
                0 => Core::False,
                1 => out.pop().unwrap_or(Core::False),
                _ => Core::Or(out),
            }
        }
        Core::Eventually(iv, g) => match simplify(*g, memo) {
            c @ (Core::True | Core::False) => c,
            g => Core::Eventually(iv, Box::new(g)),
        },
        Core::Always(iv, g) => match simplify(*g, memo) {
            c @ (Core::True | Core::False) => c,
            g => Core::Always(iv, Box::new(g)),
        },
        Core::Until(iv, a, b) => match (simplify(*a, memo), simplify(*b, memo)) {
            (_, Core::False) | (Core::False, _) => Core::False,
            (Core::True, Core::True) => Core::True,
            (a, Core::True) => Core::Always(Interval { a: 0, b: iv.a }, Box::new(a)),
            (Core::True, b) => Core::Eventually(iv, Box::new(b)),
            (a, b) => Core::Until(iv, Box::new(a), Box::new(b)),
        },
        Core::Release(iv, a, b) => match (simplify(*a, memo), simplify(*b, memo)) {
            (_, Core::True) | (Core::True, _) => Core::True,
            (Core::False, Core::False) => Core::False,
            (a, Core::False) => Core::Eventually(Interval { a: 0, b: iv.a }, Box::new(a)),
            (Core::False, b) => Core::Always(iv, Box::new(b)),
            (a, b) => Core::Release(iv, Box::new(a), Box::new(b)),
        },
        // a shared node simplified once; a constant replaces it, and a conjunction
        // (disjunction) inside one is an operand, not flattened into its parent
        Core::Shared(s) => memo.cached(&s, (), |memo| s.map(simplify(s.core().clone(), memo))),
        other => other,
    }
}

/// The operands of a conjunction (`and`) or a disjunction with, of the atoms of one
/// coefficient vector, only the one that decides them: the least constant in a
/// conjunction (on a tie, the strict one), the greatest in a disjunction (on a tie, the
/// non-strict one); in its first sibling's place. Exact for truth and robustness: the
/// atoms `c·x + k_i ⋈ 0` have robustness `c·x + k_i`, their minimum (maximum) is the
/// least (greatest) `k_i`'s, and that atom implies (is implied by) the others. Keeps a
/// long conjunction of bounds on one expression (issue 22: 5,000 of them) from being
/// encoded atom by atom in every query.
fn dominant(fs: Vec<Core>, and: bool) -> Vec<Core> {
    use std::collections::HashMap;
    // whether atom `a` decides over `b` of the same coefficients
    let decides = |a: (&Rat, bool), b: (&Rat, bool)| {
        if and {
            a.0 < b.0 || (a.0 == b.0 && a.1 && !b.1)
        } else {
            a.0 > b.0 || (a.0 == b.0 && !a.1 && b.1)
        }
    };
    if fs.iter().filter(|g| matches!(g, Core::Atom { .. })).count() < 2 {
        return fs;
    }
    let mut at: HashMap<Vec<Rat>, usize> = HashMap::new();
    let mut out: Vec<Core> = Vec::with_capacity(fs.len());
    for g in fs {
        let Core::Atom { mu, strict } = &g else {
            out.push(g);
            continue;
        };
        match at.get(&mu.coefs) {
            Some(&k) => {
                if let Core::Atom { mu: m, strict: s } = &out[k] {
                    if decides((&mu.constant, *strict), (&m.constant, *s)) {
                        out[k] = g;
                    }
                }
            }
            None => {
                at.insert(mu.coefs.clone(), out.len());
                out.push(g);
            }
        }
    }
    out
}

fn push(f: &Core, neg: bool, memo: &mut Memo<bool, Core>) -> Core {
    let mut go = |g: &Core, neg: bool| Box::new(push(g, neg, memo));
    match (f, neg) {
        (Core::True, false) | (Core::False, true) => Core::True,
        (Core::True, true) | (Core::False, false) => Core::False,
        (Core::Atom { mu, strict }, false) => Core::Atom {
            mu: mu.clone(),
            strict: *strict,
        },
        (Core::Atom { mu, strict }, true) => Core::Atom {
            mu: mu.neg(),
            strict: !*strict,
        },
        (Core::Not(g), _) => *go(g, !neg),
        (Core::And(fs), false) => Core::And(fs.iter().map(|g| *go(g, false)).collect()),
        (Core::And(fs), true) => Core::Or(fs.iter().map(|g| *go(g, true)).collect()),
        (Core::Or(fs), false) => Core::Or(fs.iter().map(|g| *go(g, false)).collect()),
        (Core::Or(fs), true) => Core::And(fs.iter().map(|g| *go(g, true)).collect()),
        (Core::Eventually(iv, g), false) => Core::Eventually(*iv, go(g, false)),
        (Core::Eventually(iv, g), true) => Core::Always(*iv, go(g, true)),
        (Core::Always(iv, g), false) => Core::Always(*iv, go(g, false)),
        (Core::Always(iv, g), true) => Core::Eventually(*iv, go(g, true)),
        (Core::Until(iv, a, b), false) => {
            let a = go(a, false);
            Core::Until(*iv, a, go(b, false))
        }
        (Core::Until(iv, a, b), true) => {
            let a = go(a, true);
            Core::Release(*iv, a, go(b, true))
        }
        (Core::Release(iv, a, b), false) => {
            let a = go(a, false);
            Core::Release(*iv, a, go(b, false))
        }
        (Core::Release(iv, a, b), true) => {
            let a = go(a, true);
            Core::Until(*iv, a, go(b, true))
        }
        // a shared node and its negation each pushed once
        (Core::Shared(s), _) => memo.cached(s, neg, |memo| s.map(push(s.core(), neg, memo))),
    }
}

/// How deeply regions may refer to other regions.
pub const MAX_REGION_DEPTH: usize = 64;

/// What names mean while resolving: the state variables and the named regions.
#[derive(Debug, Clone, Default)]
pub struct Scope {
    /// State variable names, in the problem's order.
    pub vars: Vec<String>,
    /// Named regions (already parsed).
    pub regions: BTreeMap<String, Formula>,
}

/// Why a formula does not resolve.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ResolveErrorKind {
    /// A variable that is not a state variable.
    #[error("unknown variable `{name}`; expected one of the state variables: {known}")]
    UnknownVariable {
        /// The name written.
        name: String,
        /// The state variables, comma separated.
        known: String,
    },
    /// A region name that the problem does not define.
    #[error("unknown region `{name}`; defined regions: {known}")]
    UnknownRegion {
        /// The name written.
        name: String,
        /// The defined regions, comma separated.
        known: String,
    },
    /// Regions that refer to each other in a cycle.
    #[error("regions refer to each other in a cycle: {0}")]
    Cycle(String),
    /// Regions nested deeper than `MAX_REGION_DEPTH` (64).
    #[error("regions refer to regions more than {0} levels deep")]
    TooDeep(usize),
    /// Regions that copy each other past [`MAX_EXPANDED`] formula nodes.
    #[error(
        "the formula grows past {limit} nodes through the regions {chain}: each copy of a region counts its whole formula (a region named twice in another doubles it)"
    )]
    TooLarge {
        /// The limit ([`MAX_EXPANDED`]).
        limit: usize,
        /// The regions being resolved when the limit was reached, outermost first, and on
        /// down the largest copies.
        chain: String,
    },
    /// `x in [lo, hi]` with `lo > hi` (or an empty open range).
    #[error("empty range: {0}")]
    EmptyRange(String),
}

/// A resolution error: what, where (span in the text it was written in), and in which
/// region's text (`None`: the formula itself).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{kind}")]
pub struct ResolveError {
    /// What went wrong.
    pub kind: ResolveErrorKind,
    /// Where, in the text named by `region`.
    pub span: Span,
    /// The region whose text holds the span, or `None` for the formula being resolved.
    pub region: Option<String>,
}

/// How many formula nodes resolving one formula may copy from regions resolved before,
/// where they are named again: a region named twice in the next, and so on, doubles at
/// each level (24 levels: sixteen million copies of the first). Past this, resolution
/// stops with [`ResolveErrorKind::TooLarge`] naming the regions that multiply. (What is
/// written out in the text is not counted: its size is the file's.)
pub const MAX_EXPANDED: usize = 200_000;

/// Resolves a surface formula against a scope: inlines regions, indexes variables,
/// rewrites `->`, `<->` and `in` into the core operators.
///
/// Each region is resolved once and copied where it is named again; an operand that
/// names a region, written more than once in one conjunction or disjunction, is kept
/// once (`R ∧ R ≡ R`, `F R ∧ F R ≡ F R`; exact for truth and robustness:
/// `min(ρ, ρ) = ρ`). The copies count towards [`MAX_EXPANDED`].
pub fn resolve(f: &Formula, scope: &Scope) -> Result<Core, ResolveError> {
    let mut r = Resolver {
        scope,
        stack: Vec::new(),
        done: BTreeMap::new(),
        built: 0,
        shared: named_twice(f, scope),
    };
    r.go(f)
}

/// The regions that the resolution of `f` names more than once, counting every place a
/// region names another, as often as it is reached: those become [`Core::Shared`] nodes,
/// the others are inlined where they are named (their one place). Linear in the file: a
/// region's count stops at two. A cycle is left to [`resolve`] to report.
fn named_twice(f: &Formula, scope: &Scope) -> std::collections::HashSet<String> {
    let names = region_names;
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    let mut named: BTreeMap<&str, BTreeMap<&str, usize>> = BTreeMap::new();
    // (region, how many more times it is reached, how deep): the increase passed down
    let mut work: Vec<(&str, usize, usize)> =
        names(f).into_iter().map(|(n, k)| (n, k, 0)).collect();
    while let Some((name, more, depth)) = work.pop() {
        let Some(body) = scope.regions.get(name) else {
            continue;
        };
        let old = count.get(name).copied().unwrap_or(0);
        let new = (old + more).min(2);
        if new == old || depth > MAX_REGION_DEPTH {
            continue;
        }
        count.insert(name, new);
        let inside = named.entry(name).or_insert_with(|| names(body)).clone();
        for (n, k) in inside {
            work.push((n, (new - old) * k, depth + 1));
        }
    }
    count
        .into_iter()
        .filter(|&(_, k)| k >= 2)
        .map(|(n, _)| n.to_string())
        .collect()
}

/// The state of one resolution: the regions being resolved (outermost first), those
/// resolved (their formula, node count and how many levels of regions they nest), and
/// how many nodes were copied from them.
struct Resolver<'a> {
    scope: &'a Scope,
    stack: Vec<String>,
    done: BTreeMap<String, (Core, usize, usize)>,
    built: usize,
    shared: std::collections::HashSet<String>,
}

impl Resolver<'_> {
    fn go(&mut self, f: &Formula) -> Result<Core, ResolveError> {
        let here = |stack: &[String], kind| ResolveError {
            kind,
            span: f.span,
            region: stack.last().cloned(),
        };
        let scope = self.scope;
        Ok(match &f.kind {
            Kind::True => Core::True,
            Kind::False => Core::False,
            Kind::Atom { expr, strict } => Core::Atom {
                mu: affine(expr, scope).map_err(|k| here(&self.stack, k))?,
                strict: *strict,
            },
            Kind::In {
                var,
                lo,
                hi,
                lo_open,
                hi_open,
            } => {
                if lo > hi || (lo == hi && (*lo_open || *hi_open)) {
                    return Err(here(
                        &self.stack,
                        ResolveErrorKind::EmptyRange(format!(
                            "`{var}` cannot lie in {}{}, {}{}",
                            if *lo_open { '(' } else { '[' },
                            crate::rational::format_rational(lo),
                            crate::rational::format_rational(hi),
                            if *hi_open { ')' } else { ']' }
                        )),
                    ));
                }
                let x = affine(&LinExpr::var(var), scope).map_err(|k| here(&self.stack, k))?;
                let lower = Core::Atom {
                    mu: x.shifted(lo),
                    strict: *lo_open,
                };
                let upper = Core::Atom {
                    mu: x.neg().shifted(&-hi.clone()),
                    strict: *hi_open,
                };
                Core::And(vec![lower, upper])
            }
            Kind::Region(name) => {
                let Some(body) = scope.regions.get(name) else {
                    return Err(here(
                        &self.stack,
                        ResolveErrorKind::UnknownRegion {
                            name: name.clone(),
                            known: list(scope.regions.keys()),
                        },
                    ));
                };
                // resolved before, and its nesting fits here: a copy (else resolved
                // again below, which finds the same error at the same place as ever)
                if let Some((core, size, levels)) = self.done.get(name) {
                    if self.stack.len() + levels <= MAX_REGION_DEPTH {
                        // a shared node costs nothing where it is named again
                        if !matches!(core, Core::Shared(_)) {
                            self.built += size;
                        }
                        if self.built > MAX_EXPANDED {
                            return Err(here(&self.stack, self.too_large(name)));
                        }
                        return Ok(core.clone());
                    }
                }
                if self.stack.len() >= MAX_REGION_DEPTH {
                    return Err(here(
                        &self.stack,
                        ResolveErrorKind::TooDeep(MAX_REGION_DEPTH),
                    ));
                }
                if let Some(i) = self.stack.iter().position(|r| r == name) {
                    let mut path = self.stack[i..].to_vec();
                    path.push(name.clone());
                    return Err(here(
                        &self.stack,
                        ResolveErrorKind::Cycle(path.join(" -> ")),
                    ));
                }
                self.stack.push(name.clone());
                let r = self.go(body);
                self.stack.pop();
                let core = r?;
                let core = match core {
                    c @ (Core::True | Core::False | Core::Atom { .. } | Core::Shared(_)) => c,
                    c if self.shared.contains(name) => Core::Shared(Shared::new(name, c)),
                    c => c,
                };
                let levels = 1 + region_levels(body, &self.done);
                self.done
                    .insert(name.clone(), (core.clone(), core.size(), levels));
                core
            }
            Kind::Not(g) => Core::Not(self.sub(g)?),
            // A chain `a & b & c & …` parses left-nested, as deep as it is long: walk its
            // left spine in a loop into one n-ary node (conjunction is associative, so the
            // meaning and the robustness are the same), which keeps every later pass (NNF,
            // the semantics, the encoders) shallow on a 10,000-atom conjunction.
            Kind::And(..) => self.chain(f, true)?,
            Kind::Or(..) => self.chain(f, false)?,
            Kind::Implies(a, b) => Core::Or(vec![Core::Not(self.sub(a)?), *self.sub(b)?]),
            // each operand is named twice: shared, so nested `<->` stays the file's size
            Kind::Iff(a, b) => {
                let share = |c: Box<Core>| match *c {
                    c @ (Core::True | Core::False | Core::Atom { .. } | Core::Shared(_)) => {
                        Box::new(c)
                    }
                    c => Box::new(Core::Shared(Shared::new("iff", c))),
                };
                let (a, b) = (share(self.sub(a)?), share(self.sub(b)?));
                Core::And(vec![
                    Core::Or(vec![Core::Not(a.clone()), (*b).clone()]),
                    Core::Or(vec![Core::Not(b), *a]),
                ])
            }
            Kind::Eventually(iv, g) => Core::Eventually(*iv, self.sub(g)?),
            Kind::Always(iv, g) => Core::Always(*iv, self.sub(g)?),
            Kind::Until(iv, a, b) => Core::Until(*iv, self.sub(a)?, self.sub(b)?),
            Kind::Release(iv, a, b) => Core::Release(*iv, self.sub(a)?, self.sub(b)?),
        })
    }

    fn sub(&mut self, g: &Formula) -> Result<Box<Core>, ResolveError> {
        self.go(g).map(Box::new)
    }

    /// The maximal left-nested chain of `&` (`and = true`) or `|` at `f`, resolved into
    /// one n-ary node, operands in written order, found without recursion along the
    /// chain; an operand naming a region written again in the chain is not repeated
    /// (`φ ∧ φ ≡ φ`), and a chain left with one operand is that operand.
    fn chain(&mut self, f: &Formula, and: bool) -> Result<Core, ResolveError> {
        let mut rights = Vec::new();
        let mut at = f;
        while let (Kind::And(a, b), true) | (Kind::Or(a, b), false) = (&at.kind, and) {
            rights.push(&**b);
            at = a;
        }
        // operands that name a region, as written (the printer round-trips: equal text,
        // equal formula); those without one are as large as their text already
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::with_capacity(rights.len() + 1);
        for g in std::iter::once(at).chain(rights.into_iter().rev()) {
            if names_region(g) && !seen.insert(super::printer::print(g)) {
                continue;
            }
            out.push(self.go(g)?);
        }
        Ok(match out.len() {
            1 => out.pop().unwrap_or(Core::True),
            _ if and => Core::And(out),
            _ => Core::Or(out),
        })
    }

    /// The error past [`MAX_EXPANDED`]: the regions being resolved, outermost first,
    /// `then`, the one copied when the count ran out, and on down the largest region each
    /// names.
    fn too_large(&self, then: &str) -> ResolveErrorKind {
        let mut chain: Vec<&str> = self.stack.iter().map(String::as_str).collect();
        chain.push(then);
        // on from the copied region, down the largest region each one names
        while let Some(body) = chain.last().and_then(|r| self.scope.regions.get(*r)) {
            let mut largest: Option<(&str, usize)> = None;
            let mut work = vec![body];
            while let Some(g) = work.pop() {
                if let Kind::Region(n) = &g.kind {
                    if let Some((_, size, _)) = self.done.get(n) {
                        if largest.is_none_or(|(_, s)| *size > s) {
                            largest = Some((n.as_str(), *size));
                        }
                    }
                }
                work.extend(g.children());
            }
            match largest {
                Some((n, _)) if chain.len() <= MAX_REGION_DEPTH && !chain.contains(&n) => {
                    chain.push(n)
                }
                _ => break,
            }
        }
        ResolveErrorKind::TooLarge {
            limit: MAX_EXPANDED,
            chain: chain.join(" -> "),
        }
    }
}

/// The regions `f`'s text names, with how often.
fn region_names(f: &Formula) -> BTreeMap<&str, usize> {
    let mut out = BTreeMap::new();
    let mut work = vec![f];
    while let Some(g) = work.pop() {
        if let Kind::Region(n) = &g.kind {
            *out.entry(n.as_str()).or_insert(0) += 1;
        }
        work.extend(g.children());
    }
    out
}

/// Whether `f` names a region.
fn names_region(f: &Formula) -> bool {
    !region_names(f).is_empty()
}

/// How many levels of regions `f` nests, given the levels of the regions in `done`
/// (a region not there counts as none: `f` resolved, so every region it names is).
fn region_levels(f: &Formula, done: &BTreeMap<String, (Core, usize, usize)>) -> usize {
    region_names(f)
        .keys()
        .map(|n| done.get(*n).map_or(0, |d| d.2))
        .max()
        .unwrap_or(0)
}

fn affine(e: &LinExpr, scope: &Scope) -> Result<Affine, ResolveErrorKind> {
    let mut coefs = vec![Rat::zero(); scope.vars.len()];
    for (v, c) in &e.terms {
        let Some(i) = scope.vars.iter().position(|s| s == v) else {
            return Err(ResolveErrorKind::UnknownVariable {
                name: v.clone(),
                known: list(scope.vars.iter()),
            });
        };
        coefs[i] = c.clone();
    }
    Ok(Affine {
        coefs,
        constant: e.constant.clone(),
    })
}

fn list<'a>(names: impl Iterator<Item = &'a String>) -> String {
    let v: Vec<&str> = names.map(String::as_str).collect();
    if v.is_empty() {
        "(none)".to_string()
    } else {
        v.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;

    fn scope() -> Scope {
        let mut s = Scope {
            vars: vec!["x".into(), "y".into()],
            ..Scope::default()
        };
        for (n, t) in [
            ("A", "x in [0, 1] & B"),
            ("B", "y >= 2"),
            ("C", "D"),
            ("D", "C"),
        ] {
            s.regions.insert(n.into(), parse(t).unwrap());
        }
        s
    }

    #[test]
    fn regions_inline_and_cycles_are_found() {
        let s = scope();
        let c = resolve(&parse("F[0,2] A").unwrap(), &s).unwrap();
        assert_eq!(c.horizon(), 2);
        let e = resolve(&parse("C").unwrap(), &s).unwrap_err();
        assert!(
            matches!(e.kind, ResolveErrorKind::Cycle(ref p) if p == "C -> D -> C"),
            "{e}"
        );
        let e = resolve(&parse("Z & A").unwrap(), &s).unwrap_err();
        assert!(matches!(e.kind, ResolveErrorKind::UnknownRegion { .. }));
        let e = resolve(&parse("z >= 1").unwrap(), &s).unwrap_err();
        assert!(matches!(e.kind, ResolveErrorKind::UnknownVariable { .. }));
        assert_eq!(e.span, Span::new(0, 6));
        let e = resolve(&parse("x in [2, 1]").unwrap(), &s).unwrap_err();
        assert!(matches!(e.kind, ResolveErrorKind::EmptyRange(_)));
    }

    /// A scope of `levels + 1` regions, `R0 = x >= 1` and `R{i}` = `body(i)`.
    fn chain(levels: usize, body: impl Fn(usize) -> String) -> Scope {
        let mut s = Scope {
            vars: vec!["x".into()],
            ..Scope::default()
        };
        s.regions.insert("R0".into(), parse("x >= 1").unwrap());
        for i in 1..=levels {
            s.regions.insert(format!("R{i}"), parse(&body(i)).unwrap());
        }
        s
    }

    #[test]
    fn a_region_named_twice_is_kept_once() {
        let s = chain(40, |i| format!("R{} & R{}", i - 1, i - 1));
        let c = resolve(&parse("R40").unwrap(), &s).unwrap();
        assert_eq!(c, resolve(&parse("x >= 1").unwrap(), &s).unwrap());
        let s = chain(40, |i| format!("R{} | R{} | R{}", i - 1, i - 1, i - 1));
        assert_eq!(resolve(&parse("R40").unwrap(), &s).unwrap().size(), 1);
        // not an operand of the same chain: both stay
        let c = resolve(&parse("R1 & F[0,1] R1").unwrap(), &s).unwrap();
        assert_eq!(c.size(), 4);
        // an operand written twice, as text (spaces and parentheses aside)
        let s = chain(40, |i| format!("F[0,1] R{} & (F[0, 1] R{})", i - 1, i - 1));
        assert_eq!(resolve(&parse("R40").unwrap(), &s).unwrap().horizon(), 40);
        // without a region, as written
        let c = resolve(&parse("F[0,1] x >= 1 & F[0,1] x >= 1").unwrap(), &s).unwrap();
        assert_eq!(c.size(), 5);
        // copies keep their meaning: a region resolved once, named again elsewhere
        let s = chain(3, |i| format!("(R{} | x >= {i}) & !R{}", i - 1, i - 1));
        let once = resolve(&parse("R3 & G[0,1] R3").unwrap(), &s).unwrap();
        let Core::And(parts) = &once else {
            panic!("{once:?}")
        };
        assert_eq!(
            Core::Always(Interval { a: 0, b: 1 }, Box::new(parts[0].clone())),
            parts[1]
        );
    }

    #[test]
    fn regions_that_multiply_are_shared_not_copied() {
        use crate::stl::{robustness, satisfied};
        let s = chain(30, |i| format!("(R{} | x >= {i}) & !R{}", i - 1, i - 1));
        let c = resolve(&parse("G[0,1] R30 & F[0,1] !R30").unwrap(), &s).unwrap();
        // written out, 2^30 copies of R0; as resolved, a node or a few per region
        assert!(c.size() > 1 << 30, "{}", c.size());
        assert!(c.dag_size() < 200, "{}", c.dag_size());
        assert_eq!(c.horizon(), 1);
        assert_eq!(c.region_chain().split(" -> ").count(), 30);
        assert!(c.region_chain().starts_with("R30 -> R29 -> "));
        let n = nnf(&c);
        assert!(n.dag_size() < 400, "{}", n.dag_size());
        assert!(n.with_margin(&Rat::from_integer(1.into())).dag_size() < 400);
        assert!(raised(&c, &Rat::from_integer(1.into())).dag_size() < 400);
        // the same meaning as the tree written out, for a chain small enough to write out
        let text = "G[0,1] R8 & F[0,1] !R8 | R7";
        let shared = resolve(&parse(text).unwrap(), &s).unwrap();
        let tree = shared.expanded();
        assert!(tree.dag_size() == tree.size() && tree.size() > 1 << 8);
        assert!(matches!(shared, Core::Or(_)));
        for seed in 0..40i64 {
            let tr: Vec<Vec<Rat>> = (0..3)
                .map(|t| vec![Rat::new(((seed * 7 + t * 13) % 23 - 5).into(), 2.into())])
                .collect();
            assert_eq!(robustness(&shared, &tr, 0), robustness(&tree, &tr, 0));
            assert_eq!(satisfied(&shared, &tr, 0), satisfied(&tree, &tr, 0));
            let (ns, nt) = (nnf(&shared), nnf(&tree));
            assert_eq!(robustness(&ns, &tr, 0), robustness(&nt, &tr, 0));
            assert_eq!(satisfied(&ns, &tr, 0), satisfied(&nt, &tr, 0));
            assert_eq!(ns.expanded(), nt.expanded());
        }
    }

    #[test]
    fn copied_regions_keep_the_depth_limit() {
        // R64 nests 65 levels: too deep whether R63 was resolved before or not
        let s = chain(MAX_REGION_DEPTH, |i| format!("R{}", i - 1));
        let deep = format!("R{MAX_REGION_DEPTH}");
        let e = resolve(&parse(&deep).unwrap(), &s).unwrap_err();
        assert_eq!(e.kind, ResolveErrorKind::TooDeep(MAX_REGION_DEPTH));
        let e2 = resolve(&parse(&format!("R63 & {deep}")).unwrap(), &s).unwrap_err();
        assert_eq!(e2, e);
        assert!(resolve(&parse("R63 & R63").unwrap(), &s).is_ok());
    }

    #[test]
    fn error_inside_region_names_the_region() {
        let mut s = scope();
        s.regions.insert("E".into(), parse("q >= 1").unwrap());
        let e = resolve(&parse("F[0,1] E").unwrap(), &s).unwrap_err();
        assert_eq!(e.region.as_deref(), Some("E"));
    }

    #[test]
    fn horizons() {
        let s = scope();
        let h = |t: &str| resolve(&parse(t).unwrap(), &s).unwrap().horizon();
        assert_eq!(h("x >= 1"), 0);
        assert_eq!(h("F[1,10] A & G[14,16] A & F[20,25] A"), 25);
        assert_eq!(h("G[0,3] F[1,2] x >= 0"), 5);
        assert_eq!(h("(F[0,4] B) U[1,3] B"), 7);
    }

    #[test]
    fn nnf_has_no_negation() {
        fn has_not(c: &Core) -> bool {
            match c {
                Core::Not(_) => true,
                Core::True | Core::False | Core::Atom { .. } => false,
                Core::And(fs) | Core::Or(fs) => fs.iter().any(has_not),
                Core::Eventually(_, f) | Core::Always(_, f) => has_not(f),
                Core::Until(_, a, b) | Core::Release(_, a, b) => has_not(a) || has_not(b),
                Core::Shared(s) => has_not(s.core()),
            }
        }
        let s = scope();
        let c = resolve(
            &parse("!(A U[0,2] !B) <-> !G[0,1] (x > 0 -> !(y >= 1))").unwrap(),
            &s,
        )
        .unwrap();
        assert!(has_not(&c));
        assert!(!has_not(nnf(&c).core()));
    }

    #[test]
    fn nnf_keeps_only_the_deciding_atom_of_each_direction() {
        use crate::stl::{robustness, satisfied};
        let s = scope();
        let f = |t: &str| resolve(&parse(t).unwrap(), &s).unwrap();
        let atoms = |c: &Core| match c {
            Core::And(fs) | Core::Or(fs) => fs.len(),
            _ => 1,
        };
        let texts = [
            // (the formula, how many operands its NNF keeps)
            ("x >= 1 & y <= 3 & x >= 2 & x > 2 & x >= 0", 2),
            ("x >= 1 | x > 3 | x >= 3 | y >= 0 | x >= 2", 2),
            ("x > 1 & x >= 1", 1),
            ("x > 1 | x >= 1", 1),
            ("!(x >= 1 | x >= 4) & F[0,1] y >= 1", 2),
        ];
        for (text, kept) in texts {
            let (c, n) = (f(text), nnf(&f(text)));
            assert_eq!(atoms(n.core()), kept, "{text}: {:?}", n.core());
            for x in -3..=5 {
                for y in [-1, 2, 4] {
                    let tr: Vec<Vec<Rat>> = (0..2)
                        .map(|t| {
                            vec![
                                Rat::from_integer((x + t).into()),
                                Rat::from_integer(y.into()),
                            ]
                        })
                        .collect();
                    assert_eq!(
                        robustness(&c, &tr, 0),
                        robustness(n.core(), &tr, 0),
                        "{text}"
                    );
                    assert_eq!(satisfied(&c, &tr, 0), satisfied(n.core(), &tr, 0), "{text}");
                }
            }
        }
    }
}
