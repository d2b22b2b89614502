//! `fair render MESH -o view.png`: a picture of a mesh from the headless renderer
//! ([`fair::render`]), and the `--snapshot` before/after pictures of fairing and hole
//! filling.

use super::common::{load, print_json};
use clap::{Args, ValueEnum};
use fair::energy::mean_curvature::{diverging_color, diverging_colors, DEFAULT_CLIP_PERCENTILE};
use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::operators::laplacian::LaplacianKind;
use fair::render::{
    render, ColorBar, Colors, Image, Panel, RenderOptions, View, HIGHLIGHT, SURFACE,
};
use fair::{Error, Result, TriMesh};
use serde_json::json;
use std::path::{Path, PathBuf};

/// What to colour the surface by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderColorBy {
    /// Signed mean curvature H of the consistent operator (hp, default radius rule); blue
    /// < 0 < red, clipped at the 98th percentile of |H|.
    Curvature,
    /// Signed displacement from --reference: along the reference's vertex normals, vertex i
    /// against vertex i, when both have the same vertex count (as fairing keeps); otherwise
    /// the signed distance to the reference surface (outside positive).
    Displacement,
}

/// Arguments of `fair render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Input mesh (.obj .ply .off .stl .gltf .glb).
    pub mesh: PathBuf,
    /// Output picture (.png).
    #[arg(short, long, value_name = "FILE.png")]
    pub output: PathBuf,
    /// Picture size in pixels (the whole picture; panels share its width).
    #[arg(long, value_name = "WxH", default_value = "800x600", value_parser = parse_size)]
    pub size: (usize, usize),
    /// Viewing direction: front (from +z), back, left, right, top (from +y), iso (45°,
    /// 30°), or AZ,EL in degrees (azimuth about +y from +z towards +x, elevation up).
    #[arg(long, default_value = "iso", value_parser = parse_view, allow_hyphen_values = true)]
    pub view: View,
    /// Draw the edges.
    #[arg(long)]
    pub wireframe: bool,
    /// Colour the surface (with a colour bar).
    #[arg(long, value_enum)]
    pub color_by: Option<RenderColorBy>,
    /// The mesh that --color-by displacement measures against.
    #[arg(long, value_name = "MESH", requires = "color_by")]
    pub reference: Option<PathBuf>,
    /// A second mesh drawn to the right with the same camera (before/after).
    #[arg(long, value_name = "OTHER")]
    pub compare: Option<PathBuf>,
    /// Highlight what hole filling added: faces beyond --original's face count (the
    /// original's vertices must come first, unchanged).
    #[arg(long, requires = "original", conflicts_with = "color_by")]
    pub highlight_new: bool,
    /// The mesh before hole filling, for --highlight-new.
    #[arg(long, value_name = "MESH", requires = "highlight_new")]
    pub original: Option<PathBuf>,
    /// Print one JSON object on stdout (size, panels, coverage, colour scale).
    #[arg(long)]
    pub json: bool,
    /// No warnings or summary.
    #[arg(short, long)]
    pub quiet: bool,
}

fn parse_size(s: &str) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("expected WxH in pixels, e.g. 800x600 (got {s:?})");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: usize = w.trim().parse().map_err(|_| bad())?;
    let h: usize = h.trim().parse().map_err(|_| bad())?;
    let max = fair::render::MAX_SIDE;
    if !(1..=max).contains(&w) || !(1..=max).contains(&h) {
        return Err(format!("each side must be 1..{max} pixels (got {s:?})"));
    }
    Ok((w, h))
}

fn parse_view(s: &str) -> std::result::Result<View, String> {
    s.parse::<View>().map_err(|e| e.to_string())
}

/// Refuse an output that is not a .png before any work is done.
pub fn check_png(path: &Path, flag: &str) -> Result<()> {
    let ok = path
        .extension()
        .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case("png"));
    if !ok {
        return Err(Error::BadInput(format!(
            "{}: {flag} writes .png files",
            path.display()
        )));
    }
    Ok(())
}

