//! Property tests of the STL pipeline (parser, printer, resolution, NNF, exact semantics)
//! on random formulas over two state variables `x`, `y` and random traces of small
//! rationals.
//!
//! The formulas are generated as syntax trees, printed, and parsed back; the parsed
//! formula is what the semantic properties use. Coefficients, constants and trace values
//! come from the same small symmetric set of rationals, so atoms are often exactly 0 on
//! the trace and strict / non-strict comparisons disagree there.
//!
//! The number of cases is proptest's default (256), which `PROPTEST_CASES` overrides.

use num_traits::Zero;
use proptest::prelude::*;

use stackstl::rational::{rat, Rat};
use stackstl::stl::{
    nnf, parse, parse_with, print, print_grouped, resolve, robustness, satisfied, Core, Ext,
    Formula, Interval, Kind, LinExpr, Scope,
};

const VARS: [&str; 2] = ["x", "y"];

/// Trace values and constants (symmetric, closed under negation).
const VALUES: [(i64, i64); 11] = [
    (-2, 1),
    (-1, 1),
    (-1, 2),
    (-1, 3),
    (0, 1),
    (1, 3),
    (1, 2),
    (1, 1),
    (2, 1),
    (3, 2),
    (-3, 2),
];

/// Non-zero coefficients.
const COEFS: [(i64, i64); 8] = [
    (-2, 1),
    (-1, 1),
    (-1, 2),
    (1, 2),
    (1, 1),
    (2, 1),
    (3, 1),
    (-2, 3),
];

fn value() -> impl Strategy<Value = Rat> {
    prop::sample::select(&VALUES[..]).prop_map(|(n, d)| rat(n, d))
}

fn coef() -> impl Strategy<Value = Rat> {
    prop::sample::select(&COEFS[..]).prop_map(|(n, d)| rat(n, d))
}

fn f(kind: Kind) -> Formula {
    Formula::new(kind)
}

fn bx(g: Formula) -> Box<Formula> {
    Box::new(g)
}

/// `cx·x + cy·y + k ≥ 0` / `> 0`, either coefficient possibly absent.
fn atom() -> impl Strategy<Value = Kind> {
    (
        prop::option::weighted(0.8, coef()),
        prop::option::weighted(0.5, coef()),
        value(),
        any::<bool>(),
    )
        .prop_map(|(cx, cy, k, strict)| {
            let mut expr = LinExpr::constant(k);
            for (v, c) in VARS.iter().zip([cx, cy]) {
                if let Some(c) = c {
                    expr.terms.insert(v.to_string(), c);
                }
            }
            Kind::Atom { expr, strict }
        })
}

/// `v in [lo, hi]` (round brackets only where the range stays non-empty).
fn range() -> impl Strategy<Value = Kind> {
    (
        prop::sample::select(&VARS[..]),
        value(),
        value(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(var, a, b, lo_open, hi_open)| {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            let closed = lo == hi;
            Kind::In {
                var: var.to_string(),
                lo,
                hi,
                lo_open: lo_open && !closed,
                hi_open: hi_open && !closed,
            }
        })
}

fn interval() -> impl Strategy<Value = Interval> {
    (0usize..=2, 0usize..=2).prop_map(|(a, d)| Interval { a, b: a + d })
}

fn leaf() -> impl Strategy<Value = Formula> {
    prop_oneof![
        1 => Just(Kind::True),
        1 => Just(Kind::False),
        6 => atom(),
        3 => range(),
    ]
    .prop_map(f)
}

fn formula() -> impl Strategy<Value = Formula> {
    leaf().prop_recursive(5, 32, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| f(Kind::Not(bx(a)))),
            (interval(), inner.clone()).prop_map(|(i, a)| f(Kind::Eventually(i, bx(a)))),
            (interval(), inner.clone()).prop_map(|(i, a)| f(Kind::Always(i, bx(a)))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| f(Kind::And(bx(a), bx(b)))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| f(Kind::Or(bx(a), bx(b)))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| f(Kind::Implies(bx(a), bx(b)))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| f(Kind::Iff(bx(a), bx(b)))),
            (interval(), inner.clone(), inner.clone()).prop_map(|(i, a, b)| f(Kind::Until(
                i,
                bx(a),
                bx(b)
            ))),
            (interval(), inner.clone(), inner.clone()).prop_map(|(i, a, b)| f(Kind::Release(
                i,
                bx(a),
                bx(b)
            ))),
        ]
    })
}

fn scope() -> Scope {
    Scope {
        vars: VARS.iter().map(|v| v.to_string()).collect(),
        ..Scope::default()
    }
}

