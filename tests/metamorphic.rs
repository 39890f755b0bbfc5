//! Metamorphic tests (issue #8, item 4): rewrites of a random small problem
//! (`common::random`) that must not change the answer.
//!
//! | rewrite | what must stay | why |
//! |---|---|---|
//! | rename every variable | verdicts, exact worst case, qe optimum | names carry no meaning |
//! | permute the state order (2-D) | the same | `P A Pᵀ`, `P B`, `P x₀` is the same system |
//! | `φ ∧ ψ` ↔ `ψ ∧ φ`, `φ ∨ ψ` ↔ `ψ ∨ φ` | the same | min / max commute |
//! | `φ` → `φ ∧ (φ ∨ ψ)`, `φ` → `¬¬φ` | the same | absorption: `min(a, max(a, b)) = a` |
//! | `φF` → `φF ∧ G[0,N] x ∈ X` | the same | true on every admissible play: SR(uL) unchanged |
//! | every atom of `φL` scaled by `k > 0` | verdicts; worst case × k | robustness is positively homogeneous |
//! | `OP[a,b] ψ` → `G[1,1] OP[a−1,b−1] ψ` (a ≥ 1) | the same | a one-step shift of the time origin |
//! | a trace shifted by one step | `ρ(φ, τ, 1) = ρ(φ, τ[1..], 0)` | the semantics is time-invariant |
//!
//! Case count from `PROPTEST_CASES` (default 24).

mod common;

use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use common::random::{self, Gen};
use stackstl::cegis::Kind;
use stackstl::dynamics::Sequence;
use stackstl::game::{CheckOptions, Checker, FollowerModel, Verdict};
use stackstl::problem::Problem;
use stackstl::qe::Qe;
use stackstl::rational::{format_rational, parse_rational, Rat};
use stackstl::stl;

const LIMIT: Duration = Duration::from_secs(10);

/// Rewrites every identifier token `from[i]` to `to[i]`.
fn rename(text: &str, from: &[&str], to: &[&str]) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        let w = from
            .iter()
            .position(|f| f == word)
            .map_or(word.as_str(), |i| to[i]);
        out.push_str(w);
        word.clear();
    };
    for ch in text.chars() {
        if ch.is_ascii_alphanumeric() || ch == '_' {
            if word.is_empty() && ch.is_ascii_digit() {
                out.push(ch);
                continue;
            }
            word.push(ch);
        } else {
            flush(&mut word, &mut out);
            out.push(ch);
        }
    }
    flush(&mut word, &mut out);
    out
}

/// Scales every atom `LHS OP K` of a generated formula by `k`: `k*(LHS) OP k*(K)`.
fn scale_atoms(text: &str, k: &str) -> String {
    // atoms contain no brackets, parentheses, `&`, `|` or `!`: split on those
    let mut out = String::new();
    let mut cur = String::new();
    let emit = |cur: &mut String, out: &mut String| {
        let ops = [">=", "<=", ">", "<"];
        let found = ops.iter().find_map(|op| cur.find(op).map(|i| (i, *op)));
        match found {
            Some((i, op)) if !cur.trim().is_empty() => {
                let (lhs, rhs) = (&cur[..i], &cur[i + op.len()..]);
                let lead = &lhs[..lhs.len() - lhs.trim_start().len()];
                out.push_str(&format!(
                    "{lead}{k}*({}) {op} {k}*({})",
                    lhs.trim(),
                    rhs.trim()
                ));
            }
            _ => out.push_str(cur),
        }
        cur.clear();
    };
    let mut in_interval = false;
    for ch in text.chars() {
        match ch {
            '[' => {
                emit(&mut cur, &mut out);
                in_interval = true;
                out.push(ch);
            }
            ']' => {
                in_interval = false;
                out.push(ch);
            }
            _ if in_interval => out.push(ch),
            '(' | ')' | '&' | '|' | '!' => {
                emit(&mut cur, &mut out);
                out.push(ch);
            }
            _ => cur.push(ch),
        }
    }
    emit(&mut cur, &mut out);
    out
}

/// `OP[a,b] (ψ)` with a ≥ 1 → `G[1,1] (OP[a−1,b−1] (ψ))`.
fn shift(text: &str) -> Option<String> {
    let op = text.chars().next()?;
    if !matches!(op, 'F' | 'G') || !text.starts_with(&format!("{op}[")) {
        return None;
    }
    let close = text.find(']')?;
    let (a, b) = text[2..close].split_once(',')?;
    let (a, b): (usize, usize) = (a.parse().ok()?, b.parse().ok()?);
    if a == 0 {
        return None;
    }
    Some(format!(
        "G[1,1] ({op}[{},{}]{})",
        a - 1,
        b - 1,
        &text[close + 1..]
    ))
}

/// One rewrite: the two problems to compare and the factor on the leader's margins.
struct Pair {
    name: &'static str,
    a: random::Spec,
    b: random::Spec,
    factor: Rat,
}

