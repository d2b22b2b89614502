//! The `--json` objects of `fair info` ([`info_json`]) and `fair energy`
//! ([`energy_json`]), built from a mesh in memory.

use super::settings::{describe_radius, EnergySettings};
use crate::energy::willmore::{willmore_energy, WillmoreEnergy};
use crate::mesh::{MeshMeasures, Topology, ValidationReport};
use crate::operators::radius::RadiusRule;
use crate::TriMesh;
use serde_json::json;

/// Where the mesh of a report came from: the file's name, and how many of its vertices
/// were welded (`fair info`'s `file`, `file_vertices`, `welded_vertices`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Source {
    /// The file (`null` in the report for a mesh given in memory).
    pub file: Option<String>,
    /// Vertices as the file numbers them (the mesh's own count when not read from a file).
    pub file_vertices: usize,
    /// File vertices merged into another by the weld.
    pub welded_vertices: usize,
}

impl Source {
    /// A mesh given in memory: no file, nothing welded.
    pub fn memory(mesh: &TriMesh) -> Source {
        Source {
            file: None,
            file_vertices: mesh.num_vertices(),
            welded_vertices: 0,
        }
    }
}

/// The `fair info --json` object: counts, topology, quality and size measures.
pub fn info_json(
    mesh: &TriMesh,
    topology: &Topology,
    validation: &ValidationReport,
    source: &Source,
) -> serde_json::Value {
    let measures = MeshMeasures::compute(mesh, topology);
    let loops = &topology.boundary_component_lengths;
    json!({
        "file": source.file,
        "vertices": mesh.num_vertices(),
        "referenced_vertices": topology.num_referenced_vertices,
        "unreferenced_vertices": validation.unreferenced_vertices,
        "file_vertices": source.file_vertices,
        "welded_vertices": source.welded_vertices,
        "faces": mesh.num_faces(),
        "edges": topology.edges.len(),
        "boundary_edges": topology.num_boundary_edges(),
        "boundary_loops": loops.len(),
        "boundary_loop_lengths": loops,
        "components": topology.num_components,
        "euler_characteristic": topology.euler_characteristic(),
        "genus": topology.genus(mesh),
        "component_genera": topology.component_genera(mesh),
        "closed": topology.is_closed(),
        "manifold": topology.is_manifold(),
        "non_manifold_edges": topology.non_manifold_edges.len(),
        "pinched_vertices": topology.pinched_vertices.len(),
        "consistently_oriented": topology.is_consistently_oriented(),
        "inconsistent_edges": topology.inconsistent_edges.len(),
        "zero_area_faces": validation.zero_area_faces,
        "duplicate_faces": validation.duplicate_faces,
        "duplicate_vertices": validation.duplicate_vertices,
        "mesh_size_h": measures.mesh_size_h,
        "mean_edge_length": measures.mean_edge_length,
        "min_angle_deg": measures.min_angle_deg,
        "area": measures.area,
        "volume": if topology.is_closed() { Some(measures.signed_volume) } else { None },
        "bbox": {
            "min": [measures.bbox_min.x, measures.bbox_min.y, measures.bbox_min.z],
            "max": [measures.bbox_max.x, measures.bbox_max.y, measures.bbox_max.z],
        },
    })
}

/// The files `fair energy` wrote besides its report (`curvature_out`, `output`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnergyOutputs {
    /// The input file (`null` for a mesh in memory).
    pub file: Option<String>,
    /// `--curvature-out FILE.csv`.
    pub curvature_out: Option<String>,
    /// `-o OUT` (the coloured mesh).
    pub output: Option<String>,
}