/// Parses printed text, failing the property (not panicking) on a parse error.
fn reparse(text: &str) -> Result<Formula, TestCaseError> {
    parse(text).map_err(|e| {
        TestCaseError::fail(format!(
            "printed text does not parse: {text:?}: {e} at {:?}",
            e.span
        ))
    })
}

/// A generated formula, printed and parsed back, its core form, and a trace long enough
/// to evaluate it at 1..=3 time points.
#[derive(Debug, Clone)]
struct Sample {
    generated: Formula,
    text: String,
    trace: Vec<Vec<Rat>>,
}

fn sample() -> impl Strategy<Value = Sample> {
    formula().prop_flat_map(|g| {
        let text = print(&g);
        // Generated formulas always resolve; a failure here is reported by the properties.
        let h = resolve(&g, &scope()).map_or(0, |c| c.horizon());
        let state = prop::collection::vec(value(), 2);
        (
            Just(g),
            Just(text),
            prop::collection::vec(state, h + 1..=h + 3),
        )
            .prop_map(|(generated, text, trace)| Sample {
                generated,
                text,
                trace,
            })
    })
}

/// The parsed formula and its core form.
fn load(s: &Sample) -> Result<(Formula, Core), TestCaseError> {
    let parsed = reparse(&s.text)?;
    let core = resolve(&parsed, &scope())
        .map_err(|e| TestCaseError::fail(format!("{:?} does not resolve: {e}", s.text)))?;
    Ok((parsed, core))
}

/// The times at which `core` can be evaluated on the trace.
fn times(core: &Core, trace: &[Vec<Rat>]) -> std::ops::Range<usize> {
    0..trace.len() - core.horizon()
}

fn sat(c: &Core, trace: &[Vec<Rat>], t: usize) -> Result<bool, TestCaseError> {
    satisfied(c, trace, t).map_err(|e| TestCaseError::fail(format!("satisfied at {t}: {e}")))
}

fn rho(c: &Core, trace: &[Vec<Rat>], t: usize) -> Result<Ext, TestCaseError> {
    robustness(c, trace, t).map_err(|e| TestCaseError::fail(format!("robustness at {t}: {e}")))
}

fn show(trace: &[Vec<Rat>]) -> String {
    let rows: Vec<String> = trace
        .iter()
        .map(|x| {
            let v: Vec<String> = x.iter().map(|r| r.to_string()).collect();
            format!("({})", v.join(", "))
        })
        .collect();
    rows.join(" ")
}

// ---------------------------------------------------------------------------------
// An independent reference evaluator on the surface syntax, written from docs/DESIGN.md §1
// (the paper's inclusive until, Donzé–Maler robustness) and the desugaring of `->`,
// `<->` and `in` documented in stl/core.rs.

fn neg(e: Ext) -> Ext {
    match e {
        Ext::NegInf => Ext::PosInf,
        Ext::PosInf => Ext::NegInf,
        Ext::Fin(r) => Ext::Fin(-r),
    }
}

fn lin(e: &LinExpr, x: &[Rat]) -> Rat {
    let mut v = e.constant.clone();
    for (name, c) in &e.terms {
        let i = VARS.iter().position(|v| v == name).expect("x or y");
        v += c * &x[i];
    }
    v
}

fn ref_sat(g: &Formula, tr: &[Vec<Rat>], t: usize) -> bool {
    let window = |iv: &Interval| t + iv.a..=t + iv.b;
    match &g.kind {
        Kind::True => true,
        Kind::False => false,
        Kind::Atom { expr, strict } => {
            let v = lin(expr, &tr[t]);
            if *strict {
                v > Rat::zero()
            } else {
                v >= Rat::zero()
            }
        }
        Kind::In {
            var,
            lo,
            hi,
            lo_open,
            hi_open,
        } => {
            let v = &tr[t][VARS.iter().position(|n| n == var).unwrap()];
            (if *lo_open { v > lo } else { v >= lo }) && (if *hi_open { v < hi } else { v <= hi })
        }
        Kind::Region(_) => unreachable!("no regions are generated"),
        Kind::Not(a) => !ref_sat(a, tr, t),
        Kind::And(a, b) => ref_sat(a, tr, t) && ref_sat(b, tr, t),
        Kind::Or(a, b) => ref_sat(a, tr, t) || ref_sat(b, tr, t),
        Kind::Implies(a, b) => !ref_sat(a, tr, t) || ref_sat(b, tr, t),
        Kind::Iff(a, b) => ref_sat(a, tr, t) == ref_sat(b, tr, t),
        Kind::Eventually(iv, a) => window(iv).any(|u| ref_sat(a, tr, u)),
        Kind::Always(iv, a) => window(iv).all(|u| ref_sat(a, tr, u)),
        Kind::Until(iv, a, b) => {
            window(iv).any(|u| ref_sat(b, tr, u) && (t..=u).all(|v| ref_sat(a, tr, v)))
        }
        // φ R ψ ≡ ¬(¬φ U ¬ψ)
        Kind::Release(iv, a, b) => {
            !window(iv).any(|u| !ref_sat(b, tr, u) && (t..=u).all(|v| !ref_sat(a, tr, v)))
        }
    }
}

