//! The trajectory view ([`trajectories_svg`]): the workspace, every region the specs
//! mention, the plays of the certificate, the start and time stamps, and the legend.

use std::fmt::Write as _;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::geometry::{self, Axis, Plane, RegionRef};
use super::plays::{plays, Play, Role};
use super::svg::{
    agent_colours, bold, draw_err, esc, finish, font, headline, line_style, owner_colour, shorten,
    tick, Area, Chart, Groups, Legend, BOTH, FOLLOWER, GREY, LEADER,
};
use super::{f, PlotError, PlotOptions};
use crate::certificate::Certificate;
use crate::dynamics::Trajectory;
use crate::problem::Problem;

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

/// A step between time stamps: about five stamps along the horizon.
fn stamp_step(n: usize) -> usize {
    [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000]
        .into_iter()
        .find(|&s| n / s <= 6)
        .unwrap_or(n.max(1))
}

/// What the steps of the trajectory view draw: the problem and the certificate, the
/// plane of the axes, the plays, the view rectangle and the regions the specs mention.
struct Scene<'p> {
    p: &'p Problem,
    c: &'p Certificate,
    plane: Plane,
    plays: Vec<Play>,
    view: [[f64; 2]; 2],
    /// Several agents in the plane: their lines are coloured by agent.
    multi: bool,
    colours: Vec<RGBColor>,
    regions: Vec<RegionRef>,
}

/// Where the trajectory view draws: the whole picture (groups, legend), the chart in it,
/// and the groups opened so far.
struct Pen<'r, 'a> {
    root: &'r Area<'a>,
    chart: Chart<'a>,
    g: &'r mut Groups,
}

/// The trajectory view of a certificate: workspace, regions, plays, start, time stamps.
pub fn trajectories_svg(
    p: &Problem,
    c: &Certificate,
    opts: &PlotOptions,
) -> Result<String, PlotError> {
    draw(Scene::new(p, c, opts)?, opts, None)
}

/// The closed loop's picture (`stackstl mpc --svg`): the scene of the first commitment's
/// certificate `c` (workspace, regions), with `plays` (the played trajectory first,
/// then each commitment's plan) instead of the certificate's, under `title`.
pub fn closed_loop_svg(
    p: &Problem,
    c: &Certificate,
    played: Trajectory,
    commitments: Vec<(usize, Trajectory)>,
    title: &str,
    opts: &PlotOptions,
) -> Result<String, PlotError> {
    let mut scene = Scene::new(p, c, opts)?;
    scene.plays = std::iter::once(super::plays::drawn(Role::Played, None, played))
        .chain(
            commitments
                .into_iter()
                .map(|(k, x)| super::plays::drawn(Role::Commitment, Some(k.to_string()), x)),
        )
        .collect();
    scene.view = view(p, &scene.plane, &scene.plays);
    draw(scene, opts, Some(title))
}

fn draw(scene: Scene<'_>, opts: &PlotOptions, title: Option<&str>) -> Result<String, PlotError> {
    let (p, c) = (scene.p, scene.c);
    let (w, h) = opts.size;
    // A square chart (equal units for equal ranges) and the legend beside it.
    let panel = w.saturating_sub(h * 77 / 80).max(w / 4);
    let mut svg = String::new();
    let mut g = Groups::default();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (left, _) = root.split_horizontally(w - panel);
        let (title, wc) = match title {
            Some(t) => (t.to_string(), None),
            None => headline(p, c),
        };
        let mut pen = Pen {
            root: &root,
            chart: scene.chart(&left, &title)?,
            g: &mut g,
        };
        scene.workspace(&mut pen)?;
        let notes = scene.regions(&mut pen)?;
        // Plays: the least important first.
        let lines = scene.lines();
        for &(pi, k) in lines.iter().rev() {
            scene.line(&mut pen, pi, k)?;
        }
        scene.start(&mut pen)?;
        let mut lg = Legend {
            root: &root,
            x: (w - panel) as i32 + 6,
            y: 24,
            width: (panel as usize).saturating_sub(24) / 7,
        };
        scene.legend(&mut lg, pen.g, wc.as_deref(), &lines, &notes)?;
        root.present().map_err(draw_err)?;
    }
    Ok(finish(&svg, &g))
}

