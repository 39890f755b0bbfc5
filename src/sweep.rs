//! Parameter synthesis (`stackstl sweep`, docs/DECISIONS.md "Parameter sweeps"): a
//! problem file with a `{NAME}` placeholder (a follower bound, a deadline, a region's
//! edge) is synthesized at parameter values chosen by exact bisection, until two values
//! at most `precision` apart bracket a switch: a certified plan at one, a proven "no
//! plan" at the other. Monotonicity is never assumed: the result is a proven bracket of
//! *a* switching point, and both ends of `[LO, HI]` are evaluated first (when they do not
//! differ, there is nothing to bracket and the sweep says so). Every evaluated value's
//! problem file and certificate are written out, so that `stackstl verify` re-checks
//! each one; a value whose synthesis is undecided (a timeout, an iteration limit) is
//! never a bracket end.
//!
//! With a margin `M` ([`SweepOptions::margin`]) "plan" means a certified plan of
//! worst-case leader robustness `≥ M`, and "no plan" a proof that no plan reaches `M`: a
//! no-plan certificate, or a proven cost bound that, with no effort term, bounds every
//! plan's worst-case robustness below `M`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use num_traits::{One, Signed, ToPrimitive, Zero};
use serde::Serialize;

use crate::certificate::{self, CertVerdict, Certificate};
use crate::problem::Problem;
use crate::rational::{approx_decimal, format_rational, parse_rational, Rat};
use crate::synth::{self, SynthOptions};

/// `NAME=LO..HI`: the parameter and its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The placeholder's name (`{NAME}` in the file).
    pub name: String,
    /// The low end.
    pub lo: Rat,
    /// The high end (`> lo`).
    pub hi: Rat,
}

/// Reads `NAME=LO..HI` (`a=0..3`, `b=1/100..0.25`, `T=-2..5`): a name of letters, digits
/// and `_` (not starting with a digit), two exact numbers, `LO < HI`.
pub fn parse_param(text: &str) -> Result<Param, String> {
    let form = "expected NAME=LO..HI, e.g. `a=0..3` or `b=1/100..0.25`";
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| format!("--param `{text}`: no `=` ({form})"))?;
    let name = name.trim();
    let good = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !good {
        return Err(format!(
            "--param `{text}`: `{name}` is not a parameter name (letters, digits and `_`, not starting with a digit; {form})"
        ));
    }
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| format!("--param `{text}`: no `..` between LO and HI ({form})"))?;
    let num = |s: &str, which: &str| {
        parse_rational(s).map_err(|e| format!("--param `{text}`: {which} `{}`: {e}", s.trim()))
    };
    let (lo, hi) = (num(lo, "LO")?, num(hi, "HI")?);
    if lo >= hi {
        return Err(format!(
            "--param `{text}`: LO must be less than HI (found {} and {})",
            format_rational(&lo),
            format_rational(&hi)
        ));
    }
    Ok(Param {
        name: name.to_string(),
        lo,
        hi,
    })
}

/// Where a placeholder stands, which decides how a value is written there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// A bare TOML value (`x = [0, {a}]`).
    Bare,
    /// Inside a string that is a number (`"-{b}"`, `"{w}/10"`): read by the number reader.
    NumberString,
    /// Inside a formula (`"x >= {a}"`, `"F[0,{T}] Goal"`): read by the STL parser.
    Formula,
}

/// A problem file's text with its `{NAME}` placeholders located.
#[derive(Debug, Clone)]
pub struct Template {
    text: String,
    name: String,
    /// Byte offsets of the placeholders (outside comments), each with its place.
    at: Vec<(usize, Place)>,
    /// Whether some placeholder sits where only an integer can (the `horizon` line, a
    /// temporal operator's interval such as `F[0,{T}]`).
    pub integer_place: bool,
}

/// The quoted string of `line` around byte `i`, if any: its content, for a basic
/// (`"…"`) or a literal (`'…'`) TOML string; `Err(())` when `i` is inside a comment.
fn string_around(line: &str, i: usize) -> Result<Option<&str>, ()> {
    let mut open: Option<(char, usize)> = None;
    let mut escaped = false;
    for (j, c) in line.char_indices() {
        if j >= i {
            break;
        }
        match open {
            Some(('"', _)) if escaped => escaped = false,
            Some(('"', _)) if c == '\\' => escaped = true,
            Some((q, _)) if c == q => open = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => open = Some((c, j + 1)),
            None if c == '#' => return Err(()),
            None => {}
        }
    }
    Ok(open.map(|(q, start)| {
        let end = line[i..].find(q).map_or(line.len(), |k| i + k);
        &line[start..end]
    }))
}

/// Whether the text before a `[` ends in a temporal operator (`F[`, `G [`, `U[`,
/// `always [`, …), whose interval takes natural numbers, rather than in `in` (`x in [a,
/// b]`, whose ends are any numbers).
fn temporal(before: &str) -> bool {
    let trimmed = before.trim_end();
    let word_start = trimmed
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .map_or(0, |k| k + 1);
    let word = &trimmed[word_start..];
    match word {
        "" | "in" => false,
        "F" | "G" | "U" | "R" | "always" | "eventually" | "until" | "release" | "alw_" | "ev_" => {
            true
        }
        // an operator written against its bracket (`F[`, an alias `alw_[`)
        _ => trimmed.len() == before.len(),
    }
}

