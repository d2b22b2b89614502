//! Vertex colours of an OBJ (`v x y z r g b`, the common extension) through hole filling:
//! the new vertices get colours extended harmonically from the hole's loop, with as many
//! values as the loop's `v` lines; the input's lines are kept byte for byte; a loop whose
//! vertices do not all have colours gives new vertices without colours and a warning.

use serde_json::Value;
use std::path::Path;

#[path = "support/run_in.rs"]
mod run_in;
use run_in::fair;

const RINGS: usize = 12;
const SEGMENTS: usize = 24;

/// A UV sphere (no seam: longitude wraps around) with the vertices of rings 5–6,
/// segments 5–7 and their faces left out, so one hole of several rings; returns its
/// positions and triangles (0-based), the removed vertices compacted away.
fn holed_sphere() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let id = |r: usize, s: usize| -> usize {
        match r {
            0 => 0,
            r if r == RINGS => 1 + (RINGS - 1) * SEGMENTS,
            r => 1 + (r - 1) * SEGMENTS + s % SEGMENTS,
        }
    };
    let mut positions = vec![[0.0, 0.0, 1.0]];
    for r in 1..RINGS {
        for s in 0..SEGMENTS {
            let th = std::f64::consts::PI * r as f64 / RINGS as f64;
            let ph = 2.0 * std::f64::consts::PI * s as f64 / SEGMENTS as f64;
            positions.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let removed: Vec<usize> = [5, 6]
        .iter()
        .flat_map(|&r| (5..=7).map(move |s| id(r, s)))
        .collect();
    let mut faces = Vec::new();
    for r in 0..RINGS {
        for s in 0..SEGMENTS {
            let (a, b, c, d) = (id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1));
            for f in [[a, b, d], [b, c, d]] {
                let degenerate = f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
                if !degenerate && !f.iter().any(|v| removed.contains(v)) {
                    faces.push(f);
                }
            }
        }
    }
    let mut index = vec![usize::MAX; positions.len()];
    let mut kept = Vec::new();
    for (v, p) in positions.iter().enumerate() {
        if !removed.contains(&v) {
            index[v] = kept.len();
            kept.push(*p);
        }
    }
    let faces = faces.iter().map(|f| f.map(|v| index[v])).collect();
    (kept, faces)
}

/// The colour values of a vertex at `p`: `columns` smooth functions of the position in
/// [0, 1], written with four decimals.
fn colour(p: [f64; 3], columns: usize) -> Vec<String> {
    (0..columns)
        .map(|k| {
            let x = match k {
                0..=2 => (p[k] + 1.0) / 2.0,
                _ => (p[0] * p[1] + 1.0) / 2.0,
            };
            format!("{x:.4}")
        })
        .collect()
}

/// The vertices on the boundary of `faces` (edges used once).
fn boundary_vertices(faces: &[[usize; 3]]) -> Vec<usize> {
    let mut count = std::collections::HashMap::new();
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut out: Vec<usize> = count
        .into_iter()
        .filter(|&(_, n)| n == 1)
        .flat_map(|((a, b), _)| [a, b])
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// The words of every `v` line of `text` after `v x y z`.
fn vertex_extras(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| {
            l.split_ascii_whitespace()
                .skip(4)
                .map(|w| w.parse().unwrap())
                .collect()
        })
        .collect()
}

fn boundary_loops(dir: &Path, file: &str) -> Value {
    let out = fair(dir, &["info", file, "--json"]);
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    info["boundary_loops"].clone()
}

