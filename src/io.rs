//! Reading the user's other files: plans (JSON) and traces (CSV or JSON), with exact
//! numbers and located errors.
//!
//! * Plan: `{"leader": [[...], ...], "follower": [[...], ...]}` (`follower` optional);
//!   one inner list per time step `0..N`, numbers as JSON numbers (read from their
//!   text, exactly) or strings (`"1/8"`, `"1.6e-7"`).
//! * Trace: CSV with a header row naming every state variable (any order) and one row
//!   per time step from 0; or JSON `{"states": [[...], ...]}` in the problem's state order.
//!
//! Every input file is read through [`read_input`]: at most [`input_limit`] bytes
//! (default [`DEFAULT_INPUT_LIMIT`], 64 MiB; the command line sets it from the
//! environment variable [`INPUT_LIMIT_ENV`]), so that `/dev/zero` or a runaway file is
//! refused at once instead of filling memory. Every JSON input is checked for duplicate
//! keys ([`check_unique_keys`]): JSON readers disagree on which copy wins (serde_json
//! silently keeps the last), so a file with two `"leader"` keys means nothing definite.
//!
//! Every output file goes through [`write_atomic`]: written to a temporary file beside
//! it and renamed into place, so a failed write (full disk, file-size limit) leaves the
//! previous file as it was and no fragment behind. [`check_writable`] checks an output
//! path before a run starts.

use std::collections::HashSet;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde_json::Value;
use thiserror::Error;

use crate::diag::{render, Location, Span};
use crate::dynamics::{Sequence, Trajectory};
use crate::interrupt::show_size;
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
    /// The file is larger than [`input_limit`].
    #[error("the file is larger than the input limit of {}", show_size(*.0))]
    TooLarge(u64),
    /// A JSON object with the same key twice.
    #[error("duplicate key `{0}`")]
    DuplicateKey(String),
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

/// The default of [`input_limit`]: 64 MiB.
pub const DEFAULT_INPUT_LIMIT: u64 = 64 << 20;

/// The environment variable from which the command line takes [`input_limit`]: a number
/// of bytes, optionally with a binary suffix `K`, `M` or `G` (`STACKSTL_MAX_INPUT=256M`).
pub const INPUT_LIMIT_ENV: &str = "STACKSTL_MAX_INPUT";

static INPUT_LIMIT: AtomicU64 = AtomicU64::new(DEFAULT_INPUT_LIMIT);

/// The largest input file [`read_input`] accepts, in bytes (process-wide; default
/// [`DEFAULT_INPUT_LIMIT`]).
pub fn input_limit() -> u64 {
    INPUT_LIMIT.load(Ordering::Relaxed)
}

/// Sets [`input_limit`] (process-wide).
pub fn set_input_limit(bytes: u64) {
    INPUT_LIMIT.store(bytes, Ordering::Relaxed);
}

/// Parses a size: a positive number of bytes, optionally followed by `K`, `M` or `G`
/// (binary: KiB, MiB, GiB; an optional `iB` or `B` after it is accepted).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let digits = t.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let unit = t[digits.len()..].to_ascii_uppercase();
    let shift = match unit.as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        _ => {
            return Err(format!(
                "unknown unit `{}` in `{text}` (expected K, M or G)",
                &t[digits.len()..]
            ))
        }
    };
    let n: u64 = digits
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a size (expected e.g. 64M or 1048576)"))?;
    match n.checked_mul(1 << shift) {
        Some(0) => Err(format!("the size `{text}` must be positive")),
        Some(b) => Ok(b),
        None => Err(format!("the size `{text}` is too large")),
    }
}

