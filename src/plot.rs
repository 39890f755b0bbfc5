//! Pictures of a certificate (SVG, drawn with `plotters`): the trajectories in a 2-D
//! projection of the state space with every region the specs mention
//! ([`trajectories_svg`]), and each spec's robustness over time ([`timeline_svg`]).
//!
//! What is drawn, from the certificate and its problem:
//! * the workspace (the state bounds of the two axes, and the extra state constraints
//!   over them) and every region the leader's and the follower's specs mention — named
//!   regions and inline state formulas — as exact polygons (negation normal form, then
//!   one cell per disjunct, each clipped to the view in rationals; only the vertices
//!   become `f64`). Constraints on other coordinates are ignored and listed; a region
//!   relating several agents (e.g. a follow distance) is listed as not drawn;
//! * the plays, replayed exactly and converted to `f64` for drawing only: the leader's
//!   plan against the follower's fallback, against the witness (cooperative), the
//!   worst-case best response and the refuting response when the certificate has them,
//!   and every counterexample of the synthesis history (faded, numbered by iteration).
//!   The certificate keeps the follower sequences but not the intermediate plans, so a
//!   counterexample is drawn as its follower sequence replayed against the **final** plan;
//! * the start `x[0]` and time stamps along the main play;
//! * for a state `x1, y1, x2, y2, …` one trajectory per agent, coloured by who moves it.
//!
//! Text is emitted as SVG `<text>` without measuring (plotters without a font backend;
//! no system font is read). plotters gives SVG elements no identifiers, so every drawn
//! object is bracketed by invisible marker texts that `finish` rewrites into
//! `<g id=… class=…>` groups: `trajectory`, `region`, `workspace`, `start`, `signal`,
//! `window` (see the tests for the exact structure). Floating point here never decides
//! a verdict.

mod geometry;

use std::fmt::Write as _;

use num_traits::ToPrimitive;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use thiserror::Error;

use crate::certificate::{seq_in, Certificate};
use crate::dynamics::{self, Sequence, Trajectory};
use crate::problem::Problem;
use crate::rational::{approx_decimal, parse_rational, Rat};
use crate::stl::{self, Core, Formula, Kind};
use geometry::{Axis, Controller, Plane};

/// What can go wrong when plotting.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PlotError {
    /// `--axes` names something that is not a state variable (nor `t`), or the same twice.
    #[error("{0}")]
    Axes(String),
    /// The certificate does not fit the problem (malformed numbers, wrong shapes).
    #[error("the certificate does not fit the problem: {0}")]
    Certificate(String),
    /// The drawing backend failed.
    #[error("cannot draw: {0}")]
    Draw(String),
}

/// Options of both views.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotOptions {
    /// The two coordinates to draw (state names, or `t` for time); default: the first
    /// two position-like state names (`x`, `y`, `x1`, `pos_y`, …), else the first two
    /// states, else time and the only state.
    pub axes: Option<[String; 2]>,
    /// Width and height in pixels (default 1160 × 800).
    pub size: (u32, u32),
}

impl Default for PlotOptions {
    fn default() -> PlotOptions {
        PlotOptions {
            axes: None,
            size: (1160, 800),
        }
    }
}

/// Parses `--axes x,y`.
pub fn parse_axes(text: &str) -> Result<[String; 2], PlotError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] if !a.is_empty() && !b.is_empty() => Ok([a.to_string(), b.to_string()]),
        _ => Err(PlotError::Axes(format!(
            "--axes expects two names separated by a comma (e.g. `x,y`), found `{text}`"
        ))),
    }
}

// ---------------------------------------------------------------------------------
// Plays

/// Which play of the certificate a trajectory is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Witness,
    Refuting,
    Fallback,
    Worst,
    Counterexample,
}

impl Role {
    fn class(self) -> &'static str {
        match self {
            Role::Witness => "witness",
            Role::Refuting => "refuting",
            Role::Fallback => "fallback",
            Role::Worst => "worst-case",
            Role::Counterexample => "counterexample",
        }
    }
    fn label(self, verdict: &str) -> &'static str {
        match self {
            Role::Witness => "plan + follower witness (successful response)",
            Role::Refuting => "plan + refuting follower response",
            Role::Fallback if verdict == "antagonistic" => {
                "the play: plan + follower fallback (the follower cannot succeed)"
            }
            Role::Fallback => "plan + follower fallback",
            Role::Worst => "plan + worst-case best response",
            Role::Counterexample => "counterexamples (by iteration) vs the final plan",
        }
    }
}

struct Play {
    role: Role,
    /// The iteration tag of a counterexample (`3`, or `c3` / `a3` under `auto`).
    tag: Option<String>,
    follower: Sequence,
    exact: Trajectory,
    traj: Vec<Vec<f64>>,
}

fn f(r: &Rat) -> f64 {
    r.to_f64().unwrap_or(f64::NAN)
}

fn seq(s: &[Vec<String>], what: &str) -> Result<Sequence, PlotError> {
    seq_in(s).ok_or_else(|| PlotError::Certificate(format!("the {what} has a malformed number")))
}