fn ref_rho(g: &Formula, tr: &[Vec<Rat>], t: usize) -> Ext {
    let window = |iv: &Interval| t + iv.a..=t + iv.b;
    let max = |it: &mut dyn Iterator<Item = Ext>| it.max().unwrap_or(Ext::NegInf);
    let min = |it: &mut dyn Iterator<Item = Ext>| it.min().unwrap_or(Ext::PosInf);
    match &g.kind {
        Kind::True => Ext::PosInf,
        Kind::False => Ext::NegInf,
        Kind::Atom { expr, .. } => Ext::Fin(lin(expr, &tr[t])),
        Kind::In { var, lo, hi, .. } => {
            let v = &tr[t][VARS.iter().position(|n| n == var).unwrap()];
            Ext::Fin(v - lo).min(Ext::Fin(hi - v))
        }
        Kind::Region(_) => unreachable!("no regions are generated"),
        Kind::Not(a) => neg(ref_rho(a, tr, t)),
        Kind::And(a, b) => ref_rho(a, tr, t).min(ref_rho(b, tr, t)),
        Kind::Or(a, b) => ref_rho(a, tr, t).max(ref_rho(b, tr, t)),
        Kind::Implies(a, b) => neg(ref_rho(a, tr, t)).max(ref_rho(b, tr, t)),
        Kind::Iff(a, b) => {
            let (ra, rb) = (ref_rho(a, tr, t), ref_rho(b, tr, t));
            neg(ra.clone()).max(rb.clone()).min(neg(rb).max(ra))
        }
        Kind::Eventually(iv, a) => max(&mut window(iv).map(|u| ref_rho(a, tr, u))),
        Kind::Always(iv, a) => min(&mut window(iv).map(|u| ref_rho(a, tr, u))),
        Kind::Until(iv, a, b) => max(&mut window(iv).map(|u| {
            let prefix = min(&mut (t..=u).map(|v| ref_rho(a, tr, v)));
            ref_rho(b, tr, u).min(prefix)
        })),
        Kind::Release(iv, a, b) => min(&mut window(iv).map(|u| {
            let prefix = max(&mut (t..=u).map(|v| ref_rho(a, tr, v)));
            ref_rho(b, tr, u).max(prefix)
        })),
    }
}