/// Reads an input file as UTF-8 text, refusing one larger than [`input_limit`] without
/// reading more than one byte past the limit (`/dev/zero` is refused at once).
pub fn read_input(path: &Path) -> Result<String, InputError> {
    let name = path.display().to_string();
    let err = |kind| InputError {
        kind,
        at: Location::file_only(&name),
        help: None,
    };
    let limit = input_limit();
    let too_large = || {
        InputError {
        kind: InputErrorKind::TooLarge(limit),
        at: Location::file_only(&name),
        help: Some(format!(
            "raise the limit with --max-input (e.g. --max-input 512M) or the environment variable {INPUT_LIMIT_ENV}"
        )),
    }
    };
    let file = std::fs::File::open(path).map_err(|e| err(InputErrorKind::Io(e.to_string())))?;
    let meta = file
        .metadata()
        .map_err(|e| err(InputErrorKind::Io(e.to_string())))?;
    if meta.is_dir() {
        return Err(err(InputErrorKind::Io("it is a directory".into())));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| err(InputErrorKind::Io(e.to_string())))?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|e| {
        err(InputErrorKind::Io(format!(
            "the file is not UTF-8 text ({e})"
        )))
    })
}

fn read(path: &Path) -> Result<(String, String), InputError> {
    let name = path.display().to_string();
    let text = read_input(path)?;
    Ok((name, text))
}

fn parse_json(name: &str, text: &str) -> Result<Value, InputError> {
    let v = serde_json::from_str(text).map_err(|e| {
        let offset = offset_of(text, e.line(), e.column());
        InputError {
            kind: InputErrorKind::Json(strip_position(&e.to_string())),
            at: Location::of(name, text, Span::new(offset, offset + 1)),
            help: None,
        }
    })?;
    check_unique_keys(name, text)?;
    Ok(v)
}

/// Rejects JSON text in which some object has the same key twice (after unescaping:
/// `"leader"` and `"le\u0061der"` are the same key), located at the second copy.
/// Text that is not JSON passes: its syntax error is the caller's JSON reader's to
/// report. For every JSON input (plans, traces, follower sequences, certificates).
pub fn check_unique_keys(name: &str, text: &str) -> Result<(), InputError> {
    use serde::de::DeserializeSeed;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut de = serde_json::Deserializer::from_str(text);
    match UniqueKeys.deserialize(&mut de) {
        Ok(()) => Ok(()),
        Err(e) if e.classify() == serde_json::error::Category::Data => {
            let msg = strip_position(&e.to_string());
            let key = msg
                .strip_prefix(DUPLICATE)
                .map(str::to_string)
                .unwrap_or(msg);
            // serde_json reports the position just after the key's closing quote
            let end = offset_of(text, e.line(), e.column()) + 1;
            let start = text[..end.min(text.len())]
                .trim_end_matches('"')
                .rfind('"')
                .unwrap_or(end.saturating_sub(1));
            Err(InputError {
                kind: InputErrorKind::DuplicateKey(key),
                at: Location::of(name, text, Span::new(start, end)),
                help: Some("each key may appear only once in an object".into()),
            })
        }
        Err(_) => Ok(()),
    }
}

/// The prefix of [`UniqueKeys`]' error message (the key follows).
const DUPLICATE: &str = "\u{0}duplicate key ";

/// A serde visitor that walks any JSON value and fails at a repeated key.
struct UniqueKeys;

impl<'de> serde::de::DeserializeSeed<'de> for UniqueKeys {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for UniqueKeys {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while seq.next_element_seed(UniqueKeys)?.is_some() {}
        Ok(())
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(k) = map.next_key::<String>()? {
            if seen.contains(&k) {
                return Err(serde::de::Error::custom(format!("{DUPLICATE}{k}")));
            }
            map.next_value_seed(UniqueKeys)?;
            seen.insert(k);
        }
        Ok(())
    }
}

/// Checks, before a run, that `path` can be written as an output file: its folder
/// exists and accepts a new file (tried by creating and removing one), and the path is
/// not a folder or a read-only file. The message says what is wrong.
pub fn check_writable(path: &Path) -> Result<(), String> {
    let target = resolve_link(path);
    if target.as_os_str().is_empty() || target.is_dir() {
        return Err(format!("{} is a directory, not a file", path.display()));
    }
    if let Ok(m) = std::fs::metadata(&target) {
        if m.permissions().readonly() {
            return Err(format!("{} is read-only", path.display()));
        }
    }
    let dir = folder_of(&target);
    if !dir.is_dir() {
        return Err(format!(
            "the folder {} does not exist",
            if dir.as_os_str() == "." {
                ".".into()
            } else {
                dir.display().to_string()
            }
        ));
    }
    let probe = temp_beside(&target);
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!("cannot create a file in {}: {e}", dir.display())),
    }
}