/// The plan and every play of the certificate, most important first (the main play is
/// the refuting response, else the witness, else the fallback play).
fn plays(p: &Problem, c: &Certificate) -> Result<Vec<Play>, PlotError> {
    let Some(plan) = &c.leader_plan else {
        return Ok(Vec::new());
    };
    let plan = seq(plan, "leader plan")?;
    let mut out: Vec<Play> = Vec::new();
    let mut add = |role: Role, tag: Option<String>, follower: Sequence| -> Result<(), PlotError> {
        if role != Role::Counterexample && out.iter().any(|q| q.follower == follower) {
            return Ok(());
        }
        let exact = dynamics::simulate(p, &plan, &follower)
            .map_err(|e| PlotError::Certificate(e.to_string()))?;
        let traj = exact.iter().map(|x| x.iter().map(f).collect()).collect();
        out.push(Play {
            role,
            tag,
            follower,
            exact,
            traj,
        });
        Ok(())
    };
    // A refuted certificate's witness, if any, is its refuting response: drawn as that.
    if let Some(w) = &c.counterexample {
        add(Role::Refuting, None, seq(w, "counterexample")?)?;
    }
    if let Some(w) = &c.follower_witness {
        add(Role::Witness, None, seq(w, "follower witness")?)?;
    }
    add(Role::Fallback, None, seq(&c.fallback, "fallback")?)?;
    if let Some(w) = c.worst_case.as_ref().and_then(|w| w.response.as_ref()) {
        add(Role::Worst, None, seq(w, "worst-case response")?)?;
    }
    let kinds: std::collections::BTreeSet<&str> = c
        .counterexamples
        .iter()
        .filter_map(|x| x.broke.split_once(':').map(|(k, _)| k))
        .collect();
    for x in &c.counterexamples {
        let tag = match x.broke.split_once(':') {
            Some((k, _)) if kinds.len() > 1 => format!("{}{}", &k[..1], x.iteration),
            _ => x.iteration.to_string(),
        };
        add(
            Role::Counterexample,
            Some(tag),
            seq(&x.follower, "counterexample")?,
        )?;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------
// SVG groups

const MARK: &str = "stackstl-mark:";
const END: &str = "stackstl-end";

/// Attributes of the groups opened so far (the markers in the SVG index into this).
#[derive(Default)]
struct Groups(Vec<String>);

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// The font family written into the SVG: a list, so that viewers and rasterizers
/// without a `sans-serif` alias still find a common font.
const FAMILY: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

const MARK_COLOUR: RGBAColor = RGBAColor(0, 0, 0, 0.01);

fn marker_style() -> TextStyle<'static> {
    TextStyle::from((FAMILY, 1).into_font()).color(&MARK_COLOUR)
}

impl Groups {
    /// Opens a group `<g attrs><title>title</title>`.
    fn open(&mut self, root: &Area, attrs: &str, title: &str) -> Result<(), PlotError> {
        let i = self.0.len();
        self.0
            .push(format!("<g {attrs}><title>{}</title>", esc(title)));
        root.draw_text(&format!("{MARK}{i}"), &marker_style(), (0, 0))
            .map_err(draw_err)
    }
    fn close(&mut self, root: &Area) -> Result<(), PlotError> {
        root.draw_text(END, &marker_style(), (0, 0))
            .map_err(draw_err)
    }
}

/// Rewrites the marker texts into `<g>` … `</g>`.
fn finish(svg: &str, groups: &Groups) -> String {
    let mut out = String::with_capacity(svg.len());
    let mut rest = svg;
    while let Some(at) = rest.find("stackstl-") {
        let open = rest[..at].rfind("<text").unwrap_or(at);
        let close = rest[at..]
            .find("</text>")
            .map_or(at, |i| at + i + "</text>".len());
        let close = if rest[close..].starts_with('\n') {
            close + 1
        } else {
            close
        };
        out.push_str(&rest[..open]);
        let token = rest[at..].split_whitespace().next().unwrap_or("");
        if let Some(i) = token.strip_prefix(MARK) {
            let i: usize = i.parse().unwrap_or(usize::MAX);
            out.push_str(groups.0.get(i).map_or("<g>", String::as_str));
            out.push('\n');
        } else {
            out.push_str("</g>\n");
        }
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

// ---------------------------------------------------------------------------------
// Style

const LEADER: RGBColor = RGBColor(31, 95, 168);
const FOLLOWER: RGBColor = RGBColor(224, 123, 0);
const BOTH: RGBColor = RGBColor(46, 139, 87);
const WORST: RGBColor = RGBColor(192, 57, 43);
const GREY: RGBColor = RGBColor(110, 110, 110);
const LEADER_AGENTS: [RGBColor; 3] = [
    RGBColor(31, 95, 168),
    RGBColor(42, 157, 143),
    RGBColor(94, 60, 153),
];
const FOLLOWER_AGENTS: [RGBColor; 3] = [
    RGBColor(224, 123, 0),
    RGBColor(192, 57, 43),
    RGBColor(184, 134, 11),
];
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 95, 168),
    RGBColor(224, 123, 0),
    RGBColor(46, 139, 87),
    RGBColor(192, 57, 43),
    RGBColor(94, 60, 153),
    RGBColor(140, 86, 75),
];

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

fn bold(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size, FontStyle::Bold).into_font())
}