impl Template {
    /// Locates `{name}` in `text` (not in comments); an error when it does not occur.
    pub fn new(text: &str, name: &str) -> Result<Template, String> {
        let needle = format!("{{{name}}}");
        let mut at = Vec::new();
        let mut integer_place = false;
        let mut line_start = 0;
        for line in text.split_inclusive('\n') {
            let mut from = 0;
            while let Some(i) = line[from..].find(&needle) {
                let i = from + i;
                from = i + needle.len();
                let before = &line[..i];
                let place = match string_around(line, i) {
                    Err(()) => continue,
                    Ok(None) => Place::Bare,
                    // a number string when it reads as a number with the placeholders at 1
                    Ok(Some(content)) if parse_rational(&content.replace(&needle, "1")).is_ok() => {
                        Place::NumberString
                    }
                    Ok(Some(_)) => Place::Formula,
                };
                at.push((line_start + i, place));
                let interval = before
                    .rfind('[')
                    .is_some_and(|j| !before[j..].contains(']') && temporal(&before[..j]));
                if interval || line.trim_start().starts_with("horizon") {
                    integer_place = true;
                }
            }
            line_start += line.len();
        }
        if at.is_empty() {
            return Err(format!(
                "the problem file has no placeholder `{needle}` outside comments (write `{needle}` where the parameter goes, e.g. `spec = \"F[0,3] x >= {needle}\"`)"
            ));
        }
        Ok(Template {
            text: text.to_string(),
            name: name.to_string(),
            at,
            integer_place,
        })
    }

    /// The number of placeholders.
    pub fn occurrences(&self) -> usize {
        self.at.len()
    }

    /// The text with every placeholder replaced by `v`, exactly: in a formula `p/q` in
    /// parentheses (so that `6/{a}` reads `6/(11/5)`; a natural number as it is, as an
    /// interval bound needs), in a number string `p/q`, as a bare TOML value an integer
    /// (within 64 bits) or a quoted `"p/q"`.
    pub fn at(&self, v: &Rat) -> String {
        let exact = format_rational(v);
        let natural = v.is_integer() && !v.is_negative();
        let formula = if natural {
            exact.clone()
        } else {
            format!("({exact})")
        };
        let bare = if v.is_integer() && v.numer().to_i64().is_some() {
            exact.clone()
        } else {
            format!("\"{exact}\"")
        };
        let len = self.name.len() + 2;
        let mut out = String::with_capacity(self.text.len() + 16);
        let mut last = 0;
        for &(i, place) in &self.at {
            out.push_str(&self.text[last..i]);
            out.push_str(match place {
                Place::Bare => &bare,
                Place::NumberString => &exact,
                Place::Formula => &formula,
            });
            last = i + len;
        }
        out.push_str(&self.text[last..]);
        out
    }
}

/// What a sweep runs.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The parameter and its range.
    pub param: Param,
    /// Bisect over integers (a deadline, a horizon).
    pub integer: bool,
    /// Stop when the bracket is at most this wide (integers: at width 1 at the least).
    pub precision: Rat,
    /// "Plan" means a certified plan of worst-case leader robustness at least this.
    pub margin: Option<Rat>,
    /// How each value is synthesized (its `timeout` is per value).
    pub synth: SynthOptions,
    /// Where each value's problem file and certificate go.
    pub out_dir: PathBuf,
    /// The problem file's stem, naming the files written.
    pub stem: String,
    /// The problem file (with its placeholders) as given, for the reports.
    pub source: String,
    /// Stop after this many undecided values (default 4).
    pub max_undecided: usize,
}

/// What one value's synthesis proved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// A certified plan (of margin `≥ M` with a margin).
    Plan,
    /// Proven: no plan (none of margin `≥ M`).
    NoPlan,
    /// Neither proven: never a bracket end.
    Undecided,
}

impl Status {
    /// The spelling in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Plan => "plan",
            Status::NoPlan => "no-plan",
            Status::Undecided => "undecided",
        }
    }
}

/// One evaluated value.
#[derive(Debug, Clone)]
pub struct Point {
    /// The parameter's value.
    pub value: Rat,
    /// What it proved.
    pub status: Status,
    /// Why (one line).
    pub why: String,
    /// The certificate.
    pub certificate: Certificate,
    /// The certified worst-case leader robustness, when a plan is certified.
    pub margin: Option<Rat>,
    /// A proven upper bound on every plan's worst-case robustness, when one follows from
    /// the certificate's cost bound (no effort term).
    pub margin_bound: Option<Rat>,
    /// The problem file written for it.
    pub problem_file: PathBuf,
    /// Its certificate's file.
    pub certificate_file: PathBuf,
    /// The synthesis' wall time.
    pub elapsed: Duration,
}

/// How a sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A proven bracket: `plan_at` and `no_plan_at` are indices into the points; `narrow`
    /// says whether it is at most `precision` wide (false: undecided values stopped it).
    Bracket {
        /// The point with the plan.
        plan_at: usize,
        /// The point with the no-plan proof.
        no_plan_at: usize,
        /// Whether the width reached the precision.
        narrow: bool,
    },
    /// Both ends of `[LO, HI]` have this status: nothing to bracket.
    Same(Status),
    /// An end of `[LO, HI]` is undecided (the points say which).
    EndUndecided,
}

/// A sweep: every evaluated value in the order evaluated, and how it ended.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The options.
    pub options: SweepOptions,
    /// The values evaluated.
    pub points: Vec<Point>,
    /// The result.
    pub outcome: Outcome,
    /// Wall time of the whole sweep.
    pub elapsed: Duration,
}

