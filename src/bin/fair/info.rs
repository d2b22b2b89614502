//! `fair info MESH [--json]`.

use super::common::print_json;
use super::common::read_welded;
use clap::Args;
use fair::mesh::{MeshMeasures, Topology};
use fair::pipeline::{info_json, Source};
use fair::Result;
use std::path::PathBuf;

/// Arguments of `fair info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Input mesh (.obj .ply .off .stl .gltf .glb).
    pub mesh: PathBuf,
    /// Print one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Accepted like everywhere; `info` prints no warnings (its counts are the report).
    #[arg(short, long)]
    pub quiet: bool,
}

/// Run `fair info`.
pub fn run(args: &InfoArgs) -> Result<()> {
    let (document, report) = read_welded(&args.mesh, args.json)?;
    let (file_vertices, welded_vertices) =
        (document.file_positions().len(), document.weld.num_merged());
    let mesh = document.mesh;
    let topology = Topology::build(&mesh);
    let measures = MeshMeasures::compute(&mesh, &topology);
    let genus = topology.genus(&mesh);
    let loops = &topology.boundary_component_lengths;
    let source = Source {
        file: Some(args.mesh.display().to_string()),
        file_vertices,
        welded_vertices,
    };
    let value = info_json(&mesh, &topology, &report, &source);
    if args.json {
        print_json(&value);
        return Ok(());
    }
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    outln!("file                  {}", args.mesh.display());
    outln!(
        "vertices              {} ({} unreferenced)",
        mesh.num_vertices(),
        report.unreferenced_vertices
    );
    outln!("faces                 {}", mesh.num_faces());
    outln!("edges                 {}", topology.edges.len());
    outln!(
        "boundary              {} edges in {} loop(s) {:?}",
        topology.num_boundary_edges(),
        loops.len(),
        loops
    );
    outln!("components            {}", topology.num_components);
    outln!("euler characteristic  {}", topology.euler_characteristic());
    match genus {
        Some(g) => outln!("genus                 {g}"),
        None => outln!("genus                 - (not a closed, oriented manifold)"),
    }
    outln!(
        "manifold              {} ({} non-manifold edges, {} pinched vertices)",
        yes_no(topology.is_manifold()),
        topology.non_manifold_edges.len(),
        topology.pinched_vertices.len()
    );
    outln!(
        "oriented              {} ({} inconsistent edges)",
        yes_no(topology.is_consistently_oriented()),
        topology.inconsistent_edges.len()
    );
    outln!(
        "warnings              {} zero-area faces, {} duplicate faces, {} duplicate vertices",
        report.zero_area_faces,
        report.duplicate_faces,
        report.duplicate_vertices
    );
    outln!("mesh size h           {:.6e}", measures.mesh_size_h);
    outln!("mean edge length      {:.6e}", measures.mean_edge_length);
    outln!("min angle             {:.3} deg", measures.min_angle_deg);
    outln!("area                  {:.6e}", measures.area);
    if topology.is_closed() {
        outln!("volume                {:.6e}", measures.signed_volume);
    }
    outln!(
        "bbox                  [{:.6}, {:.6}, {:.6}] .. [{:.6}, {:.6}, {:.6}]",
        measures.bbox_min.x,
        measures.bbox_min.y,
        measures.bbox_min.z,
        measures.bbox_max.x,
        measures.bbox_max.y,
        measures.bbox_max.z
    );
    Ok(())
}