/// How a (play, agent) line looks: colour, width, dash pattern, opacity.
fn line_style(role: Role, agent_colour: Option<RGBColor>) -> (RGBColor, u32, &'static str, f64) {
    let dash = match role {
        Role::Witness | Role::Refuting => "",
        Role::Fallback if agent_colour.is_some() => "8 5",
        Role::Fallback => "",
        Role::Worst => "2 4",
        Role::Counterexample => "",
    };
    let colour = agent_colour.unwrap_or(match role {
        Role::Witness => FOLLOWER,
        Role::Refuting | Role::Worst => WORST,
        Role::Fallback => LEADER,
        Role::Counterexample => GREY,
    });
    match role {
        Role::Counterexample => (agent_colour.unwrap_or(GREY), 1, dash, 0.3),
        Role::Worst => (colour, 2, dash, 1.0),
        _ => (colour, 3, dash, 1.0),
    }
}

fn agent_colours(plane: &Plane) -> Vec<RGBColor> {
    let (mut nl, mut nf) = (0, 0);
    plane
        .agents
        .iter()
        .map(|g| match g.controller {
            Controller::Leader => {
                nl += 1;
                LEADER_AGENTS[(nl - 1) % 3]
            }
            Controller::Follower => {
                nf += 1;
                FOLLOWER_AGENTS[(nf - 1) % 3]
            }
            Controller::Both => BOTH,
            Controller::Neither => GREY,
        })
        .collect()
}

fn owner_colour(o: geometry::Owners) -> RGBColor {
    match (o.leader, o.follower) {
        (true, false) => LEADER,
        (false, true) => FOLLOWER,
        _ => BOTH,
    }
}

/// Word-wraps `text` to lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("non-empty");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n - 1).collect::<String>())
    }
}

/// A value for humans, with its relation: `= 1`, `= -3/2` when short, else `≈ 0.3094`.
fn show(r: &Rat) -> String {
    let exact = crate::rational::format_rational(r);
    if exact.len() <= 8 {
        format!("= {exact}")
    } else {
        format!("≈ {}", approx_decimal(r, 6))
    }
}

/// `name: verdict` and the certified worst case, for titles.
fn headline(p: &Problem, c: &Certificate) -> (String, Option<String>) {
    let title = format!("{}: {}", p.name, c.verdict);
    let wc = c.worst_case.as_ref().map(|w| {
        let shown = |x: &str| parse_rational(x).map_or_else(|_| format!("= {x}"), |r| show(&r));
        format!(
            "worst case over best responses: ρ(φL) {}, cost {}",
            shown(&w.leader_robustness),
            shown(&w.cost)
        )
    });
    (title, wc)
}

/// A legend being written down the right-hand panel.
struct Legend<'a, 'b> {
    root: &'b Area<'a>,
    x: i32,
    y: i32,
    width: usize,
}