/// The `stackstl-sweep/1` document.
#[derive(Debug, Clone, Serialize)]
pub struct SweepDoc {
    /// Always `stackstl-sweep/1`.
    pub format: &'static str,
    /// The problem file swept (with its placeholders).
    pub problem: ProblemOut,
    /// The parameter's name.
    pub param: String,
    /// `[LO, HI]`.
    pub range: RangeOut,
    /// Whether the values are integers.
    pub integer: bool,
    /// `--precision`.
    pub precision: String,
    /// `--margin`, if given.
    pub margin: Option<String>,
    /// The kinds asked for (the certificates' `solution`).
    pub solution: Option<String>,
    /// `rational` or `adversarial`.
    pub follower_model: Option<crate::game::FollowerModel>,
    /// `bracket`, `bracket-wide`, `same-plan`, `same-no-plan` or `end-undecided`.
    pub outcome: &'static str,
    /// Always false: the bracket holds *a* switching point.
    pub monotone_assumed: bool,
    /// The proven bracket, if any.
    pub bracket: Option<BracketOut>,
    /// The certificate at the bracket's plan end.
    pub plan_certificate: Option<Certificate>,
    /// The certificate at the bracket's no-plan end.
    pub no_plan_certificate: Option<Certificate>,
    /// Every value evaluated, in parameter order.
    pub points: Vec<PointOut>,
    /// Where the files are.
    pub out_dir: String,
    /// Wall time of the sweep.
    pub elapsed_ms: u64,
}

/// The problem of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct ProblemOut {
    /// Its name (as the first value's certificate records it).
    pub name: Option<String>,
    /// The file as given.
    pub path: String,
}

/// `[LO, HI]`.
#[derive(Debug, Clone, Serialize)]
pub struct RangeOut {
    /// LO.
    pub lo: String,
    /// HI.
    pub hi: String,
}

/// A proven bracket.
#[derive(Debug, Clone, Serialize)]
pub struct BracketOut {
    /// The value with a certified plan.
    pub plan_at: String,
    /// The value with a no-plan proof.
    pub no_plan_at: String,
    /// `|plan_at − no_plan_at|`.
    pub width: String,
    /// Whether the width is at most the precision.
    pub narrow: bool,
    /// The plan end's problem file.
    pub plan_problem_file: String,
    /// The plan end's certificate.
    pub plan_certificate_file: String,
    /// The no-plan end's problem file.
    pub no_plan_problem_file: String,
    /// The no-plan end's certificate.
    pub no_plan_certificate_file: String,
}

/// One value of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct PointOut {
    /// The value.
    pub value: String,
    /// `plan | no-plan | undecided`.
    pub status: Status,
    /// The certificate's verdict.
    pub verdict: CertVerdict,
    /// The certified worst-case leader robustness of its plan.
    pub margin: Option<String>,
    /// The proven bound on every plan's worst-case robustness, if one follows.
    pub margin_bound: Option<String>,
    /// Why (one line).
    pub why: String,
    /// Its problem file.
    pub problem_file: String,
    /// Its certificate.
    pub certificate_file: String,
    /// Its synthesis' wall time.
    pub elapsed_ms: u64,
}

/// Why a sweep could not go on: a substituted file that is not a valid problem, an
/// output that cannot be written, a synthesis that cannot start.
#[derive(Debug)]
pub struct SweepError(pub String);

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SweepError {}

/// A value as a file-name part: `3_2` for 3/2, `m1_4` for −1/4.
fn tag(v: &Rat) -> String {
    format_rational(v).replace('-', "m").replace('/', "_")
}

/// Synthesizes one value: its problem file and certificate written, its status judged.
fn evaluate(t: &Template, o: &SweepOptions, v: &Rat) -> Result<Point, SweepError> {
    let text = t.at(v);
    let base = format!("{}_{}_{}", o.stem, o.param.name, tag(v));
    let problem_file = o.out_dir.join(format!("{base}.toml"));
    let certificate_file = o.out_dir.join(format!("{base}.cert.json"));
    let write = |path: &Path, bytes: &[u8]| {
        crate::io::write_atomic(path, bytes)
            .map_err(|e| SweepError(format!("error: cannot write {}: {e}", path.display())))
    };
    write(&problem_file, text.as_bytes())?;
    let p = Problem::from_toml(&problem_file.display().to_string(), &text).map_err(|e| {
        SweepError(format!(
            "error: with {} = {} the problem file is not valid:\n{e}",
            o.param.name,
            format_rational(v)
        ))
    })?;
    let start = Instant::now();
    let run = synth::run(&p, &o.synth, |_| {}).map_err(|e| SweepError(format!("error: {e}")))?;
    let cert = certificate::from_run(&p, &run);
    let elapsed = start.elapsed();
    write(&certificate_file, cert.to_json().as_bytes())?;
    let certified = cert.verdict.certifies() && cert.certified == Some(true);
    let margin = if certified {
        cert.worst_case
            .as_ref()
            .and_then(|w| certificate::rat_in(&w.leader_robustness))
    } else {
        None
    };
    let margin_bound = margin_bound(&p, &cert);
    let (status, why) = judge(
        o.margin.as_ref(),
        cert.verdict,
        &cert.reason,
        margin.as_ref(),
        margin_bound.as_ref(),
    );
    Ok(Point {
        value: v.clone(),
        status,
        why,
        certificate: cert,
        margin,
        margin_bound,
        problem_file,
        certificate_file,
        elapsed,
    })
}