// ---------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::default())]

    /// (b) `parse(print(φ)) == φ`, and printing is idempotent.
    #[test]
    fn print_then_parse_is_identity(g in formula()) {
        let text = print(&g);
        let back = reparse(&text)?;
        prop_assert_eq!(&back, &g, "printed as {:?}", text);
        let again = print(&back);
        prop_assert_eq!(&again, &text, "print is not idempotent");
        prop_assert_eq!(reparse(&again)?, back);
    }

    /// Generated formulas resolve, and the printed text means the same as the tree.
    #[test]
    fn printed_text_resolves_like_the_tree(s in sample()) {
        let (_, core) = load(&s)?;
        let direct = resolve(&s.generated, &scope())
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert_eq!(core, direct, "{}", s.text);
    }

    /// (a) robustness > 0 ⇒ satisfied, robustness < 0 ⇒ not satisfied, at every valid time,
    /// for the formula and for its NNF.
    #[test]
    fn robustness_sign_agrees_with_truth(s in sample()) {
        let (_, core) = load(&s)?;
        let n = nnf(&core);
        let zero = Ext::Fin(Rat::zero());
        for c in [&core, n.core()] {
            for t in times(c, &s.trace) {
                let (b, r) = (sat(c, &s.trace, t)?, rho(c, &s.trace, t)?);
                if r > zero {
                    prop_assert!(b, "{} at t={}: ρ = {} > 0 but violated; trace {}",
                        s.text, t, r, show(&s.trace));
                }
                if r < zero {
                    prop_assert!(!b, "{} at t={}: ρ = {} < 0 but satisfied; trace {}",
                        s.text, t, r, show(&s.trace));
                }
            }
        }
    }

    /// (c) NNF preserves Boolean truth and robustness at every time valid for the formula.
    #[test]
    fn nnf_preserves_truth_and_robustness(s in sample()) {
        let (_, core) = load(&s)?;
        let n = nnf(&core);
        // Constant propagation may shorten the horizon (`a U[i,j] true ≡ G[0,i] a`), never lengthen it.
        prop_assert!(n.core().horizon() <= core.horizon(), "{} has a longer NNF", s.text);
        for t in times(&core, &s.trace) {
            prop_assert_eq!(sat(n.core(), &s.trace, t)?, sat(&core, &s.trace, t)?,
                "truth of {} at t={} on {}", s.text, t, show(&s.trace));
            prop_assert_eq!(rho(n.core(), &s.trace, t)?, rho(&core, &s.trace, t)?,
                "robustness of {} at t={} on {}", s.text, t, show(&s.trace));
        }
    }

    /// (d) `with_margin(r)` holds iff ρ ≥ r, `with_strict_margin(r)` iff ρ > r — tried at
    /// every finite robustness value of the trace (the boundary) and a few others.
    #[test]
    fn margin_forms_match_robustness(s in sample(), extra in value()) {
        let (_, core) = load(&s)?;
        let n = nnf(&core);
        let ts = times(&core, &s.trace);
        let rhos: Vec<Ext> = ts.clone().map(|t| rho(&core, &s.trace, t)).collect::<Result<_, _>>()?;
        let mut margins = vec![Rat::zero(), extra, rat(1, 7), rat(-1, 7)];
        for r in rhos.iter().filter_map(Ext::finite) {
            margins.push(r.clone());
            margins.push(r + rat(1, 6));
            margins.push(r - rat(1, 6));
        }
        margins.sort();
        margins.dedup();
        for m in &margins {
            let ge = n.with_margin(m);
            let gt = n.with_strict_margin(m);
            for (t, r) in ts.clone().zip(&rhos) {
                let fm = Ext::Fin(m.clone());
                prop_assert_eq!(sat(ge.core(), &s.trace, t)?, *r >= fm,
                    "{} at t={}: ρ = {}, margin {} (≥); trace {}", s.text, t, r, m, show(&s.trace));
                prop_assert_eq!(sat(gt.core(), &s.trace, t)?, *r > fm,
                    "{} at t={}: ρ = {}, margin {} (>); trace {}", s.text, t, r, m, show(&s.trace));
            }
        }
    }

    /// `raised(φ, c)` (what `synth --least-violating` solves) has robustness `ρ(φ) + c` at
    /// every valid time, on the core formula (negations inside) and on its NNF.
    #[test]
    fn raised_formulas_shift_robustness_exactly(s in sample(), c in value()) {
        let (_, core) = load(&s)?;
        let up = stackstl::stl::raised(&core, &c);
        let up_nnf = nnf(&up);
        for t in times(&core, &s.trace) {
            let want = match rho(&core, &s.trace, t)? {
                Ext::Fin(v) => Ext::Fin(v + &c),
                other => other,
            };
            prop_assert_eq!(rho(&up, &s.trace, t)?, want.clone(),
                "{} raised by {} at t={} on {}", s.text, c, t, show(&s.trace));
            prop_assert_eq!(rho(up_nnf.core(), &s.trace, t)?, want,
                "NNF of {} raised by {} at t={}", s.text, c, t);
        }
    }

    /// The library's semantics agree with a direct reference evaluator of the surface
    /// formula, and evaluation past the end of the trace is an error, not a guess.
    #[test]
    fn semantics_match_reference(s in sample()) {
        let (parsed, core) = load(&s)?;
        for t in times(&core, &s.trace) {
            prop_assert_eq!(sat(&core, &s.trace, t)?, ref_sat(&parsed, &s.trace, t),
                "truth of {} at t={} on {}", s.text, t, show(&s.trace));
            prop_assert_eq!(rho(&core, &s.trace, t)?, ref_rho(&parsed, &s.trace, t),
                "robustness of {} at t={} on {}", s.text, t, show(&s.trace));
        }
        let past = s.trace.len() - core.horizon();
        prop_assert!(satisfied(&core, &s.trace, past).is_err());
        prop_assert!(robustness(&core, &s.trace, past).is_err());
    }

    /// `Problem::robustness_cap` bounds the robustness of every trace in the state box
    /// (here `[−2, 2]²`, which holds every generated trace value), at every valid time,
    /// for the formula and for its NNF: a margin optimization capped by it loses no plan.
    #[test]
    fn robustness_cap_bounds_every_trace_in_the_box(s in sample()) {
        let (_, core) = load(&s)?;
        let n = nnf(&core);
        let p = boxed_problem();
        for c in [&core, n.core()] {
            let Some(cap) = p.robustness_cap(c) else { continue };
            for t in times(c, &s.trace) {
                let r = rho(c, &s.trace, t)?;
                prop_assert!(r <= Ext::Fin(cap.clone()),
                    "{} at t={}: ρ = {} above the cap {}; trace {}", s.text, t, r, cap, show(&s.trace));
            }
        }
    }
}

