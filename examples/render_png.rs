//! Renders an SVG (e.g. from `stackstl plot`) to PNG with `resvg`, using the system's
//! fonts for the text. This is how `docs/figures/*.png` are made (`scripts/render_png`):
//!
//! ```sh
//! cargo run --release --example render_png -- plot.svg plot.png [SCALE]
//! ```
//!
//! `resvg` is a dev-dependency, so the `stackstl` binary itself does not carry a
//! rasterizer.

use std::process::ExitCode;

use resvg::{tiny_skia, usvg};

fn render(svg: &str, png: &str, scale: f32) -> Result<(), String> {
    let data = std::fs::read(svg).map_err(|e| format!("cannot read {svg}: {e}"))?;
    let mut opt = usvg::Options::default();
    opt.fontdb_mut().load_system_fonts();
    let tree = usvg::Tree::from_data(&data, &opt).map_err(|e| format!("{svg}: {e}"))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or("bad scale")?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("empty picture")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .save_png(png)
        .map_err(|e| format!("cannot write {png}: {e}"))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (svg, png, scale) = match args.as_slice() {
        [s, p] => (s, p, 1.0),
        [s, p, k] => match k.parse::<f32>() {
            Ok(k) if k > 0.0 && k <= 8.0 => (s, p, k),
            _ => {
                eprintln!("error: SCALE must be a number in (0, 8], found `{k}`");
                return ExitCode::from(2);
            }
        },
        _ => {
            eprintln!("usage: render_png IN.svg OUT.png [SCALE]");
            return ExitCode::from(2);
        }
    };
    match render(svg, png, scale) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