impl Legend<'_, '_> {
    fn heading(&mut self, s: &str) -> Result<(), PlotError> {
        self.y += 8;
        self.root
            .draw_text(s, &bold(17), (self.x, self.y))
            .map_err(draw_err)?;
        self.y += 24;
        Ok(())
    }
    fn text(&mut self, s: &str, indent: i32) -> Result<(), PlotError> {
        for line in wrap(s, self.width - indent as usize / 7) {
            self.root
                .draw_text(&line, &font(14), (self.x + indent, self.y))
                .map_err(draw_err)?;
            self.y += 18;
        }
        Ok(())
    }
    /// A short line sample (coloured, dashed via the group) and its text.
    fn line(
        &mut self,
        g: &mut Groups,
        colour: RGBColor,
        width: u32,
        dash: &str,
        opacity: f64,
        s: &str,
    ) -> Result<(), PlotError> {
        let mut attrs = "class=\"legend-line\" stroke-linecap=\"round\"".to_string();
        if !dash.is_empty() {
            let _ = write!(attrs, " stroke-dasharray=\"{dash}\"");
        }
        g.open(self.root, &attrs, s)?;
        let y = self.y + 7;
        self.root
            .draw(&PathElement::new(
                vec![(self.x, y), (self.x + 34, y)],
                colour.mix(opacity).stroke_width(width),
            ))
            .map_err(draw_err)?;
        g.close(self.root)?;
        self.text_after(s)
    }
    fn swatch(&mut self, colour: RGBColor, s: &str) -> Result<(), PlotError> {
        self.root
            .draw(&Rectangle::new(
                [(self.x + 4, self.y), (self.x + 30, self.y + 14)],
                colour.mix(0.25).filled(),
            ))
            .map_err(draw_err)?;
        self.root
            .draw(&Rectangle::new(
                [(self.x + 4, self.y), (self.x + 30, self.y + 14)],
                colour.stroke_width(2),
            ))
            .map_err(draw_err)?;
        self.text_after(s)
    }
    fn dot(&mut self, colour: RGBColor, s: &str) -> Result<(), PlotError> {
        self.root
            .draw(&Circle::new((self.x + 17, self.y + 7), 6, colour.filled()))
            .map_err(draw_err)?;
        self.text_after(s)
    }
    fn text_after(&mut self, s: &str) -> Result<(), PlotError> {
        let lines = wrap(s, self.width - 6);
        for (i, line) in lines.iter().enumerate() {
            self.root
                .draw_text(line, &font(14), (self.x + 44, self.y + i as i32 * 17))
                .map_err(draw_err)?;
        }
        self.y += 17 * lines.len() as i32 + 6;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------
// The trajectory view

fn coord(traj: &[f64], t: usize, ax: Axis) -> f64 {
    match ax {
        Axis::Time => t as f64,
        Axis::State(i) => traj[i],
    }
}

/// The view rectangle: the state bounds of the axes (over all agents), widened to the
/// data where a bound is missing or the data leaves it.
fn view(p: &Problem, plane: &Plane, plays: &[Play]) -> [[f64; 2]; 2] {
    let mut out = [[0.0; 2]; 2];
    for (k, range) in out.iter_mut().enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut blo, mut bhi) = (Some(f64::INFINITY), Some(f64::NEG_INFINITY));
        for g in &plane.agents {
            match g.axes[k] {
                Axis::Time => {
                    blo = blo.map(|v| v.min(0.0));
                    bhi = bhi.map(|v| v.max(p.horizon as f64));
                }
                Axis::State(i) => {
                    blo = blo
                        .zip(p.state_set.lower[i].as_ref())
                        .map(|(v, b)| v.min(f(b)));
                    bhi = bhi
                        .zip(p.state_set.upper[i].as_ref())
                        .map(|(v, b)| v.max(f(b)));
                    lo = lo.min(f(&p.initial[i]));
                    hi = hi.max(f(&p.initial[i]));
                }
            }
            for play in plays {
                for (t, x) in play.traj.iter().enumerate() {
                    let v = coord(x, t, g.axes[k]);
                    if v.is_finite() {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
        }
        let pad = |lo: f64, hi: f64| ((hi - lo) * 0.08).max(0.5);
        let (mut a, mut b) = (lo, hi);
        if !a.is_finite() {
            (a, b) = (-1.0, 1.0);
        }
        match (blo, bhi) {
            (Some(l), Some(h)) if l.is_finite() && h.is_finite() && l < h => {
                let d = pad(l, h) * 0.25;
                a = if a < l { a - d } else { l };
                b = if b > h { b + d } else { h };
            }
            _ => {
                let d = pad(a, b);
                a -= d;
                b += d;
            }
        }
        *range = [a, b];
    }
    out
}

/// A tick label: integers only on a time axis, else plotters' usual short form.
fn tick(v: f64, time: bool) -> String {
    if !time {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return if s == "-0" { "0".into() } else { s.into() };
    }
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// A step between time stamps: about five stamps along the horizon.
fn stamp_step(n: usize) -> usize {
    [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000]
        .into_iter()
        .find(|&s| n / s <= 6)
        .unwrap_or(n.max(1))
}

/// The trajectory view of a certificate: workspace, regions, plays, start, time stamps.
pub fn trajectories_svg(
    p: &Problem,
    c: &Certificate,
    opts: &PlotOptions,
) -> Result<String, PlotError> {
    let names = opts
        .axes
        .clone()
        .unwrap_or_else(|| geometry::default_axes(p));
    let plane = geometry::plane(p, &names).map_err(PlotError::Axes)?;
    let plays = plays(p, c)?;
    let view = view(p, &plane, &plays);
    let multi = plane.agents.len() > 1;
    let colours = agent_colours(&plane);

    let mut regions = Vec::new();
    geometry::spec_regions(p, &p.leader.formula, true, &mut regions).map_err(PlotError::Axes)?;
    geometry::spec_regions(p, &p.follower.formula, false, &mut regions).map_err(PlotError::Axes)?;

    let (w, h) = opts.size;
    // A square chart (equal units for equal ranges) and the legend beside it.
    let panel = w.saturating_sub(h * 77 / 80).max(w / 4);
    let mut svg = String::new();
    let mut g = Groups::default();
    let mut notes: Vec<String> = Vec::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (left, _) = root.split_horizontally(w - panel);
        let (title, wc) = headline(p, c);
        let mut chart = ChartBuilder::on(&left)
            .caption(&title, bold(24))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(62)
            .build_cartesian_2d(view[0][0]..view[0][1], view[1][0]..view[1][1])
            .map_err(draw_err)?;
        let axis_name = |k: usize| {
            let mut v: Vec<String> = Vec::new();
            for agent in &plane.agents {
                let n = match agent.axes[k] {
                    Axis::Time => "t".to_string(),
                    Axis::State(i) => p.state[i].clone(),
                };
                if !v.contains(&n) {
                    v.push(n);
                }
            }
            v.join(", ")
        };
        chart
            .configure_mesh()
            .x_desc(axis_name(0))
            .y_desc(axis_name(1))
            .axis_desc_style(bold(20))
            .label_style(font(16))
            .x_label_formatter(&|v| tick(*v, plane.agents[0].axes[0] == Axis::Time))
            .y_label_formatter(&|v| tick(*v, plane.agents[0].axes[1] == Axis::Time))
            .bold_line_style(BLACK.mix(0.08))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(draw_err)?;

        // Workspace: the extra state constraints over the axes (the box is the frame).
        if let Some(ws) = geometry::workspace(p, &plane, view) {
            g.open(&root, "class=\"workspace\"", "workspace X")?;
            let mut pts = ws.clone();
            pts.push(ws[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    BLACK.stroke_width(2),
                )))
                .map_err(draw_err)?;
            g.close(&root)?;
        }

        // Regions
        let mut used: Vec<(f64, f64)> = Vec::new();
        for (ri, r) in regions.iter().enumerate() {
            let proj = geometry::project(p, &plane, &r.core, view);
            if let Some(why) = &proj.not_drawn {
                notes.push(format!("{} not drawn: {why}.", shorten(&r.label, 40)));
                continue;
            }
            if !proj.ignored.is_empty() {
                notes.push(format!(
                    "{}: constraints on {} not shown.",
                    shorten(&r.label, 40),
                    proj.ignored.iter().cloned().collect::<Vec<_>>().join(", ")
                ));
            }
            let colour = owner_colour(r.owners);
            let owner = match (r.owners.leader, r.owners.follower) {
                (true, false) => "leader",
                (false, true) => "follower",
                _ => "leader follower",
            };
            for (ci, poly) in proj.polygons.iter().enumerate() {
                g.open(
                    &root,
                    &format!(
                        "id=\"region-{ri}-{ci}\" class=\"region {owner}\" data-region=\"{}\"",
                        esc(&r.label)
                    ),
                    &r.label,
                )?;
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly.clone(),
                        colour.mix(0.16).filled(),
                    )))
                    .map_err(draw_err)?;
                let mut outline = poly.clone();
                outline.push(poly[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        outline,
                        colour.mix(0.9).stroke_width(2),
                    )))
                    .map_err(draw_err)?;
                let label = if r.named {
                    r.label.clone()
                } else {
                    shorten(&r.label, 18)
                };
                let size = if r.named { 20 } else { 14 };
                // A box is labelled in its upper left corner (clear of most paths), any
                // other polygon at its vertex centroid.
                let (x0, x1, y0, y1) = poly.iter().fold(
                    (
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    ),
                    |(a, b, c, d), q| (a.min(q.0), b.max(q.0), c.min(q.1), d.max(q.1)),
                );
                let is_box = poly.len() == 4
                    && poly
                        .iter()
                        .all(|q| (q.0 == x0 || q.0 == x1) && (q.1 == y0 || q.1 == y1));
                let n = poly.len() as f64;
                let corners = [
                    ((x0, y1), (6, 5), (HPos::Left, VPos::Top)),
                    ((x0, y0), (6, -5), (HPos::Left, VPos::Bottom)),
                    ((x1, y1), (-6, 5), (HPos::Right, VPos::Top)),
                    ((x1, y0), (-6, -5), (HPos::Right, VPos::Bottom)),
                ];
                let free = corners.iter().find(|c| !used.contains(&c.0)).copied();
                let (at, offset, anchor) = if let (true, Some(corner)) = (is_box, free) {
                    used.push(corner.0);
                    corner
                } else {
                    let cx = poly.iter().map(|q| q.0).sum::<f64>() / n;
                    let cy = poly.iter().map(|q| q.1).sum::<f64>() / n;
                    ((cx, cy), (0, 0), (HPos::Center, VPos::Center))
                };
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(at)
                            + Text::new(
                                label,
                                offset,
                                bold(size).color(&colour).pos(Pos::new(anchor.0, anchor.1)),
                            ),
                    ))
                    .map_err(draw_err)?;
                g.close(&root)?;
            }
        }

        // Plays: decide which (play, agent) lines to draw (an agent's line identical to
        // one of a more important play is drawn once), then draw the least important first.
        let mut lines: Vec<(usize, usize)> = Vec::new();
        for (pi, play) in plays.iter().enumerate() {
            for (k, agent) in plane.agents.iter().enumerate() {
                let same = |q: &Play| {
                    (0..=p.horizon).all(|t| {
                        agent.axes.iter().all(|ax| match ax {
                            Axis::Time => true,
                            Axis::State(i) => q.exact[t][*i] == play.exact[t][*i],
                        })
                    })
                };
                if !lines.iter().any(|&(qi, qk)| qk == k && same(&plays[qi])) {
                    lines.push((pi, k));
                }
            }
        }
        for &(pi, k) in lines.iter().rev() {
            let play = &plays[pi];
            let agent = &plane.agents[k];
            let (colour, width, dash, opacity) = line_style(play.role, multi.then(|| colours[k]));
            let mut attrs = format!(
                "id=\"trajectory-{pi}-{k}\" class=\"trajectory {}\" data-agent=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
                play.role.class(),
                esc(&agent.key)
            );
            if let Some(tag) = &play.tag {
                let _ = write!(attrs, " data-iteration=\"{}\"", esc(tag));
            }
            if !dash.is_empty() {
                let _ = write!(attrs, " stroke-dasharray=\"{dash}\"");
            }
            let title = match &play.tag {
                Some(t) => format!("counterexample {t}"),
                None => play.role.label(&c.verdict).to_string(),
            };
            g.open(&root, &attrs, &title)?;
            let pts: Vec<(f64, f64)> = play
                .traj
                .iter()
                .enumerate()
                .map(|(t, x)| (coord(x, t, agent.axes[0]), coord(x, t, agent.axes[1])))
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts.clone(),
                    colour.mix(opacity).stroke_width(width),
                )))
                .map_err(draw_err)?;
            if pi == 0 {
                // Step dots and time stamps along the main play.
                chart
                    .draw_series(pts.iter().map(|&q| Circle::new(q, 3, colour.filled())))
                    .map_err(draw_err)?;
                let step = stamp_step(p.horizon);
                let time_axis = agent.axes.contains(&Axis::Time);
                if !time_axis {
                    let stamps = pts
                        .iter()
                        .enumerate()
                        .filter(|(t, _)| *t > 0 && (t % step == 0 || *t == p.horizon));
                    for (t, &q) in stamps {
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at(q)
                                    + Text::new(
                                        format!("t={t}"),
                                        (7, -16),
                                        font(14).color(&colour),
                                    ),
                            ))
                            .map_err(draw_err)?;
                    }
                }
            }
            if let Some(tag) = &play.tag {
                let end = *pts.last().expect("N >= 1");
                // Right of the end point, or left of it near the right edge.
                let right = end.0 > view[0][1] - 0.15 * (view[0][1] - view[0][0]);
                let (dx, h) = if right {
                    (-5, HPos::Right)
                } else {
                    (5, HPos::Left)
                };
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(end)
                            + Text::new(
                                tag.clone(),
                                (dx, 2),
                                font(12).color(&GREY.mix(0.8)).pos(Pos::new(h, VPos::Top)),
                            ),
                    ))
                    .map_err(draw_err)?;
            }
            g.close(&root)?;
        }

        // Start
        for agent in &plane.agents {
            let x0: Vec<f64> = p.initial.iter().map(f).collect();
            let q = (coord(&x0, 0, agent.axes[0]), coord(&x0, 0, agent.axes[1]));
            g.open(&root, "class=\"start\"", "start x[0]")?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(q)
                        + Circle::new((0, 0), 8, BLACK.filled())
                        + Circle::new((0, 0), 4, WHITE.filled()),
                ))
                .map_err(draw_err)?;
            g.close(&root)?;
        }

        // Legend panel
        let mut lg = Legend {
            root: &root,
            x: (w - panel) as i32 + 6,
            y: 24,
            width: (panel as usize).saturating_sub(24) / 7,
        };
        lg.heading(&c.verdict.to_uppercase())?;
        if let Some(wc) = &wc {
            lg.text(wc, 0)?;
        }
        if plays.is_empty() {
            lg.text("no leader plan in this certificate", 0)?;
        }
        lg.heading("Trajectories")?;
        let mut roles: Vec<Role> = Vec::new();
        for &(pi, _) in &lines {
            if !roles.contains(&plays[pi].role) {
                roles.push(plays[pi].role);
            }
        }
        for role in roles {
            let (colour, width, dash, opacity) = line_style(role, multi.then_some(BLACK));
            // A counterexample's sample line a little stronger than the faded lines.
            let (width, opacity) = if role == Role::Counterexample {
                (2, 0.6)
            } else {
                (width, opacity)
            };
            lg.line(&mut g, colour, width, dash, opacity, role.label(&c.verdict))?;
        }
        if multi {
            lg.heading("Agents")?;
            for (k, agent) in plane.agents.iter().enumerate() {
                let [a, b] = agent.axes.map(|ax| match ax {
                    Axis::Time => "t".to_string(),
                    Axis::State(i) => p.state[i].clone(),
                });
                lg.line(
                    &mut g,
                    colours[k],
                    3,
                    "",
                    1.0,
                    &format!("({a}, {b}): moved by the {}", agent.controller.as_str()),
                )?;
            }
        }
        lg.dot(BLACK, "start x[0]")?;
        if !plane.agents[0].axes.contains(&Axis::Time) && !plays.is_empty() {
            lg.text(
                &match stamp_step(p.horizon) {
                    1 => "t=k: time stamps at every step".to_string(),
                    k => format!("t=k: time stamps every {k} steps"),
                },
                0,
            )?;
        }
        if !regions.is_empty() {
            lg.heading("Regions")?;
            let mut kinds = Vec::new();
            for r in &regions {
                let k = (r.owners.leader, r.owners.follower);
                if !kinds.contains(&k) {
                    kinds.push(k);
                }
            }
            for (l, fo) in kinds {
                let (colour, s) = match (l, fo) {
                    (true, false) => (LEADER, "in the leader's spec φL"),
                    (false, true) => (FOLLOWER, "in the follower's spec φF"),
                    _ => (BOTH, "in both specs"),
                };
                lg.swatch(colour, s)?;
            }
        }
        if !notes.is_empty() || plays.iter().any(|q| q.role == Role::Counterexample) {
            lg.heading("Notes")?;
            for n in &notes {
                lg.text(&format!("• {n}"), 0)?;
            }
            if plays.iter().any(|q| q.role == Role::Counterexample) {
                lg.text(
                    "• counterexamples: the follower sequences of the synthesis history, replayed against the final plan",
                    0,
                )?;
            }
        }
        lg.y += 10;
        lg.text(&format!("problem: {}", p.source.path), 0)?;
        root.present().map_err(draw_err)?;
    }
    Ok(finish(&svg, &g))
}