fn pairs(s: &random::Spec, extra: &[u8]) -> Vec<Pair> {
    let one = Rat::from_integer(1.into());
    let mut g = Gen::new(extra);
    let psi = random::formula(&mut g, &s.state, s.horizon, 1);
    let mut out = Vec::new();
    let with = |f: &dyn Fn(&mut random::Spec)| {
        let mut t = s.clone();
        f(&mut t);
        t
    };
    // rename
    let from = ["x", "y"];
    let to = ["pos", "speed_2"];
    out.push(Pair {
        name: "rename",
        a: s.clone(),
        b: with(&|t| {
            t.state = t.state.iter().map(|v| rename(v, &from, &to)).collect();
            t.leader = rename(&t.leader, &from, &to);
            t.follower = rename(&t.follower, &from, &to);
        }),
        factor: one.clone(),
    });
    // permute the states
    if s.state.len() == 2 {
        out.push(Pair {
            name: "permute states",
            a: s.clone(),
            b: with(&|t| {
                t.state.swap(0, 1);
                t.a = vec![
                    vec![s.a[1][1].clone(), s.a[1][0].clone()],
                    vec![s.a[0][1].clone(), s.a[0][0].clone()],
                ];
                t.b_leader.swap(0, 1);
                t.b_follower.swap(0, 1);
                t.initial.swap(0, 1);
            }),
            factor: one.clone(),
        });
    }
    // commute ∧ and ∨
    for op in ["&", "|"] {
        out.push(Pair {
            name: if op == "&" {
                "commute and"
            } else {
                "commute or"
            },
            a: with(&|t| t.leader = format!("({}) {op} ({psi})", s.leader)),
            b: with(&|t| t.leader = format!("({psi}) {op} ({})", s.leader)),
            factor: one.clone(),
        });
    }
    // absorption, double negation
    out.push(Pair {
        name: "absorption",
        a: s.clone(),
        b: with(&|t| t.leader = format!("({0}) & (({0}) | ({psi}))", s.leader)),
        factor: one.clone(),
    });
    out.push(Pair {
        name: "double negation",
        a: s.clone(),
        b: with(&|t| t.leader = format!("!(!({}))", s.leader)),
        factor: one.clone(),
    });
    // the follower's spec with a conjunct true on every admissible play
    let in_x = s
        .state
        .iter()
        .map(|v| format!("{v} >= -4 & {v} <= 4"))
        .collect::<Vec<_>>()
        .join(" & ");
    out.push(Pair {
        name: "follower tautology",
        a: s.clone(),
        b: with(&|t| t.follower = format!("({}) & G[0,{}] ({in_x})", s.follower, s.horizon)),
        factor: one.clone(),
    });
    // scaling the leader's atoms
    let k = ["2", "1/3", "5/2"][extra.first().copied().unwrap_or(0) as usize % 3];
    out.push(Pair {
        name: "scale leader atoms",
        a: s.clone(),
        b: with(&|t| t.leader = scale_atoms(&s.leader, k)),
        factor: parse_rational(k).unwrap(),
    });
    // shifting the time origin
    if let Some(sh) = shift(&s.leader) {
        out.push(Pair {
            name: "time shift",
            a: s.clone(),
            b: with(&|t| t.leader = sh.clone()),
            factor: one.clone(),
        });
    }
    out
}

