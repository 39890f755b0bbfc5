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
mod plays;
mod svg;
mod timeline;
mod trajectories;

pub use timeline::timeline_svg;
pub use trajectories::{closed_loop_svg, trajectories_svg};

use num_traits::ToPrimitive;
use thiserror::Error;

use crate::rational::Rat;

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

/// Writes `lines` as a red banner across the top of a drawn picture (`plot` of a
/// certificate that `verify` rejects says so on the figure, issue 22 item 6), in a group
/// `<g id="verification" class="rejected">`.
pub fn with_banner(svg: &str, lines: &[String]) -> String {
    let Some(end) = svg.rfind("</svg>") else {
        return svg.to_string();
    };
    let mut g = String::from(
        "<g id=\"verification\" class=\"rejected\"><title>rejected by stackstl verify</title>\n",
    );
    let h = 12 + 22 * lines.len();
    g.push_str(&format!(
        "<rect x=\"0\" y=\"0\" width=\"100%\" height=\"{h}\" fill=\"#c0392b\" fill-opacity=\"0.9\"/>\n"
    ));
    for (i, line) in lines.iter().enumerate() {
        g.push_str(&format!(
            "<text x=\"12\" y=\"{}\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"16\" font-weight=\"bold\" fill=\"#ffffff\">{}</text>\n",
            24 + 22 * i,
            svg::esc(line)
        ));
    }
    g.push_str("</g>\n");
    format!("{}{g}{}", &svg[..end], &svg[end..])
}

/// The output format a picture's file name asks for: `.png` is PNG, `.svg` (or no
/// extension) SVG; anything else is refused (`Err`: the message).
pub fn format_of(path: &std::path::Path) -> Result<ImageFormat, String> {
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        None | Some("svg") => Ok(ImageFormat::Svg),
        Some("png") => Ok(ImageFormat::Png),
        Some(other) => Err(format!(
            "cannot draw a `.{other}` picture: stackstl writes SVG (`.svg`) or PNG (`.png`)"
        )),
    }
}

/// A picture file's format ([`format_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// SVG text, as drawn.
    Svg,
    /// The SVG rendered by resvg at its own size, text in the system's fonts.
    Png,
}

/// Renders a drawn SVG picture as PNG (resvg; text in the system's sans-serif fonts:
/// with none installed the PNG has no text, and the second value says so).
pub fn svg_to_png(svg: &str) -> Result<(Vec<u8>, bool), PlotError> {
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut().load_system_fonts();
    let fonts = !opt.fontdb.is_empty();
    let tree =
        resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| PlotError::Draw(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| PlotError::Draw("the picture has no area".into()))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    let png = pixmap
        .encode_png()
        .map_err(|e| PlotError::Draw(e.to_string()))?;
    Ok((png, fonts))
}

pub(crate) fn f(r: &Rat) -> f64 {
    r.to_f64().unwrap_or(f64::NAN)
}

/// A commitment drawn: its step `k`, `uL[k..N)`, the follower's answer `uF[k..N)`.
pub type Commitment<'a> = (usize, &'a [Vec<Rat>], &'a [Vec<Rat>]);

/// What the picture of a closed-loop run draws (from an [`crate::mpc::MpcRun`], or read
/// back from its `mpc.json`: [`crate::mpc::json::read_back`]).
pub struct ClosedLoop<'a> {
    /// The first commitment's certificate: the scene (workspace, regions).
    pub first: &'a crate::certificate::Certificate,
    /// The played states `x[0..=N]`.
    pub states: &'a [Vec<Rat>],
    /// Per commitment: its step, `uL[k..N)` and the follower's chosen answer `uF[k..N)`.
    pub commitments: Vec<Commitment<'a>>,
    /// The follower's policy.
    pub policy: &'a str,
}

/// The picture of a closed-loop run (`stackstl mpc --svg`, `stackstl plot mpc.json`): the
/// played trajectory, each commitment's plan faded behind it (the played past, then the
/// commitment against the follower's answer to it), on the first commitment's scene.
/// `None` when the run stopped before its last step.
pub fn closed_loop(
    p: &crate::problem::Problem,
    run: &ClosedLoop<'_>,
) -> Option<Result<String, PlotError>> {
    if run.states.len() < p.horizon + 1 {
        return None;
    }
    let mut commitments = Vec::new();
    for &(k, plan, response) in &run.commitments {
        let mut x: Vec<Vec<Rat>> = run.states.get(..=k)?.to_vec();
        let mut at = x[k].clone();
        for (ul, uf) in plan.iter().zip(response) {
            at = crate::dynamics::step(p, &at, ul, uf);
            x.push(at.clone());
        }
        if x.len() != p.horizon + 1 {
            return None;
        }
        commitments.push((k, x));
    }
    let played = run.states[..=p.horizon].to_vec();
    let title = format!("{}: closed loop, follower policy {}", p.name, run.policy);
    Some(closed_loop_svg(
        p,
        run.first,
        played,
        commitments,
        &title,
        &PlotOptions::default(),
    ))
}

/// [`closed_loop`] of a run.
pub fn mpc_svg(
    p: &crate::problem::Problem,
    run: &crate::mpc::MpcRun,
) -> Option<Result<String, PlotError>> {
    let first = run.steps.first()?.certificate.as_ref()?;
    let cl = ClosedLoop {
        first,
        states: &run.states,
        commitments: run
            .steps
            .iter()
            .filter(|s| s.certificate.is_some())
            .map(|s| (s.k, s.commitment.as_slice(), s.response.as_slice()))
            .collect(),
        policy: run.policy,
    };
    closed_loop(p, &cl)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn picture_formats_and_the_rejection_banner() {
        use std::path::Path;
        assert_eq!(format_of(Path::new("a.svg")), Ok(ImageFormat::Svg));
        assert_eq!(format_of(Path::new("a")), Ok(ImageFormat::Svg));
        assert_eq!(format_of(Path::new("a.PNG")), Ok(ImageFormat::Png));
        assert!(format_of(Path::new("a.pdf"))
            .unwrap_err()
            .contains("`.pdf`"));
        let svg = "<svg><rect/></svg>\n";
        let b = with_banner(svg, &["REJECTED <x>".to_string()]);
        assert!(b.starts_with("<svg><rect/><g id=\"verification\" class=\"rejected\">"));
        assert!(b.contains("REJECTED &lt;x&gt;</text>"), "{b}");
        assert!(b.ends_with("</g>\n</svg>\n"));
        let (png, _) = svg_to_png(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"4\" height=\"4\"><rect width=\"2\" height=\"2\"/></svg>",
        )
        .unwrap();
        assert!(png.starts_with(b"\x89PNG"));
    }
}
