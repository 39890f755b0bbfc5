//! Building a [`Problem`] in Rust code, without a problem file.
//!
//! A `Problem` is only ever produced by validation (docs/CONVENTIONS.md §4), so the builder does
//! not fill the struct itself: it writes the problem file it describes (exact numbers as
//! `"p/q"` strings, formulas as text) and hands it to [`Problem::from_toml`]. Every check
//! a file gets, a built problem gets, with the same error messages (their line and
//! column point into [`ProblemBuilder::to_toml`]'s text, named `<builder:NAME>`).
//!
//! ```
//! use stackstl::problem::{Norm, ProblemBuilder};
//! use stackstl::rational::{int, rat};
//!
//! // x[t+1] = x[t] + uL[t] + uF[t]; the follower wants x[2] >= 2, the leader x[2] >= 1.
//! let p = ProblemBuilder::new("one-d", 2)
//!     .state(["x"])
//!     .leader_inputs(["uL"])
//!     .follower_inputs(["uF"])
//!     .a(vec![vec![int(1)]])
//!     .b_leader(vec![vec![int(1)]])
//!     .b_follower(vec![vec![int(1)]])
//!     .initial(vec![int(0)])
//!     .state_bound("x", int(-10), int(10))
//!     .leader_bound("uL", int(-1), int(1))
//!     .follower_bound("uF", int(-1), int(1))
//!     .region("Goal", "x >= 1")
//!     .leader_spec("F[2,2] Goal")
//!     .follower_spec("F[2,2] x >= 2")
//!     .effort(rat(1, 100), Norm::L1)
//!     .build()
//!     .unwrap();
//! assert_eq!(p.horizon, 2);
//! assert_eq!(p.state, ["x"]);
//! assert_eq!(p.source.path, "<builder:one-d>");
//! ```

use toml::{Table, Value};

use super::{Norm, Problem, ProblemError};
use crate::rational::{format_rational, Rat};

/// A problem described in code; [`build`](ProblemBuilder::build) validates it.
///
/// Required: [`state`](Self::state), [`leader_inputs`](Self::leader_inputs), `A`,
/// `B_leader`, [`initial`](Self::initial), finite bounds for every input, and both specs.
/// Everything else has the problem file's defaults (README "Problem files"): no follower
/// inputs, `c = 0`, unbounded states, fallback zero, effort weight 0 (`l1`), robustness
/// weight 1.
#[derive(Debug, Clone)]
pub struct ProblemBuilder {
    name: String,
    description: String,
    horizon: usize,
    state: Vec<String>,
    leader_inputs: Vec<String>,
    follower_inputs: Vec<String>,
    a: Vec<Vec<Rat>>,
    b_leader: Vec<Vec<Rat>>,
    b_follower: Option<Vec<Vec<Rat>>>,
    c: Option<Vec<Rat>>,
    initial: Vec<Rat>,
    state_bounds: Vec<(String, Option<Rat>, Option<Rat>)>,
    leader_bounds: Vec<(String, Rat, Rat)>,
    follower_bounds: Vec<(String, Rat, Rat)>,
    state_constraints: Vec<String>,
    leader_constraints: Vec<String>,
    follower_constraints: Vec<String>,
    regions: Vec<(String, String)>,
    leader_spec: String,
    follower_spec: String,
    fallback: Option<Vec<Vec<Rat>>>,
    fallback_admissibility: Option<super::FallbackAdmissibility>,
    effort: Option<(Rat, Norm)>,
    robustness_weight: Option<Rat>,
}

fn names<S: Into<String>>(v: impl IntoIterator<Item = S>) -> Vec<String> {
    v.into_iter().map(Into::into).collect()
}

fn num(r: &Rat) -> Value {
    Value::String(format_rational(r))
}

fn vector(v: &[Rat]) -> Value {
    Value::Array(v.iter().map(num).collect())
}

fn matrix(m: &[Vec<Rat>]) -> Value {
    Value::Array(m.iter().map(|r| vector(r)).collect())
}

fn strings(v: &[String]) -> Value {
    Value::Array(v.iter().cloned().map(Value::String).collect())
}

