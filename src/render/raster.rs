//! A z-buffered triangle rasteriser with flat Lambert shading, per-vertex or per-face
//! colours and an optional wireframe drawn from barycentric edge distances (so only the
//! visible parts of edges show). Sequential and free of floating-point races: the same
//! input gives the same pixels.

use super::camera::Camera;
use super::Colors;
use crate::{TriMesh, Vec3};

/// Light, in camera coordinates: from the viewer's upper left.
const LIGHT: [f64; 3] = [-0.35, 0.55, 0.76];
/// Ambient share of the shading; the rest is diffuse.
const AMBIENT: f64 = 0.28;
/// Wireframe colour.
const EDGE_COLOR: [f32; 3] = [35.0, 35.0, 45.0];
/// Share of the wireframe colour in an edge pixel (the rest is the shaded surface), so a
/// mesh denser than the pixels turns darker, not black.
const EDGE_OPACITY: f32 = 0.7;

/// A floating-point colour buffer with a depth buffer (depth grows towards the viewer).
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear RGB in 0..255, row-major from the top.
    pub color: Vec<[f32; 3]>,
    /// Depth per pixel; `f64::NEG_INFINITY` where nothing was drawn.
    pub depth: Vec<f64>,
}

impl Frame {
    /// A frame filled with `background`.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Frame {
        let bg = background.map(f32::from);
        Frame {
            width,
            height,
            color: vec![bg; width * height],
            depth: vec![f64::NEG_INFINITY; width * height],
        }
    }
}

/// Where a panel lies in the frame and how world lengths map to pixels.
#[derive(Clone, Copy, Debug)]
pub struct Viewport {
    /// Left edge in frame pixels.
    pub x0: f64,
    /// Top edge in frame pixels.
    pub y0: f64,
    /// Width in frame pixels.
    pub width: f64,
    /// Height in frame pixels.
    pub height: f64,
    /// Wireframe line width in frame pixels (0: no wireframe).
    pub line_width: f64,
}

impl Viewport {
    /// Pixels per world unit so that the camera's sphere fits with a small margin.
    fn scale(&self, camera: &Camera) -> f64 {
        0.94 * 0.5 * self.width.min(self.height) / camera.radius
    }
}

/// Draw `mesh` into `frame` inside `viewport`, coloured by `colors`, seen by `camera`.
pub fn draw_mesh(
    frame: &mut Frame,
    mesh: &TriMesh,
    colors: &Colors,
    camera: &Camera,
    viewport: &Viewport,
) {
    let scale = viewport.scale(camera);
    let (cx, cy) = (
        viewport.x0 + 0.5 * viewport.width,
        viewport.y0 + 0.5 * viewport.height,
    );
    // Screen x, screen y (down), depth.
    let screen: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|p| {
            let c = camera.to_camera(p);
            [cx + c.x * scale, cy - c.y * scale, c.z]
        })
        .collect();
    let light = Vec3::from(LIGHT).normalize();
    let clip = Clip {
        x0: viewport.x0.max(0.0) as usize,
        y0: viewport.y0.max(0.0) as usize,
        x1: ((viewport.x0 + viewport.width).ceil() as usize).min(frame.width),
        y1: ((viewport.y0 + viewport.height).ceil() as usize).min(frame.height),
    };
    for (f, face) in mesh.faces.iter().enumerate() {
        let corners = face.map(|v| screen[v]);
        if corners.iter().flatten().any(|c| !c.is_finite()) {
            continue;
        }
        let n = mesh.face_normal(f);
        let n_cam = Vec3::new(
            n.dot(&camera.right),
            n.dot(&camera.up),
            n.dot(&camera.towards_viewer),
        );
        // Two-sided: the side facing the viewer is lit.
        let lit = AMBIENT + (1.0 - AMBIENT) * n_cam.dot(&light).abs();
        let base = face_colors(colors, f, face);
        let tri = Triangle {
            corners,
            base,
            lit: lit as f32,
        };
        rasterise(frame, &tri, &clip, viewport.line_width);
    }
}

/// The colours at the three corners of face `f`.
fn face_colors(colors: &Colors, f: usize, face: &[usize; 3]) -> [[f32; 3]; 3] {
    match colors {
        Colors::Uniform(c) => [c.map(f32::from); 3],
        Colors::PerFace(c) => [c[f].map(f32::from); 3],
        Colors::PerVertex(c) => face.map(|v| c[v].map(f32::from)),
    }
}

/// The pixel rectangle a panel may draw into (half-open).
struct Clip {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

/// A screen-space triangle with its corner colours and lighting factor.
struct Triangle {
    corners: [[f64; 3]; 3],
    base: [[f32; 3]; 3],
    lit: f32,
}

/// Fill the pixels whose centres lie inside `tri` (top-left rule by half-open edge tests)
/// and are nearer than what is there.
fn rasterise(frame: &mut Frame, tri: &Triangle, clip: &Clip, line_width: f64) {
    let [a, b, c] = tri.corners;
    let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if area2.abs() < 1e-12 {
        return;
    }
    let min_x = a[0].min(b[0]).min(c[0]).floor().max(clip.x0 as f64) as usize;
    let max_x = (a[0].max(b[0]).max(c[0]).ceil().max(0.0) as usize).min(clip.x1);
    let min_y = a[1].min(b[1]).min(c[1]).floor().max(clip.y0 as f64) as usize;
    let max_y = (a[1].max(b[1]).max(c[1]).ceil().max(0.0) as usize).min(clip.y1);
    // Edge lengths opposite each corner, for the wireframe distance.
    let len = |p: [f64; 3], q: [f64; 3]| (p[0] - q[0]).hypot(p[1] - q[1]);
    let opposite = [len(b, c), len(c, a), len(a, b)];
    let edge = |p: [f64; 3], q: [f64; 3], x: f64, y: f64| {
        ((q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])) / area2
    };
    for y in min_y..max_y {
        let py = y as f64 + 0.5;
        for x in min_x..max_x {
            let px = x as f64 + 0.5;
            let w = [edge(b, c, px, py), edge(c, a, px, py), edge(a, b, px, py)];
            if w.iter().any(|&wi| wi < 0.0) {
                continue;
            }
            let depth = w[0] * a[2] + w[1] * b[2] + w[2] * c[2];
            let i = y * frame.width + x;
            if depth <= frame.depth[i] {
                continue;
            }
            frame.depth[i] = depth;
            frame.color[i] = shade(tri, w, &opposite, area2.abs(), line_width);
        }
    }
}

/// The colour at barycentric `w`: interpolated base × lighting, blended with the edge
/// colour within half the line width of an edge.
fn shade(
    tri: &Triangle,
    w: [f64; 3],
    opposite: &[f64; 3],
    area2: f64,
    line_width: f64,
) -> [f32; 3] {
    let near_edge = line_width > 0.0
        && (0..3).any(|k| w[k] * area2 / opposite[k].max(1e-12) < 0.5 * line_width);
    let mut out = [0.0f32; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let c = w[0] as f32 * tri.base[0][k]
            + w[1] as f32 * tri.base[1][k]
            + w[2] as f32 * tri.base[2][k];
        let surface = (c * tri.lit).clamp(0.0, 255.0);
        *o = if near_edge {
            EDGE_OPACITY * EDGE_COLOR[k] + (1.0 - EDGE_OPACITY) * surface
        } else {
            surface
        };
    }
    out
}
