//! Polygons with collinear corners — a hexagon of two merged quads, a pentagon with a
//! T-junction corner on an edge, common in CAD exports — are fanned around a corner whose
//! triangles have no zero area, in OBJ, OFF, PLY and ASCII STL; the files still write back as they
//! were; polygons whose fan from the first corner is clean read exactly as that fan.

use fair::io::document::{read_document, ReadOptions};
use fair::io::read_mesh;
use fair::mesh::validate::is_zero_area;
use fair::TriMesh;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A hexagon (corners 0–5: a 2 × 1 rectangle with the midpoints of its long sides, from a
/// corner, so its fan from corner 0 starts with three collinear corners) and a pentagon
/// (corners 6–10: a unit square tilted out of the plane with a T-junction corner on its
/// bottom side), with their areas.
fn collinear_polygons() -> (Vec<[f64; 3]>, Vec<Vec<usize>>, Vec<f64>) {
    let positions = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [3.0, 0.0, 0.0],
        [3.5, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [4.0, 0.6, 0.8],
        [3.0, 0.6, 0.8],
    ];
    (
        positions,
        vec![(0..6).collect(), (6..11).collect()],
        vec![2.0, 1.0],
    )
}

/// Convex quads of a jittered 3 × 2 grid and a convex pentagon and hexagon (no three
/// corners collinear).
fn clean_polygons() -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
    let mut positions = Vec::new();
    for j in 0..3 {
        for i in 0..4 {
            let jitter = 0.01 * ((3 * i + 7 * j) % 5) as f64;
            positions.push([i as f64 + jitter, j as f64 - jitter, 0.1 * jitter]);
        }
    }
    let mut polygons = Vec::new();
    for j in 0..2 {
        for i in 0..3 {
            let v = 4 * j + i;
            polygons.push(vec![v, v + 1, v + 5, v + 4]);
        }
    }
    for n in [5, 6] {
        let first = positions.len();
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            positions.push([5.0 + a.cos(), a.sin(), 0.0]);
        }
        polygons.push((first..first + n).collect());
    }
    (positions, polygons)
}

/// The OBJ text of `polygons` with a `vt` per vertex (its x and y) named on every corner.
fn obj_text(positions: &[[f64; 3]], polygons: &[Vec<usize>]) -> String {
    let mut text = String::from("# polygons\n");
    for p in positions {
        text += &format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for p in positions {
        text += &format!("vt {:?} {:?}\n", p[0] / 4.0, p[1]);
    }
    for polygon in polygons {
        let corners: Vec<String> = polygon.iter().map(|v| format!("{0}/{0}", v + 1)).collect();
        text += &format!("f {}\n", corners.join(" "));
    }
    text
}

fn off_text(positions: &[[f64; 3]], polygons: &[Vec<usize>]) -> String {
    let mut text = format!("OFF\n{} {} 0\n", positions.len(), polygons.len());
    for p in positions {
        text += &format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for polygon in polygons {
        let corners: Vec<String> = polygon.iter().map(usize::to_string).collect();
        text += &format!("{} {}\n", polygon.len(), corners.join(" "));
    }
    text
}

/// ASCII PLY; `faces_first`: the face element comes before the vertex element.
fn ply_text(positions: &[[f64; 3]], polygons: &[Vec<usize>], faces_first: bool) -> String {
    let vertex_header = format!(
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        positions.len()
    );
    let face_header = format!(
        "element face {}\nproperty list uchar int vertex_indices\n",
        polygons.len()
    );
    let vertices: String = positions
        .iter()
        .map(|p| format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]))
        .collect();
    let faces: String = polygons
        .iter()
        .map(|polygon| {
            let corners: Vec<String> = polygon.iter().map(usize::to_string).collect();
            format!("{} {}\n", polygon.len(), corners.join(" "))
        })
        .collect();
    let (header, body) = if faces_first {
        (face_header + &vertex_header, faces + &vertices)
    } else {
        (vertex_header + &face_header, vertices + &faces)
    };
    format!("ply\nformat ascii 1.0\n{header}end_header\n{body}")
}

/// ASCII STL, a facet per polygon (its vertices are numbered in order of first use).
fn stl_text(positions: &[[f64; 3]], polygons: &[Vec<usize>]) -> String {
    let mut text = String::from("solid polygons\n");
    for polygon in polygons {
        text += "facet normal 0 0 0\nouter loop\n";
        for &v in polygon {
            let p = positions[v];
            text += &format!("vertex {:?} {:?} {:?}\n", p[0], p[1], p[2]);
        }
        text += "endloop\nendfacet\n";
    }
    text + "endsolid polygons\n"
}