impl ProblemBuilder {
    /// A problem named `name` with horizon `N` (states `x[0..=N]`, inputs `u[0..N)`).
    pub fn new(name: &str, horizon: usize) -> ProblemBuilder {
        ProblemBuilder {
            name: name.to_string(),
            description: String::new(),
            horizon,
            state: Vec::new(),
            leader_inputs: Vec::new(),
            follower_inputs: Vec::new(),
            a: Vec::new(),
            b_leader: Vec::new(),
            b_follower: None,
            c: None,
            initial: Vec::new(),
            state_bounds: Vec::new(),
            leader_bounds: Vec::new(),
            follower_bounds: Vec::new(),
            state_constraints: Vec::new(),
            leader_constraints: Vec::new(),
            follower_constraints: Vec::new(),
            regions: Vec::new(),
            leader_spec: String::new(),
            follower_spec: String::new(),
            fallback: None,
            fallback_admissibility: None,
            effort: None,
            robustness_weight: None,
        }
    }
    /// Free text (default empty).
    pub fn description(mut self, text: &str) -> Self {
        self.description = text.to_string();
        self
    }
    /// State variable names, in order.
    pub fn state<S: Into<String>>(mut self, v: impl IntoIterator<Item = S>) -> Self {
        self.state = names(v);
        self
    }
    /// Leader input names.
    pub fn leader_inputs<S: Into<String>>(mut self, v: impl IntoIterator<Item = S>) -> Self {
        self.leader_inputs = names(v);
        self
    }
    /// Follower input names (default none).
    pub fn follower_inputs<S: Into<String>>(mut self, v: impl IntoIterator<Item = S>) -> Self {
        self.follower_inputs = names(v);
        self
    }
    /// `A`, one row per state variable.
    pub fn a(mut self, rows: Vec<Vec<Rat>>) -> Self {
        self.a = rows;
        self
    }
    /// `B_leader`, one row per state variable, one column per leader input.
    pub fn b_leader(mut self, rows: Vec<Vec<Rat>>) -> Self {
        self.b_leader = rows;
        self
    }
    /// `B_follower`, one row per state variable, one column per follower input.
    pub fn b_follower(mut self, rows: Vec<Vec<Rat>>) -> Self {
        self.b_follower = Some(rows);
        self
    }
    /// The affine term `c` (default zero).
    pub fn c(mut self, v: Vec<Rat>) -> Self {
        self.c = Some(v);
        self
    }
    /// `x[0]`.
    pub fn initial(mut self, v: Vec<Rat>) -> Self {
        self.initial = v;
        self
    }
    /// `lo ≤ name ≤ hi` for `t = 1..N`.
    pub fn state_bound(self, name: &str, lo: Rat, hi: Rat) -> Self {
        self.state_bound_ends(name, Some(lo), Some(hi))
    }
    /// A state bound with optional ends (`None`: unbounded on that side).
    pub fn state_bound_ends(mut self, name: &str, lo: Option<Rat>, hi: Option<Rat>) -> Self {
        self.state_bounds.push((name.to_string(), lo, hi));
        self
    }
    /// `lo ≤ name ≤ hi` for a leader input (every input needs one).
    pub fn leader_bound(mut self, name: &str, lo: Rat, hi: Rat) -> Self {
        self.leader_bounds.push((name.to_string(), lo, hi));
        self
    }
    /// `lo ≤ name ≤ hi` for a follower input (every input needs one).
    pub fn follower_bound(mut self, name: &str, lo: Rat, hi: Rat) -> Self {
        self.follower_bounds.push((name.to_string(), lo, hi));
        self
    }
    /// An extra linear inequality of `X`, e.g. `"x + y <= 8"`.
    pub fn state_constraint(mut self, atom: &str) -> Self {
        self.state_constraints.push(atom.to_string());
        self
    }
    /// An extra linear inequality of `U_L`.
    pub fn leader_constraint(mut self, atom: &str) -> Self {
        self.leader_constraints.push(atom.to_string());
        self
    }
    /// An extra linear inequality of `U_F`.
    pub fn follower_constraint(mut self, atom: &str) -> Self {
        self.follower_constraints.push(atom.to_string());
        self
    }
    /// A named sub-formula, usable by name in the specs (and drawn by `plot`).
    pub fn region(mut self, name: &str, formula: &str) -> Self {
        self.regions.push((name.to_string(), formula.to_string()));
        self
    }
    /// `φL`, in the STL syntax of README "STL syntax".
    pub fn leader_spec(mut self, formula: &str) -> Self {
        self.leader_spec = formula.to_string();
        self
    }
    /// `φF`.
    pub fn follower_spec(mut self, formula: &str) -> Self {
        self.follower_spec = formula.to_string();
        self
    }
    /// When the fallback play must be admissible (default: always).
    pub fn fallback_admissibility(mut self, when: super::FallbackAdmissibility) -> Self {
        self.fallback_admissibility = Some(when);
        self
    }
    /// The follower's fallback sequence, `N` rows of follower inputs (default zero).
    pub fn fallback(mut self, rows: Vec<Vec<Rat>>) -> Self {
        self.fallback = Some(rows);
        self
    }
    /// The effort term of the cost (default weight 0, `l1`).
    pub fn effort(mut self, weight: Rat, norm: Norm) -> Self {
        self.effort = Some((weight, norm));
        self
    }
    /// The robustness weight of the cost (default 1).
    pub fn robustness_weight(mut self, w: Rat) -> Self {
        self.robustness_weight = Some(w);
        self
    }

