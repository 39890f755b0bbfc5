//! Implicants: literals that hold in a model and imply a formula (the robust step's
//! local search moves the model inside them).

use z3::ast::Bool;
use z3::Model;

use super::{numeral, AstMap};
use crate::rational::Rat;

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