/// The checker's answers on grid plans, and the qe engine's proven optima, agree.
fn same(pair: &Pair, picks: &[usize]) -> Result<bool, String> {
    let (ta, tb) = (pair.a.toml(), pair.b.toml());
    let (pa, pb) = match (
        Problem::from_toml("a.toml", &ta),
        Problem::from_toml("b.toml", &tb),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(_), Err(_)) => return Ok(false),
        // the loader's "mentions no state variable" is syntactic on purpose (`y - y >= 0`
        // is refused, its absorbed form that mentions ψ's variables is not)
        (Ok(_), Err(e)) | (Err(e), Ok(_))
            if e.to_string().contains("mentions no state variable") =>
        {
            return Ok(false);
        }
        (Ok(_), Err(e)) | (Err(e), Ok(_)) => {
            return Err(format!("only one of the two loads: {e}"));
        }
    };
    let n = pa.horizon;
    let lo = pa.leader_set.lower[0].clone().unwrap();
    let hi = pa.leader_set.upper[0].clone().unwrap();
    let values: Vec<Rat> = (0..=2)
        .map(|i| &lo + (&hi - &lo) * Rat::new(i.into(), 2.into()))
        .collect();
    let (ca, cb) = (Checker::new(&pa), Checker::new(&pb));
    let k = &pair.factor;
    for &pick in picks {
        let plan: Sequence = (0..n)
            .map(|t| vec![values[(pick / 3usize.pow(t as u32)) % 3].clone()])
            .collect();
        for model in [FollowerModel::Rational, FollowerModel::Adversarial] {
            let opts = CheckOptions {
                follower: model,
                timeout: Some(LIMIT),
                ..CheckOptions::default()
            };
            let ra = ca.check(&plan, &opts).map_err(|e| e.to_string())?;
            let rb = cb.check(&plan, &opts).map_err(|e| e.to_string())?;
            if ra.verdict == Verdict::Unknown || rb.verdict == Verdict::Unknown {
                continue;
            }
            let wa = ra
                .worst_case
                .as_ref()
                .map(|w| (&w.leader_robustness * k, w.attained));
            let wb = rb
                .worst_case
                .as_ref()
                .map(|w| (w.leader_robustness.clone(), w.attained));
            if ra.verdict != rb.verdict || wa != wb {
                return Err(format!(
                    "plan {:?} ({model:?}): {} {:?} vs {} {:?}",
                    plan.iter()
                        .map(|u| format_rational(&u[0]))
                        .collect::<Vec<_>>(),
                    ra.verdict.as_str(),
                    wa.map(|w| format_rational(&w.0)),
                    rb.verdict.as_str(),
                    wb.map(|w| format_rational(&w.0))
                ));
            }
        }
    }
    for kind in [Kind::Cooperative, Kind::Antagonistic, Kind::Adversarial] {
        let qa = Qe::new(&pa).with_timeout(Some(LIMIT)).run(kind);
        let qb = Qe::new(&pb).with_timeout(Some(LIMIT)).run(kind);
        let proven = |q: &stackstl::qe::QeOutcome| match (&q.stop, &q.lo, &q.hi) {
            (stackstl::qe::Stop::NoPlan, _, _) => Some(None),
            (stackstl::qe::Stop::Converged, Some(l), Some(h)) if l == h => Some(Some(l.clone())),
            _ => None,
        };
        if let (Some(a), Some(b)) = (proven(&qa), proven(&qb)) {
            if a.map(|m| m * k) != b {
                return Err(format!("qe {}: proven optima differ", kind.as_str()));
            }
        }
    }
    Ok(true)
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

#[test]
fn rewrites_keep_the_answer() {
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 100,
        ..Config::default()
    });
    let counts = std::cell::RefCell::new(std::collections::BTreeMap::<&str, usize>::new());
    let strategy = (
        proptest::collection::vec(any::<u8>(), 0..48),
        proptest::collection::vec(any::<u8>(), 0..16),
        proptest::collection::vec(0usize..27, 2),
    );
    let result = runner.run(&strategy, |(bytes, extra, picks)| {
        let s = random::problem(&bytes);
        for pair in pairs(&s, &extra) {
            match same(&pair, &picks) {
                Ok(true) => *counts.borrow_mut().entry(pair.name).or_default() += 1,
                Ok(false) => {}
                Err(e) => {
                    return Err(TestCaseError::fail(format!(
                        "{}: {e}\n--- a ---\n{}--- b ---\n{}",
                        pair.name,
                        pair.a.toml(),
                        pair.b.toml()
                    )))
                }
            }
        }
        Ok(())
    });
    eprintln!(
        "metamorphic: pairs compared per rewrite {:?}",
        counts.borrow()
    );
    if let Err(e) = result {
        panic!("a rewrite changed the answer (minimized):\n{e}");
    }
}

#[test]
fn shifted_traces_keep_robustness() {
    let mut runner = TestRunner::new(Config {
        cases: cases() * 20,
        failure_persistence: None,
        ..Config::default()
    });
    let p = Problem::from_toml(
        "chase_2d.toml",
        &std::fs::read_to_string("problems/small/chase_2d.toml").unwrap(),
    )
    .unwrap();
    let vars = vec!["x".to_string(), "y".to_string()];
    let strategy = (
        proptest::collection::vec(any::<u8>(), 0..32),
        proptest::collection::vec((-8i64..8, -8i64..8), 6),
    );
    runner
        .run(&strategy, |(bytes, pts)| {
            let text = random::formula(&mut Gen::new(&bytes), &vars, 4, 0);
            let Ok(f) = p.formula(&text) else {
                return Ok(());
            };
            let trace: Vec<Vec<Rat>> = pts
                .iter()
                .map(|(a, b)| {
                    vec![
                        Rat::new((*a).into(), 2.into()),
                        Rat::from_integer((*b).into()),
                    ]
                })
                .collect();
            let at1 = stl::robustness(&f, &trace, 1).unwrap();
            let shifted = stl::robustness(&f, &trace[1..], 0).unwrap();
            prop_assert_eq!(at1, shifted, "{}", text);
            prop_assert_eq!(
                stl::satisfied(&f, &trace, 1).unwrap(),
                stl::satisfied(&f, &trace[1..], 0).unwrap()
            );
            Ok(())
        })
        .unwrap();
}
