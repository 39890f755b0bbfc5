//! What was parsed (docs/DESIGN.md §4, §5 `stackstl parse`): the specs and regions of a
//! problem with every grouping in parentheses ([`stl::print_grouped`]), each spec with
//! how far it looks ahead, and the warnings about their text. Region names are kept in
//! the specs (the file's own words, and short); their definitions are listed apart.

use std::collections::BTreeSet;

use serde::Serialize;

use super::{Problem, ProblemWarning, Spec};
use crate::stl::{self, Formula, Kind};

/// Longest spec line in a report before it is cut ([`stl::shorten`]).
pub const REPORT_LINE: usize = 200;

impl Spec {
    /// The spec with every grouping in parentheses, atoms as written, region names kept.
    pub fn grouped(&self) -> String {
        stl::print_grouped(&self.formula, &self.text)
    }

    /// How many steps past `t` its truth at `t` depends on.
    pub fn looks_ahead(&self) -> usize {
        self.core.horizon()
    }
}

impl Problem {
    /// The two lines `leader spec: …` and `follower spec: …` of the human reports
    /// (`synth`, `check`, `verify`), grouped, each cut at [`REPORT_LINE`] characters.
    pub fn spec_lines(&self) -> String {
        let line = |who: &str, s: &Spec| {
            let text = stl::shorten(&s.grouped(), stl::atom_count(&s.formula), REPORT_LINE);
            format!("{who} spec: {text}\n")
        };
        if self.is_plain() {
            return format!(
                "{}follower: none (plain synthesis)\n",
                line("leader", &self.leader)
            );
        }
        format!(
            "{}{}",
            line("leader", &self.leader),
            line("follower", &self.follower)
        )
    }

    /// What was parsed: both specs and every region, grouped, and the warnings.
    pub fn parsed(&self) -> ParsedProblem {
        let used = self.used_regions();
        let spec = |s: &Spec| ParsedSpec {
            text: s.text.clone(),
            parsed: s.grouped(),
            looks_ahead: s.looks_ahead(),
        };
        ParsedProblem {
            format: "stackstl-parse/1",
            name: self.name.clone(),
            path: self.source.path.clone(),
            horizon: self.horizon,
            leader: spec(&self.leader),
            follower: spec(&self.follower),
            fallback_admissibility: self.fallback_admissibility.as_str(),
            regions: self
                .regions
                .iter()
                .map(|(name, f)| {
                    let text = self.region_texts.get(name).cloned().unwrap_or_default();
                    ParsedRegion {
                        name: name.clone(),
                        parsed: stl::print_grouped(f, &text),
                        text,
                        used: used.contains(name),
                    }
                })
                .collect(),
            warnings: self.warnings.iter().map(WarningOut::from).collect(),
        }
    }

    /// The regions the specs name, directly or through other regions.
    fn used_regions(&self) -> BTreeSet<String> {
        let mut used = BTreeSet::new();
        let mut work: Vec<&Formula> = vec![&self.leader.formula, &self.follower.formula];
        while let Some(f) = work.pop() {
            if let Kind::Region(name) = &f.kind {
                if used.insert(name.clone()) {
                    work.extend(self.regions.get(name));
                }
            }
            work.extend(f.children());
        }
        used
    }
}

/// What `stackstl parse` prints: the specs and regions as parsed (`--json`: this, as is).
#[derive(Debug, Clone, Serialize)]
pub struct ParsedProblem {
    /// `stackstl-parse/1`.
    pub format: &'static str,
    /// The problem's name.
    pub name: String,
    /// The problem file.
    pub path: String,
    /// The problem's horizon `N`.
    pub horizon: usize,
    /// `φL`.
    pub leader: ParsedSpec,
    /// `φF`.
    pub follower: ParsedSpec,
    /// `always` or `when-played`: when the fallback play must stay in X.
    pub fallback_admissibility: &'static str,
    /// Every named region, by name.
    pub regions: Vec<ParsedRegion>,
    /// The warnings about the file's formulas.
    pub warnings: Vec<WarningOut>,
}

