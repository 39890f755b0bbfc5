//! Why a trace gets its robustness: the robustness signal of a formula and of each of
//! its sub-formulas over time, and the chain of sub-formulas and times that decides the
//! robustness at one time, down to one atom (the argmin/argmax path of the exact
//! semantics: at `∧` the conjunct that is least robust, at `F[a,b]` the time that is
//! most robust, and so on).

use num_traits::{One, Signed, Zero};

use super::core::{Affine, Core};
use super::semantics::{check_len, rob_signal, Ext, TraceTooShort};
use crate::rational::{format_rational, Rat};

/// `ρ(f, x, t)` for every `t` at which the trace is long enough to evaluate `f`.
pub fn signal(f: &Core, trace: &[Vec<Rat>]) -> Vec<Ext> {
    rob_signal(f, trace)
}

/// The sub-formulas of `f`, `f` first, each once, in the order they are written.
pub fn subformulas(f: &Core) -> Vec<&Core> {
    let mut out: Vec<&Core> = Vec::new();
    let mut stack = vec![f];
    while let Some(g) = stack.pop() {
        // a shared node is its formula, listed once however often it is named
        let g = g.unshared();
        if out.contains(&g) {
            continue;
        }
        out.push(g);
        let children = children(g);
        stack.extend(children.into_iter().rev());
    }
    out
}

fn children(f: &Core) -> Vec<&Core> {
    match f {
        Core::True | Core::False | Core::Atom { .. } => vec![],
        Core::Shared(s) => vec![s.core()],
        Core::Not(g) | Core::Eventually(_, g) | Core::Always(_, g) => vec![g],
        Core::And(gs) | Core::Or(gs) => gs.iter().collect(),
        Core::Until(_, a, b) | Core::Release(_, a, b) => vec![a, b],
    }
}

/// One link of the deciding chain: a sub-formula, the time it is evaluated at, and its
/// robustness there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Link {
    /// The sub-formula's operator (`G[0,5]`, `&`, `U[0,3] (left)`) or, last, its atom.
    pub what: String,
    /// The time it is evaluated at.
    pub t: usize,
    /// Its robustness there.
    pub robustness: Ext,
}

/// The chain of sub-formulas and times that decides `ρ(f, x, t)`, from `f` at `t` down
/// to the atom (or constant) whose value it is. The robustness of every link is the
/// same value (a negation flips its sign).
pub fn decide(
    f: &Core,
    trace: &[Vec<Rat>],
    t: usize,
    names: &[String],
) -> Result<Vec<Link>, TraceTooShort> {
    check_len(f, trace, t)?;
    let mut out = Vec::new();
    let (mut at, mut now) = (f, t);
    loop {
        // a shared node decides as its formula does
        at = at.unshared();
        let rho = rob_signal(at, trace).swap_remove(now);
        let (what, next) = step(at, trace, now, &rho, names);
        out.push(Link {
            what,
            t: now,
            robustness: rho,
        });
        match next {
            Some((g, u)) => (at, now) = (g, u),
            None => return Ok(out),
        }
    }
}

/// The operator of `f` as a chain link, and the sub-formula and time its robustness
/// `rho` at `t` comes from.
fn step<'a>(
    f: &'a Core,
    x: &[Vec<Rat>],
    t: usize,
    rho: &Ext,
    names: &[String],
) -> (String, Option<(&'a Core, usize)>) {
    let at = |g: &Core, u: usize| rob_signal(g, x).swap_remove(u);
    let window = |g: &'a Core, a: usize, b: usize| {
        let s = rob_signal(g, x);
        (t + a..=t + b).find(|&u| &s[u] == rho).map(|u| (g, u))
    };
    match f {
        Core::True | Core::False | Core::Atom { .. } => (text(f, names), None),
        Core::Shared(s) => (s.name().to_string(), Some((s.core(), t))),
        Core::Not(g) => ("!".into(), Some((&**g, t))),
        Core::And(gs) | Core::Or(gs) => {
            let op = if matches!(f, Core::And(_)) { "&" } else { "|" };
            let k = gs.iter().position(|g| &at(g, t) == rho).unwrap_or(0);
            (
                format!("{op} (operand {} of {})", k + 1, gs.len()),
                gs.get(k).map(|g| (g, t)),
            )
        }
        Core::Eventually(iv, g) => (format!("F[{},{}]", iv.a, iv.b), window(g, iv.a, iv.b)),
        Core::Always(iv, g) => (format!("G[{},{}]", iv.a, iv.b), window(g, iv.a, iv.b)),
        Core::Until(iv, a, b) | Core::Release(iv, a, b) => {
            let op = if matches!(f, Core::Until(..)) {
                "U"
            } else {
                "R"
            };
            let (sa, sb) = (rob_signal(a, x), rob_signal(b, x));
            let until = matches!(f, Core::Until(..));
            let pick = |p: Ext, q: Ext| if until { p.min(q) } else { p.max(q) };
            // the deciding time u (its term min(ψ(u), min φ[t..=u]) is ρ; max for R), then
            // whichever of ψ at u and φ on [t, u] gives the value
            let mut prefix: Option<Ext> = None;
            for u in t..=t + iv.b {
                prefix = Some(prefix.map_or(sa[u].clone(), |p| pick(p, sa[u].clone())));
                let term = pick(sb[u].clone(), prefix.clone().unwrap_or(Ext::PosInf));
                if u < t + iv.a || term != *rho {
                    continue;
                }
                if sb[u] == *rho {
                    return (format!("{op}[{},{}] (right)", iv.a, iv.b), Some((&**b, u)));
                }
                let v = (t..=u).find(|&v| sa[v] == *rho).unwrap_or(t);
                return (format!("{op}[{},{}] (left)", iv.a, iv.b), Some((&**a, v)));
            }
            (format!("{op}[{},{}]", iv.a, iv.b), None)
        }
    }
}