impl<'p> Scene<'p> {
    /// The plane of the axes (`--axes`, else the default ones), the plays, the view
    /// rectangle and the regions of both specs.
    fn new(p: &'p Problem, c: &'p Certificate, opts: &PlotOptions) -> Result<Self, PlotError> {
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
        geometry::spec_regions(p, &p.leader.formula, true, &mut regions)
            .map_err(PlotError::Axes)?;
        geometry::spec_regions(p, &p.follower.formula, false, &mut regions)
            .map_err(PlotError::Axes)?;
        Ok(Scene {
            p,
            c,
            plane,
            plays,
            view,
            multi,
            colours,
            regions,
        })
    }

    /// The chart in `left`: title, axes named by the plane, ticks and grid.
    fn chart<'a>(&self, left: &Area<'a>, title: &str) -> Result<Chart<'a>, PlotError> {
        let (p, plane, view) = (self.p, &self.plane, self.view);
        let mut chart = ChartBuilder::on(left)
            .caption(title, bold(24))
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
        Ok(chart)
    }

    /// The workspace: the extra state constraints over the axes (the box is the frame).
    fn workspace(&self, pen: &mut Pen) -> Result<(), PlotError> {
        if let Some(ws) = geometry::workspace(self.p, &self.plane, self.view) {
            pen.g.open(pen.root, "class=\"workspace\"", "workspace X")?;
            let mut pts = ws.clone();
            pts.push(ws[0]);
            pen.chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    BLACK.stroke_width(2),
                )))
                .map_err(draw_err)?;
            pen.g.close(pen.root)?;
        }
        Ok(())
    }

    /// Every region, one group per polygon (cell); returns the notes on what is not drawn.
    fn regions(&self, pen: &mut Pen) -> Result<Vec<String>, PlotError> {
        let mut notes: Vec<String> = Vec::new();
        let mut used: Vec<(f64, f64)> = Vec::new();
        for (ri, r) in self.regions.iter().enumerate() {
            let proj = geometry::project(self.p, &self.plane, &r.core, self.view);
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
            for (ci, poly) in proj.polygons.iter().enumerate() {
                region_cell(pen, r, (ri, ci), poly, &mut used)?;
            }
        }
        Ok(notes)
    }

    /// The (play, agent) lines to draw, most important first: an agent's line identical
    /// to one of a more important play is drawn once.
    fn lines(&self) -> Vec<(usize, usize)> {
        let (p, plays) = (self.p, &self.plays);
        let mut lines: Vec<(usize, usize)> = Vec::new();
        for (pi, play) in plays.iter().enumerate() {
            for (k, agent) in self.plane.agents.iter().enumerate() {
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
        lines
    }

    /// The line of play `pi`'s agent `k`, as a group: the path, the main play's step dots
    /// and time stamps, a counterexample's tag.
    fn line(&self, pen: &mut Pen, pi: usize, k: usize) -> Result<(), PlotError> {
        let play = &self.plays[pi];
        let agent = &self.plane.agents[k];
        let (colour, width, dash, opacity) =
            line_style(play.role, self.multi.then(|| self.colours[k]));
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
            Some(t) if play.role == Role::Commitment => format!("commitment of step {t}"),
            Some(t) => format!("counterexample {t}"),
            None => play
                .role
                .label(self.c.verdict, self.c.fallback_admissibility)
                .to_string(),
        };
        pen.g.open(pen.root, &attrs, &title)?;
        let pts: Vec<(f64, f64)> = play
            .traj
            .iter()
            .enumerate()
            .map(|(t, x)| (coord(x, t, agent.axes[0]), coord(x, t, agent.axes[1])))
            .collect();
        pen.chart
            .draw_series(std::iter::once(PathElement::new(
                pts.clone(),
                colour.mix(opacity).stroke_width(width),
            )))
            .map_err(draw_err)?;
        if pi == 0 {
            self.stamps(pen, &pts, colour, agent.axes.contains(&Axis::Time))?;
        }
        if let Some(tag) = &play.tag {
            self.tag(pen, tag, *pts.last().expect("N >= 1"))?;
        }
        pen.g.close(pen.root)
    }

    /// Step dots and time stamps along the main play (no stamps on a time axis).
    fn stamps(
        &self,
        pen: &mut Pen,
        pts: &[(f64, f64)],
        colour: RGBColor,
        time_axis: bool,
    ) -> Result<(), PlotError> {
        let p = self.p;
        pen.chart
            .draw_series(pts.iter().map(|&q| Circle::new(q, 3, colour.filled())))
            .map_err(draw_err)?;
        let step = stamp_step(p.horizon);
        if !time_axis {
            let stamps = pts
                .iter()
                .enumerate()
                .filter(|(t, _)| *t > 0 && (t % step == 0 || *t == p.horizon));
            for (t, &q) in stamps {
                pen.chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(q)
                            + Text::new(format!("t={t}"), (7, -16), font(14).color(&colour)),
                    ))
                    .map_err(draw_err)?;
            }
        }
        Ok(())
    }

    /// A counterexample's iteration tag at the end point of its line.
    fn tag(&self, pen: &mut Pen, tag: &str, end: (f64, f64)) -> Result<(), PlotError> {
        let view = self.view;
        // Right of the end point, or left of it near the right edge.
        let right = end.0 > view[0][1] - 0.15 * (view[0][1] - view[0][0]);
        let (dx, h) = if right {
            (-5, HPos::Right)
        } else {
            (5, HPos::Left)
        };
        pen.chart
            .draw_series(std::iter::once(
                EmptyElement::at(end)
                    + Text::new(
                        tag.to_string(),
                        (dx, 2),
                        font(12).color(&GREY.mix(0.8)).pos(Pos::new(h, VPos::Top)),
                    ),
            ))
            .map_err(draw_err)?;
        Ok(())
    }

    /// The start `x[0]`, one mark per agent.
    fn start(&self, pen: &mut Pen) -> Result<(), PlotError> {
        for agent in &self.plane.agents {
            let x0: Vec<f64> = self.p.initial.iter().map(f).collect();
            let q = (coord(&x0, 0, agent.axes[0]), coord(&x0, 0, agent.axes[1]));
            pen.g.open(pen.root, "class=\"start\"", "start x[0]")?;
            pen.chart
                .draw_series(std::iter::once(
                    EmptyElement::at(q)
                        + Circle::new((0, 0), 8, BLACK.filled())
                        + Circle::new((0, 0), 4, WHITE.filled()),
                ))
                .map_err(draw_err)?;
            pen.g.close(pen.root)?;
        }
        Ok(())
    }

    /// The legend panel: verdict, the kinds of lines drawn, agents, start and stamps,
    /// regions, notes and the problem file.
    fn legend(
        &self,
        lg: &mut Legend,
        g: &mut Groups,
        wc: Option<&str>,
        lines: &[(usize, usize)],
        notes: &[String],
    ) -> Result<(), PlotError> {
        let (p, c, plays) = (self.p, self.c, &self.plays);
        lg.heading(&c.verdict.as_str().to_uppercase())?;
        if let Some(wc) = wc {
            lg.text(wc, 0)?;
        }
        if plays.is_empty() {
            lg.text("no leader plan in this certificate", 0)?;
        }
        self.legend_lines(lg, g, lines)?;
        if self.multi {
            self.legend_agents(lg, g)?;
        }
        lg.dot(BLACK, "start x[0]")?;
        if !self.plane.agents[0].axes.contains(&Axis::Time) && !plays.is_empty() {
            lg.text(
                &match stamp_step(p.horizon) {
                    1 => "t=k: time stamps at every step".to_string(),
                    k => format!("t=k: time stamps every {k} steps"),
                },
                0,
            )?;
        }
        if !self.regions.is_empty() {
            self.legend_regions(lg)?;
        }
        if !notes.is_empty() || plays.iter().any(|q| q.role == Role::Counterexample) {
            self.legend_notes(lg, notes)?;
        }
        lg.y += 10;
        lg.text(&format!("problem: {}", p.source.path), 0)
    }

    /// "Trajectories": one sample line per role drawn, in the order of `lines`.
    fn legend_lines(
        &self,
        lg: &mut Legend,
        g: &mut Groups,
        lines: &[(usize, usize)],
    ) -> Result<(), PlotError> {
        let plays = &self.plays;
        lg.heading("Trajectories")?;
        let mut roles: Vec<Role> = Vec::new();
        for &(pi, _) in lines {
            if !roles.contains(&plays[pi].role) {
                roles.push(plays[pi].role);
            }
        }
        for role in roles {
            let (colour, width, dash, opacity) = line_style(role, self.multi.then_some(BLACK));
            // A counterexample's sample line a little stronger than the faded lines.
            let (width, opacity) = if role == Role::Counterexample {
                (2, 0.6)
            } else {
                (width, opacity)
            };
            lg.line(
                g,
                colour,
                width,
                dash,
                opacity,
                role.label(self.c.verdict, self.c.fallback_admissibility),
            )?;
        }
        Ok(())
    }

    /// "Agents": each agent's colour, coordinates and who moves it.
    fn legend_agents(&self, lg: &mut Legend, g: &mut Groups) -> Result<(), PlotError> {
        lg.heading("Agents")?;
        for (k, agent) in self.plane.agents.iter().enumerate() {
            let [a, b] = agent.axes.map(|ax| match ax {
                Axis::Time => "t".to_string(),
                Axis::State(i) => self.p.state[i].clone(),
            });
            lg.line(
                g,
                self.colours[k],
                3,
                "",
                1.0,
                &format!("({a}, {b}): moved by the {}", agent.controller.as_str()),
            )?;
        }
        Ok(())
    }

    /// "Regions": one swatch per kind of owner (leader, follower, both).
    fn legend_regions(&self, lg: &mut Legend) -> Result<(), PlotError> {
        lg.heading("Regions")?;
        let mut kinds = Vec::new();
        for r in &self.regions {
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
        Ok(())
    }

    /// "Notes": what is not drawn, and what the counterexample lines are.
    fn legend_notes(&self, lg: &mut Legend, notes: &[String]) -> Result<(), PlotError> {
        lg.heading("Notes")?;
        for n in notes {
            lg.text(&format!("• {n}"), 0)?;
        }
        if self.plays.iter().any(|q| q.role == Role::Counterexample) {
            lg.text(
                "• counterexamples: the follower sequences of the synthesis history, replayed against the final plan",
                0,
            )?;
        }
        Ok(())
    }
}