/// The `fair energy --json` object for `result`, computed on `mesh` with `radius`.
pub fn energy_json(
    mesh: &TriMesh,
    result: &WillmoreEnergy,
    radius: &RadiusRule,
    outputs: &EnergyOutputs,
) -> serde_json::Value {
    let c = &result.curvature;
    let (min, max, mean) = curvature_stats(result);
    json!({
        "file": outputs.file,
        "laplacian": c.laplacian.name(),
        "mass": result.mass_kind.name(),
        "willmore_energy": result.energy,
        "willmore_energy_over_4pi": result.energy / (4.0 * std::f64::consts::PI),
        "mesh_size_h": c.mesh_size_h,
        "radius": c.radius,
        "radius_rule": describe_radius(radius),
        "support_radius": c.support_radius,
        "heat_t": c.heat_t,
        "mean_neighbours": c.mean_neighbours,
        "vertices": mesh.num_vertices(),
        "referenced_vertices": c.referenced_vertices,
        "vertices_used": c.vertices_used,
        "vertices_left_out": result.vertices_left_out(),
        "faces": mesh.num_faces(),
        "degenerate_faces": c.degenerate_faces,
        "mean_curvature": { "min": min, "max": max, "mean": mean },
        "curvature_out": outputs.curvature_out,
        "output": outputs.output,
    })
}

/// `fair energy`'s computation: the Willmore energy and mean curvature of `mesh` with
/// `settings`, refused ([`crate::Error::Compute`]) when the energy is not finite.
pub fn energy(mesh: &TriMesh, settings: &EnergySettings) -> crate::Result<WillmoreEnergy> {
    let result = willmore_energy(mesh, &settings.options()?)?;
    if !result.energy.is_finite() {
        return Err(crate::Error::Compute(format!(
            "the Willmore energy is not finite ({})",
            result.energy
        )));
    }
    Ok(result)
}

/// Min, max and mean of the signed mean curvature over the used vertices (zeros if none).
pub fn curvature_stats(result: &WillmoreEnergy) -> (f64, f64, f64) {
    let c = &result.curvature;
    let used: Vec<f64> = c
        .signed
        .iter()
        .zip(&c.used)
        .filter(|(_, &u)| u)
        .map(|(h, _)| *h)
        .collect();
    if used.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let min = used.iter().copied().fold(f64::INFINITY, f64::min);
    let max = used.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, max, used.iter().sum::<f64>() / used.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::willmore::WillmoreOptions;
    use crate::mesh::validate::validate;
    use crate::operators::laplacian::LaplacianKind;
    use crate::scenes::icosphere;

    #[test]
    fn info_of_a_sphere_counts_and_measures() {
        let mesh = icosphere(2);
        let topology = Topology::build(&mesh);
        let report = validate(&mesh, "sphere").unwrap();
        let v = info_json(&mesh, &topology, &report, &Source::memory(&mesh));
        assert_eq!(v["genus"], 0);
        assert_eq!(v["closed"], true);
        assert_eq!(v["file"], serde_json::Value::Null);
        assert_eq!(v["vertices"], mesh.num_vertices());
        assert!(v["volume"].as_f64().unwrap() > 0.0);
    }

    #[test]
    fn energy_report_carries_the_computed_figures() {
        let mesh = icosphere(3);
        let result = willmore_energy(&mesh, &WillmoreOptions::new(LaplacianKind::Hp)).unwrap();
        let v = energy_json(
            &mesh,
            &result,
            &RadiusRule::default(),
            &EnergyOutputs::default(),
        );
        assert_eq!(v["willmore_energy"].as_f64(), Some(result.energy));
        let over = v["willmore_energy_over_4pi"].as_f64().unwrap();
        assert_eq!(over, result.energy / (4.0 * std::f64::consts::PI));
        let h = &v["mean_curvature"];
        let (min, mean, max) = (h["min"].as_f64(), h["mean"].as_f64(), h["max"].as_f64());
        assert!(min <= mean && mean <= max, "{h}");
        assert_eq!(v["vertices_used"], result.curvature.vertices_used);
        assert_eq!(v["radius_rule"]["reference_length"], "sqrt(area/4pi)");
    }
}
