//! Checks shared by the hole-filling tests.
#![allow(dead_code)]

use fair::mesh::validate::count_warnings;
use fair::mesh::Topology;
use fair::TriMesh;

/// The mesh `file` from the folder in `FAIR_TEST_MESHES` (CI: ../shared/meshes), or `None`
/// with a note naming `test` when the variable is not set. Panics, naming the file, when it
/// cannot be read.
pub fn read_test_mesh(file: &str, test: &str) -> Option<TriMesh> {
    let Some(dir) = std::env::var_os("FAIR_TEST_MESHES") else {
        println!("note: FAIR_TEST_MESHES is not set; skipping {test}");
        return None;
    };
    let path = std::path::Path::new(&dir).join(file);
    let read = fair::io::read_mesh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(read.mesh)
}

/// Assert that `after` kept `before`'s vertices bitwise and in order, kept its faces as a
/// prefix, and only appended.
pub fn assert_only_appended(before: &TriMesh, after: &TriMesh) {
    assert!(after.num_vertices() >= before.num_vertices());
    assert!(after.num_faces() >= before.num_faces());
    for (v, (a, b)) in before.positions.iter().zip(&after.positions).enumerate() {
        for c in 0..3 {
            assert_eq!(a[c].to_bits(), b[c].to_bits(), "vertex {v} changed");
        }
    }
    assert_eq!(
        &after.faces[..before.num_faces()],
        &before.faces[..],
        "faces changed"
    );
}

/// Closed, manifold, consistently oriented, no duplicate or zero-area faces.
pub fn assert_closed_manifold(mesh: &TriMesh) -> Topology {
    let t = Topology::build(mesh);
    assert!(
        t.is_closed(),
        "{} boundary edges left",
        t.num_boundary_edges()
    );
    assert!(
        t.is_manifold(),
        "non-manifold: {} edges, {} pinched vertices",
        t.non_manifold_edges.len(),
        t.pinched_vertices.len()
    );
    assert!(
        t.is_consistently_oriented(),
        "{} inconsistent edges",
        t.inconsistent_edges.len()
    );
    let w = count_warnings(mesh);
    assert_eq!(w.duplicate_faces, 0, "duplicate faces");
    assert_eq!(w.zero_area_faces, 0, "zero-area faces");
    t
}

/// Largest and RMS of `dist` over the vertices from `first` on.
pub fn errors(mesh: &TriMesh, first: usize, dist: impl Fn(&fair::Vec3) -> f64) -> (f64, f64) {
    let e: Vec<f64> = mesh.positions[first..].iter().map(dist).collect();
    let max = e.iter().copied().fold(0.0, f64::max);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
    (max, rms)
}

/// The keys of each hole in the JSON fill report (`FillReport::to_json`, `fair … --json`).
pub const HOLE_JSON_KEYS: [&str; 6] = [
    "loop_length",
    "new_vertices",
    "new_faces",
    "energy_before",
    "energy_after",
    "seconds",
];

/// Assert that a JSON fill report found and filled exactly one hole and gives every key of
/// [`HOLE_JSON_KEYS`] for it (present, not null); returns that hole.
pub fn assert_one_hole_filled_json(report: &serde_json::Value) -> &serde_json::Value {
    assert_eq!(report["holes_found"], 1);
    assert_eq!(report["holes_filled"], 1);
    let h = &report["holes"][0];
    for key in HOLE_JSON_KEYS {
        assert!(h.get(key).is_some_and(|x| !x.is_null()), "missing {key}");
    }
    h
}

/// Two icospheres touching at one vertex, each with one face at that vertex removed: the
/// vertex is pinched between two separate sheets, each with its own hole there. Returns
/// the mesh and the shared vertex.
pub fn spheres_touching_at_a_vertex() -> (TriMesh, usize) {
    let a = fair::scenes::icosphere(2);
    let v = 0;
    let n = a.positions.len();
    let mut mesh = a.clone();
    // The second sphere is the first reflected through the plane tangent at v, so that it
    // touches the first only at v; its copy of v is v itself.
    let p = a.positions[v];
    let normal = p.normalize();
    for q in &a.positions {
        mesh.positions
            .push(q - normal * (2.0 * (q - p).dot(&normal)));
    }
    let renumber = |w: usize| if w == v { v } else { w + n };
    // Reflection reverses orientation: swap two corners to keep the faces outward.
    for f in &a.faces {
        mesh.faces
            .push([renumber(f[0]), renumber(f[2]), renumber(f[1])]);
    }
    let first_at_v = |from: usize| {
        (from..mesh.faces.len())
            .find(|&f| mesh.faces[f].contains(&v))
            .expect("a face at v")
    };
    let (fa, fb) = (first_at_v(0), first_at_v(a.faces.len()));
    // Dropping the faces also drops the reflected copy of v, which no face uses; v keeps
    // its index (the vertices before the copy keep theirs).
    mesh.retain_faces(|f| f != fa && f != fb);
    (mesh, v)
}

/// An icosphere with two faces around one vertex removed, not sharing an edge: the vertex
/// becomes pinched (two fans), the two holes touch there.
pub fn pinched_sphere() -> (TriMesh, usize) {
    let mut mesh = fair::scenes::icosphere(3);
    let t = Topology::build(&mesh);
    let v = 0;
    let star: Vec<usize> = t.vertex_faces.of(v).to_vec();
    let f1 = star[0];
    let shares_edge = |a: usize, b: usize| {
        mesh.faces[a]
            .iter()
            .filter(|x| mesh.faces[b].contains(x))
            .count()
            >= 2
    };
    let f2 = *star
        .iter()
        .find(|&&f| f != f1 && !shares_edge(f, f1))
        .unwrap();
    mesh.retain_faces(|f| f != f1 && f != f2);
    (mesh, v)
}