/// A spec as written and as parsed.
#[derive(Debug, Clone, Serialize)]
pub struct ParsedSpec {
    /// As written.
    pub text: String,
    /// Every grouping in parentheses.
    pub parsed: String,
    /// How many steps ahead it looks (at most the horizon).
    pub looks_ahead: usize,
}

/// A region as written and as parsed.
#[derive(Debug, Clone, Serialize)]
pub struct ParsedRegion {
    /// Its name.
    pub name: String,
    /// As written.
    pub text: String,
    /// Every grouping in parentheses.
    pub parsed: String,
    /// Whether a spec names it (directly or through other regions).
    pub used: bool,
}

/// A warning, located.
#[derive(Debug, Clone, Serialize)]
pub struct WarningOut {
    /// What may not be meant.
    pub message: String,
    /// The file.
    pub file: String,
    /// 1-based line (0: not known).
    pub line: usize,
    /// 1-based column (0: not known).
    pub column: usize,
    /// What the text is read as, what to write.
    pub help: Option<String>,
}

impl From<&ProblemWarning> for WarningOut {
    fn from(w: &ProblemWarning) -> WarningOut {
        WarningOut {
            message: w.message.clone(),
            file: w.at.file.clone(),
            line: w.at.line,
            column: w.at.column,
            help: w.help.clone(),
        }
    }
}

