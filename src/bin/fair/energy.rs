//! `fair energy MESH [--json] [--laplacian hp|hp-sym|cotan|belkin] [radius flags]
//! [--curvature-out FILE.csv] [--color-by curvature -o OUT.ply|OUT.glb]`: mean curvature
//! and the discrete Willmore energy of a mesh.

use super::common::{check_output, load, print_json, warn_sliver_radius};
use super::radius_args::RadiusArgs;
use clap::{Args, ValueEnum};
use fair::energy::mean_curvature::{diverging_colors, DEFAULT_CLIP_PERCENTILE};
use fair::energy::willmore::{MassKind, WillmoreEnergy};
use fair::io::{write_atomically, write_mesh_with, Format, VertexAttributes};
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::operators::laplacian::LaplacianKind;
use fair::pipeline::reports::curvature_stats;
use fair::pipeline::{energy_json, EnergyOutputs, EnergySettings};
use fair::{Error, Result, TriMesh};
use std::io::Write;
use std::path::PathBuf;

/// The operator, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LaplacianArg {
    /// Hildebrandt–Polthier L = −ΦS with r-local extrinsic hats.
    Hp,
    /// The symmetric variant L = −½(Φ+Φᵀ)S.
    HpSym,
    /// The cotan Laplacian −M⁻¹S (lumped mass).
    Cotan,
    /// The Belkin–Sun–Wang mesh Laplacian (heat kernel).
    Belkin,
}

impl From<LaplacianArg> for LaplacianKind {
    fn from(a: LaplacianArg) -> Self {
        match a {
            LaplacianArg::Hp => LaplacianKind::Hp,
            LaplacianArg::HpSym => LaplacianKind::HpSym,
            LaplacianArg::Cotan => LaplacianKind::Cotan,
            LaplacianArg::Belkin => LaplacianKind::Belkin,
        }
    }
}

/// The mass matrix of the energy, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MassArg {
    /// W_h = ¼ Σ m_i |𝐇_i|² with barycentric masses.
    Lumped,
    /// W_h = ¼ tr(𝐇ᵀ M_c 𝐇) with the consistent mass matrix.
    Consistent,
}

/// What to colour the output mesh by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorBy {
    /// Signed mean curvature H (blue < 0 < red, symmetric, clipped at a percentile of |H|).
    Curvature,
}

/// Arguments of `fair energy`.
#[derive(Args, Debug)]
pub struct EnergyArgs {
    /// Input mesh (.obj .ply .off .stl .gltf .glb).
    pub mesh: PathBuf,
    /// Print one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// The discrete Laplace–Beltrami operator.
    #[arg(long, value_enum, default_value_t = LaplacianArg::Hp)]
    pub laplacian: LaplacianArg,
    #[command(flatten)]
    pub radius: RadiusArgs,
    /// Mass matrix of the energy's L² norm.
    #[arg(long, value_enum, default_value_t = MassArg::Lumped)]
    pub mass: MassArg,
    /// Belkin: exponent β of the heat parameter t = c·ℓ²·(h/ℓ)^β (2/5 is the rate-optimal
    /// choice of Belkin–Sun–Wang's bound).
    #[arg(long, value_name = "BETA", default_value_t = 0.4)]
    pub heat_exponent: f64,
    /// Belkin: factor c of the heat parameter t = c·ℓ²·(h/ℓ)^β.
    #[arg(long, value_name = "C", default_value_t = 1.0)]
    pub heat_scale: f64,
    /// Belkin: an absolute heat parameter t instead of the rule.
    #[arg(long, value_name = "T", conflicts_with_all = ["heat_exponent", "heat_scale"])]
    pub heat_t: Option<f64>,
    /// Belkin: t = 0.075·r² with r the hat radius (the Gaussian then has the hat's second
    /// moment; far cheaper and, measured on tori and spheres, far more accurate than the
    /// rate-optimal t = h^{2/5}, whose kernel spans most of the mesh).
    #[arg(long, conflicts_with_all = ["heat_exponent", "heat_scale", "heat_t"])]
    pub heat_match_hat: bool,
    /// Write 𝐇 and H per vertex as CSV: `vertex,hx,hy,hz,mean_curvature`.
    #[arg(long, value_name = "FILE.csv")]
    pub curvature_out: Option<PathBuf>,
    /// Colour the vertices of the output mesh (needs -o).
    #[arg(long, value_enum, requires = "output")]
    pub color_by: Option<ColorBy>,
    /// Coloured output mesh (.ply, .glb or .obj; needs --color-by).
    #[arg(short, long, value_name = "OUT", requires = "color_by")]
    pub output: Option<PathBuf>,
    /// Percentile of |H| (0–100) at which the colour scale is clipped.
    #[arg(long, value_name = "P", default_value_t = 100.0 * DEFAULT_CLIP_PERCENTILE)]
    pub clip_percentile: f64,
    /// Remove zero-area and duplicate faces and unreferenced vertices before computing.
    #[arg(long)]
    pub repair: bool,
    /// No warnings or notes on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

impl EnergyArgs {
    /// The library settings of these arguments.
    fn settings(&self) -> Result<EnergySettings> {
        Ok(EnergySettings {
            laplacian: self.laplacian.into(),
            radius: self.radius.rule()?,
            mass: match self.mass {
                MassArg::Lumped => MassKind::Lumped,
                MassArg::Consistent => MassKind::Consistent,
            },
            heat_exponent: self.heat_exponent,
            heat_scale: self.heat_scale,
            heat_t: self.heat_t,
            heat_match_hat: self.heat_match_hat,
        })
    }

