//! Validation, step by step: problem-file text → [`Problem`] (the horizon, the system's
//! names and shapes, the bounds, the regions and specs, the fallback, the cost).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use num_traits::Zero;
use sha2::{Digest, Sha256};
use toml::Spanned;

use super::context::{Ctx, PResult};
use super::raw::{RawCost, RawFollower, RawProblem, RawSystem};
use super::{
    Cost, FallbackAdmissibility, LinearSet, Norm, Problem, ProblemError, ProblemErrorKind, Source,
    MAX_HORIZON,
};
use crate::diag::Location;
use crate::rational::Rat;
use crate::stl::Scope;

/// The system's names and matrices, their shapes checked.
struct System {
    /// Every variable name, where it is written (a region may not reuse one).
    seen: BTreeMap<String, Range<usize>>,
    state: Vec<String>,
    leader_inputs: Vec<String>,
    follower_inputs: Vec<String>,
    a: DMatrix<Rat>,
    b_leader: DMatrix<Rat>,
    b_follower: DMatrix<Rat>,
    c: DVector<Rat>,
    initial: DVector<Rat>,
}

impl Problem {
    /// Reads and validates a problem file.
    pub fn load(path: &Path) -> Result<Problem, ProblemError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ProblemError {
            kind: ProblemErrorKind::Io(e.to_string()),
            at: Location::file_only(&name),
            help: None,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ProblemError {
            kind: ProblemErrorKind::Io(format!("the file is not UTF-8 text ({e})")),
            at: Location::file_only(&name),
            help: None,
        })?;
        Problem::from_toml(&name, &text)
    }

    /// Validates problem-file text; `file` names it in errors.
    pub fn from_toml(file: &str, text: &str) -> Result<Problem, ProblemError> {
        let cx = Ctx {
            file,
            text,
            warnings: Default::default(),
        };
        let raw: RawProblem = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            cx.err(
                ProblemErrorKind::Toml(e.message().trim().to_string()),
                span,
                Some("see README \"Problem files\" for the expected keys".into()),
            )
        })?;
        let sha256 = {
            let mut h = Sha256::new();
            h.update(text.as_bytes());
            h.finalize().iter().map(|b| format!("{b:02x}")).collect()
        };

        let horizon = cx.horizon(&raw.horizon)?;
        let system = cx.system(&raw.system)?;
        if !raw.follower.is_written() && !system.follower_inputs.is_empty() {
            return Err(cx.err(
                ProblemErrorKind::Invalid(
                    "a problem with follower inputs needs a [follower] table".into(),
                ),
                raw.system.follower_inputs.span(),
                Some("add [follower] with its spec (and fallback), or leave follower_inputs out for plain synthesis".into()),
            ));
        }
        let (state_set, leader_set, follower_set) = cx.bounds(&raw, &system)?;

        // Regions, then specs
        let regions = cx.regions(&raw.regions, &system.seen)?;
        let scope = Scope {
            vars: system.state.clone(),
            regions: regions.clone(),
        };
        for (name, f) in &regions {
            cx.resolve(&raw.regions, &scope, &raw.regions[name], f)?;
        }
        let leader = cx.spec(&raw.regions, &scope, horizon, &raw.leader.spec, "leader")?;
        let follower = cx.spec(
            &raw.regions,
            &scope,
            horizon,
            &raw.follower.spec,
            "follower",
        )?;

        let fallback = cx.fallback(
            &raw.follower,
            horizon,
            &system.follower_inputs,
            &follower_set,
        )?;
        let fallback_admissibility = cx.fallback_admissibility(&raw.follower)?;
        let cost = cx.cost(raw.cost.as_ref())?;

        Ok(Problem {
            name: raw.name.get_ref().clone(),
            description: raw.description.clone(),
            horizon,
            state: system.state,
            leader_inputs: system.leader_inputs,
            follower_inputs: system.follower_inputs,
            a: system.a,
            b_leader: system.b_leader,
            b_follower: system.b_follower,
            c: system.c,
            initial: system.initial,
            state_set,
            leader_set,
            follower_set,
            regions,
            region_texts: raw
                .regions
                .iter()
                .map(|(n, t)| (n.clone(), t.get_ref().clone()))
                .collect(),
            leader,
            follower,
            fallback,
            fallback_admissibility,
            cost,
            source: Source {
                path: file.to_string(),
                sha256,
            },
            warnings: cx.warnings.into_inner(),
        })
    }
}