impl ParsedProblem {
    /// The human form: one block per spec, the regions, the warnings in one line each
    /// (rendered in full on stderr).
    pub fn human(&self) -> String {
        let mut out = format!(
            "problem: {} ({}), horizon {}\n",
            self.name, self.path, self.horizon
        );
        for (who, s) in [("leader", &self.leader), ("follower", &self.follower)] {
            out.push_str(&format!(
                "{who} spec (looks {} step{} ahead):\n  {}\n",
                s.looks_ahead,
                if s.looks_ahead == 1 { "" } else { "s" },
                s.parsed
            ));
        }
        out.push_str(&format!(
            "fallback play must stay in X: {} (fallback_admissibility = \"{}\")\n",
            if self.fallback_admissibility == "always" {
                "always"
            } else {
                "only when it is played"
            },
            self.fallback_admissibility
        ));
        if !self.regions.is_empty() {
            out.push_str("regions:\n");
            for r in &self.regions {
                out.push_str(&format!(
                    "  {} = {}{}\n",
                    r.name,
                    r.parsed,
                    if r.used {
                        ""
                    } else {
                        "  (not used by the specs)"
                    }
                ));
            }
        }
        if self.warnings.is_empty() {
            out.push_str("warnings: none\n");
        } else {
            out.push_str(&format!("warnings: {}\n", self.warnings.len()));
            for w in &self.warnings {
                out.push_str(&format!(
                    "  {}:{}:{}: {}\n",
                    w.file, w.line, w.column, w.message
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::Problem;

    const PROBLEM: &str = r#"
name = "shown"
horizon = 20
[system]
state = ["x", "X"]
leader_inputs = ["u"]
A = [[1, 0], [0, 1]]
B_leader = [[1], [0]]
initial = [0, 0]
[bounds]
state = {}
leader = { u = [-1, 1] }
[regions]
goal = "x in [1, 2] & X >= 0"
near = "x >= 0 U[0,2] x >= 1 & goal"
spare = "x <= 5"
[leader]
spec = "(a) U[2,6] (b) & (c) R[0,6] (d)"
[follower]
spec = "G[0,3] near"
"#;

    fn load(leader: &str) -> Problem {
        let text = PROBLEM.replace("(a) U[2,6] (b) & (c) R[0,6] (d)", leader);
        Problem::from_toml("p.toml", &text).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn specs_and_regions_are_shown_grouped() {
        let p = load("(x >= 0) U[2,6] (goal) & (X <= 1) R[0,6] (x >= 2)");
        let shown = p.parsed();
        assert_eq!(
            shown.leader.parsed,
            "x >= 0 U[2,6] ((goal & X <= 1) R[0,6] x >= 2)"
        );
        assert_eq!(shown.leader.looks_ahead, 12);
        assert_eq!(shown.follower.parsed, "G[0,3] near");
        assert_eq!(shown.follower.looks_ahead, 5);
        let regions: Vec<_> = shown
            .regions
            .iter()
            .map(|r| (r.name.as_str(), r.parsed.as_str(), r.used))
            .collect();
        assert_eq!(
            regions,
            [
                ("goal", "x in [1, 2] & X >= 0", true),
                ("near", "x >= 0 U[0,2] (x >= 1 & goal)", true),
                ("spare", "x <= 5", false),
            ]
        );
        // the leader spec's `&` inside `R`, and the region `near`'s inside `U`
        assert_eq!(p.warnings.len(), 2, "{:?}", p.warnings);
        let human = shown.human();
        assert!(human.contains("leader spec (looks 12 steps ahead):\n  x >= 0 U[2,6]"));
        assert!(human.contains("spare = x <= 5  (not used by the specs)"));
        assert!(human.contains("warnings: 2\n"), "{human}");
        assert!(p
            .spec_lines()
            .starts_with("leader spec: x >= 0 U[2,6] ((goal"));
    }

    #[test]
    fn the_grouping_warning_is_located_in_the_file() {
        let p = load("(x >= 0) U[2,6] (goal) & (X <= 1) R[0,6] (x >= 2)");
        // the region `near`'s first (regions are read first), then the leader spec's
        assert_eq!(p.warnings[0].at.line, 15, "{}", p.warnings[0]);
        let w = &p.warnings[1];
        // `(goal) & (X <= 1)` on the line of the leader spec
        assert_eq!(w.at.line, 18, "{w}");
        assert_eq!(w.at.column, 25, "{w}");
        assert_eq!(w.at.width, "(goal) & (X <= 1)".len(), "{w}");
        let shown = w.to_string();
        assert!(shown.starts_with("warning: `&` and `R[0,6]` mixed without parentheses: the `&` is grouped inside the left operand of `R[0,6]`"), "{shown}");
        assert!(
            shown.contains("read as `(goal & X <= 1) R[0,6] x >= 2`"),
            "{shown}"
        );
        // parentheses that decide the grouping silence it
        let p = load("(x >= 0) U[2,6] (goal & (X <= 1 R[0,6] x >= 2))");
        assert_eq!(p.warnings.len(), 1, "the region's: {:?}", p.warnings);
        assert_eq!(p.warnings[0].at.line, 15);
    }

    #[test]
    fn a_declared_name_is_not_taken_for_an_operator() {
        // `X` is a state variable here: an atom over it is fine, and `X x` the generic error
        let p = load("F[0,2] X >= 1 & x >= 0");
        assert_eq!(p.warnings.len(), 1, "only the region's: {:?}", p.warnings);
        let text = PROBLEM.replace("(a) U[2,6] (b) & (c) R[0,6] (d)", "X x >= 1");
        let e = Problem::from_toml("p.toml", &text).unwrap_err().to_string();
        assert!(e.contains("unexpected `x` after the end"), "{e}");
        let text = PROBLEM
            .replace("(a) U[2,6] (b) & (c) R[0,6] (d)", "H[0,2] x >= 1")
            .replace("\"X\"", "\"z\"")
            .replace("X >= 0", "z >= 0")
            .replace("X <= 1", "z <= 1");
        let e = Problem::from_toml("p.toml", &text).unwrap_err().to_string();
        assert!(
            e.contains("`H` (historically) is a past-time operator"),
            "{e}"
        );
        assert!(e.contains("p.toml:18:9"), "{e}");
    }
}
