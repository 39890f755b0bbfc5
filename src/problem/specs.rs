//! Regions and specs: parsed, resolved against the problem's names (regions inlined; an
//! unknown name or a cycle located in the text it is written in), checked against the
//! horizon; the leader spec must depend on the state.

use std::collections::BTreeMap;
use std::ops::Range;

use toml::Spanned;

use super::context::{Ctx, PResult};
use super::{ProblemErrorKind, Spec};
use crate::stl::{self, Core, Formula, Scope};

impl Ctx<'_> {
    /// The named regions as written (`sources`), parsed; a region's name must differ from
    /// the keywords and from every name in `seen`.
    pub(super) fn regions(
        &self,
        sources: &BTreeMap<String, Spanned<String>>,
        seen: &BTreeMap<String, Range<usize>>,
    ) -> PResult<BTreeMap<String, Formula>> {
        let mut regions = BTreeMap::new();
        for (name, text) in sources {
            if seen.contains_key(name) || stl::is_reserved(name) {
                return Err(self.err(
                    ProblemErrorKind::Name(format!(
                        "region name `{name}` clashes with a variable name or keyword"
                    )),
                    text.span(),
                    None,
                ));
            }
            let declared = |n: &str| seen.contains_key(n) || sources.contains_key(n);
            regions.insert(name.clone(), self.parse_formula(text, &declared)?);
        }
        Ok(regions)
    }

    /// `f`, written as `s`, resolved in `scope`; an error inside a region points into
    /// that region's text in `sources`.
    pub(super) fn resolve(
        &self,
        sources: &BTreeMap<String, Spanned<String>>,
        scope: &Scope,
        s: &Spanned<String>,
        f: &Formula,
    ) -> PResult<Core> {
        stl::resolve(f, scope).map_err(|e| {
            let (src, help) = match &e.region {
                Some(r) => (&sources[r], Some(format!("in region `{r}`"))),
                None => (s, None),
            };
            self.formula_err(
                src,
                ProblemErrorKind::Resolve(e.kind.to_string()),
                e.span,
                help,
            )
        })
    }

    /// The spec of `who` (`"leader"` or `"follower"`), written as `s`: parsed, resolved
    /// in `scope`, looking no further ahead than `horizon`; the leader's must depend on
    /// the state.
    pub(super) fn spec(
        &self,
        sources: &BTreeMap<String, Spanned<String>>,
        scope: &Scope,
        horizon: usize,
        s: &Spanned<String>,
        who: &str,
    ) -> PResult<Spec> {
        let declared = |n: &str| scope.vars.iter().any(|v| v == n) || scope.regions.contains_key(n);
        let formula = self.parse_formula(s, &declared)?;
        let core = self.resolve(sources, scope, s, &formula)?;
        if core.horizon() > horizon {
            return Err(self.err(
                ProblemErrorKind::Horizon(format!(
                    "the {who} spec looks {} steps ahead, but the horizon is {horizon}",
                    core.horizon()
                )),
                s.span(),
                Some(format!(
                    "expected horizon >= {} (or shorter time windows)",
                    core.horizon()
                )),
            ));
        }
        let nnf = stl::nnf(&core);
        if who == "leader" && nnf.is_constant() {
            return Err(self.err(
                ProblemErrorKind::Invalid(format!(
                    "the leader spec is equivalent to `{}`: it constrains nothing a plan could change",
                    if matches!(nnf.core(), Core::True) { "true" } else { "false" }
                )),
                s.span(),
                Some("write a leader spec that mentions the state, e.g. \"F[0,5] x >= 1\"".into()),
            ));
        }
        if who == "leader" && !nnf.core().mentions_state() {
            return Err(self.err(
                ProblemErrorKind::Invalid(
                    "the leader spec mentions no state variable: its truth and robustness are constants that no plan could change".into(),
                ),
                s.span(),
                Some("write a leader spec that mentions the state, e.g. \"F[0,5] x >= 1\"".into()),
            ));
        }
        Ok(Spec {
            text: s.get_ref().clone(),
            formula,
            core,
            nnf,
        })
    }
}