/// Writes `bytes` to `path` atomically: into a new temporary file in the same folder,
/// flushed to disk, then renamed over `path`. On any failure the temporary file is
/// removed and `path` is left as it was. A symbolic link is followed (its target is
/// replaced, not the link); the permissions of a file replaced are kept.
///
/// A write beyond the process's file-size limit (`ulimit -f`) fails here with `EFBIG`
/// only if `SIGXFSZ` is ignored, as the command line does; otherwise the signal ends
/// the process (the previous file is still intact, the temporary one is left).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let target = resolve_link(path);
    let tmp = temp_beside(&target);
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)?;
    let written = (|| {
        if let Ok(m) = std::fs::metadata(&target) {
            f.set_permissions(m.permissions())?;
        }
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, &target)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// `path`, or the file a symbolic link at `path` points to.
fn resolve_link(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

/// The folder a file path is in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A fresh temporary name beside `path`: `.NAME.PID-N.tmp` in the same folder, so that
/// the rename into place never crosses file systems.
fn temp_beside(path: &Path) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let n = N.fetch_add(1, Ordering::Relaxed);
    folder_of(path).join(format!(".{name}.{}-{n}.tmp", std::process::id()))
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

/// Reads a plan for `p`: JSON (as [`load_plan`]), or a CSV whose header names every
/// leader input (and optionally every follower input), one row per step `0..N`, with an
/// optional leading time column, as a floating-point solver's script writes it.
pub fn load_plan_for(path: &Path, p: &Problem) -> Result<Plan, InputError> {
    let (name, text) = read(path)?;
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    // JSON (an object, or anything else JSON starts with, for its own error), else CSV
    if body.trim_start().starts_with(['{', '[', '"']) {
        return plan_from_str(&name, &text);
    }
    csv_plan(&name, body, p)
}

fn csv_plan(name: &str, text: &str, p: &Problem) -> Result<Plan, InputError> {
    let (m, n) = (p.leader_inputs.len(), p.follower_inputs.len());
    let names: Vec<String> = p
        .leader_inputs
        .iter()
        .chain(&p.follower_inputs)
        .cloned()
        .collect();
    let t = csv_table(name, text, &names, "leader or follower input", "the plan")?;
    let has = |i: usize| t.order.contains(&i);
    let leader_missing: Vec<&str> = (0..m)
        .filter(|&i| !has(i))
        .map(|i| names[i].as_str())
        .collect();
    let followers = (m..m + n).filter(|&i| has(i)).count();
    let why = if !leader_missing.is_empty() {
        Some(format!(
            "the header lacks the leader inputs {}",
            leader_missing.join(", ")
        ))
    } else if followers != 0 && followers != n {
        Some(format!(
            "the header names some follower inputs, not all: {}",
            p.follower_inputs.join(", ")
        ))
    } else {
        None
    };
    if let Some(why) = why {
        return Err(InputError {
            kind: InputErrorKind::Csv(why),
            at: t.header,
            help: None,
        });
    }
    let split = |r: &Vec<Rat>, range: std::ops::Range<usize>| r[range].to_vec();
    Ok(Plan {
        leader: t.rows.iter().map(|r| split(r, 0..m)).collect(),
        follower: (followers == n && n > 0)
            .then(|| t.rows.iter().map(|r| split(r, m..m + n)).collect()),
    })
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
    let t = csv_table(name, text, &p.state, "state variable", "the trace")?;
    if t.order.len() != p.n() {
        let missing: Vec<&str> = (0..p.n())
            .filter(|i| !t.order.contains(i))
            .map(|i| p.state[i].as_str())
            .collect();
        return Err(InputError {
            kind: InputErrorKind::Csv(format!(
                "the header lacks the state variables {}",
                missing.join(", ")
            )),
            at: t.header,
            help: None,
        });
    }
    Ok(t.rows)
}

/// A CSV table of named columns: which of `names` its header has (in its order), the
/// header's place, and a row of `names.len()` numbers per line (zero where a column is
/// absent).
struct CsvTable {
    order: Vec<usize>,
    header: Location,
    rows: Vec<Vec<Rat>>,
}

/// Reads a CSV table whose header names some of `names` (each at most once), after an
/// optional leading time column; `what` names a column in errors, `whole` the file.
fn csv_table(
    name: &str,
    text: &str,
    names: &[String],
    what: &str,
    whole: &str,
) -> Result<CsvTable, InputError> {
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
            format!("{whole} is empty"),
            Some("expected a header row of names, then one row per time step"),
        ));
    };
    let mut order = Vec::new();
    let mut col_off = 0;
    // a leading time column (RTAMT and Breach exports), when not a state's name
    let first = header.split(',').next().unwrap_or("").trim();
    let timed = is_time_name(first) && !names.iter().any(|s| s == first);
    for (c, cell) in header.split(',').enumerate() {
        if timed && c == 0 {
            col_off += cell.len() + 1;
            continue;
        }
        let n = cell.trim();
        let lead = cell.len() - cell.trim_start().len();
        let Some(i) = names.iter().position(|s| s == n) else {
            return Err(InputError {
                kind: InputErrorKind::Csv(format!("`{n}` in the header is not a {what}")),
                at: at(hstart + col_off + lead, n.len()),
                help: Some(format!("expected a header naming: {}", names.join(","))),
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
    let skip = usize::from(timed);
    let mut out = Vec::new();
    let mut times: Vec<Rat> = Vec::new();
    for (start, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != order.len() + skip {
            return Err(InputError {
                kind: InputErrorKind::Csv(format!(
                    "row has {} values, expected {}",
                    cells.len(),
                    order.len() + skip
                )),
                at: at(start, line.len()),
                help: None,
            });
        }
        let mut x = vec![Rat::default(); names.len()];
        let mut off = 0;
        for (k, cell) in cells.iter().enumerate() {
            let lead = cell.len() - cell.trim_start().len();
            // located only on an error: a location scans the text (linear in the file)
            let (pos, len) = (start + off + lead, cell.trim().len());
            let here = || at(pos, len);
            let v = parse_rational(cell).map_err(|e| InputError {
                kind: InputErrorKind::Number(e.to_string()),
                at: here(),
                help: None,
            })?;
            off += cell.len() + 1;
            if k < skip {
                check_time(first, &times, &v).map_err(|why| InputError {
                    kind: InputErrorKind::Csv(why),
                    at: here(),
                    help: Some(format!(
                        "rows are the system's steps 0, 1, 2, …; a time column `{first}` must read 0, d, 2d, … (any step d > 0, e.g. a sampling period)"
                    )),
                })?;
                times.push(v);
            } else {
                x[order[k - skip]] = v;
            }
        }
        out.push(x);
    }
    Ok(CsvTable {
        order,
        header: at(hstart, header.len()),
        rows: out,
    })
}

/// The names a trace's leading time column may have (RTAMT, Breach, S-TaLiRo exports).
const TIME_NAMES: &[&str] = &["t", "time", "timestamp", "step", "k"];

fn is_time_name(n: &str) -> bool {
    TIME_NAMES.iter().any(|t| t.eq_ignore_ascii_case(n))
}

/// The next value `v` of a time column after `seen`: rows are steps, so the column must be
/// `0, d, 2d, …` for one `d > 0` (docs/DESIGN.md §4 "Traces"); `Err`: why not.
fn check_time(name: &str, seen: &[Rat], v: &Rat) -> Result<(), String> {
    use num_traits::{Signed, Zero};
    let k = seen.len();
    let fmt = crate::rational::format_rational;
    match seen {
        [] if !v.is_zero() => Err(format!(
            "the time column `{name}` starts at {}, expected 0 (the first row is step 0)",
            fmt(v)
        )),
        [] => Ok(()),
        [_] if !v.is_positive() => Err(format!(
            "the time column `{name}` must increase: {} after 0",
            fmt(v)
        )),
        [_] => Ok(()),
        [_, d, ..] => {
            let want = d * Rat::from_integer(k.into());
            if *v == want {
                Ok(())
            } else {
                Err(format!(
                    "the time column `{name}` is not uniform: row {k} reads {}, expected {} (step {})",
                    fmt(v),
                    fmt(&want),
                    fmt(d)
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leading_time_column_is_read_and_checked() {
        let p = crate::problem::Problem::load(std::path::Path::new(
            "problems/small/cooperative_1d.toml",
        ))
        .unwrap();
        let x = |r: &Vec<Rat>| crate::rational::format_rational(&r[0]);
        for header in ["t", "time", "Time", "timestamp"] {
            let tr = trace_from_str("t.csv", &format!("{header},x\n0,0\n1,1\n2,2\n"), &p).unwrap();
            assert_eq!(
                tr.iter().map(x).collect::<Vec<_>>(),
                ["0", "1", "2"],
                "{header}"
            );
        }
        // a sampling period: rows are still steps
        let tr = trace_from_str("t.csv", "time,x\n0,0\n0.1,1\n0.2,2\n", &p).unwrap();
        assert_eq!(tr.len(), 3);
        for (bad, why) in [
            ("t,x\n1,0\n2,1\n", "starts at 1"),
            ("t,x\n0,0\n0,1\n", "must increase"),
            (
                "t,x\n0,0\n1,1\n3,2\n",
                "not uniform: row 2 reads 3, expected 2",
            ),
            ("t,x\n0,0\n1\n", "row has 1 values, expected 2"),
        ] {
            let e = trace_from_str("t.csv", bad, &p).unwrap_err();
            assert!(e.to_string().contains(why), "{bad:?}: {e}");
        }
        // a column `t` elsewhere, or not first, is still not a state
        assert!(trace_from_str("t.csv", "x,t\n0,0\n", &p).is_err());
    }

    #[test]
    fn sizes() {
        assert_eq!(parse_size("64M"), Ok(64 << 20));
        assert_eq!(parse_size("512k"), Ok(512 << 10));
        assert_eq!(parse_size("1GiB"), Ok(1 << 30));
        assert_eq!(parse_size("1000"), Ok(1000));
        assert!(parse_size("0").is_err());
        assert!(parse_size("lots").is_err());
        assert!(parse_size("5T").is_err());
        assert!(parse_size("99999999999999999999G").is_err());
    }

    #[test]
    fn duplicate_keys_are_found_at_any_depth() {
        assert!(check_unique_keys("f", r#"{"a": 1, "b": {"a": 2}, "c": [{"a": 3}]}"#).is_ok());
        let e = check_unique_keys("f", r#"{"a": 1, "b": [{"x": 1, "x": 2}]}"#).unwrap_err();
        assert_eq!(e.kind, InputErrorKind::DuplicateKey("x".into()));
        assert_eq!((e.at.line, e.at.column), (1, 25));
        let e = check_unique_keys("f", "{\"a\": 1,\n \"\\u0061\": 2}").unwrap_err();
        assert_eq!(e.kind, InputErrorKind::DuplicateKey("a".into()));
        assert_eq!(e.at.line, 2);
        // big and exact numbers pass through the walk (serde_json's arbitrary precision)
        assert!(check_unique_keys(
            "f",
            r#"{"n": 1e400, "m": 0.1, "k": -12345678901234567890123}"#
        )
        .is_ok());
        // not JSON: left to the caller's reader
        assert!(check_unique_keys("f", "{oops").is_ok());
        let e = plan_from_str("p", r#"{"leader": [[0]], "leader": [[1]]}"#).unwrap_err();
        assert_eq!(e.kind, InputErrorKind::DuplicateKey("leader".into()));
    }

    #[test]
    fn atomic_writes_replace_or_keep() {
        let dir = std::env::temp_dir().join(format!("stackstl-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("out.json");
        write_atomic(&f, b"one").unwrap();
        write_atomic(&f, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "two");
        assert!(check_writable(&f).is_ok());
        assert!(check_writable(&dir).unwrap_err().contains("is a directory"));
        let missing = dir.join("missing").join("x.json");
        assert!(check_writable(&missing)
            .unwrap_err()
            .contains("does not exist"));
        assert!(write_atomic(&missing, b"x").is_err());
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["out.json"], "no temporary file is left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