/// The bound on every plan's worst-case leader robustness that the certificate's proven
/// cost bound `B` gives when the cost has no effort term (`J = −w_r·ρ ≥ B`, `w_r > 0`:
/// `ρ ≤ −B/w_r`); none otherwise.
fn margin_bound(p: &Problem, c: &Certificate) -> Option<Rat> {
    let b = certificate::rat_in(c.cost_bound.as_deref()?)?;
    let w = &p.cost.robustness_weight;
    (p.cost.effort_weight.is_zero() && w.is_positive()).then(|| -(b / w))
}

/// A value's status from its certificate: existence, or with a margin `M` the plan's
/// certified margin against `M` and the proven bound.
fn judge(
    m: Option<&Rat>,
    verdict: CertVerdict,
    reason: &str,
    margin: Option<&Rat>,
    bound: Option<&Rat>,
) -> (Status, String) {
    let kind = verdict.as_str();
    match (m, margin) {
        (_, None) if verdict == CertVerdict::NoPlan => {
            (Status::NoPlan, "no plan (proven)".to_string())
        }
        (None, Some(r)) => (
            Status::Plan,
            format!("plan ({kind}, certified margin {})", show(r)),
        ),
        (Some(m), Some(r)) if r >= m => (
            Status::Plan,
            format!("plan ({kind}, certified margin {} >= {})", show(r), show(m)),
        ),
        (Some(m), r) => match bound {
            Some(b) if b < m => (
                Status::NoPlan,
                format!(
                    "no plan of margin >= {} (proven: every plan's margin <= {})",
                    show(m),
                    show(b)
                ),
            ),
            _ => (
                Status::Undecided,
                match r {
                    Some(r) => format!(
                        "undecided: certified margin {} < {}, and no proof that no plan reaches it",
                        show(r),
                        show(m)
                    ),
                    None => format!("undecided ({kind}: {reason})"),
                },
            ),
        },
        (None, None) => (Status::Undecided, format!("undecided ({kind}: {reason})")),
    }
}

/// `n`, or a fraction as every summary shows one (`crate::rational::human_rational`:
/// `p/q (≈ d)`, a long one decimal first).
pub fn show(r: &Rat) -> String {
    if r.is_integer() {
        format_rational(r)
    } else {
        crate::rational::human_rational(r)
    }
}

/// The next value to try in the bracket `[a, b]` (either order), avoiding the undecided
/// values: in the widest gap between `a`, the undecided values inside and `b`, the
/// simplest rational of its middle third (so a simple threshold such as `2` or `1/4` is
/// met exactly, and each step still keeps at most 2/3 of the gap); integers: the floor of
/// the midpoint. None when no gap can be split further (wider than `precision`;
/// integers: at least 2 apart).
fn next_value(a: &Rat, b: &Rat, undecided: &[Rat], o: &SweepOptions) -> Option<Rat> {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    let mut cuts: Vec<&Rat> = vec![lo, hi];
    cuts.extend(undecided.iter().filter(|u| *u > lo && *u < hi));
    cuts.sort();
    let two = Rat::from_integer(2.into());
    let widest = cuts
        .windows(2)
        .map(|w| (w[1] - w[0], w[0], w[1]))
        .min_by(|x, y| y.0.cmp(&x.0))?; // the widest, the first of equals
    let (width, l, r) = widest;
    if o.integer {
        (width >= two).then(|| ((l + r) / &two).floor())
    } else {
        let third = &width / Rat::from_integer(3.into());
        (width > o.precision).then(|| simplest_between(&(l + &third), &(r - &third)))
    }
}

/// The simplest rational in `[lo, hi]` (`lo <= hi`): the least denominator, then the
/// least absolute numerator (continued fractions, as in the Stern–Brocot tree).
pub fn simplest_between(lo: &Rat, hi: &Rat) -> Rat {
    if !lo.is_positive() && !hi.is_negative() {
        return Rat::zero();
    }
    if hi.is_negative() {
        return -simplest_between(&-hi, &-lo);
    }
    // 0 < lo <= hi
    let fl = lo.floor();
    if &fl == lo {
        return fl;
    }
    let up = &fl + Rat::one();
    if &up <= hi {
        return up;
    }
    // fl < lo <= hi < fl + 1: lo = fl + 1/t with t in [1/(hi − fl), 1/(lo − fl)]
    let t = simplest_between(&(hi - &fl).recip(), &(lo - &fl).recip());
    fl + t.recip()
}

/// Whether the bracket `[a, b]` is narrow enough.
fn narrow(a: &Rat, b: &Rat, o: &SweepOptions) -> bool {
    let w = (a - b).abs();
    w <= o.precision || (o.integer && w <= Rat::from_integer(1.into()))
}

