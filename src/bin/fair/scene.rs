//! `fair scene NAME [params] -o FILE`: write a generated mesh.

use super::common::print_json;
use clap::{Args, ValueEnum};
use fair::scenes::{self, NoiseKind, TorusParams};
use fair::{Result, TriMesh};
use serde_json::json;
use std::path::PathBuf;

/// The generators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SceneName {
    /// Unit icosphere (`--level`).
    Icosphere,
    /// Unit UV sphere (`--segments`, `--rings`).
    UvSphere,
    /// Torus of revolution (`--major`, `--minor`, `--nu`, `--nv`, `--jitter`).
    Torus,
    /// Unit icosphere with the cap z > c removed (`--level`, `--cap`).
    SphereCap,
    /// Torus with a round hole at its outer equator (torus parameters, `--hole-radius`).
    TorusHole,
    /// Unit icosphere with `--holes` scattered caps of chord radius `--hole-radius` removed.
    SphereHoles,
}

/// Arguments of `fair scene`.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// Which mesh to generate.
    #[arg(value_enum)]
    pub name: SceneName,
    /// Output mesh (format by extension).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Icosphere subdivision level (10·4^level + 2 vertices).
    #[arg(long, default_value_t = 4)]
    pub level: u32,
    /// UV sphere meridians.
    #[arg(long, default_value_t = 64)]
    pub segments: usize,
    /// UV sphere latitude bands.
    #[arg(long, default_value_t = 32)]
    pub rings: usize,
    /// Torus centre radius R.
    #[arg(long, default_value_t = 2.0)]
    pub major: f64,
    /// Torus tube radius ρ.
    #[arg(long, default_value_t = 1.0)]
    pub minor: f64,
    /// Torus grid size around the axis.
    #[arg(long, default_value_t = 64)]
    pub nu: usize,
    /// Torus grid size around the tube.
    #[arg(long, default_value_t = 32)]
    pub nv: usize,
    /// Torus parameter jitter, as a fraction of the grid step (0 = regular grid).
    #[arg(long, default_value_t = 0.0)]
    pub jitter: f64,
    /// Height of the removed sphere cap (faces with a vertex above z = c go).
    #[arg(long, default_value_t = 0.7)]
    pub cap: f64,
    /// Radius of cut holes (torus-hole, sphere-holes).
    #[arg(long, default_value_t = 0.6)]
    pub hole_radius: f64,
    /// Number of holes (sphere-holes).
    #[arg(long, default_value_t = 8)]
    pub holes: usize,
    /// Noise amplitude (0 = none): relative for radial noise, in mean edge lengths along
    /// the normal for normal noise.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Kind of noise.
    #[arg(long, value_enum, default_value_t = NoiseArg::Radial)]
    pub noise_kind: NoiseArg,
    /// Seed of the noise, jitter and hole placement.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object on stdout: the scene, the output and its counts.
    #[arg(long)]
    pub json: bool,
    /// No note on stderr (there is none; accepted like everywhere).
    #[arg(short, long)]
    pub quiet: bool,
}

/// Kind of noise, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NoiseArg {
    /// ±a of the distance to the centroid.
    Radial,
    /// ±a mean edge lengths along the vertex normal.
    Normal,
    /// Gaussian, σ = a mean edge lengths along the normal and in the tangent plane.
    Gaussian,
}

/// Build the scene the arguments describe.
pub fn build(args: &SceneArgs) -> TriMesh {
    let torus = TorusParams {
        major_radius: args.major,
        minor_radius: args.minor,
        nu: args.nu,
        nv: args.nv,
        jitter: args.jitter,
        seed: args.seed,
    };
    let mut mesh = match args.name {
        SceneName::Icosphere => scenes::icosphere(args.level),
        SceneName::UvSphere => scenes::uv_sphere(args.segments, args.rings),
        SceneName::Torus => scenes::torus(&torus),
        SceneName::SphereCap => scenes::sphere_without_cap(args.level, args.cap),
        SceneName::TorusHole => scenes::torus_with_hole(&torus, args.hole_radius),
        SceneName::SphereHoles => {
            let mut m = scenes::icosphere(args.level);
            scenes::remove_caps(&mut m, args.holes, args.hole_radius, args.seed);
            m
        }
    };
    if args.noise != 0.0 {
        let kind = match args.noise_kind {
            NoiseArg::Radial => NoiseKind::Radial,
            NoiseArg::Normal => NoiseKind::Normal,
            NoiseArg::Gaussian => NoiseKind::Gaussian,
        };
        scenes::add_noise(&mut mesh, args.noise, kind, args.seed);
    }
    mesh
}

/// Run `fair scene`.
pub fn run(args: &SceneArgs) -> Result<()> {
    fair::io::Format::writable_from_path(&args.output)?;
    let mesh = build(args);
    fair::io::write_mesh(&args.output, &mesh)?;
    if args.json {
        print_json(&json!({
            "scene": args.name.to_possible_value().map(|v| v.get_name().to_string()),
            "output": args.output.display().to_string(),
            "vertices": mesh.num_vertices(),
            "faces": mesh.num_faces(),
        }));
    }
    Ok(())
}