impl Ctx<'_> {
    /// The horizon, in `1..=MAX_HORIZON`.
    fn horizon(&self, horizon: &Spanned<i64>) -> PResult<usize> {
        let h = *horizon.get_ref();
        if h < 1 || h as u64 > MAX_HORIZON as u64 {
            return Err(self.err(
                ProblemErrorKind::Horizon(format!("horizon {h} is out of range")),
                horizon.span(),
                Some(format!("expected 1 <= horizon <= {MAX_HORIZON}")),
            ));
        }
        Ok(h as usize)
    }

    /// `[system]`: the names (unique, not keywords; `seen` collects them) and the
    /// matrices and vectors, of the shapes the names give.
    fn system(&self, sys: &RawSystem) -> PResult<System> {
        let mut seen = BTreeMap::new();
        let state = self.names(&sys.state, &mut seen)?;
        let leader_inputs = self.names(&sys.leader_inputs, &mut seen)?;
        let follower_inputs = self.names(&sys.follower_inputs, &mut seen)?;
        if state.is_empty() {
            return Err(self.err(
                ProblemErrorKind::Shape("the state has no variables".into()),
                sys.state.span(),
                Some("expected e.g. state = [\"x\", \"v\"]".into()),
            ));
        }
        let (n, ml, mf) = (state.len(), leader_inputs.len(), follower_inputs.len());
        let a = self.matrix(&sys.A, n, n, "A")?;
        let b_leader = self.matrix(&sys.B_leader, n, ml, "B_leader")?;
        let b_follower = match &sys.B_follower {
            Some(m) => self.matrix(m, n, mf, "B_follower")?,
            None if mf == 0 => DMatrix::from_element(n, 0, Rat::zero()),
            None => {
                return Err(self.err(
                    ProblemErrorKind::Shape("B_follower is missing".into()),
                    sys.follower_inputs.span(),
                    Some("a problem with follower inputs needs [system] B_follower".into()),
                ))
            }
        };
        let c = match &sys.c {
            Some(v) => DVector::from_vec(self.vector(v, n, "c")?),
            None => DVector::from_element(n, Rat::zero()),
        };
        let initial = DVector::from_vec(self.vector(&sys.initial, n, "initial")?);
        Ok(System {
            seen,
            state,
            leader_inputs,
            follower_inputs,
            a,
            b_leader,
            b_follower,
            c,
            initial,
        })
    }

    /// Where table `name` is first written (`[name]`, `[name.…]` or a `name = …` key):
    /// the word's span, for errors about the table as a whole.
    fn table_span(&self, name: &str) -> Range<usize> {
        let mut at = 0;
        for line in self.text.split_inclusive('\n') {
            let body = line.trim_start();
            let lead = line.len() - body.len();
            let word = body
                .strip_prefix('[')
                .map_or((0, body), |b| (1, b.trim_start()));
            if word.1.starts_with(name)
                && !word.1[name.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_')
            {
                let start = at + lead + word.0 + (body.len() - word.0 - word.1.len());
                return start..start + name.len();
            }
            at += line.len();
        }
        0..0
    }

    /// `[bounds]`: the sets X, U_L and U_F; the initial state must lie in X.
    fn bounds(
        &self,
        raw: &RawProblem,
        system: &System,
    ) -> PResult<(LinearSet, LinearSet, LinearSet)> {
        let b = &raw.bounds;
        let bspan = self.table_span("bounds");
        let state_set = self.set(
            &system.state,
            &b.state,
            &b.state_constraints,
            "state",
            bspan.clone(),
            false,
        )?;
        let leader_set = self.set(
            &system.leader_inputs,
            &b.leader,
            &b.leader_constraints,
            "leader",
            bspan.clone(),
            true,
        )?;
        let follower_set = self.set(
            &system.follower_inputs,
            &b.follower,
            &b.follower_constraints,
            "follower",
            bspan.clone(),
            true,
        )?;
        if let Some(v) = state_set.violation(system.initial.as_slice()) {
            return Err(self.err(
                ProblemErrorKind::Invalid(format!(
                    "the initial state is outside the state bounds: {v}"
                )),
                raw.system.initial.span(),
                None,
            ));
        }
        Ok((state_set, leader_set, follower_set))
    }

    /// `[follower] fallback_admissibility`: `"always"` (the default) or `"when-played"`.
    fn fallback_admissibility(&self, follower: &RawFollower) -> PResult<FallbackAdmissibility> {
        let Some(v) = &follower.fallback_admissibility else {
            return Ok(FallbackAdmissibility::default());
        };
        match v.get_ref().as_str() {
            "always" => Ok(FallbackAdmissibility::Always),
            "when-played" => Ok(FallbackAdmissibility::WhenPlayed),
            other => Err(self.err(
                ProblemErrorKind::Fallback(format!(
                    "unknown fallback_admissibility `{other}` (expected `always` or `when-played`)"
                )),
                v.span(),
                Some(
                    "`always`: every plan keeps the fallback play in X; `when-played`: only a plan \
                     under which the follower cannot succeed (the fallback is played) must"
                        .into(),
                ),
            )),
        }
    }

    /// The follower's fallback play (zero by default): `horizon` steps of
    /// `follower_inputs`, each in `follower_set`.
    fn fallback(
        &self,
        follower: &RawFollower,
        horizon: usize,
        follower_inputs: &[String],
        follower_set: &LinearSet,
    ) -> PResult<Vec<Vec<Rat>>> {
        let mf = follower_inputs.len();
        let zero = || vec![vec![Rat::zero(); mf]; horizon];
        let fallback = match &follower.fallback {
            None => zero(),
            Some(fb) => match fb.get_ref() {
                toml::Value::String(w) if w == "zero" => zero(),
                toml::Value::Array(rows) => {
                    if rows.len() != horizon {
                        return Err(self.err(
                            ProblemErrorKind::Fallback(format!(
                                "the fallback has {} steps, expected {horizon} (one per time step 0..{})",
                                rows.len(),
                                horizon - 1
                            )),
                            fb.span(),
                            None,
                        ));
                    }
                    let mut seq = Vec::new();
                    for (t, row) in rows.iter().enumerate() {
                        let cells = match row {
                            toml::Value::Array(c) if c.len() == mf => c,
                            _ => {
                                return Err(self.err(
                                    ProblemErrorKind::Fallback(format!(
                                        "fallback step {t} must be a list of {mf} numbers ({})",
                                        follower_inputs.join(", ")
                                    )),
                                    fb.span(),
                                    None,
                                ))
                            }
                        };
                        let mut v = Vec::new();
                        for c in cells {
                            v.push(self.fallback_num(c, fb.span())?);
                        }
                        seq.push(v);
                    }
                    seq
                }
                other => {
                    let shown = match other {
                        toml::Value::String(w) => w.clone(),
                        v => v.to_string(),
                    };
                    return Err(self.err(
                        ProblemErrorKind::Fallback(format!("unknown fallback `{shown}`")),
                        fb.span(),
                        Some(format!("expected \"zero\" or a list of {horizon} follower inputs, each of {mf} numbers")),
                    ));
                }
            },
        };
        for (t, u) in fallback.iter().enumerate() {
            if let Some(v) = follower_set.violation(u) {
                let span = follower.fallback.as_ref().map_or(0..0, |f| f.span());
                return Err(self.err(
                    ProblemErrorKind::Fallback(format!("fallback step {t} is outside U_F: {v}")),
                    span,
                    None,
                ));
            }
        }
        Ok(fallback)
    }

    /// `[cost]`: the effort weight and norm, the robustness weight (both weights `>= 0`).
    fn cost(&self, raw: Option<&RawCost>) -> PResult<Cost> {
        let mut cost = Cost {
            effort_weight: Rat::zero(),
            norm: Norm::L1,
            robustness_weight: Rat::from_integer(1.into()),
        };
        if let Some(rc) = raw {
            if let Some(e) = &rc.effort {
                cost.effort_weight = self.num(&e.weight)?;
                let norm = &e.norm;
                cost.norm = match norm.get_ref().as_str() {
                    "l1" => Norm::L1,
                    "linf" => Norm::Linf,
                    "l2sq" => Norm::L2sq,
                    other => {
                        return Err(self.err(
                            ProblemErrorKind::Invalid(format!("unknown effort norm `{other}`")),
                            norm.span(),
                            Some("expected \"l1\", \"linf\" or \"l2sq\"".into()),
                        ))
                    }
                };
                if cost.effort_weight < Rat::zero() {
                    return Err(self.err(
                        ProblemErrorKind::Invalid("the effort weight is negative".into()),
                        e.weight.span(),
                        Some("expected a weight >= 0".into()),
                    ));
                }
            }
            if let Some(w) = &rc.robustness_weight {
                cost.robustness_weight = self.num(w)?;
                if cost.robustness_weight < Rat::zero() {
                    return Err(self.err(
                        ProblemErrorKind::Invalid("the robustness weight is negative".into()),
                        w.span(),
                        Some("expected a weight >= 0".into()),
                    ));
                }
            }
        }
        Ok(cost)
    }
}