// ---------------------------------------------------------------------------------
// The timeline view

/// One curve of the timeline: a conjunct of a spec and its robustness signal.
struct Signal {
    label: String,
    /// The window `[a, b]` of an outermost `F` / `G`, whose body the signal is.
    window: Option<(char, usize, usize)>,
    points: Vec<(f64, f64)>,
    /// The conjunct's exact robustness at `t = 0`.
    at0: String,
}

fn conjuncts(f: &Formula) -> Vec<&Formula> {
    match &f.kind {
        Kind::And(a, b) => {
            let mut v = conjuncts(a);
            v.extend(conjuncts(b));
            v
        }
        _ => vec![f],
    }
}

fn signals(p: &Problem, spec: &Formula, x: &Trajectory) -> Result<Vec<Signal>, PlotError> {
    let scope = p.scope();
    let resolve = |g: &Formula| {
        stl::resolve(g, &scope).map_err(|e| PlotError::Certificate(e.kind.to_string()))
    };
    let mut out = Vec::new();
    for c in conjuncts(spec) {
        let whole = resolve(c)?;
        let at0 = match stl::robustness(&whole, x, 0) {
            Ok(stl::Ext::Fin(r)) => show(&r),
            Ok(e) => format!("= {e}"),
            Err(e) => e.to_string(),
        };
        let (window, body): (_, Core) = match &c.kind {
            Kind::Eventually(iv, b) => (Some(('F', iv.a, iv.b)), resolve(b)?),
            Kind::Always(iv, b) => (Some(('G', iv.a, iv.b)), resolve(b)?),
            _ => (None, whole),
        };
        let last = x.len().saturating_sub(body.horizon());
        let points = (0..last)
            .filter_map(|t| match stl::robustness(&body, x, t) {
                Ok(stl::Ext::Fin(r)) => Some((t as f64, f(&r))),
                _ => None,
            })
            .collect();
        out.push(Signal {
            label: stl::print(c),
            window,
            points,
            at0,
        });
    }
    Ok(out)
}

