//! A headless, deterministic software renderer: meshes to PNG pictures.
//!
//! No GPU and no window: an orthographic [`Camera`] frames every mesh of the picture, a
//! z-buffered rasteriser ([`raster`]) draws flat-shaded (Lambert, two-sided) triangles at
//! twice the resolution, and a 2×2 box filter brings the picture down to its size. Colours
//! are uniform, per face or per vertex (interpolated), with an optional wireframe and a
//! diverging colour bar ([`ColorBar`]). Several [`Panel`]s are drawn side by side with the
//! same camera, so before/after pictures compare directly. Everything runs sequentially in
//! a fixed order: the same meshes and options give the same pixels.
//!
//! ```
//! use fair::render::{render, Colors, Panel, RenderOptions};
//! let mesh = fair::scenes::icosphere(2);
//! let image = render(&[Panel::new(&mesh, Colors::default())], &RenderOptions::new(64, 48))?;
//! assert_eq!((image.width, image.height), (64, 48));
//! assert!(image.coverage([255, 255, 255]) > 0.3); // the sphere covers the middle
//! # Ok::<(), fair::Error>(())
//! ```

pub mod camera;
pub mod font;
pub mod raster;

pub use camera::{Camera, View};

use crate::energy::mean_curvature::diverging_color;
use crate::io::write_atomically;
use crate::{Error, Result, TriMesh};
use raster::{draw_mesh, Frame, Viewport};
use std::path::Path;

/// The default surface colour (a light blue-grey).
pub const SURFACE: [u8; 3] = [178, 188, 204];
/// The colour of highlighted faces (new hole patches).
pub const HIGHLIGHT: [u8; 3] = [236, 128, 32];
/// The background colour.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Supersampling factor per axis.
const SUPERSAMPLE: usize = 2;
/// The largest picture side accepted, in pixels.
pub const MAX_SIDE: usize = 8192;

/// How a mesh's surface is coloured.
#[derive(Clone, Debug)]
pub enum Colors {
    /// One colour everywhere.
    Uniform([u8; 3]),
    /// One colour per face.
    PerFace(Vec<[u8; 3]>),
    /// One colour per vertex, interpolated across faces.
    PerVertex(Vec<[u8; 3]>),
}

impl Default for Colors {
    fn default() -> Self {
        Colors::Uniform(SURFACE)
    }
}

/// One mesh of a picture and its colours.
#[derive(Clone, Debug)]
pub struct Panel<'a> {
    /// The mesh.
    pub mesh: &'a TriMesh,
    /// Its colours.
    pub colors: Colors,
}

impl<'a> Panel<'a> {
    /// A panel; fails in [`render`] if the colours do not match the mesh's counts.
    pub fn new(mesh: &'a TriMesh, colors: Colors) -> Self {
        Panel { mesh, colors }
    }

    fn check(&self, k: usize) -> Result<()> {
        let (got, want, what) = match &self.colors {
            Colors::Uniform(_) => return Ok(()),
            Colors::PerFace(c) => (c.len(), self.mesh.num_faces(), "face"),
            Colors::PerVertex(c) => (c.len(), self.mesh.num_vertices(), "vertex"),
        };
        if got != want {
            return Err(Error::BadInput(format!(
                "panel {k}: {got} {what} colours for {want} {what}s"
            )));
        }
        Ok(())
    }
}

/// A vertical colour bar for a diverging map from −`clip` (blue, bottom) to +`clip` (red,
/// top), labelled with its ends, 0 and a one-letter name.
#[derive(Clone, Debug, PartialEq)]
pub struct ColorBar {
    /// The value at either end of the scale.
    pub clip: f64,
    /// A short name drawn above the bar (the font has `H` and `d`).
    pub label: String,
}

/// Picture size, view and decorations.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Width of the whole picture in pixels (panels share it).
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The viewing direction.
    pub view: View,
    /// Draw the edges.
    pub wireframe: bool,
    /// A colour bar at the right.
    pub color_bar: Option<ColorBar>,
}

impl RenderOptions {
    /// `width × height`, the `iso` view, no wireframe, no colour bar.
    pub fn new(width: usize, height: usize) -> Self {
        RenderOptions {
            width,
            height,
            view: View::iso(),
            wireframe: false,
            color_bar: None,
        }
    }
}

/// An 8-bit RGB picture.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// RGB triples, row-major from the top.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// A picture filled with `color`.
    pub fn filled(width: usize, height: usize, color: [u8; 3]) -> Image {
        Image {
            width,
            height,
            pixels: vec![color; width * height],
        }
    }

    /// The pixel at (`x`, `y`).
    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        self.pixels[y * self.width + x]
    }

    /// Set the pixel at (`x`, `y`); outside the picture nothing happens.
    pub fn set(&mut self, x: usize, y: usize, color: [u8; 3]) {
        if x < self.width && y < self.height {
            self.pixels[y * self.width + x] = color;
        }
    }

    /// The fraction of pixels that differ from `background`.
    pub fn coverage(&self, background: [u8; 3]) -> f64 {
        let n = self.pixels.iter().filter(|&&p| p != background).count();
        n as f64 / self.pixels.len().max(1) as f64
    }

    /// The PNG encoding (8-bit RGB, best compression).
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        self.write_png_to(&mut out)
            .map_err(|e| Error::Output(format!("cannot encode the PNG: {e}")))?;
        Ok(out)
    }

    fn write_png_to(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut encoder = png::Encoder::new(w, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::High);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
        writer
            .write_image_data(&data)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    /// Write the picture as PNG to `path`, atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        write_atomically(path, |w| self.write_png_to(w))
    }
}