/// A shared node written out at most this large; a larger one is written as its name.
pub const TEXT_LIMIT: usize = 10_000;

/// A core formula in the text syntax, every operand that is not an atom in parentheses;
/// a shared node written out, or by its region's name when it is larger than
/// [`TEXT_LIMIT`] nodes written out.
pub fn text(f: &Core, names: &[String]) -> String {
    let paren = |g: &Core| {
        let bare = matches!(g.unshared(), Core::True | Core::False | Core::Atom { .. })
            || matches!(g, Core::Shared(s) if s.core().size() > TEXT_LIMIT);
        if bare {
            text(g, names)
        } else {
            format!("({})", text(g, names))
        }
    };
    match f {
        Core::Shared(s) if s.core().size() > TEXT_LIMIT => s.name().to_string(),
        Core::Shared(s) => text(s.core(), names),
        Core::True => "true".into(),
        Core::False => "false".into(),
        Core::Atom { mu, strict } => atom(mu, *strict, names),
        Core::Not(g) => format!("!({})", text(g, names)),
        Core::And(gs) | Core::Or(gs) if gs.is_empty() => if matches!(f, Core::And(_)) {
            "true"
        } else {
            "false"
        }
        .into(),
        Core::And(gs) | Core::Or(gs) => {
            let op = if matches!(f, Core::And(_)) {
                " & "
            } else {
                " | "
            };
            gs.iter().map(paren).collect::<Vec<_>>().join(op)
        }
        Core::Eventually(iv, g) => format!("F[{},{}] {}", iv.a, iv.b, paren(g)),
        Core::Always(iv, g) => format!("G[{},{}] {}", iv.a, iv.b, paren(g)),
        Core::Until(iv, a, b) => format!("{} U[{},{}] {}", paren(a), iv.a, iv.b, paren(b)),
        Core::Release(iv, a, b) => format!("{} R[{},{}] {}", paren(a), iv.a, iv.b, paren(b)),
    }
}

/// `μ ≥ 0` (or `> 0`) written as the user would: variables left, constant right, the
/// first coefficient positive (`-x + 3 >= 0` is `x <= 3`).
fn atom(mu: &Affine, strict: bool, names: &[String]) -> String {
    let flip = mu
        .coefs
        .iter()
        .find(|c| !c.is_zero())
        .is_some_and(|c| c.is_negative());
    let sign = |r: &Rat| if flip { -r } else { r.clone() };
    let mut lhs = String::new();
    for (c, n) in mu.coefs.iter().map(sign).zip(names) {
        if c.is_zero() {
            continue;
        }
        let mag = c.abs();
        let sep = match (lhs.is_empty(), c.is_negative()) {
            (true, false) => "",
            (true, true) => "-",
            (false, false) => " + ",
            (false, true) => " - ",
        };
        lhs.push_str(sep);
        if !mag.is_one() {
            lhs.push_str(&format_rational(&mag));
            lhs.push('*');
        }
        lhs.push_str(n);
    }
    if lhs.is_empty() {
        lhs.push('0');
    }
    let op = match (flip, strict) {
        (false, false) => ">=",
        (false, true) => ">",
        (true, false) => "<=",
        (true, true) => "<",
    };
    format!("{lhs} {op} {}", format_rational(&-sign(&mu.constant)))
}