    /// The problem file this builder describes (what [`build`](Self::build) validates;
    /// write it to a file to use the problem from the command line).
    pub fn to_toml(&self) -> String {
        let mut root = Table::new();
        root.insert("name".into(), Value::String(self.name.clone()));
        if !self.description.is_empty() {
            root.insert(
                "description".into(),
                Value::String(self.description.clone()),
            );
        }
        root.insert(
            "horizon".into(),
            Value::Integer(i64::try_from(self.horizon).unwrap_or(i64::MAX)),
        );
        let mut sys = Table::new();
        sys.insert("state".into(), strings(&self.state));
        sys.insert("leader_inputs".into(), strings(&self.leader_inputs));
        if !self.follower_inputs.is_empty() {
            sys.insert("follower_inputs".into(), strings(&self.follower_inputs));
        }
        sys.insert("A".into(), matrix(&self.a));
        sys.insert("B_leader".into(), matrix(&self.b_leader));
        if let Some(b) = &self.b_follower {
            sys.insert("B_follower".into(), matrix(b));
        }
        if let Some(c) = &self.c {
            sys.insert("c".into(), vector(c));
        }
        sys.insert("initial".into(), vector(&self.initial));
        root.insert("system".into(), Value::Table(sys));

        let end = |r: &Option<Rat>, inf: &str| {
            r.as_ref()
                .map_or_else(|| Value::String(inf.to_string()), num)
        };
        let mut bounds = Table::new();
        let mut state = Table::new();
        for (n, lo, hi) in &self.state_bounds {
            state.insert(
                n.clone(),
                Value::Array(vec![end(lo, "-inf"), end(hi, "inf")]),
            );
        }
        let input = |v: &[(String, Rat, Rat)]| {
            let mut t = Table::new();
            for (n, lo, hi) in v {
                t.insert(n.clone(), Value::Array(vec![num(lo), num(hi)]));
            }
            Value::Table(t)
        };
        bounds.insert("state".into(), Value::Table(state));
        bounds.insert("leader".into(), input(&self.leader_bounds));
        bounds.insert("follower".into(), input(&self.follower_bounds));
        bounds.insert("state_constraints".into(), strings(&self.state_constraints));
        bounds.insert(
            "leader_constraints".into(),
            strings(&self.leader_constraints),
        );
        bounds.insert(
            "follower_constraints".into(),
            strings(&self.follower_constraints),
        );
        root.insert("bounds".into(), Value::Table(bounds));

        let mut regions = Table::new();
        for (n, f) in &self.regions {
            regions.insert(n.clone(), Value::String(f.clone()));
        }
        root.insert("regions".into(), Value::Table(regions));
        let mut leader = Table::new();
        leader.insert("spec".into(), Value::String(self.leader_spec.clone()));
        root.insert("leader".into(), Value::Table(leader));
        let mut follower = Table::new();
        follower.insert("spec".into(), Value::String(self.follower_spec.clone()));
        if let Some(fb) = &self.fallback {
            follower.insert("fallback".into(), matrix(fb));
        }
        if let Some(when) = self.fallback_admissibility {
            follower.insert(
                "fallback_admissibility".into(),
                Value::String(when.as_str().into()),
            );
        }
        root.insert("follower".into(), Value::Table(follower));
        let mut text =
            toml::to_string(&root).expect("a TOML table of strings, integers and arrays");
        // `[cost]` is written by hand, with an inline `effort` table: the loader's spanned
        // `[cost]` cannot be an implicit table (a lone `[cost.effort]` header).
        if self.effort.is_some() || self.robustness_weight.is_some() {
            text.push_str("\n[cost]\n");
            if let Some((w, norm)) = &self.effort {
                let norm = match norm {
                    Norm::L1 => "l1",
                    Norm::Linf => "linf",
                    Norm::L2sq => "l2sq",
                };
                text.push_str(&format!(
                    "effort = {{ weight = \"{}\", norm = \"{norm}\" }}\n",
                    format_rational(w)
                ));
            }
            if let Some(w) = &self.robustness_weight {
                text.push_str(&format!("robustness_weight = \"{}\"\n", format_rational(w)));
            }
        }
        text
    }

