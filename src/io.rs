//! Reading the user's other files: plans (JSON) and traces (CSV or JSON), with exact
//! numbers and located errors.
//!
//! * Plan: `{"leader": [[...], ...], "follower": [[...], ...]}` (`follower` optional);
//!   one inner list per time step `0..N`, numbers as JSON numbers (read from their
//!   text, exactly) or strings (`"1/8"`, `"1.6e-7"`).
//! * Trace: CSV with a header row naming every state variable (any order) and one row
//!   per time step from 0; or JSON `{"states": [[...], ...]}` in the problem's state order.

use std::path::Path;

use serde_json::Value;
use thiserror::Error;

use crate::diag::{render, Location, Span};
use crate::dynamics::{Sequence, Trajectory};
use crate::problem::Problem;
use crate::rational::{parse_rational, Rat};

/// What is wrong with a plan or trace file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum InputErrorKind {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// Not JSON (with the JSON reader's message).
    #[error("not valid JSON: {0}")]
    Json(String),
    /// JSON of the wrong shape.
    #[error("{0}")]
    Shape(String),
    /// A value that is not an exact number.
    #[error("{0}")]
    Number(String),
    /// A CSV header or row that does not fit the problem.
    #[error("{0}")]
    Csv(String),
}

/// An error in a plan or trace file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// What.
    pub kind: InputErrorKind,
    /// Where.
    pub at: Location,
    /// What would be accepted.
    pub help: Option<String>,
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}",
            render(&self.kind.to_string(), &self.at, self.help.as_deref())
        )
    }
}

impl std::error::Error for InputError {}

/// A leader plan, optionally with a follower sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// `uL[0..N]`.
    pub leader: Sequence,
    /// `uF[0..N]`, when the file gives one.
    pub follower: Option<Sequence>,
}

fn read(path: &Path) -> Result<(String, String), InputError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError {
        kind: InputErrorKind::Io(e.to_string()),
        at: Location::file_only(&name),
        help: None,
    })?;
    Ok((name, text))
}

fn parse_json(name: &str, text: &str) -> Result<Value, InputError> {
    serde_json::from_str(text).map_err(|e| {
        let offset = offset_of(text, e.line(), e.column());
        InputError {
            kind: InputErrorKind::Json(strip_position(&e.to_string())),
            at: Location::of(name, text, Span::new(offset, offset + 1)),
            help: None,
        }
    })
}

fn strip_position(msg: &str) -> String {
    match msg.find(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return off + column.saturating_sub(1).min(l.len());
        }
        off += l.len();
    }
    text.len()
}

fn shape(name: &str, msg: String, help: Option<&str>) -> InputError {
    InputError {
        kind: InputErrorKind::Shape(msg),
        at: Location::file_only(name),
        help: help.map(str::to_string),
    }
}

/// An exact number from a JSON value (a number, read from its text, or a string).
pub fn json_rational(v: &Value) -> Option<Rat> {
    match v {
        Value::Number(n) => parse_rational(&n.to_string()).ok(),
        Value::String(s) => parse_rational(s).ok(),
        _ => None,
    }
}

/// A JSON list of lists of exact numbers; `what` names it in errors.
pub fn json_matrix(name: &str, v: &Value, what: &str) -> Result<Vec<Vec<Rat>>, InputError> {
    let Value::Array(rows) = v else {
        return Err(shape(
            name,
            format!("`{what}` must be a list with one list of numbers per time step"),
            None,
        ));
    };
    rows.iter()
        .enumerate()
        .map(|(t, row)| {
            let Value::Array(cells) = row else {
                return Err(shape(name, format!("`{what}[{t}]` must be a list of numbers, found {}", kind_of(row)), None));
            };
            cells
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    json_rational(c).ok_or_else(|| InputError {
                        kind: InputErrorKind::Number(format!(
                            "`{what}[{t}][{i}]` is not an exact number: {c}"
                        )),
                        at: Location::file_only(name),
                        help: Some("write numbers as JSON numbers or as strings such as \"1/8\" or \"1.6e-7\"".into()),
                    })
                })
                .collect()
        })
        .collect()
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a Boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

/// Reads a plan file.
pub fn load_plan(path: &Path) -> Result<Plan, InputError> {
    let (name, text) = read(path)?;
    plan_from_str(&name, &text)
}

/// Reads plan text; `name` names it in errors.
pub fn plan_from_str(name: &str, text: &str) -> Result<Plan, InputError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let v = parse_json(name, text)?;
    let Value::Object(map) = &v else {
        return Err(shape(
            name,
            format!("a plan must be a JSON object, found {}", kind_of(&v)),
            Some("expected {\"leader\": [[...], ...]}"),
        ));
    };
    for k in map.keys() {
        if k != "leader" && k != "follower" {
            return Err(shape(
                name,
                format!("unknown key `{k}` in the plan"),
                Some("a plan has the keys `leader` and (optionally) `follower`"),
            ));
        }
    }
    let leader = match map.get("leader") {
        Some(l) => json_matrix(name, l, "leader")?,
        None => {
            return Err(shape(
                name,
                "the plan has no `leader` key".into(),
                Some("expected {\"leader\": [[...], ...]}"),
            ))
        }
    };
    let follower = map
        .get("follower")
        .map(|f| json_matrix(name, f, "follower"))
        .transpose()?;
    Ok(Plan { leader, follower })
}