/// Run `fair render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    check_png(&args.output, "-o")?;
    if args.color_by == Some(RenderColorBy::Displacement) && args.reference.is_none() {
        return Err(Error::BadInput(
            "--color-by displacement needs --reference MESH".into(),
        ));
    }
    let mut meshes = vec![(args.mesh.clone(), load(&args.mesh, false, args.quiet)?)];
    if let Some(other) = &args.compare {
        meshes.push((other.clone(), load(other, false, args.quiet)?));
    }
    let reference = match &args.reference {
        Some(p) => Some(load(p, false, args.quiet)?),
        None => None,
    };
    let original = match (&args.original, args.highlight_new) {
        (Some(p), true) => Some((p.as_path(), load(p, false, args.quiet)?)),
        _ => None,
    };
    let (colors, bar) = panel_colors(args, &meshes, reference.as_ref(), original.as_ref())?;
    let panels: Vec<Panel> = meshes
        .iter()
        .zip(colors)
        .map(|((_, m), c)| Panel::new(m, c))
        .collect();
    let options = RenderOptions {
        width: args.size.0,
        height: args.size.1,
        view: args.view,
        wireframe: args.wireframe,
        color_bar: bar.clone(),
    };
    let image = render(&panels, &options)?;
    image.write_png(&args.output)?;
    report(args, &image, &meshes, bar.as_ref());
    Ok(())
}

/// The JSON object, or a one-line note on stderr unless quiet.
fn report(args: &RenderArgs, image: &Image, meshes: &[(PathBuf, TriMesh)], bar: Option<&ColorBar>) {
    let coverage = image.coverage(fair::render::BACKGROUND);
    if args.json {
        print_json(&json!({
            "output": args.output.display().to_string(),
            "width": image.width,
            "height": image.height,
            "panels": meshes.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>(),
            "view": [args.view.azimuth_deg, args.view.elevation_deg],
            "coverage": coverage,
            "color_by": args.color_by.map(|c| match c {
                RenderColorBy::Curvature => "curvature",
                RenderColorBy::Displacement => "displacement",
            }),
            "color_scale_clip": bar.map(|b| b.clip),
        }));
    } else if !args.quiet {
        eprintln!(
            "fair: wrote {} ({}x{}, {} panel(s), {:.1}% covered)",
            args.output.display(),
            image.width,
            image.height,
            meshes.len(),
            100.0 * coverage
        );
    }
}

/// The colours of every panel and the colour bar they share (one scale: the largest of the
/// panels' clips, so no panel saturates more than at its own 98th percentile).
fn panel_colors(
    args: &RenderArgs,
    meshes: &[(PathBuf, TriMesh)],
    reference: Option<&TriMesh>,
    original: Option<&(&Path, TriMesh)>,
) -> Result<(Vec<Colors>, Option<ColorBar>)> {
    let values: Option<Vec<(Vec<f64>, Vec<bool>)>> = match args.color_by {
        None => None,
        Some(RenderColorBy::Curvature) => Some(
            meshes
                .iter()
                .map(|(_, m)| curvature(m))
                .collect::<Result<_>>()?,
        ),
        Some(RenderColorBy::Displacement) => {
            let reference = reference.expect("checked in run");
            Some(
                meshes
                    .iter()
                    .map(|(_, m)| displacement(m, reference))
                    .collect(),
            )
        }
    };
    let mut colors = Vec::new();
    let bar = match values {
        None => {
            for (path, m) in meshes {
                colors.push(match original {
                    Some((orig_path, orig)) => highlight_new(path, m, orig_path, orig)?,
                    None => Colors::Uniform(SURFACE),
                });
            }
            None
        }
        Some(values) => {
            let clip = values
                .iter()
                .map(|(v, used)| diverging_colors(v, Some(used), DEFAULT_CLIP_PERCENTILE).clip)
                .fold(0.0, f64::max);
            for (v, used) in &values {
                colors.push(Colors::PerVertex(shared_scale_colors(v, used, clip)));
            }
            let label = match args.color_by {
                Some(RenderColorBy::Curvature) => "H",
                _ => "d",
            };
            Some(ColorBar {
                clip,
                label: label.into(),
            })
        }
    };
    Ok((colors, bar))
}

/// Vertices left out of a quantity (e.g. hats reaching the boundary), as in `fair energy`.
const LEFT_OUT: [u8; 3] = [64, 64, 64];