/// A problem over `x, y` whose state box `[−2, 2]²` holds every generated trace value.
fn boxed_problem() -> stackstl::problem::Problem {
    stackstl::problem::Problem::from_toml(
        "box.toml",
        r#"
name = "box"
horizon = 1
[system]
state = ["x", "y"]
leader_inputs = ["u"]
follower_inputs = ["v"]
A = [[1, 0], [0, 1]]
B_leader = [[1], [0]]
B_follower = [[0], [1]]
initial = [0, 0]
[bounds]
state = { x = [-2, 2], y = [-2, 2] }
leader = { u = [-1, 1] }
follower = { v = [-1, 1] }
[leader]
spec = "F[1,1] x >= 0"
[follower]
spec = "F[1,1] y >= 0"
"#,
    )
    .expect("the box problem parses")
}

/// Exact zeros really occur in the generated samples (so strictness is exercised): a
/// deterministic sweep over the strategy counts atoms that are exactly 0 on the trace.
#[test]
fn generator_produces_atoms_at_exactly_zero() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, TestRunner};

    fn atoms<'a>(c: &'a Core, out: &mut Vec<&'a stackstl::stl::Affine>) {
        match c {
            Core::Atom { mu, .. } => out.push(mu),
            Core::True | Core::False => {}
            Core::Not(a) | Core::Eventually(_, a) | Core::Always(_, a) => atoms(a, out),
            Core::And(fs) | Core::Or(fs) => fs.iter().for_each(|g| atoms(g, out)),
            Core::Until(_, a, b) | Core::Release(_, a, b) => {
                atoms(a, out);
                atoms(b, out);
            }
            Core::Shared(s) => atoms(s.core(), out),
        }
    }

    let mut runner = TestRunner::new(Config::default());
    let strategy = sample();
    let (mut total, mut zeros) = (0usize, 0usize);
    for _ in 0..200 {
        let s = strategy.new_tree(&mut runner).unwrap().current();
        let core = resolve(&s.generated, &scope()).unwrap();
        let mut found = Vec::new();
        atoms(&core, &mut found);
        for mu in found {
            total += 1;
            if s.trace.iter().any(|x| mu.eval(x).is_zero()) {
                zeros += 1;
            }
        }
    }
    assert!(total > 0);
    assert!(
        zeros * 10 >= total,
        "only {zeros} of {total} atoms are ever exactly 0 on their trace"
    );
}

/// Evaluating at a time past the end of the trace is an error, however large the time.
#[test]
fn evaluation_at_a_huge_time_is_an_error() {
    let core = resolve(&parse("F[0,2] x >= 0").unwrap(), &scope()).unwrap();
    let trace = vec![vec![rat(0, 1), rat(0, 1)]; 3];
    for t in [usize::MAX, usize::MAX - 1, usize::MAX - 2] {
        assert!(satisfied(&core, &trace, t).is_err(), "t = {t}");
        assert!(robustness(&core, &trace, t).is_err(), "t = {t}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::default())]

    /// The grouped printing (`stackstl parse`, the summaries) reads back as the same
    /// formula, from the tree alone (canonical atoms) and from a text (atoms as written);
    /// what it shows draws no grouping warning (parentheses decide every grouping), and
    /// printing it again gives it again.
    #[test]
    fn grouped_print_then_parse_is_identity(g in formula()) {
        let grouped = print_grouped(&g, "");
        prop_assert_eq!(&reparse(&grouped)?, &g, "grouped as {:?}", grouped);
        let text = print(&g);
        let parsed = reparse(&text)?;
        let shown = print_grouped(&parsed, &text);
        let back = reparse(&shown)?;
        prop_assert_eq!(&back, &parsed, "{:?} grouped as {:?}", text, shown);
        let warned = parse_with(&shown, &|_| false).map_or(0, |p| p.warnings.len());
        prop_assert_eq!(warned, 0, "{:?} is warned about", shown);
        prop_assert_eq!(print_grouped(&back, &shown), shown);
    }
}