/// Fill the holed sphere written with `columns` colour values per vertex (`uv`: with a `vt`
/// per vertex and `v/vt` corners) and check the new vertices' colours: as many values as
/// the input's, each inside the loop's range, not all copies of a loop vertex's; the
/// input's lines unchanged; no warning about colours.
fn fill_and_check(columns: usize, uv: bool) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (positions, faces) = holed_sphere();
    let mut text = String::from("# coloured sphere with a hole\n");
    for p in &positions {
        let c = colour(*p, columns).join(" ");
        text.push_str(&format!("v {} {} {} {c}\n", p[0], p[1], p[2]));
    }
    if uv {
        for p in &positions {
            text.push_str(&format!(
                "vt {} {}\n",
                (p[0] + 1.0) / 2.0,
                (p[2] + 1.0) / 2.0
            ));
        }
    }
    for f in &faces {
        let [a, b, c] = f.map(|v| v + 1);
        if uv {
            text.push_str(&format!("f {a}/{a} {b}/{b} {c}/{c}\n"));
        } else {
            text.push_str(&format!("f {a} {b} {c}\n"));
        }
    }
    std::fs::write(d.join("holed.obj"), &text).unwrap();
    assert_eq!(boundary_loops(d, "holed.obj"), 1);
    let run = fair(d, &["holed.obj", "-o", "filled.obj", "--fill-holes"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        !stderr.contains("colour") && !stderr.contains("seam"),
        "unexpected warning: {stderr}"
    );
    assert_eq!(boundary_loops(d, "filled.obj"), 0);
    let got = std::fs::read_to_string(d.join("filled.obj")).unwrap();
    assert!(
        got.starts_with(&text),
        "the input's lines are not kept byte for byte"
    );
    let added = &got[text.len()..];
    let new_colours = vertex_extras(added);
    assert!(
        new_colours.len() >= 3,
        "only {} new vertices",
        new_colours.len()
    );
    if uv {
        let vt = added.lines().filter(|l| l.starts_with("vt ")).count();
        assert_eq!(vt, new_colours.len(), "one vt per new vertex");
    }
    let loop_colours: Vec<Vec<f64>> = boundary_vertices(&faces)
        .iter()
        .map(|&v| {
            colour(positions[v], columns)
                .iter()
                .map(|w| w.parse().unwrap())
                .collect()
        })
        .collect();
    for k in 0..columns {
        let lo = loop_colours
            .iter()
            .map(|c| c[k])
            .fold(f64::INFINITY, f64::min);
        let hi = loop_colours
            .iter()
            .map(|c| c[k])
            .fold(f64::NEG_INFINITY, f64::max);
        for (v, c) in new_colours.iter().enumerate() {
            assert_eq!(c.len(), columns, "new vertex {v} has colours {c:?}");
            assert!(
                (lo..=hi).contains(&c[k]),
                "new vertex {v}: value {k} = {} outside the loop's [{lo}, {hi}]",
                c[k]
            );
        }
    }
    assert!(
        new_colours.iter().any(|c| !loop_colours.contains(c)),
        "every new colour is a copy of a loop vertex's: not interpolated"
    );
}

/// `v x y z r g b` with `f a b c`: the new `v` lines get three interpolated values.
#[test]
fn filled_hole_interpolates_rgb_vertex_colours() {
    fill_and_check(3, false);
}

/// `v x y z r g b a` with a `vt` per vertex: four interpolated values and a `vt` per new
/// vertex.
#[test]
fn filled_hole_interpolates_rgba_vertex_colours_beside_uvs() {
    fill_and_check(4, true);
}

/// When one of the loop's vertices has no colour, the new vertices are written without
/// colours and a warning names the hole and the vertex.
#[test]
fn loop_with_an_uncoloured_vertex_warns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (positions, faces) = holed_sphere();
    let bare = boundary_vertices(&faces)[0];
    let mut text = String::new();
    for (v, p) in positions.iter().enumerate() {
        let c = if v == bare {
            String::new()
        } else {
            format!(" {}", colour(*p, 3).join(" "))
        };
        text.push_str(&format!("v {} {} {}{c}\n", p[0], p[1], p[2]));
    }
    for f in &faces {
        let [a, b, c] = f.map(|v| v + 1);
        text.push_str(&format!("f {a} {b} {c}\n"));
    }
    std::fs::write(d.join("mixed.obj"), &text).unwrap();
    let run = fair(d, &["mixed.obj", "-o", "filled.obj", "--fill-holes"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("filled hole 0")
            && stderr.contains(&format!("(v {})", bare + 1))
            && stderr.contains("without vertex colours"),
        "no warning naming the hole and the vertex: {stderr}"
    );
    let got = std::fs::read_to_string(d.join("filled.obj")).unwrap();
    assert!(got.starts_with(&text));
    let new_colours = vertex_extras(&got[text.len()..]);
    assert!(!new_colours.is_empty());
    assert!(new_colours.iter().all(Vec::is_empty), "{new_colours:?}");
}