/// The diverging colours of `values` on the scale ±`clip`; [`LEFT_OUT`] where not `used`.
fn shared_scale_colors(values: &[f64], used: &[bool], clip: f64) -> Vec<[u8; 3]> {
    values
        .iter()
        .zip(used)
        .map(|(&x, &u)| match (u, clip > 0.0) {
            (false, _) => LEFT_OUT,
            (true, true) => diverging_color(x / clip),
            (true, false) => diverging_color(0.0),
        })
        .collect()
}

/// Signed mean curvature H per vertex (consistent operator, default radius) and which
/// vertices it is defined at.
fn curvature(mesh: &TriMesh) -> Result<(Vec<f64>, Vec<bool>)> {
    let w = willmore_energy(mesh, &WillmoreOptions::new(LaplacianKind::Hp))?;
    Ok((w.curvature.signed, w.curvature.used))
}

/// Signed displacement of `mesh` from `reference`: `(x_i − y_i)·n_i` (n the reference's
/// area-weighted vertex normals) when the vertex counts agree, else the distance of each
/// vertex to the reference surface, signed by the nearest face's normal.
fn displacement(mesh: &TriMesh, reference: &TriMesh) -> (Vec<f64>, Vec<bool>) {
    let values = if mesh.num_vertices() == reference.num_vertices() {
        let normals = reference.vertex_normals();
        mesh.positions
            .iter()
            .zip(&reference.positions)
            .zip(&normals)
            .map(|((x, y), n)| (x - y).dot(n))
            .collect()
    } else {
        signed_distances(mesh, reference)
    };
    (values, vec![true; mesh.num_vertices()])
}

/// Distance of every vertex of `mesh` to the surface of `reference`, positive on the side
/// its nearest face's normal points to.
fn signed_distances(mesh: &TriMesh, reference: &TriMesh) -> Vec<f64> {
    use fair::mesh::distance::{closest_point_on_triangle, PointToMesh};
    let surface = PointToMesh::new(&reference.positions, &reference.faces);
    mesh.positions
        .iter()
        .map(|p| {
            let (d, f) = surface.closest(p);
            let [a, b, c] = reference.triangle(f);
            let q = closest_point_on_triangle(p, &a, &b, &c);
            let normal = (b - a).cross(&(c - a));
            if (p - q).dot(&normal) < 0.0 {
                -d
            } else {
                d
            }
        })
        .collect()
}

/// Faces beyond the original's count in [`HIGHLIGHT`], the rest in [`SURFACE`]; refuses a
/// mesh that does not start with the original's vertices, bitwise.
fn highlight_new(path: &Path, mesh: &TriMesh, orig_path: &Path, orig: &TriMesh) -> Result<Colors> {
    let extends = mesh.num_vertices() >= orig.num_vertices()
        && mesh.num_faces() >= orig.num_faces()
        && mesh.positions[..orig.num_vertices()] == orig.positions[..];
    if !extends {
        return Err(Error::input(
            path,
            format!(
                "does not extend {} (its vertices must come first, unchanged, as hole filling \
                 keeps them)",
                orig_path.display()
            ),
        ));
    }
    let f0 = orig.num_faces();
    Ok(Colors::PerFace(
        (0..mesh.num_faces())
            .map(|f| if f < f0 { SURFACE } else { HIGHLIGHT })
            .collect(),
    ))
}

/// Size of the `--snapshot` pictures: two panels side by side.
const SNAPSHOT_SIZE: (usize, usize) = (1200, 600);

/// `--snapshot FILE.png`: `input` (read again from its file) beside `after`, same camera,
/// iso view; with `highlight` the faces `after` adds to the input are highlighted.
pub fn snapshot(path: &Path, input: &Path, after: &TriMesh, highlight: bool) -> Result<()> {
    let before = load(input, false, true)?;
    let after_colors = if highlight {
        highlight_new(Path::new("the filled mesh"), after, input, &before)?
    } else {
        Colors::Uniform(SURFACE)
    };
    let panels = [
        Panel::new(&before, Colors::Uniform(SURFACE)),
        Panel::new(after, after_colors),
    ];
    let image = render(
        &panels,
        &RenderOptions::new(SNAPSHOT_SIZE.0, SNAPSHOT_SIZE.1),
    )?;
    image.write_png(path)
}