/// One cell (polygon) of region `r` as a group `region-{ri}-{ci}`: filled, outlined and
/// labelled (a box in a corner not `used` yet, any other polygon at its centroid).
fn region_cell(
    pen: &mut Pen,
    r: &RegionRef,
    (ri, ci): (usize, usize),
    poly: &[(f64, f64)],
    used: &mut Vec<(f64, f64)>,
) -> Result<(), PlotError> {
    let colour = owner_colour(r.owners);
    let owner = match (r.owners.leader, r.owners.follower) {
        (true, false) => "leader",
        (false, true) => "follower",
        _ => "leader follower",
    };
    pen.g.open(
        pen.root,
        &format!(
            "id=\"region-{ri}-{ci}\" class=\"region {owner}\" data-region=\"{}\"",
            esc(&r.label)
        ),
        &r.label,
    )?;
    pen.chart
        .draw_series(std::iter::once(Polygon::new(
            poly.to_vec(),
            colour.mix(0.16).filled(),
        )))
        .map_err(draw_err)?;
    let mut outline = poly.to_vec();
    outline.push(poly[0]);
    pen.chart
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
    let (at, offset, anchor) = label_place(poly, used);
    pen.chart
        .draw_series(std::iter::once(
            EmptyElement::at(at)
                + Text::new(
                    label,
                    offset,
                    bold(size).color(&colour).pos(Pos::new(anchor.0, anchor.1)),
                ),
        ))
        .map_err(draw_err)?;
    pen.g.close(pen.root)
}

/// Where a region cell's label goes: a box in its upper left corner (clear of most
/// paths; another corner if that one is `used`, and it is then used), any other polygon
/// at its vertex centroid. The point, the offset in pixels and the text anchor.
fn label_place(
    poly: &[(f64, f64)],
    used: &mut Vec<(f64, f64)>,
) -> ((f64, f64), (i32, i32), (HPos, VPos)) {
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
    if let (true, Some(corner)) = (is_box, free) {
        used.push(corner.0);
        corner
    } else {
        let cx = poly.iter().map(|q| q.0).sum::<f64>() / n;
        let cy = poly.iter().map(|q| q.1).sum::<f64>() / n;
        ((cx, cy), (0, 0), (HPos::Center, VPos::Center))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_and_ticks() {
        assert_eq!(stamp_step(2), 1);
        assert_eq!(stamp_step(25), 5);
        assert_eq!(stamp_step(100), 20);
        assert_eq!(tick(2.0, true), "2");
        assert_eq!(tick(2.5, true), "");
        assert_eq!(tick(2.5, false), "2.5");
        assert_eq!(tick(-0.0, false), "0");
    }
}
