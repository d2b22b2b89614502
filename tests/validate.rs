//! Validation warnings and the opt-in repair.

use fair::mesh::validate::{count_warnings, repair, validate, RepairOptions};
use fair::{scenes, Vec3};

#[test]
fn warnings_are_counted_and_repaired() {
    let mut mesh = scenes::icosphere(2);
    let n = mesh.num_vertices();
    let f0 = mesh.faces[0];
    mesh.faces.push(f0); // duplicate, same orientation
    mesh.faces.push([f0[0], f0[2], f0[1]]); // duplicate, flipped
                                            // A collinear (zero-area) triangle on three new vertices, and one unreferenced vertex.
    mesh.positions.push(Vec3::new(5.0, 0.0, 0.0));
    mesh.positions.push(Vec3::new(6.0, 0.0, 0.0));
    mesh.positions.push(Vec3::new(7.0, 0.0, 0.0));
    mesh.positions.push(Vec3::new(9.0, 9.0, 9.0));
    mesh.faces.push([n, n + 1, n + 2]);
    let report = validate(&mesh, "test").unwrap();
    assert_eq!(report.duplicate_faces, 2);
    assert_eq!(report.zero_area_faces, 1);
    assert_eq!(report.unreferenced_vertices, 1);
    assert_eq!(report, count_warnings(&mesh));
    assert_eq!(report.warnings().len(), 3);

    let removed = repair(&mut mesh, RepairOptions::all());
    assert_eq!(removed.duplicate_faces, 2);
    assert_eq!(removed.zero_area_faces, 1);
    // The zero-area face's three vertices are unreferenced once it is gone.
    assert_eq!(removed.unreferenced_vertices, 4);
    assert_eq!(
        mesh,
        scenes::icosphere(2),
        "repair gives back the clean sphere"
    );
    assert_eq!(count_warnings(&mesh), Default::default());
}

#[test]
fn hard_errors_name_the_element() {
    let mut mesh = scenes::icosphere(1);
    mesh.positions[7].y = f64::NAN;
    let e = validate(&mesh, "x.obj").unwrap_err().to_string();
    assert!(e.contains("x.obj") && e.contains("vertex 7"), "{e}");

    let mut mesh = scenes::icosphere(1);
    mesh.faces[3] = [1, 2, 1];
    let e = validate(&mesh, "x.obj").unwrap_err().to_string();
    assert!(e.contains("face 3") && e.contains("repeats"), "{e}");

    let mut mesh = scenes::icosphere(1);
    mesh.faces[4] = [1, 2, 999];
    let e = validate(&mesh, "x.obj").unwrap_err().to_string();
    assert!(e.contains("face 4") && e.contains("999"), "{e}");

    let mut mesh = scenes::icosphere(1);
    mesh.faces.clear();
    let e = validate(&mesh, "x.obj").unwrap_err().to_string();
    assert!(e.contains("no faces"), "{e}");
}
