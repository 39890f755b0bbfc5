//! The timeline view: each spec's robustness over time on the certificate's main play.

use plotters::prelude::*;

use super::plays::plays;
use super::svg::{
    bold, draw_err, esc, finish, font, headline, shorten, show, tick, Area, Chart, Groups, Legend,
    PALETTE,
};
use super::{f, PlotError, PlotOptions};
use crate::certificate::Certificate;
use crate::dynamics::Trajectory;
use crate::problem::{Problem, Spec};
use crate::stl::{self, Core, Formula, Kind};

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
            no_plan(&root, &title)?;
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
            main.role.label(c.verdict, c.fallback_admissibility),
            wc.map(|s| format!("; {s}")).unwrap_or_default()
        );
        top.draw_text(&sub, &font(15), (20, 38)).map_err(draw_err)?;
        let panes = body.split_evenly((2, 1));
        let specs = [
            ("leader spec φL", &p.leader),
            ("follower spec φF", &p.follower),
        ];
        let mut shared = Panes {
            p,
            x: &main.exact,
            root: &root,
            g: &mut g,
            w,
            panel,
        };
        for (pane, (name, spec)) in panes.iter().zip(specs) {
            shared.pane(pane, name, spec)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(finish(&svg, &g))
}

/// The picture of a certificate without a plan: its title and that there is no plan.
fn no_plan(root: &Area, title: &str) -> Result<(), PlotError> {
    root.draw_text(title, &bold(24), (20, 30))
        .map_err(draw_err)?;
    root.draw_text("no leader plan in this certificate", &font(18), (20, 70))
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// What the panes of the timeline share: the problem, the main play, the picture and its
/// groups, its width and the legend panel's.
struct Panes<'r, 'a> {
    p: &'r Problem,
    x: &'r Trajectory,
    root: &'r Area<'a>,
    g: &'r mut Groups,
    w: u32,
    panel: u32,
}

impl Panes<'_, '_> {
    /// One spec's pane: the chart of its conjuncts' signals (captioned with the spec's
    /// robustness and whether it holds), their windows above them, and their legend.
    fn pane(&mut self, pane: &Area, name: &str, spec: &Spec) -> Result<(), PlotError> {
        let (p, x) = (self.p, self.x);
        let sigs = signals(p, &spec.formula, x)?;
        let rho = match stl::robustness(&spec.core, x, 0) {
            Ok(stl::Ext::Fin(r)) => show(&r),
            Ok(e) => e.to_string(),
            Err(e) => e.to_string(),
        };
        let holds = stl::satisfied(&spec.core, x, 0).unwrap_or(false);
        let (lo, hi) = sigs
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let pad = ((hi - lo) * 0.08).max(0.25);
        // One strip per windowed signal above the curves: its time window.
        let row = ((hi - lo) + 2.0 * pad) * 0.045;
        let strips = sigs.iter().filter(|s| s.window.is_some()).count() as f64;
        let top = hi + pad + row * strips;
        let (plot, legend) = pane.split_horizontally(self.w - self.panel);
        let caption = format!(
            "{name}: ρ {rho} ({})",
            if holds { "satisfied" } else { "violated" }
        );
        let mut chart = self.chart(&plot, caption, (lo - pad)..top)?;
        self.windows(&mut chart, &sigs, top, row)?;
        for (i, s) in sigs.iter().enumerate() {
            self.signal(&mut chart, i, s)?;
        }
        self.legend(legend.get_base_pixel().1, &sigs)
    }

    /// The chart of a pane over `t` and robustness `range`: caption, axes, grid and the
    /// zero line.
    fn chart<'a>(
        &self,
        plot: &Area<'a>,
        caption: String,
        range: std::ops::Range<f64>,
    ) -> Result<Chart<'a>, PlotError> {
        let p = self.p;
        let mut chart = ChartBuilder::on(plot)
            .caption(caption, bold(18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(62)
            .build_cartesian_2d(-0.5..p.horizon as f64 + 0.5, range)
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
        Ok(chart)
    }

    /// The time window of each windowed signal, one strip each from `top` down.
    fn windows(
        &mut self,
        chart: &mut Chart,
        sigs: &[Signal],
        top: f64,
        row: f64,
    ) -> Result<(), PlotError> {
        let mut strip = 0.0;
        for (i, s) in sigs.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            if let Some((_, a, b)) = s.window {
                let y1 = top - strip * row - row * 0.15;
                let y0 = y1 - row * 0.7;
                strip += 1.0;
                self.g.open(
                    self.root,
                    "class=\"window\"",
                    &format!("window of {}", s.label),
                )?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a as f64 - 0.3, y0), (b as f64 + 0.3, y1)],
                        colour.mix(0.85).filled(),
                    )))
                    .map_err(draw_err)?;
                self.g.close(self.root)?;
            }
        }
        Ok(())
    }

    /// Signal `i` as a group: the whole signal thin, the part inside its window thick.
    fn signal(&mut self, chart: &mut Chart, i: usize, s: &Signal) -> Result<(), PlotError> {
        let colour = PALETTE[i % PALETTE.len()];
        self.g.open(
            self.root,
            &format!(
                "class=\"signal\" data-formula=\"{}\" stroke-linejoin=\"round\"",
                esc(&s.label)
            ),
            &s.label,
        )?;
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
        self.g.close(self.root)
    }

    /// The pane's legend from pixel row `y`: each signal's line, text and value at `t = 0`.
    fn legend(&mut self, y: i32, sigs: &[Signal]) -> Result<(), PlotError> {
        let (w, panel) = (self.w, self.panel);
        let mut lg = Legend {
            root: self.root,
            x: (w - panel) as i32 + 6,
            y: y + 12,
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
                self.g,
                colour,
                3,
                "",
                1.0,
                &format!("{} (ρ {}){what}", shorten(&s.label, 60), s.at0),
            )?;
        }
        Ok(())
    }
}