    /// Validates the problem exactly as a problem file is validated.
    pub fn build(&self) -> Result<Problem, ProblemError> {
        Problem::from_toml(&format!("<builder:{}>", self.name), &self.to_toml())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, rat};

    fn chase() -> ProblemBuilder {
        ProblemBuilder::new("chase-2d", 2)
            .state(["x", "y"])
            .leader_inputs(["uL"])
            .follower_inputs(["uF"])
            .a(vec![vec![int(1), int(0)], vec![int(0), int(1)]])
            .b_leader(vec![vec![int(1)], vec![int(0)]])
            .b_follower(vec![vec![int(0)], vec![int(1)]])
            .initial(vec![int(0), int(0)])
            .state_bound("x", int(-5), int(5))
            .state_bound("y", int(-5), int(5))
            .leader_bound("uL", int(-1), int(1))
            .follower_bound("uF", int(0), int(1))
            .leader_spec("F[2,2] (x >= 1 & y >= 1)")
            .follower_spec("F[2,2] y >= x")
    }

    #[test]
    fn built_equals_the_problem_file() {
        let built = chase().build().unwrap();
        let file = Problem::load(std::path::Path::new("problems/small/chase_2d.toml")).unwrap();
        assert_eq!(built.state, file.state);
        assert_eq!(built.a, file.a);
        assert_eq!(built.b_leader, file.b_leader);
        assert_eq!(built.b_follower, file.b_follower);
        assert_eq!(built.initial, file.initial);
        assert_eq!(built.state_set, file.state_set);
        assert_eq!(built.leader_set, file.leader_set);
        assert_eq!(built.follower_set, file.follower_set);
        assert_eq!(built.leader.core, file.leader.core);
        assert_eq!(built.follower.core, file.follower.core);
        assert_eq!(built.fallback, file.fallback);
        assert_eq!(built.cost, file.cost);
        // an effort term alone (no robustness weight) is a well-formed `[cost]`
        let e = chase().effort(rat(1, 100), Norm::Linf).build().unwrap();
        assert_eq!(e.cost.norm, Norm::Linf);
        assert_eq!(e.cost.robustness_weight, int(1));
        // building twice gives the same file, byte for byte
        assert_eq!(chase().to_toml(), chase().to_toml());
        assert_eq!(built.source.sha256, chase().build().unwrap().source.sha256);
    }

    #[test]
    fn exact_numbers_and_optional_parts() {
        let p = chase()
            .c(vec![rat(1, 3), int(0)])
            .state_bound_ends("x", None, Some(int(5)))
            .state_constraint("x + y <= 8")
            .region("Goal", "x >= 1 & y >= 1")
            .leader_spec("F[2,2] Goal")
            .fallback(vec![vec![rat(1, 2)], vec![int(0)]])
            .effort(parse("1.6e-7"), Norm::L2sq)
            .robustness_weight(int(2))
            .description("with every optional part")
            .build()
            .unwrap();
        assert_eq!(p.c[0], rat(1, 3));
        assert_eq!(p.state_set.lower[0], None);
        assert_eq!(p.state_set.constraints.len(), 1);
        assert_eq!(p.fallback[0][0], rat(1, 2));
        assert_eq!(p.cost.effort_weight, rat(16, 100_000_000));
        assert_eq!(p.cost.norm, Norm::L2sq);
        assert_eq!(p.cost.robustness_weight, int(2));
        assert!(p.regions.contains_key("Goal"));
    }

    fn parse(s: &str) -> Rat {
        crate::rational::parse_rational(s).unwrap()
    }

    #[test]
    fn invalid_problems_are_rejected_with_located_errors() {
        let e = chase()
            .a(vec![vec![int(1)]])
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("A has 1 rows, expected 2"), "{e}");
        assert!(e.contains("<builder:chase-2d>"), "{e}");
        let e = chase()
            .leader_spec("F[3,3] x >= 1")
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("looks 3 steps ahead"), "{e}");
        let e = chase().leader_spec("F[2,2] z >= 1").build().unwrap_err();
        assert!(e.to_string().contains('z'), "{e}");
    }
}
