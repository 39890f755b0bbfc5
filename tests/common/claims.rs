//! The contract of an `auto` certificate's claims (issue 24), shared by
//! `tests/optimality_claims.rs` and `tests/differential.rs`: its `optimal` and
//! `cost_bound` are claims over *both* kinds.
//!
//! - `optimal: true` only when every kind is decided ("no plan" proven,
//!   [`Stop::NoPlan`], or a cost bound proven) and the returned plan's cost is the least
//!   proven bound;
//! - `cost_bound` is the minimum of the kinds' proven bounds: never above a kind's proven
//!   bound or a certified plan's cost, and absent when a kind that is not proven to have
//!   no plan has no proven bound.

use stackstl::cegis::{Outcome, Stop};
use stackstl::certificate::Certificate;
use stackstl::rational::{format_rational, parse_rational, Rat};

/// The cost of a kind's certified plan.
pub fn cost_of(o: &Outcome) -> Option<Rat> {
    o.best
        .as_ref()
        .and_then(|b| b.worst_case.as_ref())
        .map(|w| w.cost.clone())
}

/// Whether a kind is decided: "no plan" proven, or a bound on its cost proven (its
/// optimum, or a lower bound that the other kind's plan may meet).
pub fn decided(o: &Outcome) -> bool {
    o.stop == Stop::NoPlan || o.proven_bound.is_some()
}

/// What the certificate claims beyond what the kinds' outcomes prove (the contract in
/// the module docs); empty when every claim is backed.
pub fn unbacked_claims(cert: &Certificate, outcomes: &[Outcome]) -> Vec<String> {
    let mut out = Vec::new();
    let cost = cert
        .worst_case
        .as_ref()
        .filter(|_| cert.certified == Some(true))
        .and_then(|w| parse_rational(&w.cost).ok());
    if cert.optimal == Some(true) {
        for o in outcomes.iter().filter(|o| !decided(o)) {
            out.push(format!(
                "optimal: true, but the {} kind is undecided (stop {:?})",
                o.kind.as_str(),
                o.stop
            ));
        }
        match &cost {
            None => out.push("optimal: true without a certified plan".into()),
            Some(c) => {
                let least = outcomes.iter().filter_map(|o| o.proven_bound.clone()).min();
                if least.as_ref() != Some(c) {
                    out.push(format!(
                        "optimal: true at cost {}, but the least proven bound is {}",
                        format_rational(c),
                        least.as_ref().map_or("none".into(), format_rational)
                    ));
                }
                for o in outcomes {
                    if let Some(other) = cost_of(o).filter(|x| x < c) {
                        out.push(format!(
                            "optimal: true at cost {}, but the {} plan costs {}",
                            format_rational(c),
                            o.kind.as_str(),
                            format_rational(&other)
                        ));
                    }
                }
            }
        }
    }
    if let Some(b) = &cert.cost_bound {
        let Ok(b) = parse_rational(b) else {
            return vec![format!("cost_bound {b} is not a number")];
        };
        for o in outcomes {
            match (&o.proven_bound, &o.stop) {
                (Some(kb), _) if &b > kb => out.push(format!(
                    "cost_bound {} is above the {} kind's proven bound {}",
                    format_rational(&b),
                    o.kind.as_str(),
                    format_rational(kb)
                )),
                (None, s) if *s != Stop::NoPlan => out.push(format!(
                    "cost_bound {} stated, but the {} kind has no proven bound (stop {s:?})",
                    format_rational(&b),
                    o.kind.as_str()
                )),
                _ => {}
            }
            if let Some(c) = cost_of(o).filter(|c| c < &b) {
                out.push(format!(
                    "cost_bound {} is above the certified {} cost {}",
                    format_rational(&b),
                    o.kind.as_str(),
                    format_rational(&c)
                ));
            }
        }
    }
    out
}