    /// The settings, checked (as the library checks them, and the clip percentile).
    fn checked_settings(&self) -> Result<EnergySettings> {
        let settings = self.settings()?;
        settings.options()?;
        if !(0.0..=100.0).contains(&self.clip_percentile) {
            return Err(Error::BadInput(format!(
                "--clip-percentile must be in 0..100, got {}",
                self.clip_percentile
            )));
        }
        Ok(settings)
    }
}

/// Run `fair energy`.
pub fn run(args: &EnergyArgs) -> Result<()> {
    let settings = args.checked_settings()?;
    check_outputs(args)?;
    let mesh = load(&args.mesh, args.repair, args.quiet)?;
    let topology = Topology::build(&mesh);
    if !args.quiet {
        warn_topology(&args.mesh, &topology);
    }
    let result = fair::pipeline::energy(&mesh, &settings)?;
    if !args.quiet {
        warn_energy(args, &mesh, &topology, &result);
    }
    write_outputs(args, &mesh, &result)?;
    if args.json {
        let outputs = EnergyOutputs {
            file: Some(args.mesh.display().to_string()),
            curvature_out: args.curvature_out.as_ref().map(|p| p.display().to_string()),
            output: args.output.as_ref().map(|p| p.display().to_string()),
        };
        print_json(&energy_json(&mesh, &result, &settings.radius, &outputs));
    } else {
        print_text(args, &mesh, &result);
    }
    Ok(())
}

/// `-o` must be a format with vertex colours, and neither output the input mesh.
fn check_outputs(args: &EnergyArgs) -> Result<()> {
    if let Some(out) = &args.output {
        check_output(&args.mesh, out, false)?;
        match Format::from_path(out)? {
            Format::Ply | Format::Glb | Format::Obj => {}
            _ => {
                return Err(Error::input(
                    out,
                    "this format holds no vertex colours; write .ply, .glb or .obj",
                ))
            }
        }
    }
    if let Some(csv) = &args.curvature_out {
        if csv == &args.mesh {
            return Err(Error::input(csv, "the CSV output is the input mesh"));
        }
    }
    Ok(())
}

/// The per-vertex CSV (`--curvature-out`) and the curvature-coloured mesh (`-o` with
/// `--color-by curvature`).
fn write_outputs(args: &EnergyArgs, mesh: &TriMesh, result: &WillmoreEnergy) -> Result<()> {
    let c = &result.curvature;
    if let Some(csv) = &args.curvature_out {
        write_atomically(csv, |w| write_csv(w, result))?;
    }
    if let (Some(out), Some(ColorBy::Curvature)) = (&args.output, args.color_by) {
        let colors = diverging_colors(&c.signed, Some(&c.used), args.clip_percentile / 100.0);
        write_mesh_with(
            out,
            mesh,
            &VertexAttributes {
                normals: Some(&c.normals),
                colors: Some(&colors.colors),
            },
        )?;
    }

    Ok(())
}

/// The text report: operator, counts, h, r, support size, energy and the range of H.
fn print_text(args: &EnergyArgs, mesh: &TriMesh, result: &WillmoreEnergy) {
    let c = &result.curvature;
    let left_out = result.vertices_left_out();
    let stats = curvature_stats(result);
    outln!("file                  {}", args.mesh.display());
    outln!(
        "laplacian             {} ({} mass)",
        c.laplacian.name(),
        result.mass_kind.name()
    );
    outln!(
        "vertices              {} ({} used by the energy, {} left out near the boundary)",
        mesh.num_vertices(),
        c.vertices_used,
        left_out
    );
    outln!("mesh size h           {:.6e}", c.mesh_size_h);
    match c.radius {
        Some(r) => outln!("hat radius r          {r:.6e}"),
        None => outln!("hat radius r          -"),
    }
    if let Some(t) = c.heat_t {
        outln!("heat parameter t      {t:.6e}");
    }
    outln!("mean support size     {:.1} vertices", c.mean_neighbours);
    outln!(
        "willmore energy       {:.9} ({:.6} × 4π)",
        result.energy,
        result.energy / (4.0 * std::f64::consts::PI)
    );
    outln!(
        "mean curvature H      min {:.6e}, max {:.6e}, mean {:.6e} (used vertices)",
        stats.0,
        stats.1,
        stats.2
    );
}

/// Warnings on stderr about the energy's inputs: a hat radius set by a sliver, skipped
/// zero-area faces, vertices left out near the boundary.
fn warn_energy(
    args: &EnergyArgs,
    mesh: &fair::TriMesh,
    topology: &Topology,
    result: &WillmoreEnergy,
) {
    let c = &result.curvature;
    if let (None, Ok(rule)) = (args.radius.radius, args.radius.rule()) {
        warn_sliver_radius(&args.mesh, c, &rule, mean_edge_length(mesh, topology));
    }
    if c.degenerate_faces > 0 {
        eprintln!(
            "fair: warning: {}: {} zero-area face(s) skipped in the cotan weights",
            args.mesh.display(),
            c.degenerate_faces
        );
    }
    let left_out = result.vertices_left_out();
    if left_out > 0 {
        eprintln!(
            "fair: note: {} of {} vertices left out of the energy: their {} support reaches the boundary",
            left_out,
            c.referenced_vertices,
            if c.laplacian == LaplacianKind::Cotan { "one-ring" } else { "test function's" }
        );
    }
}

/// Warnings on stderr for the topology problems the energy works through but that change
/// what its figures mean.
fn warn_topology(path: &std::path::Path, t: &Topology) {
    let path = path.display();
    if let Some(&e) = t.non_manifold_edges.first() {
        let [a, b] = t.edges[e];
        eprintln!(
            "fair: warning: {path}: {} non-manifold edge(s), first ({a}, {b}): the cotan weights \
             add up the faces of every sheet meeting there",
            t.non_manifold_edges.len()
        );
    }
    if let Some(&v) = t.pinched_vertices.first() {
        eprintln!(
            "fair: warning: {path}: {} pinched vertex(es), first {v}: the surface sheets meeting \
             there share one mean curvature vector",
            t.pinched_vertices.len()
        );
    }
    if let Some(&e) = t.inconsistent_edges.first() {
        let [a, b] = t.edges[e];
        eprintln!(
            "fair: warning: {path}: {} inconsistently oriented edge(s), first ({a}, {b}): W_h \
             does not depend on the orientation, but the signed mean curvature and the colours \
             near them do",
            t.inconsistent_edges.len()
        );
    }
}

fn write_csv(w: &mut dyn Write, result: &WillmoreEnergy) -> std::io::Result<()> {
    let c = &result.curvature;
    writeln!(w, "vertex,hx,hy,hz,mean_curvature")?;
    for (i, (h, s)) in c.vectors.iter().zip(&c.signed).enumerate() {
        writeln!(w, "{i},{},{},{},{}", h.x, h.y, h.z, s)?;
    }
    Ok(())
}
