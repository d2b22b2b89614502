//! The shared test meshes: with `FAIR_TEST_MESHES` set to their folder, every mesh listed
//! in its README.md table loads, and its vertex, face and boundary-loop counts match the
//! table (parsed from the README, not copied here). Without the variable the test is
//! skipped with a note.

use fair::io::read_mesh;
use fair::mesh::Topology;
use std::path::Path;

/// One row of the README table.
#[derive(Debug)]
struct Row {
    file: String,
    vertices: usize,
    faces: usize,
    boundary_loops: usize,
}

/// The first number in `cell`, thousands separators removed ("35,947 (1,113 …)" → 35947).
fn first_number(cell: &str) -> Option<usize> {
    let start = cell.find(|c: char| c.is_ascii_digit())?;
    let digits: String = cell[start..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == ',')
        .filter(|c| c.is_ascii_digit())
        .collect();
    digits.parse().ok()
}

/// Rows of the markdown table whose header has `file`, `vertices`, `faces` and
/// `boundary loops` columns.
fn parse_table(readme: &str) -> Vec<Row> {
    let cells = |line: &str| -> Vec<String> {
        line.trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let mut rows = Vec::new();
    let mut columns: Option<(usize, usize, usize, usize)> = None;
    for line in readme.lines() {
        if !line.trim_start().starts_with('|') {
            columns = None;
            continue;
        }
        let c = cells(line);
        if c.iter().all(|x| x.chars().all(|ch| "-: ".contains(ch))) {
            continue; // the separator row
        }
        match columns {
            None => {
                let find = |name: &str| c.iter().position(|x| x.to_lowercase().starts_with(name));
                if let (Some(f), Some(v), Some(fa), Some(b)) = (
                    find("file"),
                    find("vertices"),
                    find("faces"),
                    find("boundary loops"),
                ) {
                    columns = Some((f, v, fa, b));
                }
            }
            Some((f, v, fa, b)) => {
                let file = c[f].trim_matches('`').to_string();
                let number = |k: usize| {
                    first_number(&c[k])
                        .unwrap_or_else(|| panic!("no number in '{}' of row {file}", c[k]))
                };
                rows.push(Row {
                    vertices: number(v),
                    faces: number(fa),
                    boundary_loops: number(b),
                    file,
                });
            }
        }
    }
    rows
}

#[test]
fn table_parser() {
    let readme = "text\n\n| file | vertices | faces | boundary loops (holes) | other |\n\
        |---|---|---|---|---|\n\
        | `a.obj` | 35,947 (1,113 unreferenced) | 69,451 | 5 (80, 42 boundary vertices) | x |\n\
        | `b.obj` | 2,930 | 5,856 | 0 | y |\n\nafter\n| not | a | table |\n";
    let rows = parse_table(readme);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].file, "a.obj");
    assert_eq!(
        (rows[0].vertices, rows[0].faces, rows[0].boundary_loops),
        (35947, 69451, 5)
    );
    assert_eq!(
        (rows[1].vertices, rows[1].faces, rows[1].boundary_loops),
        (2930, 5856, 0)
    );
}

#[test]
fn shared_meshes_match_their_table() {
    let Some(dir) = std::env::var_os("FAIR_TEST_MESHES") else {
        println!("FAIR_TEST_MESHES not set; skipping");
        return;
    };
    let dir = Path::new(&dir);
    let readme = std::fs::read_to_string(dir.join("README.md"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.join("README.md").display()));
    let rows = parse_table(&readme);
    assert!(!rows.is_empty(), "no table rows in {}", dir.display());
    let mut failures = Vec::new();
    for row in &rows {
        let path = dir.join(&row.file);
        let mesh = match read_mesh(&path) {
            Ok(r) => r.mesh,
            Err(e) => {
                failures.push(format!("{}: {e}", row.file));
                continue;
            }
        };
        let loops = Topology::build(&mesh).num_boundary_loops();
        let got = (mesh.num_vertices(), mesh.num_faces(), loops);
        let want = (row.vertices, row.faces, row.boundary_loops);
        println!(
            "{:<28} vertices {:>7} faces {:>7} boundary loops {:>3}",
            row.file, got.0, got.1, got.2
        );
        if got != want {
            failures.push(format!(
                "{}: (vertices, faces, boundary loops) = {got:?}, table says {want:?}",
                row.file
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