/// The timeline view: for the leader's and the follower's spec, each top-level conjunct's
/// robustness over time on the main play (for `F[a,b] ψ` / `G[a,b] ψ`, the robustness of
/// `ψ` at every `t`, with the window `[a, b]` shaded).
pub fn timeline_svg(p: &Problem, c: &Certificate, opts: &PlotOptions) -> Result<String, PlotError> {
    let plays = plays(p, c)?;
    let (w, h) = opts.size;
    let panel = 380.min(w / 3);
    let mut svg = String::new();
    let mut g = Groups::default();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (title, wc) = headline(p, c);
        let Some(main) = plays.first() else {
            root.draw_text(&title, &bold(24), (20, 30))
                .map_err(draw_err)?;
            root.draw_text("no leader plan in this certificate", &font(18), (20, 70))
                .map_err(draw_err)?;
            root.present().map_err(draw_err)?;
            drop(root);
            return Ok(finish(&svg, &g));
        };
        let (top, body) = root.split_vertically(56);
        top.draw_text(
            &format!("{title} — robustness over time"),
            &bold(24),
            (20, 12),
        )
        .map_err(draw_err)?;
        let sub = format!(
            "play: {}{}",
            main.role.label(&c.verdict),
            wc.map(|s| format!("; {s}")).unwrap_or_default()
        );
        top.draw_text(&sub, &font(15), (20, 38)).map_err(draw_err)?;
        let panes = body.split_evenly((2, 1));
        let specs = [
            ("leader spec φL", &p.leader),
            ("follower spec φF", &p.follower),
        ];
        for (pane, (name, spec)) in panes.iter().zip(specs) {
            let sigs = signals(p, &spec.formula, &main.exact)?;
            let rho = match stl::robustness(&spec.core, &main.exact, 0) {
                Ok(stl::Ext::Fin(r)) => show(&r),
                Ok(e) => e.to_string(),
                Err(e) => e.to_string(),
            };
            let holds = stl::satisfied(&spec.core, &main.exact, 0).unwrap_or(false);
            let (lo, hi) = sigs
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            let pad = ((hi - lo) * 0.08).max(0.25);
            // One strip per windowed signal above the curves: its time window.
            let row = ((hi - lo) + 2.0 * pad) * 0.045;
            let strips = sigs.iter().filter(|s| s.window.is_some()).count() as f64;
            let top = hi + pad + row * strips;
            let (plot, legend) = pane.split_horizontally(w - panel);
            let mut chart = ChartBuilder::on(&plot)
                .caption(
                    format!(
                        "{name}: ρ {rho} ({})",
                        if holds { "satisfied" } else { "violated" }
                    ),
                    bold(18),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(62)
                .build_cartesian_2d(-0.5..p.horizon as f64 + 0.5, (lo - pad)..top)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc("t")
                .y_desc("robustness")
                .x_label_formatter(&|v| tick(*v, true))
                .axis_desc_style(bold(16))
                .label_style(font(14))
                .bold_line_style(BLACK.mix(0.08))
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-0.5, 0.0), (p.horizon as f64 + 0.5, 0.0)],
                    BLACK.mix(0.6).stroke_width(1),
                )))
                .map_err(draw_err)?;
            let mut strip = 0.0;
            for (i, s) in sigs.iter().enumerate() {
                let colour = PALETTE[i % PALETTE.len()];
                if let Some((_, a, b)) = s.window {
                    let y1 = top - strip * row - row * 0.15;
                    let y0 = y1 - row * 0.7;
                    strip += 1.0;
                    g.open(&root, "class=\"window\"", &format!("window of {}", s.label))?;
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(a as f64 - 0.3, y0), (b as f64 + 0.3, y1)],
                            colour.mix(0.85).filled(),
                        )))
                        .map_err(draw_err)?;
                    g.close(&root)?;
                }
            }
            for (i, s) in sigs.iter().enumerate() {
                let colour = PALETTE[i % PALETTE.len()];
                g.open(
                    &root,
                    &format!(
                        "class=\"signal\" data-formula=\"{}\" stroke-linejoin=\"round\"",
                        esc(&s.label)
                    ),
                    &s.label,
                )?;
                // The whole signal thin, the part inside its window thick.
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        s.points.clone(),
                        colour
                            .mix(if s.window.is_some() { 0.45 } else { 1.0 })
                            .stroke_width(2),
                    )))
                    .map_err(draw_err)?;
                if let Some((_, a, b)) = s.window {
                    let inside: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|q| q.0 >= a as f64 && q.0 <= b as f64)
                        .collect();
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            inside.clone(),
                            colour.stroke_width(4),
                        )))
                        .map_err(draw_err)?;
                    chart
                        .draw_series(inside.iter().map(|&q| Circle::new(q, 4, colour.filled())))
                        .map_err(draw_err)?;
                } else {
                    chart
                        .draw_series(s.points.iter().map(|&q| Circle::new(q, 3, colour.filled())))
                        .map_err(draw_err)?;
                }
                g.close(&root)?;
            }
            let mut lg = Legend {
                root: &root,
                x: (w - panel) as i32 + 6,
                y: legend.get_base_pixel().1 + 12,
                width: (panel as usize).saturating_sub(24) / 7,
            };
            for (i, s) in sigs.iter().enumerate() {
                let colour = PALETTE[i % PALETTE.len()];
                let what = match s.window {
                    Some(('F', a, b)) => {
                        format!(": body's ρ over t, needed at some t in [{a},{b}] (bar)")
                    }
                    Some((_, a, b)) => {
                        format!(": body's ρ over t, needed at all t in [{a},{b}] (bar)")
                    }
                    None => String::new(),
                };
                lg.line(
                    &mut g,
                    colour,
                    3,
                    "",
                    1.0,
                    &format!("{} (ρ {}){what}", shorten(&s.label, 60), s.at0),
                )?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    Ok(finish(&svg, &g))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_become_groups() {
        let mut g = Groups::default();
        g.0.push("<g class=\"a\"><title>A</title>".into());
        let svg = "<svg>\n<text x=\"0\" y=\"0\">\nstackstl-mark:0\n</text>\n<polyline points=\"1,2 \"/>\n<text x=\"0\">\nstackstl-end\n</text>\n</svg>\n";
        assert_eq!(
            finish(svg, &g),
            "<svg>\n<g class=\"a\"><title>A</title>\n<polyline points=\"1,2 \"/>\n</g>\n</svg>\n"
        );
    }

    #[test]
    fn axes_option() {
        assert_eq!(
            parse_axes("x, y").unwrap(),
            ["x".to_string(), "y".to_string()]
        );
        assert!(parse_axes("x").is_err());
        assert!(parse_axes("x,y,z").is_err());
        assert!(parse_axes(",y").is_err());
    }

    #[test]
    fn stamps_and_wrapping() {
        assert_eq!(stamp_step(2), 1);
        assert_eq!(stamp_step(25), 5);
        assert_eq!(stamp_step(100), 20);
        assert_eq!(wrap("a bb ccc dddd", 6), vec!["a bb", "ccc", "dddd"]);
        assert_eq!(shorten("abcdef", 4), "abc…");
    }
}