/// Runs the sweep over `text` (the problem file with its placeholder): `LO` and `HI`
/// first, then bisection while their statuses differ; `progress` hears every value.
pub fn run(
    text: &str,
    o: &SweepOptions,
    mut progress: impl FnMut(&Point),
) -> Result<Sweep, SweepError> {
    let start = Instant::now();
    let t = Template::new(text, &o.param.name).map_err(|e| SweepError(format!("error: {e}")))?;
    if o.integer && !(o.param.lo.is_integer() && o.param.hi.is_integer()) {
        return Err(SweepError(format!(
            "error: --param {}: an integer parameter needs integer ends (found {} and {})",
            o.param.name,
            format_rational(&o.param.lo),
            format_rational(&o.param.hi)
        )));
    }
    std::fs::create_dir_all(&o.out_dir).map_err(|e| {
        SweepError(format!(
            "error: cannot create the folder {}: {e}",
            o.out_dir.display()
        ))
    })?;
    let mut points: Vec<Point> = Vec::new();
    let mut eval = |v: &Rat, points: &mut Vec<Point>| -> Result<usize, SweepError> {
        let pt = evaluate(&t, o, v)?;
        progress(&pt);
        points.push(pt);
        Ok(points.len() - 1)
    };
    let lo = eval(&o.param.lo, &mut points)?;
    let hi = eval(&o.param.hi, &mut points)?;
    let (sl, sh) = (points[lo].status, points[hi].status);
    let outcome = if sl == Status::Undecided || sh == Status::Undecided {
        Outcome::EndUndecided
    } else if sl == sh {
        Outcome::Same(sl)
    } else {
        let (mut plan_at, mut no_plan_at) = if sl == Status::Plan {
            (lo, hi)
        } else {
            (hi, lo)
        };
        let mut undecided: Vec<Rat> = Vec::new();
        loop {
            let (a, b) = (&points[plan_at].value, &points[no_plan_at].value);
            if narrow(a, b, o) {
                break Outcome::Bracket {
                    plan_at,
                    no_plan_at,
                    narrow: true,
                };
            }
            let next =
                next_value(a, b, &undecided, o).filter(|_| undecided.len() < o.max_undecided);
            let Some(v) = next else {
                break Outcome::Bracket {
                    plan_at,
                    no_plan_at,
                    narrow: false,
                };
            };
            let i = eval(&v, &mut points)?;
            match points[i].status {
                Status::Plan => plan_at = i,
                Status::NoPlan => no_plan_at = i,
                Status::Undecided => undecided.push(v),
            }
        }
    };
    Ok(Sweep {
        options: o.clone(),
        points,
        outcome,
        elapsed: start.elapsed(),
    })
}

impl Sweep {
    /// The exit code (docs/DESIGN.md §5): 0 a bracket at most `precision` wide, 1 both
    /// ends of `[LO, HI]` alike (no switch to bracket), 3 an end undecided or a bracket
    /// that undecided values kept wider than `precision`.
    pub fn exit_code(&self) -> u8 {
        match self.outcome {
            Outcome::Bracket { narrow: true, .. } => 0,
            Outcome::Same(_) => 1,
            _ => 3,
        }
    }

    /// The points in parameter order.
    pub fn sorted(&self) -> Vec<&Point> {
        let mut v: Vec<&Point> = self.points.iter().collect();
        v.sort_by(|a, b| a.value.cmp(&b.value));
        v
    }

    /// The human summary.
    pub fn human(&self) -> String {
        let o = &self.options;
        let n = &o.param.name;
        let mut s = String::new();
        let plan = match &o.margin {
            Some(m) => format!("a plan of worst-case margin >= {}", show(m)),
            None => "a plan".to_string(),
        };
        s.push_str(&format!("problem: {}\n", o.source));
        s.push_str(&format!(
            "parameter: {n} in [{}, {}]{}, \"plan\" = {plan}\n",
            format_rational(&o.param.lo),
            format_rational(&o.param.hi),
            if o.integer { ", integers" } else { "" }
        ));
        match &self.outcome {
            Outcome::Bracket {
                plan_at,
                no_plan_at,
                narrow,
            } => {
                let (p, q) = (&self.points[*plan_at], &self.points[*no_plan_at]);
                let w = (&p.value - &q.value).abs();
                s.push_str(&format!(
                    "bracket: plan at {n} = {}, no plan at {n} = {} (width {}{})\n",
                    show(&p.value),
                    show(&q.value),
                    show(&w),
                    if *narrow && o.integer && w.is_one() {
                        ", adjacent integers".to_string()
                    } else if *narrow {
                        format!(" <= precision {}", format_rational(&o.precision))
                    } else {
                        format!(
                            ", NOT narrowed to precision {}: undecided values inside",
                            format_rational(&o.precision)
                        )
                    }
                ));
                s.push_str(
                    "  a switching point lies between them (proven at both ends; monotonicity is not\n  assumed: [LO, HI] may hold other switches)\n",
                );
                s.push_str(&format!(
                    "  plan:    {}\n           {}\n",
                    p.certificate_file.display(),
                    p.why
                ));
                s.push_str(&format!(
                    "  no plan: {}\n           {}\n",
                    q.certificate_file.display(),
                    q.why
                ));
                s.push_str("  re-check either with `stackstl verify CERT` (its problem file is beside it)\n");
            }
            Outcome::Same(st) => s.push_str(&format!(
                "no switch to bracket: both ends of [{}, {}] are {} ({} = {} and {n} = {}); the sweep does not look inside\n",
                format_rational(&o.param.lo),
                format_rational(&o.param.hi),
                st.as_str(),
                n,
                format_rational(&o.param.lo),
                format_rational(&o.param.hi)
            )),
            Outcome::EndUndecided => s.push_str(
                "no bracket: an end of the range is undecided (its point says why: a time or iteration limit, or with --margin a certified margin below M without a proof that no plan reaches it)\n",
            ),
        }
        s.push_str(&format!(
            "points ({}, in parameter order):\n",
            self.points.len()
        ));
        s.push_str(&format!(
            "  {:>24}  {:<10} {:>12}  {:>8}\n",
            n, "status", "margin", "time s"
        ));
        for p in self.sorted() {
            s.push_str(&format!(
                "  {:>24}  {:<10} {:>12}  {:>8.2}\n",
                format_rational(&p.value),
                p.status.as_str(),
                p.margin
                    .as_ref()
                    .map_or("-".to_string(), |m| approx_decimal(m, 6)),
                p.elapsed.as_secs_f64()
            ));
        }
        s.push_str(&format!(
            "files: {} (each value's problem file and certificate)\n",
            o.out_dir.display()
        ));
        s
    }