#[cfg(test)]
mod tests {
    use super::super::{parse, resolve, Scope};
    use super::*;
    use crate::rational::int;

    fn core(text: &str) -> Core {
        let scope = Scope {
            vars: vec!["x".into(), "y".into()],
            ..Scope::default()
        };
        resolve(&parse(text).unwrap(), &scope).unwrap()
    }
    fn names() -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
    fn tr(xs: &[i64]) -> Vec<Vec<Rat>> {
        xs.iter().map(|&v| vec![int(v), int(0)]).collect()
    }
    fn chain(f: &str, xs: &[i64]) -> Vec<(String, usize, Ext)> {
        decide(&core(f), &tr(xs), 0, &names())
            .unwrap()
            .into_iter()
            .map(|l| (l.what, l.t, l.robustness))
            .collect()
    }

    #[test]
    fn the_chain_ends_at_the_atom_and_time_that_decide() {
        // G[0,3] x >= 1 on 3, 2, 0, 5: decided by x >= 1 at t = 2 (robustness -1)
        let c = chain("G[0,3] x >= 1", &[3, 2, 0, 5]);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].0, "G[0,3]");
        assert_eq!((c[1].0.as_str(), c[1].1), ("x >= 1", 2));
        assert!(c.iter().all(|l| l.2 == Ext::Fin(int(-1))));
        // F picks the best time; & the worst operand
        let c = chain("F[0,2] (x >= 1 & x <= 4)", &[0, 5, 3]);
        assert_eq!(c[1].1, 2);
        assert_eq!(c[2].0, "x <= 4");
        assert_eq!((c[2].1, &c[2].2), (2, &Ext::Fin(int(1))));
        // a negation flips the sign along the chain
        let c = chain("!(x >= 2)", &[5]);
        assert_eq!(c[0].2, Ext::Fin(int(-3)));
        assert_eq!(c[1].2, Ext::Fin(int(3)));
    }

    #[test]
    fn until_names_the_operand_that_decides() {
        // x >= 0 U[0,2] x >= 4 on 1, -2, 5: at u = 2 the left operand's -2 at t = 1 decides
        let c = chain("x >= 0 U[0,2] x >= 4", &[1, -2, 5]);
        assert_eq!(c[0].0, "U[0,2] (left)");
        assert_eq!((c[1].0.as_str(), c[1].1), ("x >= 0", 1));
        // robustness is max over u of min(ψ(u), min φ[0..u]) = max(-3, -2, -2) = -2
        let rho = crate::stl::robustness(&core("x >= 0 U[0,2] x >= 4"), &tr(&[1, -2, 5]), 0);
        assert_eq!(rho.unwrap(), Ext::Fin(int(-2)));
        assert_eq!(c.last().unwrap().2, Ext::Fin(int(-2)));
        assert_eq!(c.last().unwrap().1, 1);
    }

    #[test]
    fn atoms_print_as_written() {
        assert_eq!(text(&core("x >= 1"), &names()), "x >= 1");
        assert_eq!(text(&core("x <= 3"), &names()), "x <= 3");
        assert_eq!(text(&core("2*x - y > 1/2"), &names()), "2*x - y > 1/2");
        assert_eq!(
            text(&core("G[0,2] (x >= 0 & F[1,1] y <= 1)"), &names()),
            "G[0,2] (x >= 0 & (F[1,1] y <= 1))"
        );
        assert_eq!(text(&core("!(x < 0)"), &names()), "!(x < 0)");
    }

    #[test]
    fn subformulas_are_listed_once_in_order() {
        let f = core("G[0,2] (x >= 0 & x >= 0) | F[0,1] y >= 1");
        let subs: Vec<String> = subformulas(&f).iter().map(|g| text(g, &names())).collect();
        assert_eq!(subs[0], text(&f, &names()));
        assert_eq!(subs.iter().filter(|s| *s == "x >= 0").count(), 1);
        assert_eq!(subs.last().unwrap(), "y >= 1");
    }

    #[test]
    fn the_signal_is_the_robustness_at_every_time() {
        let f = core("F[0,1] x >= 2");
        let x = tr(&[0, 1, 3, 2]);
        let s = signal(&f, &x);
        assert_eq!(s.len(), 3);
        for (t, r) in s.iter().enumerate() {
            assert_eq!(r, &crate::stl::robustness(&f, &x, t).unwrap());
        }
    }
}
