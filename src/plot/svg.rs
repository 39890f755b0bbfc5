//! The SVG side of the plots: element groups (marker texts rewritten into `<g>`), colours,
//! fonts, the legend panel and text helpers. Nothing here knows a problem's semantics.

use std::fmt::Write as _;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::geometry::{self, Controller, Plane};
use super::plays::Role;
use super::PlotError;
use crate::certificate::Certificate;
use crate::problem::Problem;
use crate::rational::{approx_decimal, parse_rational, Rat};

pub(super) const MARK: &str = "stackstl-mark:";
pub(super) const END: &str = "stackstl-end";

/// Attributes of the groups opened so far (the markers in the SVG index into this).
#[derive(Default)]
pub(super) struct Groups(pub(super) Vec<String>);

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(super) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// A chart of either view (`f64` on both axes).
pub(super) type Chart<'a> =
    ChartContext<'a, SVGBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(super) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// The font family written into the SVG: a list, so that viewers and rasterizers
/// without a `sans-serif` alias still find a common font.
pub(super) const FAMILY: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

pub(super) const MARK_COLOUR: RGBAColor = RGBAColor(0, 0, 0, 0.01);

pub(super) fn marker_style() -> TextStyle<'static> {
    TextStyle::from((FAMILY, 1).into_font()).color(&MARK_COLOUR)
}

impl Groups {
    /// Opens a group `<g attrs><title>title</title>`.
    pub(super) fn open(&mut self, root: &Area, attrs: &str, title: &str) -> Result<(), PlotError> {
        let i = self.0.len();
        self.0
            .push(format!("<g {attrs}><title>{}</title>", esc(title)));
        root.draw_text(&format!("{MARK}{i}"), &marker_style(), (0, 0))
            .map_err(draw_err)
    }
    pub(super) fn close(&mut self, root: &Area) -> Result<(), PlotError> {
        root.draw_text(END, &marker_style(), (0, 0))
            .map_err(draw_err)
    }
}

/// Rewrites the marker texts into `<g>` … `</g>`.
pub(super) fn finish(svg: &str, groups: &Groups) -> String {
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

pub(super) const LEADER: RGBColor = RGBColor(31, 95, 168);
pub(super) const FOLLOWER: RGBColor = RGBColor(224, 123, 0);
pub(super) const BOTH: RGBColor = RGBColor(46, 139, 87);
pub(super) const WORST: RGBColor = RGBColor(192, 57, 43);
pub(super) const GREY: RGBColor = RGBColor(110, 110, 110);
pub(super) const LEADER_AGENTS: [RGBColor; 3] = [
    RGBColor(31, 95, 168),
    RGBColor(42, 157, 143),
    RGBColor(94, 60, 153),
];
pub(super) const FOLLOWER_AGENTS: [RGBColor; 3] = [
    RGBColor(224, 123, 0),
    RGBColor(192, 57, 43),
    RGBColor(184, 134, 11),
];
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 95, 168),
    RGBColor(224, 123, 0),
    RGBColor(46, 139, 87),
    RGBColor(192, 57, 43),
    RGBColor(94, 60, 153),
    RGBColor(140, 86, 75),
];

pub(super) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

pub(super) fn bold(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size, FontStyle::Bold).into_font())
}

/// How a (play, agent) line looks: colour, width, dash pattern, opacity.
pub(super) fn line_style(
    role: Role,
    agent_colour: Option<RGBColor>,
) -> (RGBColor, u32, &'static str, f64) {
    let dash = match role {
        Role::Witness | Role::Refuting => "",
        Role::Fallback if agent_colour.is_some() => "8 5",
        Role::Fallback => "",
        Role::Worst => "2 4",
        Role::Counterexample | Role::Played | Role::Commitment => "",
    };
    let colour = agent_colour.unwrap_or(match role {
        Role::Witness => FOLLOWER,
        Role::Refuting | Role::Worst => WORST,
        Role::Fallback | Role::Played => LEADER,
        Role::Counterexample | Role::Commitment => GREY,
    });
    match role {
        Role::Counterexample => (agent_colour.unwrap_or(GREY), 1, dash, 0.3),
        Role::Commitment => (colour, 2, dash, 0.25),
        Role::Worst => (colour, 2, dash, 1.0),
        _ => (colour, 3, dash, 1.0),
    }
}

pub(super) fn agent_colours(plane: &Plane) -> Vec<RGBColor> {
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

pub(super) fn owner_colour(o: geometry::Owners) -> RGBColor {
    match (o.leader, o.follower) {
        (true, false) => LEADER,
        (false, true) => FOLLOWER,
        _ => BOTH,
    }
}

/// Word-wraps `text` to lines of at most `width` characters.
pub(super) fn wrap(text: &str, width: usize) -> Vec<String> {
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

pub(super) fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n - 1).collect::<String>())
    }
}

/// A tick label: integers only on a time axis, else plotters' usual short form.
pub(super) fn tick(v: f64, time: bool) -> String {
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

/// A value for humans, with its relation: `= 1`, `= -3/2` when short, else `≈ 0.3094`.
pub(super) fn show(r: &Rat) -> String {
    let exact = crate::rational::format_rational(r);
    if exact.len() <= 8 {
        format!("= {exact}")
    } else {
        format!("≈ {}", approx_decimal(r, 6))
    }
}

/// `name: verdict` and the certified worst case, for titles.
pub(super) fn headline(p: &Problem, c: &Certificate) -> (String, Option<String>) {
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
pub(super) struct Legend<'a, 'b> {
    pub(super) root: &'b Area<'a>,
    pub(super) x: i32,
    pub(super) y: i32,
    pub(super) width: usize,
}

impl Legend<'_, '_> {
    pub(super) fn heading(&mut self, s: &str) -> Result<(), PlotError> {
        self.y += 8;
        self.root
            .draw_text(s, &bold(17), (self.x, self.y))
            .map_err(draw_err)?;
        self.y += 24;
        Ok(())
    }
    pub(super) fn text(&mut self, s: &str, indent: i32) -> Result<(), PlotError> {
        for line in wrap(s, self.width - indent as usize / 7) {
            self.root
                .draw_text(&line, &font(14), (self.x + indent, self.y))
                .map_err(draw_err)?;
            self.y += 18;
        }
        Ok(())
    }
    /// A short line sample (coloured, dashed via the group) and its text.
    pub(super) fn line(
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
    pub(super) fn swatch(&mut self, colour: RGBColor, s: &str) -> Result<(), PlotError> {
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
    pub(super) fn dot(&mut self, colour: RGBColor, s: &str) -> Result<(), PlotError> {
        self.root
            .draw(&Circle::new((self.x + 17, self.y + 7), 6, colour.filled()))
            .map_err(draw_err)?;
        self.text_after(s)
    }
    pub(super) fn text_after(&mut self, s: &str) -> Result<(), PlotError> {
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
    fn text_helpers() {
        assert_eq!(wrap("a bb ccc dddd", 6), vec!["a bb", "ccc", "dddd"]);
        assert_eq!(shorten("abcdef", 4), "abc…");
        assert_eq!(show(&crate::rational::rat(-3, 2)), "= -3/2");
        assert_eq!(show(&crate::rational::rat(487, 1600)), "= 487/1600");
        assert_eq!(show(&crate::rational::rat(1234567, 10000000)), "≈ 0.123457");
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