    /// The `stackstl-sweep/1` document (docs/DESIGN.md §9), fields in a fixed order.
    pub fn json(&self) -> SweepDoc {
        let o = &self.options;
        let point = |p: &Point| PointOut {
            value: format_rational(&p.value),
            status: p.status,
            verdict: p.certificate.verdict,
            margin: p.margin.as_ref().map(format_rational),
            margin_bound: p.margin_bound.as_ref().map(format_rational),
            why: p.why.clone(),
            problem_file: p.problem_file.display().to_string(),
            certificate_file: p.certificate_file.display().to_string(),
            elapsed_ms: p.elapsed.as_millis() as u64,
        };
        let (outcome, bracket, pc, nc) = match &self.outcome {
            Outcome::Bracket {
                plan_at,
                no_plan_at,
                narrow,
            } => {
                let (p, q) = (&self.points[*plan_at], &self.points[*no_plan_at]);
                (
                    if *narrow { "bracket" } else { "bracket-wide" },
                    Some(BracketOut {
                        plan_at: format_rational(&p.value),
                        no_plan_at: format_rational(&q.value),
                        width: format_rational(&(&p.value - &q.value).abs()),
                        narrow: *narrow,
                        plan_problem_file: p.problem_file.display().to_string(),
                        plan_certificate_file: p.certificate_file.display().to_string(),
                        no_plan_problem_file: q.problem_file.display().to_string(),
                        no_plan_certificate_file: q.certificate_file.display().to_string(),
                    }),
                    Some(p.certificate.clone()),
                    Some(q.certificate.clone()),
                )
            }
            Outcome::Same(Status::Plan) => ("same-plan", None, None, None),
            Outcome::Same(_) => ("same-no-plan", None, None, None),
            Outcome::EndUndecided => ("end-undecided", None, None, None),
        };
        let first = self.points.first().map(|p| &p.certificate);
        SweepDoc {
            format: "stackstl-sweep/1",
            problem: ProblemOut {
                name: first.map(|c| c.problem.name.clone()),
                path: o.source.clone(),
            },
            param: o.param.name.clone(),
            range: RangeOut {
                lo: format_rational(&o.param.lo),
                hi: format_rational(&o.param.hi),
            },
            integer: o.integer,
            precision: format_rational(&o.precision),
            margin: o.margin.as_ref().map(format_rational),
            solution: first.and_then(|c| c.solution.clone()),
            follower_model: first.map(|c| c.follower_model),
            outcome,
            monotone_assumed: false,
            bracket,
            plan_certificate: pc,
            no_plan_certificate: nc,
            points: self.sorted().into_iter().map(point).collect(),
            out_dir: o.out_dir.display().to_string(),
            elapsed_ms: self.elapsed.as_millis() as u64,
        }
    }