/// The polygons written in every reader's format: (file name, text).
fn files(positions: &[[f64; 3]], polygons: &[Vec<usize>]) -> Vec<(&'static str, String)> {
    vec![
        ("p.obj", obj_text(positions, polygons)),
        ("p.off", off_text(positions, polygons)),
        ("p.ply", ply_text(positions, polygons, false)),
        ("faces_first.ply", ply_text(positions, polygons, true)),
    ]
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn read(path: &Path) -> TriMesh {
    let read = read_mesh(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    read.mesh
}

/// The fan of `polygon` around corner `apex`: triangles (apex, apex + k, apex + k + 1).
fn fan(polygon: &[usize], apex: usize) -> Vec<[usize; 3]> {
    let n = polygon.len();
    (1..n - 1)
        .map(|k| [apex, apex + k, apex + k + 1].map(|j| polygon[j % n]))
        .collect()
}

/// Twice the signed area of triangle `f` of `mesh` against `normal`.
fn signed_area(mesh: &TriMesh, f: usize, normal: &fair::Vec3) -> f64 {
    let [a, b, c] = mesh.triangle(f);
    0.5 * (b - a).cross(&(c - a)).dot(normal)
}

#[test]
fn collinear_corners_draw_no_zero_area_triangle() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, polygons, areas) = collinear_polygons();
    let mut files = files(&positions, &polygons);
    files.push(("p.stl", stl_text(&positions, &polygons)));
    for (name, text) in files {
        let path = write(dir.path(), name, &text);
        let read = read_mesh(&path).unwrap();
        let mesh = &read.mesh;
        assert_eq!(read.report.zero_area_faces, 0, "{name}");
        assert_eq!(mesh.num_faces(), 4 + 3, "{name}");
        let mut first = 0;
        for (polygon, area) in polygons.iter().zip(&areas) {
            let triangles = first..first + polygon.len() - 2;
            let faces = &mesh.faces[triangles.clone()];
            let apex = (0..polygon.len()).find(|&r| fan(polygon, r) == faces);
            assert!(
                apex.is_some_and(|r| r != 0),
                "{name}: {faces:?} is not a rotated fan of {polygon:?}"
            );
            let [a, b, c] = mesh.triangle(first);
            let normal = (b - a).cross(&(c - a)).normalize();
            let mut sum = 0.0;
            for f in triangles {
                assert!(!is_zero_area(mesh, f), "{name}: face {f}");
                let signed = signed_area(mesh, f, &normal);
                assert!(signed > 0.0, "{name}: face {f} folds over ({signed})");
                sum += signed;
            }
            assert!((sum - area).abs() < 1e-12, "{name}: area {sum}, not {area}");
            first += polygon.len() - 2;
        }
    }
}

#[test]
fn rotated_fans_write_back_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, polygons, _) = collinear_polygons();
    for (name, text) in files(&positions, &polygons) {
        let path = write(dir.path(), name, &text);
        let (doc, report) = read_document(&path, &ReadOptions::default()).unwrap();
        assert_eq!(report.zero_area_faces, 0, "{name}");
        let out = dir.path().join(format!("out_{name}"));
        doc.write(&out, &doc.mesh).unwrap();
        let written = std::fs::read_to_string(&out).unwrap();
        if name.ends_with(".ply") {
            // PLY writes its values back in its own number format: the same values.
            let again = read(&out);
            assert_eq!(again.faces, doc.mesh.faces, "{name}");
            assert_eq!(again.positions, doc.mesh.positions, "{name}");
            assert!(
                written.contains("\n6 0 1 2 3 4 5\n5 6 7 8 9 10\n"),
                "{written}"
            );
        } else {
            assert_eq!(written, text, "{name}");
        }
    }
}

#[test]
fn clean_polygons_are_fanned_from_their_first_corner() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, polygons) = clean_polygons();
    let expected: Vec<[usize; 3]> = polygons.iter().flat_map(|p| fan(p, 0)).collect();
    // The list spelled out for the first quad and the pentagon.
    assert_eq!(expected[..2], [[0, 1, 5], [0, 5, 4]]);
    assert_eq!(expected[12..15], [[12, 13, 14], [12, 14, 15], [12, 15, 16]]);
    for (name, text) in files(&positions, &polygons) {
        let path = write(dir.path(), name, &text);
        let mesh = read(&path);
        assert_eq!(mesh.faces, expected, "{name}");
        let (doc, _) = read_document(&path, &ReadOptions::default()).unwrap();
        assert_eq!(doc.file_faces(), &expected[..], "{name}");
    }
}

/// A 2k × k grid of quads (straight rows, bent between them) merged in pairs into
/// hexagons, as CAD tools export them.
fn hexagon_grid(k: usize) -> String {
    let (nx, ny) = (2 * k + 1, k + 1);
    let mut positions = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            positions.push([i as f64, j as f64, 0.25 * (j as f64 * 0.7).sin()]);
        }
    }
    let at = |i: usize, j: usize| j * nx + i;
    let mut polygons = Vec::new();
    for j in 0..k {
        for i in (0..2 * k).step_by(2) {
            polygons.push(vec![
                at(i, j),
                at(i + 1, j),
                at(i + 2, j),
                at(i + 2, j + 1),
                at(i + 1, j + 1),
                at(i, j + 1),
            ]);
        }
    }
    obj_text(&positions, &polygons)
}

#[test]
fn info_counts_no_zero_area_faces_on_merged_quads() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "hex.obj", &hexagon_grid(4));
    let out = Command::new(env!("CARGO_BIN_EXE_fair"))
        .current_dir(dir.path())
        .args(["info", "hex.obj", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["faces"], 16 * 4, "{info}");
    assert_eq!(info["zero_area_faces"], 0, "{info}");
    assert!(info["min_angle_deg"].as_f64().unwrap() > 20.0, "{info}");
}