/// Render `panels` side by side (equal widths, one camera framing them all) with `options`.
/// Fails on an empty panel list, a size of zero or above [`MAX_SIDE`], colours that do not
/// match their mesh, or meshes with no finite face.
pub fn render(panels: &[Panel], options: &RenderOptions) -> Result<Image> {
    let (w, h) = (options.width, options.height);
    if !(1..=MAX_SIDE).contains(&w) || !(1..=MAX_SIDE).contains(&h) {
        return Err(Error::BadInput(format!(
            "picture size {w}x{h}: each side must be 1..{MAX_SIDE} pixels"
        )));
    }
    if panels.is_empty() {
        return Err(Error::BadInput("nothing to render: no mesh".into()));
    }
    for (k, p) in panels.iter().enumerate() {
        p.check(k)?;
        if let Some(bad) = p
            .mesh
            .faces
            .iter()
            .flatten()
            .find(|&&v| v >= p.mesh.num_vertices())
        {
            return Err(Error::BadInput(format!(
                "panel {k}: a face refers to vertex {bad} of {}",
                p.mesh.num_vertices()
            )));
        }
    }
    let meshes: Vec<&TriMesh> = panels.iter().map(|p| p.mesh).collect();
    let camera = Camera::framing(&meshes, options.view)?;
    let bar_width = options.color_bar.as_ref().map_or(0, |_| bar_width(w, h));
    let panel_width = (w.saturating_sub(bar_width)) as f64 / panels.len() as f64;
    let s = SUPERSAMPLE;
    let mut frame = Frame::new(w * s, h * s, BACKGROUND);
    for (k, p) in panels.iter().enumerate() {
        let viewport = Viewport {
            x0: k as f64 * panel_width * s as f64,
            y0: 0.0,
            width: panel_width * s as f64,
            height: (h * s) as f64,
            line_width: if options.wireframe {
                1.2 * s as f64
            } else {
                0.0
            },
        };
        draw_mesh(&mut frame, p.mesh, &p.colors, &camera, &viewport);
    }
    let mut image = downsample(&frame, s);
    if let Some(bar) = &options.color_bar {
        draw_color_bar(&mut image, w - bar_width, bar_width, bar);
    }
    Ok(image)
}

/// The font scale of the colour bar's labels for a picture `h` pixels high.
fn bar_font_scale(h: usize) -> usize {
    (h / 240).clamp(1, 4)
}

/// The colour bar's strip width: a tenth of the picture, at least 72 pixels, and room for
/// the bar and a seven-character label ("+1.23e-2").
fn bar_width(w: usize, h: usize) -> usize {
    let scale = bar_font_scale(h);
    let label = font::text_width("+1.23e-2", scale);
    (w / 10).max(72).max(label + 14 * scale + 16).min(w / 2)
}

/// Average `s × s` blocks of the frame into an 8-bit picture.
fn downsample(frame: &Frame, s: usize) -> Image {
    let (w, h) = (frame.width / s, frame.height / s);
    let mut image = Image::filled(w, h, BACKGROUND);
    let norm = (s * s) as f32;
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0.0f32; 3];
            for dy in 0..s {
                for dx in 0..s {
                    let c = frame.color[(y * s + dy) * frame.width + x * s + dx];
                    for k in 0..3 {
                        sum[k] += c[k];
                    }
                }
            }
            image.set(
                x,
                y,
                sum.map(|v| (v / norm).round().clamp(0.0, 255.0) as u8),
            );
        }
    }
    image
}

/// Draw the colour bar into the strip of `width` pixels starting at column `x0`.
fn draw_color_bar(image: &mut Image, x0: usize, width: usize, bar: &ColorBar) {
    let h = image.height;
    let scale = bar_font_scale(h);
    let glyph_h = font::GLYPH.1 * scale;
    let top = (h / 8).max(glyph_h * 2 + 4);
    let bottom = h.saturating_sub(h / 8).max(top + 2);
    let bar_x = x0 + 4 * scale;
    let bar_w = 8 * scale;
    let span = (bottom - top - 1).max(1) as f64;
    for y in top..bottom {
        let x = 1.0 - 2.0 * (y - top) as f64 / span;
        let c = diverging_color(x);
        for dx in 0..bar_w {
            image.set(bar_x + dx, y, c);
        }
    }
    let ink = [30, 30, 30];
    let label_x = bar_x + bar_w + scale * 5;
    let labels = [
        (top, format!("+{}", format_value(bar.clip))),
        ((top + bottom) / 2, "0".to_string()),
        (bottom - 1, format!("-{}", format_value(bar.clip))),
    ];
    for (y, text) in labels {
        for dx in 0..2 * scale {
            image.set(bar_x + bar_w + dx, y, ink);
        }
        let room = (x0 + width).saturating_sub(label_x);
        let text = fit(&text, room, scale);
        font::draw_text(
            image,
            label_x,
            y.saturating_sub(glyph_h / 2),
            &text,
            scale,
            ink,
        );
    }
    font::draw_text(image, bar_x, top - 2 * glyph_h - 2, &bar.label, scale, ink);
}

/// `v` in three significant digits, scientific below 0.01 and from 1000 on.
fn format_value(v: f64) -> String {
    if v != 0.0 && !(0.01..1000.0).contains(&v.abs()) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// `text`, cut to what fits in `room` pixels at `scale`.
fn fit(text: &str, room: usize, scale: usize) -> String {
    let mut out = String::new();
    for c in text.chars() {
        out.push(c);
        if font::text_width(&out, scale) > room {
            out.pop();
            break;
        }
    }
    out
}