    /// The certified margin against the parameter (SVG): a dot per plan at its margin,
    /// a cross per no-plan value on the axis, a ring per undecided value, the bracket
    /// shaded, and `M` as a dashed line with a margin.
    pub fn svg(&self) -> String {
        let o = &self.options;
        let f = |r: &Rat| approx_decimal(r, 9).parse::<f64>().unwrap_or(0.0);
        let (x0, x1) = (f(&o.param.lo), f(&o.param.hi));
        let margins: Vec<f64> = self
            .points
            .iter()
            .filter_map(|p| p.margin.as_ref().map(f))
            .collect();
        let mut y0 = margins.iter().cloned().fold(0.0_f64, f64::min);
        let mut y1 = margins.iter().cloned().fold(0.0_f64, f64::max);
        if let Some(m) = &o.margin {
            y0 = y0.min(f(m));
            y1 = y1.max(f(m));
        }
        if y1 - y0 < 1e-12 {
            y1 = y0 + 1.0;
        }
        let pad = (y1 - y0) * 0.08;
        let (y0, y1) = (y0 - pad, y1 + pad);
        let (w, h, l, r, t, b) = (640.0, 400.0, 70.0, 20.0, 40.0, 50.0);
        let sx = |x: f64| l + (x - x0) / (x1 - x0).max(1e-300) * (w - l - r);
        let sy = |y: f64| h - b - (y - y0) / (y1 - y0) * (h - t - b);
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
        );
        s.push_str(&format!(
            "<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">certified worst-case margin against {}</text>\n",
            w / 2.0,
            xml(&o.param.name)
        ));
        if let Outcome::Bracket {
            plan_at,
            no_plan_at,
            ..
        } = &self.outcome
        {
            let (a, c) = (
                f(&self.points[*plan_at].value),
                f(&self.points[*no_plan_at].value),
            );
            let (xa, xc) = (sx(a.min(c)), sx(a.max(c)));
            s.push_str(&format!(
                "<rect x=\"{xa:.2}\" y=\"{t}\" width=\"{:.2}\" height=\"{}\" fill=\"#f4c542\" fill-opacity=\"0.35\"><title>proven bracket</title></rect>\n",
                (xc - xa).max(1.0),
                h - t - b
            ));
        }
        // axes, ticks at both ends and at zero
        s.push_str(&format!(
            "<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n",
            h - b, w - r, h - b, h - b
        ));
        for (x, label) in [
            (x0, format_rational(&o.param.lo)),
            (x1, format_rational(&o.param.hi)),
        ] {
            s.push_str(&format!(
                "<text x=\"{:.2}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                sx(x),
                h - b + 16.0,
                xml(&label)
            ));
        }
        for y in [y0 + pad, 0.0, y1 - pad] {
            s.push_str(&format!(
                "<text x=\"{}\" y=\"{:.2}\" text-anchor=\"end\">{:.4}</text>\n",
                l - 6.0,
                sy(y) + 4.0,
                y
            ));
        }
        s.push_str(&format!(
            "<line x1=\"{l}\" y1=\"{:.2}\" x2=\"{}\" y2=\"{:.2}\" stroke=\"#999\" stroke-width=\"0.5\"/>\n",
            sy(0.0),
            w - r,
            sy(0.0)
        ));
        if let Some(m) = &o.margin {
            s.push_str(&format!(
                "<line x1=\"{l}\" y1=\"{:.2}\" x2=\"{}\" y2=\"{:.2}\" stroke=\"#c00\" stroke-dasharray=\"6 4\"><title>M = {}</title></line>\n",
                sy(f(m)),
                w - r,
                sy(f(m)),
                format_rational(m)
            ));
        }
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">worst-case leader robustness</text>\n",
            (l + w - r) / 2.0,
            h - 12.0,
            xml(&o.param.name),
            (t + h - b) / 2.0,
            (t + h - b) / 2.0
        ));
        let plans: Vec<String> = self
            .sorted()
            .into_iter()
            .filter_map(|p| {
                p.margin
                    .as_ref()
                    .map(|m| format!("{:.2},{:.2}", sx(f(&p.value)), sy(f(m))))
            })
            .collect();
        if plans.len() > 1 {
            s.push_str(&format!(
                "<polyline points=\"{}\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1\"/>\n",
                plans.join(" ")
            ));
        }
        for p in &self.points {
            let x = sx(f(&p.value));
            let title = format!(
                "{} = {}: {}",
                o.param.name,
                format_rational(&p.value),
                p.why
            );
            match (p.status, &p.margin) {
                (_, Some(m)) => s.push_str(&format!(
                    "<circle cx=\"{x:.2}\" cy=\"{:.2}\" r=\"4\" fill=\"{}\"><title>{}</title></circle>\n",
                    sy(f(m)),
                    if p.status == Status::Plan { "#1f77b4" } else { "#aaa" },
                    xml(&title)
                )),
                (Status::NoPlan, None) => {
                    let y = h - b;
                    s.push_str(&format!(
                        "<path d=\"M{:.2},{:.2} l8,8 m0,-8 l-8,8\" stroke=\"#d62728\" stroke-width=\"2\"><title>{}</title></path>\n",
                        x - 4.0,
                        y - 4.0,
                        xml(&title)
                    ));
                }
                _ => s.push_str(&format!(
                    "<circle cx=\"{x:.2}\" cy=\"{:.2}\" r=\"4\" fill=\"none\" stroke=\"#777\"><title>{}</title></circle>\n",
                    h - b,
                    xml(&title)
                )),
            }
        }
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\" font-size=\"10\">dot: certified plan; cross: no plan (proven); ring: undecided; shaded: the proven bracket</text>\n",
            w - r,
            t - 4.0
        ));
        s.push_str("</svg>\n");
        s
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, rat};

    #[test]
    fn params_parse_exactly() {
        let p = parse_param("a=1/3..0.5").unwrap();
        assert_eq!((p.name.as_str(), p.lo, p.hi), ("a", rat(1, 3), rat(1, 2)));
        let p = parse_param("T_1=-2..5").unwrap();
        assert_eq!((p.lo, p.hi), (int(-2), int(5)));
        for bad in [
            "a", "a=1", "a=2..1", "a=1..1", "1a=0..1", "=0..1", "a=x..1", "a b=0..1",
        ] {
            assert!(parse_param(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn placeholders_substitute_exactly() {
        let text = "horizon = 2\nx = [0, {a}]\nspec = \"F[0,2] x >= {a}\"\n";
        let t = Template::new(text, "a").unwrap();
        assert_eq!(t.occurrences(), 2);
        assert!(!t.integer_place);
        assert_eq!(
            t.at(&rat(-1, 3)),
            "horizon = 2\nx = [0, \"-1/3\"]\nspec = \"F[0,2] x >= (-1/3)\"\n"
        );
        assert_eq!(
            t.at(&int(2)),
            "horizon = 2\nx = [0, 2]\nspec = \"F[0,2] x >= 2\"\n"
        );
        assert!(Template::new(text, "b").is_err());
        assert!(
            Template::new("spec = \"F[0,{T}] x >= 1\"", "T")
                .unwrap()
                .integer_place
        );
        assert!(Template::new("horizon = {N}", "N").unwrap().integer_place);
        // a space before the interval's bracket is still an interval
        assert!(
            Template::new("spec = \"F [0,{T}] x >= 1\"", "T")
                .unwrap()
                .integer_place
        );
        // in a formula a fraction is parenthesized: `6/{a}` at 11/5 is 6/(11/5), not 6/11/5;
        // in a number string it is the number itself; beyond 64 bits a bare integer is quoted
        let t = Template::new(
            "a = \"x >= 6/{a}\"\nb = \"-{a}\"\nc = {a}\nd = 'x >= {a}'\n",
            "a",
        )
        .unwrap();
        assert_eq!(
            t.at(&rat(11, 5)),
            "a = \"x >= 6/(11/5)\"\nb = \"-11/5\"\nc = \"11/5\"\nd = 'x >= (11/5)'\n"
        );
        let big = Rat::from_integer(num_bigint::BigInt::from(10).pow(30));
        assert!(t.at(&big).contains(&format!("c = \"1{}\"", "0".repeat(30))));
        // a placeholder in a comment is not one
        assert!(Template::new("x = 1 # was {a}\n", "a").is_err());
        let t = Template::new("s = \"x # {a}\" # {a}\n", "a").unwrap();
        assert_eq!(t.occurrences(), 1);
        assert!(
            !Template::new("s = \"x in [0, {a}]\"", "a")
                .unwrap()
                .integer_place
        );
    }

    fn opts(integer: bool) -> SweepOptions {
        SweepOptions {
            param: parse_param("a=0..8").unwrap(),
            integer,
            precision: rat(1, 4),
            margin: None,
            synth: SynthOptions::default(),
            out_dir: PathBuf::from("."),
            stem: "p".into(),
            source: "p.toml".into(),
            max_undecided: 4,
        }
    }

    #[test]
    fn bisection_avoids_undecided_values() {
        let o = opts(false);
        // the simplest value of the middle third [8/3, 16/3]
        assert_eq!(next_value(&int(0), &int(8), &[], &o), Some(int(3)));
        // 4 undecided: the widest gap's (the first of equals), within [4/3, 8/3]
        assert_eq!(next_value(&int(8), &int(0), &[int(4)], &o), Some(int(2)));
        assert_eq!(next_value(&int(0), &int(8), &[int(2)], &o), Some(int(4)));
        assert_eq!(next_value(&int(0), &rat(1, 4), &[], &o), None);
        assert_eq!(next_value(&int(2), &int(3), &[], &o), Some(rat(5, 2)));
        let o = opts(true);
        assert_eq!(next_value(&int(0), &int(3), &[], &o), Some(int(1)));
        assert_eq!(next_value(&int(0), &int(2), &[int(1)], &o), None);
        assert!(narrow(&int(3), &int(4), &o));
    }

    #[test]
    fn simplest_rationals() {
        let s = |a: Rat, b: Rat| simplest_between(&a, &b);
        assert_eq!(s(rat(-1, 2), rat(1, 3)), int(0));
        assert_eq!(s(rat(1, 3), rat(1, 2)), rat(1, 2));
        assert_eq!(s(rat(3, 10), rat(2, 5)), rat(1, 3));
        assert_eq!(s(rat(13, 6), rat(7, 3)), rat(7, 3));
        assert_eq!(s(rat(13, 6), rat(9, 4)), rat(9, 4));
        assert_eq!(s(rat(13, 6), rat(11, 5)), rat(11, 5));
        assert_eq!(s(rat(-11, 5), rat(-13, 6)), rat(-11, 5));
        assert_eq!(s(rat(5, 3), rat(7, 3)), int(2));
        assert_eq!(s(rat(7, 4), rat(7, 4)), rat(7, 4));
        // against a brute force over small denominators
        for (a, b) in [
            (rat(31, 100), rat(33, 100)),
            (rat(101, 7), rat(102, 7)),
            (rat(1, 1000), rat(1, 999)),
        ] {
            let got = s(a.clone(), b.clone());
            assert!(got >= a && got <= b);
            let q = got.denom().clone();
            for d in 1..q.to_string().parse::<i64>().unwrap() {
                let n = (a.clone() * int(d)).ceil();
                assert!(
                    Rat::new(n.to_integer(), d.into()) > b,
                    "{a}..{b}: {got}, but denominator {d} fits"
                );
            }
        }
    }

    #[test]
    fn margin_judgement_claims_only_what_is_proven() {
        let m = rat(1, 2);
        let coop = CertVerdict::Cooperative;
        let j = |m: Option<&Rat>, v, r: Option<Rat>, b: Option<Rat>| {
            judge(m, v, "why", r.as_ref(), b.as_ref()).0
        };
        assert_eq!(j(Some(&m), coop, Some(int(1)), None), Status::Plan);
        assert_eq!(j(Some(&m), coop, Some(rat(1, 4)), None), Status::Undecided);
        // the proven bound below M decides "no plan of margin >= M"; at M it does not
        assert_eq!(
            j(Some(&m), coop, Some(rat(1, 4)), Some(rat(1, 3))),
            Status::NoPlan
        );
        assert_eq!(
            j(Some(&m), coop, Some(rat(1, 4)), Some(rat(1, 2))),
            Status::Undecided
        );
        assert_eq!(j(None, coop, Some(rat(1, 4)), None), Status::Plan);
        assert_eq!(j(Some(&m), CertVerdict::NoPlan, None, None), Status::NoPlan);
        assert_eq!(j(None, CertVerdict::Unknown, None, None), Status::Undecided);
    }
}
