//! What every figure of the tool shares (plotters): a figure draws itself on
//! any backend and is written as SVG and as a PNG beside it, each whole; the
//! text is drawn with `crate::fonts`; one palette.
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output;

/// Distinct colours for up to ten models (then they repeat).
pub const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub fn draw_err(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    const SIZE: (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::io::Result<()>;
}

/// plotters' text needs a registered font, on the SVG backend too (for the layout).
fn register_font() -> std::io::Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    let result = REGISTERED.get_or_init(|| {
        let (path, bytes) = crate::fonts::read()?;
        // registered once per process and kept for its life, as plotters asks
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).map_err(|_| format!("{path}: not a font plotters can read"))
    });
    result.clone().map_err(|e| std::io::Error::other(format!("the figures' font: {e}")))
}

/// Writes the figure to `path` (SVG) and to `path` with `.png`, each whole.
pub fn save<F: Figure>(figure: &F, path: &Path) -> std::io::Result<()> {
    register_font()?;
    let (w, h) = F::SIZE;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        figure.draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    output::write(path, svg.as_bytes())?;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        figure.draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.write_header().and_then(|mut writer| writer.write_image_data(&rgb)).map_err(draw_err)?;
    }
    output::write(&path.with_extension("png"), &png)
}
