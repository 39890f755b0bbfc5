//! The leader spec's top-level conjuncts, and the problem with the leader spec cut down
//! to some of them (one, perhaps, with its `G` window shrunk): the modified problems
//! whose answers explain why a problem has no plan (docs/DECISIONS.md "Why there is no
//! plan"). Built here so that synthesis (`crate::why`) and `verify` rebuild the same one.

use super::{Problem, Spec};
use num_traits::{One, Zero};

use crate::rational::Rat;
use crate::stl::{self, Core, Formula, Interval, Kind};

/// A window put on one conjunct: `G[a,b]` in place of the conjunct's own `G` window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Which conjunct (an index into [`Problem::leader_conjuncts`]).
    pub conjunct: usize,
    /// The new window (inside the conjunct's own).
    pub interval: Interval,
}

impl Problem {
    /// The top-level conjuncts of the leader spec, with their text as written: the
    /// operands of the resolved spec's top `&` (a spec that is no conjunction is one
    /// conjunct). The text is the conjunct's own where the written chain of `&` matches
    /// the resolved one, else `conjunct k`.
    pub fn leader_conjuncts(&self) -> Vec<(String, Core)> {
        // (a conjunct that is a shared region is its formula here: it is a part of its own)
        let cores: Vec<Core> = match self.leader.core.unshared() {
            Core::And(v) => v.iter().map(|c| c.unshared().clone()).collect(),
            other => vec![other.clone()],
        };
        let written = written_conjuncts(&self.leader.formula, &self.leader.text);
        let texts = if written.len() == cores.len() {
            written
        } else {
            (1..=cores.len()).map(|k| format!("conjunct {k}")).collect()
        };
        texts.into_iter().zip(cores).collect()
    }

    /// The problem with the leader spec the conjunction of the conjuncts `kept` (in the
    /// order given; `true` when none), the conjunct of `window` (if any, and if it is a
    /// `G`) with that window. Nothing else changes (the source, so its certificates
    /// name the same file).
    pub fn with_leader_conjuncts(&self, kept: &[usize], window: Option<Window>) -> Problem {
        let all = self.leader_conjuncts();
        let mut texts = Vec::new();
        let mut cores = Vec::new();
        for &k in kept {
            let Some((text, core)) = all.get(k) else {
                continue;
            };
            match (window, core) {
                (Some(w), Core::Always(_, body)) if w.conjunct == k => {
                    texts.push(format!("G[{},{}] ({text})", w.interval.a, w.interval.b));
                    cores.push(Core::Always(w.interval, body.clone()));
                }
                _ => {
                    texts.push(format!("({text})"));
                    cores.push(core.clone());
                }
            }
        }
        let core = match cores.len() {
            // no conjunct left: a leader spec that always holds, with the finite
            // robustness 1 (the engines' objective needs one; `true`'s is +∞)
            0 => Core::Atom {
                mu: crate::stl::Affine {
                    coefs: vec![Rat::zero(); self.n()],
                    constant: Rat::one(),
                },
                strict: false,
            },
            1 => cores.pop().unwrap_or(Core::True),
            _ => Core::And(cores),
        };
        let mut p = self.clone();
        p.leader = Spec {
            text: if texts.is_empty() {
                "true".into()
            } else {
                texts.join(" & ")
            },
            // the written formula is for display only; the engines read `core`/`nnf`
            formula: self.leader.formula.clone(),
            nnf: stl::nnf(&core),
            core,
        };
        p
    }
}

/// The operands of the written formula's left-nested chain of `&`, as written; an operand
/// naming a region written before in the chain is left out, as the resolver does.
fn written_conjuncts(f: &Formula, text: &str) -> Vec<String> {
    let mut rights = Vec::new();
    let mut at = f;
    while let Kind::And(a, b) = &at.kind {
        rights.push(&**b);
        at = a;
    }
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for g in std::iter::once(at).chain(rights.into_iter().rev()) {
        if matches!(g.kind, Kind::Region(_)) && !seen.insert(stl::print(g)) {
            continue;
        }
        let s = text
            .get(g.span.start..g.span.end)
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|| stl::print(g));
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny(spec: &str) -> Problem {
        let text = format!(
            r#"
name = "t"
horizon = 3
[system]
state = ["x"]
leader_inputs = ["u"]
A = [[1]]
B_leader = [[1]]
initial = [0]
[bounds]
leader = {{ u = [-1, 1] }}
[regions]
Hi = "x >= 2"
[leader]
spec = "{spec}"
"#
        );
        Problem::from_toml("t.toml", &text).unwrap()
    }

    #[test]
    fn conjuncts_as_written() {
        let p = tiny("F[0,3] Hi & G[0,3] x <= 1 & (x >= -5 | x <= 5)");
        let c = p.leader_conjuncts();
        let texts: Vec<&str> = c.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(texts, ["F[0,3] Hi", "G[0,3] x <= 1", "(x >= -5 | x <= 5)"]);
        let one = tiny("G[0,3] x <= 1");
        assert_eq!(one.leader_conjuncts().len(), 1);
    }

    #[test]
    fn cut_down_and_windowed() {
        let p = tiny("F[0,3] Hi & G[0,3] x <= 1");
        let q = p.with_leader_conjuncts(&[1], None);
        assert_eq!(q.leader.core, p.leader_conjuncts()[1].1);
        let w = Window {
            conjunct: 1,
            interval: Interval { a: 1, b: 2 },
        };
        let r = p.with_leader_conjuncts(&[0, 1], Some(w));
        let Core::And(v) = &r.leader.core else {
            panic!("a conjunction")
        };
        assert!(matches!(&v[1], Core::Always(iv, _) if *iv == Interval { a: 1, b: 2 }));
        // no conjunct: a spec that always holds, with the finite robustness 1 (a
        // constant atom `1 >= 0`), not `true` (robustness +inf, which no engine optimizes)
        let empty = p.with_leader_conjuncts(&[], None).leader.core;
        let Core::Atom { mu, strict: false } = &empty else {
            panic!("a constant atom, got {empty:?}")
        };
        assert!(mu.coefs.iter().all(Zero::is_zero));
        assert_eq!(mu.constant, Rat::one());
    }
}
