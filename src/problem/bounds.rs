//! `[bounds]` → the linear sets: per-variable ends, finite for inputs, and the extra
//! constraints, each a conjunction of linear inequalities; a set must not be empty.

use std::collections::BTreeMap;
use std::ops::Range;

use toml::Spanned;

use super::context::{Ctx, PResult};
use super::raw::{RawNum, SVec};
use super::{LinearConstraint, LinearSet, ProblemErrorKind};
use crate::rational::{format_rational, Rat};
use crate::stl::{self, Core, Scope};

/// A box's lower and upper ends, per variable (`None`: no end).
type Ends = (Vec<Option<Rat>>, Vec<Option<Rat>>);

impl Ctx<'_> {
    /// The set of `what` (`"state"`, `"leader"`, `"follower"`) over `names`: the ends of
    /// the `bounds` table (all finite when `need_finite`; `table_span` locates a missing
    /// one), then the `constraints`; an empty set is an error.
    pub(super) fn set(
        &self,
        names: &[String],
        bounds: &BTreeMap<String, SVec>,
        constraints: &[Spanned<String>],
        what: &str,
        table_span: Range<usize>,
        need_finite: bool,
    ) -> PResult<LinearSet> {
        let (lower, upper) = self.ends(names, bounds, what, table_span, need_finite)?;
        let cons = self.constraints(names, constraints)?;
        let set = LinearSet {
            names: names.to_vec(),
            lower,
            upper,
            constraints: cons,
        };
        if !constraints.is_empty() && set.is_empty() {
            let first = constraints[0].span();
            let last = constraints[constraints.len() - 1].span();
            return Err(self.err(
                ProblemErrorKind::Bounds(format!(
                    "the {what} set {} is empty: no point satisfies its bounds and constraints",
                    match what {
                        "leader" => "U_L",
                        "follower" => "U_F",
                        _ => "X",
                    }
                )),
                first.start..last.end,
                Some(format!(
                    "a {what} set must contain a point (check the signs of the constraints)"
                )),
            ));
        }
        Ok(set)
    }

    /// The ends of the bounds table per variable of `names`; `"-inf"` / `"inf"` stand for
    /// a missing end unless `need_finite`, and then every variable needs both ends.
    fn ends(
        &self,
        names: &[String],
        bounds: &BTreeMap<String, SVec>,
        what: &str,
        table_span: Range<usize>,
        need_finite: bool,
    ) -> PResult<Ends> {
        let mut lower = vec![None; names.len()];
        let mut upper = vec![None; names.len()];
        for (name, v) in bounds {
            let Some(i) = names.iter().position(|n| n == name) else {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "bounds for `{name}`, which is not a {what} variable"
                    )),
                    v.span(),
                    Some(format!("{what} variables: {}", names.join(", "))),
                ));
            };
            if v.get_ref().len() != 2 {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "bounds of `{name}` have {} entries, expected [lower, upper]",
                        v.get_ref().len()
                    )),
                    v.span(),
                    None,
                ));
            }
            let end = |k: usize, inf: &str| -> PResult<Option<Rat>> {
                let n = &v.get_ref()[k];
                if let RawNum::Str(s) = n.get_ref() {
                    if s.trim() == inf && !need_finite {
                        return Ok(None);
                    }
                }
                self.num(n).map(Some)
            };
            let lo = end(0, "-inf")?;
            let hi = end(1, "inf")?;
            if let (Some(l), Some(h)) = (&lo, &hi) {
                if l > h {
                    return Err(self.err(
                        ProblemErrorKind::Bounds(format!(
                            "the bounds of `{name}` are empty: lower {} exceeds upper {}",
                            format_rational(l),
                            format_rational(h)
                        )),
                        v.span(),
                        Some("write [lower, upper] with lower <= upper".into()),
                    ));
                }
            }
            lower[i] = lo;
            upper[i] = hi;
        }
        if need_finite {
            if let Some(i) = (0..names.len()).find(|&i| lower[i].is_none()) {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "the {what} input `{}` has no bounds",
                        names[i]
                    )),
                    table_span,
                    Some(format!(
                        "every input needs finite bounds, e.g. {} = [-1, 1] under [bounds] {what}",
                        names[i]
                    )),
                ));
            }
        }
        Ok((lower, upper))
    }

    /// The extra inequalities over `names`, each written as a conjunction of atoms.
    fn constraints(
        &self,
        names: &[String],
        constraints: &[Spanned<String>],
    ) -> PResult<Vec<LinearConstraint>> {
        let scope = Scope {
            vars: names.to_vec(),
            regions: BTreeMap::new(),
        };
        let mut cons = Vec::new();
        for s in constraints {
            let f = self.parse_formula(s, &|n| names.iter().any(|v| v == n))?;
            let core = stl::resolve(&f, &scope).map_err(|e| {
                self.formula_err(
                    s,
                    ProblemErrorKind::Resolve(e.kind.to_string()),
                    e.span,
                    None,
                )
            })?;
            let mut atoms = Vec::new();
            if !flatten_atoms(&core, &mut atoms) {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "`{}` is not a conjunction of linear inequalities",
                        s.get_ref()
                    )),
                    s.span(),
                    Some("write constraints such as \"x + y <= 10\"".into()),
                ));
            }
            for (mu, strict) in atoms {
                cons.push(LinearConstraint {
                    coefs: mu.coefs,
                    constant: mu.constant,
                    strict,
                    text: s.get_ref().clone(),
                });
            }
        }
        Ok(cons)
    }
}

fn flatten_atoms(c: &Core, out: &mut Vec<(stl::Affine, bool)>) -> bool {
    match c {
        Core::Atom { mu, strict } => {
            out.push((mu.clone(), *strict));
            true
        }
        Core::And(fs) => fs.iter().all(|f| flatten_atoms(f, out)),
        Core::Shared(s) => flatten_atoms(s.core(), out),
        Core::True => true,
        _ => false,
    }
}