/// Reads a follower sequence file: `{"follower": [...]}` (or a plan that has one).
pub fn load_follower(path: &Path) -> Result<Sequence, InputError> {
    let (name, text) = read(path)?;
    let v = parse_json(&name, &text)?;
    match &v {
        Value::Object(map) if map.contains_key("follower") => {
            json_matrix(&name, &map["follower"], "follower")
        }
        _ => Err(shape(
            &name,
            "the file has no `follower` key".into(),
            Some("expected {\"follower\": [[...], ...]}"),
        )),
    }
}

/// Reads a trace for `p` (CSV with a header, or JSON `{"states": ...}`), choosing by
/// content: a file whose first non-blank character is `{` is JSON.
pub fn load_trace(path: &Path, p: &Problem) -> Result<Trajectory, InputError> {
    let (name, text) = read(path)?;
    trace_from_str(&name, &text, p)
}

/// Reads trace text; `name` names it in errors.
pub fn trace_from_str(name: &str, text: &str, p: &Problem) -> Result<Trajectory, InputError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let trace = if text.trim_start().starts_with('{') {
        let v = parse_json(name, text)?;
        let states = match &v {
            Value::Object(m) if m.contains_key("states") => &m["states"],
            _ => {
                return Err(shape(
                    name,
                    "a JSON trace needs a `states` key".into(),
                    Some("expected {\"states\": [[...], ...]}"),
                ))
            }
        };
        let rows = json_matrix(name, states, "states")?;
        for (t, r) in rows.iter().enumerate() {
            if r.len() != p.n() {
                return Err(shape(
                    name,
                    format!(
                        "`states[{t}]` has {} values, expected {} ({})",
                        r.len(),
                        p.n(),
                        p.state.join(", ")
                    ),
                    None,
                ));
            }
        }
        rows
    } else {
        csv_trace(name, text, p)?
    };
    if trace.is_empty() {
        return Err(shape(name, "the trace has no states".into(), None));
    }
    Ok(trace)
}

fn csv_trace(name: &str, text: &str, p: &Problem) -> Result<Trajectory, InputError> {
    let mut lines = text
        .split_inclusive('\n')
        .scan(0usize, |off, l| {
            let start = *off;
            *off += l.len();
            Some((start, l.trim_end_matches(['\n', '\r'])))
        })
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let at =
        |start: usize, len: usize| Location::of(name, text, Span::new(start, start + len.max(1)));
    let Some((hstart, header)) = lines.next() else {
        return Err(shape(
            name,
            "the trace is empty".into(),
            Some("expected a header row of state names, then one row per time step"),
        ));
    };
    let mut order = Vec::new();
    let mut col_off = 0;
    for cell in header.split(',') {
        let n = cell.trim();
        let lead = cell.len() - cell.trim_start().len();
        let Some(i) = p.state.iter().position(|s| s == n) else {
            return Err(InputError {
                kind: InputErrorKind::Csv(format!("`{n}` in the header is not a state variable")),
                at: at(hstart + col_off + lead, n.len()),
                help: Some(format!(
                    "expected a header naming the state variables: {}",
                    p.state.join(",")
                )),
            });
        };
        if order.contains(&i) {
            return Err(InputError {
                kind: InputErrorKind::Csv(format!("`{n}` appears twice in the header")),
                at: at(hstart + col_off + lead, n.len()),
                help: None,
            });
        }
        order.push(i);
        col_off += cell.len() + 1;
    }
    if order.len() != p.n() {
        let missing: Vec<&str> = (0..p.n())
            .filter(|i| !order.contains(i))
            .map(|i| p.state[i].as_str())
            .collect();
        return Err(InputError {
            kind: InputErrorKind::Csv(format!(
                "the header lacks the state variables {}",
                missing.join(", ")
            )),
            at: at(hstart, header.len()),
            help: None,
        });
    }
    let mut out = Vec::new();
    for (start, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != order.len() {
            return Err(InputError {
                kind: InputErrorKind::Csv(format!(
                    "row has {} values, expected {}",
                    cells.len(),
                    order.len()
                )),
                at: at(start, line.len()),
                help: None,
            });
        }
        let mut x = vec![Rat::default(); p.n()];
        let mut off = 0;
        for (k, cell) in cells.iter().enumerate() {
            let lead = cell.len() - cell.trim_start().len();
            x[order[k]] = parse_rational(cell).map_err(|e| InputError {
                kind: InputErrorKind::Number(e.to_string()),
                at: at(start + off + lead, cell.trim().len()),
                help: None,
            })?;
            off += cell.len() + 1;
        }
        out.push(x);
    }
    Ok(out)
}
