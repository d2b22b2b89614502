//! Triangulation of one boundary loop without new vertices.
//!
//! Loops of up to [`TriangulationOptions::dp_max_vertices`] vertices are triangulated by
//! Liepa's (2003) dynamic program: over all triangulations of the polygon, minimise the
//! largest dihedral angle between adjacent triangles (the mesh faces along the loop
//! included), then the total area. It is O(k³) in time and O(k²) in memory, with exact
//! pruning of the apexes that cannot win (`holes::dp`).
//!
//! Longer loops are split recursively along a chord (a pair of loop vertices) that is short
//! compared with the loop length between its ends, runs into the hole at both ends and
//! leaves at least a quarter of the vertices on each side, until the pieces have at most
//! [`TriangulationOptions::long_loop_piece_vertices`] vertices; the pieces are then
//! triangulated by the dynamic program. Choosing a chord costs O(k²) distance checks up to
//! 256 vertices and is searched coarse to fine above, so a 5,000-vertex loop triangulates
//! in milliseconds.
//!
//! Triangles never use an edge the mesh already has between two loop vertices (that would
//! make it non-manifold), never repeat an existing face, and are oriented against the loop:
//! the loop runs with the mesh on its left, so the patch holds each loop edge reversed.

use super::dp::{liepa_dp, liepa_dp_delaunay_first, SearchSpace};
use super::refine::PairHasher;
use crate::Vec3;
use std::collections::HashSet;

/// A set of small integer tuples hashed by [`PairHasher`] (SipHash showed in the profile of
/// the dynamic program, which asks for every chord).
type FastSet<K> = HashSet<K, std::hash::BuildHasherDefault<PairHasher>>;

/// Edges and faces the mesh already has among a loop's vertices, in loop-local indices
/// (position in the loop). The patch must not create them again.
#[derive(Clone, Debug, Default)]
pub struct LoopConstraints {
    edges: FastSet<(u32, u32)>,
    faces: FastSet<[u32; 3]>,
}

impl LoopConstraints {
    /// No constraints (a loop in isolation).
    pub fn none() -> Self {
        LoopConstraints::default()
    }

    /// Record an existing edge between loop vertices `i` and `j`.
    pub fn add_edge(&mut self, i: usize, j: usize) {
        self.edges.insert((i.min(j) as u32, i.max(j) as u32));
    }

    /// Record an existing face on loop vertices `i`, `j`, `k`.
    pub fn add_face(&mut self, i: usize, j: usize, k: usize) {
        let mut f = [i as u32, j as u32, k as u32];
        f.sort_unstable();
        self.faces.insert(f);
    }

    /// True when the mesh already joins loop vertices `i` and `j` by an edge.
    #[inline]
    pub fn edge_exists(&self, i: usize, j: usize) -> bool {
        !self.edges.is_empty() && self.edges.contains(&(i.min(j) as u32, i.max(j) as u32))
    }

    /// True when the mesh already has a face on loop vertices `i`, `j`, `k`.
    #[inline]
    pub fn face_exists(&self, i: usize, j: usize, k: usize) -> bool {
        if self.faces.is_empty() {
            return false;
        }
        let mut f = [i as u32, j as u32, k as u32];
        f.sort_unstable();
        self.faces.contains(&f)
    }

    /// Number of recorded edges (loop edges included when they were recorded).
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }
}

/// Parameters of [`triangulate_loop`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangulationOptions {
    /// Largest loop (in vertices) handed to the O(k³) dynamic program whole; longer loops
    /// are split recursively first.
    pub dp_max_vertices: usize,
    /// A loop longer than `dp_max_vertices` is split until its pieces have at most this
    /// many vertices (the pieces of a long loop are cheap, far from the quality-critical
    /// size of mid-size holes; 20 took bunny-scan-bun000's 1,406-edge border from 10 to
    /// 4 ms; docs/holes.md, sixth round).
    pub long_loop_piece_vertices: usize,
    /// For a loop of at most `delaunay_max_vertices` vertices, search the faces of the
    /// Delaunay tetrahedralisation of its vertices first, and all triangles only when
    /// those hold no triangulation or only ones with a degenerate triangle (CGAL's
    /// default; [`super::delaunay`]). On by default, off always for the pieces of longer
    /// loops. Alone it moves single holes by up to 2× either way and the benchmark's
    /// sum by under 1 % (docs/holes.md, ninth round); with the flattened operator of the
    /// final solve ([`super::FillOptions::operator_flattening`]) and the bound
    /// `delaunay_max_vertices` it takes 432 held-out cut holes from 209.8 to 199.4 summed
    /// RMS (fifteenth round).
    pub delaunay_search_space: bool,
    /// Longest loop (in vertices) searched over the Delaunay faces first (default 100).
    /// Above it the restricted program took 2–4× the time of the unrestricted one (16
    /// against 4 ms on a 152-edge loop; the empty-sphere tests are a small part of it, the
    /// weaker pruning the rest), and over 864 cut holes a bound of 100 fills about as
    /// closely: 411.0 / 451.9 summed RMS (vertex / area-weighted) against 409.7 / 452.8
    /// with 300 (docs/holes.md, fifteenth round).
    pub delaunay_max_vertices: usize,
}

impl Default for TriangulationOptions {
    fn default() -> Self {
        TriangulationOptions {
            dp_max_vertices: 300,
            long_loop_piece_vertices: 20,
            delaunay_search_space: true,
            delaunay_max_vertices: 100,
        }
    }
}

/// The geometry of one loop for the triangulation.
#[derive(Clone, Copy, Debug)]
pub struct LoopGeometry<'a> {
    /// Loop vertex positions, in loop order (the mesh on the left).
    pub points: &'a [Vec3],
    /// For each loop edge `i → i+1` (the last one closing the loop), the unit normal of the
    /// mesh face on it, if known; used for the dihedral angles along the loop.
    pub edge_face_normals: &'a [Option<Vec3>],
    /// Unit surface normal at each loop vertex (zero if unknown); used to tell on which
    /// side of the loop the hole lies when choosing chords.
    pub vertex_normals: &'a [Vec3],
}

/// Triangulate a loop (see the module documentation). Returns patch faces in loop-local
/// indices, oriented consistently with the mesh, or an error message when no
/// triangulation avoids the existing edges.
pub fn triangulate_loop(
    geometry: &LoopGeometry,
    constraints: &LoopConstraints,
    options: &TriangulationOptions,
) -> std::result::Result<Vec<[usize; 3]>, String> {
    let k = geometry.points.len();
    if k < 3 {
        return Err(format!("a loop of {k} vertices cannot be triangulated"));
    }
    if geometry.edge_face_normals.len() != k || geometry.vertex_normals.len() != k {
        return Err("loop geometry arrays differ in length".into());
    }
    let polygon: Vec<usize> = (0..k).collect();
    let neighbours: Vec<Option<Vec3>> = geometry.edge_face_normals.to_vec();
    let hole_side = hole_side_directions(geometry);
    let mut faces = Vec::with_capacity(k.saturating_sub(2));
    let mut stack = vec![(polygon, neighbours)];
    let dp_max = if k > options.dp_max_vertices.max(3) {
        options
            .long_loop_piece_vertices
            .clamp(3, options.dp_max_vertices.max(3))
    } else {
        options.dp_max_vertices.max(3)
    };
    // The pieces of a long loop (split at chords) keep all triangles: a piece of a scan's
    // jagged border is nearly collinear, and its Delaunay faces are slivers.
    let delaunay = options.delaunay_search_space
        && k <= options.dp_max_vertices.max(3)
        && k <= options.delaunay_max_vertices;
    let program = |poly: &[usize], neigh: &[Option<Vec3>]| {
        if delaunay {
            liepa_dp_delaunay_first(geometry.points, poly, neigh, constraints)
        } else {
            liepa_dp(geometry.points, poly, neigh, constraints, SearchSpace::All)
        }
    };
    while let Some((poly, neigh)) = stack.pop() {
        if poly.len() <= dp_max {
            faces.extend(program(&poly, &neigh)?);
            continue;
        }
        match best_chord(geometry.points, &poly, &hole_side, constraints) {
            Some((a, b)) => {
                let n = poly.len();
                let mut pa: Vec<usize> = poly[a..=b].to_vec();
                let mut na: Vec<Option<Vec3>> = neigh[a..b].to_vec();
                na.push(None);
                let mut pb: Vec<usize> = poly[b..].to_vec();
                pb.extend_from_slice(&poly[..=a]);
                let mut nb: Vec<Option<Vec3>> = neigh[b..n].to_vec();
                nb.extend_from_slice(&neigh[..a]);
                nb.push(None);
                debug_assert_eq!(pa.len(), na.len());
                debug_assert_eq!(pb.len(), nb.len());
                stack.push((std::mem::take(&mut pa), na));
                stack.push((std::mem::take(&mut pb), nb));
            }
            None if poly.len() <= 4 * dp_max => {
                faces.extend(program(&poly, &neigh)?);
            }
            None => {
                return Err(format!(
                    "no chord splits a loop of {} vertices without repeating an existing edge",
                    poly.len()
                ))
            }
        }
    }
    Ok(faces)
}

/// Relative tolerance of [`encloses_no_area`]: a loop counts as enclosing no area when some
/// triangulation of it has an area of at most this times its perimeter squared (a round
/// hole has about 0.08 times; a slot of width w and length ℓ has w/(4ℓ)).
pub const ZERO_AREA_LOOP_RELATIVE: f64 = 1e-10;

/// Largest loop [`encloses_no_area`] confirms with its O(k³) minimum-area triangulation.
/// Longer loops are never reported as enclosing no area.
pub const ZERO_AREA_LOOP_MAX_VERTICES: usize = 1000;

/// True when the closed polygon `points` spans (numerically) no area: a slit, whose two
/// sides run along the same edges (vertices duplicated in place), or a loop whose vertices
/// are collinear. Such a hole has no surface to fill: any patch is either made of zero-area
/// triangles or folds back onto itself.
///
/// The test is the area of a minimum-area triangulation of the loop (no new vertices)
/// against [`ZERO_AREA_LOOP_RELATIVE`]·perimeter². It only runs when the loop's vector
/// area `½ Σ pᵢ × pᵢ₊₁` — a lower bound of the area of any surface spanning it — is below
/// that bound too, so it costs O(k) on every ordinary hole.
pub fn encloses_no_area(points: &[Vec3]) -> bool {
    let k = points.len();
    if k < 3 {
        return true;
    }
    let perimeter: f64 = (0..k)
        .map(|i| (points[(i + 1) % k] - points[i]).norm())
        .sum();
    let bound = ZERO_AREA_LOOP_RELATIVE * perimeter * perimeter;
    if bound.is_nan() || bound <= 0.0 {
        // All vertices coincide (or the coordinates are not finite).
        return true;
    }
    let o = points[0];
    let vector_area = (1..k - 1)
        .map(|i| (points[i] - o).cross(&(points[i + 1] - o)))
        .fold(Vec3::zeros(), |s, c| s + c)
        * 0.5;
    if vector_area.norm() > bound || k > ZERO_AREA_LOOP_MAX_VERTICES {
        return false;
    }
    min_triangulation_area(points) <= bound
}

/// Area of a minimum-area triangulation of the polygon `points` (no new vertices), by the
/// O(k³) dynamic program over sub-polygons.
fn min_triangulation_area(points: &[Vec3]) -> f64 {
    let n = points.len();
    let mut best = vec![0.0f64; n * n];
    for gap in 2..n {
        for i in 0..n - gap {
            let j = i + gap;
            let (pi, pj) = (points[i], points[j]);
            let mut b = f64::INFINITY;
            for m in i + 1..j {
                let a = 0.5 * (points[m] - pi).cross(&(pj - pi)).norm();
                b = b.min(best[i * n + m] + best[m * n + j] + a);
            }
            best[i * n + j] = b;
        }
    }
    best[n - 1]
}

/// Direction into the hole at each loop vertex: the loop tangent crossed with the surface
/// normal (the mesh lies to the left of the loop, the hole to the right).
fn hole_side_directions(geometry: &LoopGeometry) -> Vec<Vec3> {
    let p = geometry.points;
    let k = p.len();
    (0..k)
        .map(|i| {
            let t = p[(i + 1) % k] - p[(i + k - 1) % k];
            let d = t.cross(&geometry.vertex_normals[i]);
            let len = d.norm();
            if len > 0.0 {
                d / len
            } else {
                Vec3::zeros()
            }
        })
        .collect()
}

/// Above this many vertices [`best_chord`] searches coarse to fine: first the pairs of
/// every `n / COARSE_CHORD_GRID`-th vertex, then every pair within one stride of the best
/// coarse one (O(n²) pairs would be a million on a 1,406-edge border, per level of the
/// recursion).
const COARSE_CHORD_GRID: usize = 128;

/// The chord (a, b), a < b positions in `poly`, that splits it best: both sides hold at
/// least a quarter of the vertices, the chord is not an existing edge, and it minimises
/// chord length / (loop length of the shorter side), preferring chords that point into
/// the hole at both ends. Long polygons are searched coarse to fine
/// ([`COARSE_CHORD_GRID`]).
fn best_chord(
    points: &[Vec3],
    poly: &[usize],
    hole_side: &[Vec3],
    constraints: &LoopConstraints,
) -> Option<(usize, usize)> {
    let n = poly.len();
    let search = ChordSearch::new(points, poly, hole_side, constraints);
    if n <= 2 * COARSE_CHORD_GRID {
        return search.best(0..n, |_| 0..n, 1).map(|(_, _, a, b)| (a, b));
    }
    let stride = n / COARSE_CHORD_GRID;
    let coarse = search.best(0..n, |_| 0..n, stride);
    let fine = coarse.and_then(|(_, _, a0, b0)| {
        let a_range = a0.saturating_sub(stride)..(a0 + stride + 1).min(n);
        search.best(
            a_range,
            |_| b0.saturating_sub(stride)..(b0 + stride + 1).min(n),
            1,
        )
    });
    fine.or(coarse).map(|(_, _, a, b)| (a, b))
}

/// The chord candidates of one polygon: its arc lengths and the hole-side directions.
struct ChordSearch<'a> {
    points: &'a [Vec3],
    poly: &'a [usize],
    hole_side: &'a [Vec3],
    constraints: &'a LoopConstraints,
    arc: Vec<f64>,
}

impl<'a> ChordSearch<'a> {
    fn new(
        points: &'a [Vec3],
        poly: &'a [usize],
        hole_side: &'a [Vec3],
        constraints: &'a LoopConstraints,
    ) -> Self {
        let n = poly.len();
        let mut arc = vec![0.0f64; n + 1];
        for i in 0..n {
            arc[i + 1] = arc[i] + (points[poly[(i + 1) % n]] - points[poly[i]]).norm();
        }
        ChordSearch {
            points,
            poly,
            hole_side,
            constraints,
            arc,
        }
    }

    /// The best chord `(score, inward, a, b)` with `a` in `a_range` (every `stride`-th)
    /// and `b` in `b_range(a)` (every `stride`-th), a < b.
    fn best(
        &self,
        a_range: std::ops::Range<usize>,
        b_range: impl Fn(usize) -> std::ops::Range<usize>,
        stride: usize,
    ) -> Option<(f64, bool, usize, usize)> {
        let (points, poly) = (self.points, self.poly);
        let n = poly.len();
        let total = self.arc[n];
        let min_gap = (n / 4).max(2);
        let mut best: Option<(f64, bool, usize, usize)> = None;
        for a in a_range.step_by(stride) {
            let (pa, da) = (points[poly[a]], self.hole_side[poly[a]]);
            let range = b_range(a);
            for b in (range.start.max(a + min_gap)..range.end).step_by(stride) {
                if n - (b - a) < min_gap {
                    break;
                }
                let (pb, db) = (points[poly[b]], self.hole_side[poly[b]]);
                let d = pb - pa;
                let along = self.arc[b] - self.arc[a];
                let shorter = along.min(total - along);
                if shorter <= 0.0 {
                    continue;
                }
                let score = d.norm() / shorter;
                let inward = d.dot(&da) > 0.0 && d.dot(&db) < 0.0;
                let better = match best {
                    None => true,
                    Some((s, w, _, _)) => (inward && !w) || (inward == w && score < s),
                };
                if better && !self.constraints.edge_exists(poly[a], poly[b]) {
                    best = Some((score, inward, a, b));
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `k` points on the ellipse of half-axes `rx` and 1, lifted by `lift·sin(waves·t)`.
    fn wavy_ellipse(k: usize, rx: f64, lift: f64, waves: f64) -> Vec<Vec3> {
        (0..k)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / k as f64;
                Vec3::new(rx * t.cos(), t.sin(), lift * (waves * t).sin())
            })
            .collect()
    }

    fn circle(k: usize) -> Vec<Vec3> {
        wavy_ellipse(k, 1.0, 0.3, 3.0)
    }

    /// On a long wavy stadium loop (a 1,000-vertex border), the coarse-to-fine chord
    /// search finds a chord scoring within 2 % of the exhaustive search's best.
    #[test]
    fn coarse_to_fine_chords_are_nearly_the_best() {
        let k = 1000;
        let points = wavy_ellipse(k, 3.0, 0.1, 7.0);
        let poly: Vec<usize> = (0..k).collect();
        let geometry = LoopGeometry {
            points: &points,
            edge_face_normals: &vec![None; k],
            // Seen from the normal the loop runs clockwise: the hole on its right.
            vertex_normals: &vec![Vec3::new(0.0, 0.0, -1.0); k],
        };
        let side = hole_side_directions(&geometry);
        let none = LoopConstraints::none();
        let search = ChordSearch::new(&points, &poly, &side, &none);
        let exhaustive = search.best(0..k, |_| 0..k, 1).unwrap();
        let (a, b) = best_chord(&points, &poly, &side, &none).unwrap();
        let found = search.best(a..a + 1, |_| b..b + 1, 1).unwrap();
        assert!(found.1 && exhaustive.1, "both chords point into the hole");
        assert!(
            found.0 <= 1.02 * exhaustive.0,
            "{} vs {}",
            found.0,
            exhaustive.0
        );
        // The chord crosses the stadium's narrow middle (|x| small at both ends).
        assert!(
            points[a].x.abs() < 0.5 && points[b].x.abs() < 0.5,
            "{a}, {b}"
        );
    }

    #[test]
    fn zero_area_loops_are_recognised() {
        // A slit: out along a bent chain and back along its copies.
        let chain = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.2, 0.1),
            Vec3::new(2.0, 0.1, 0.4),
            Vec3::new(3.0, 0.5, 0.2),
        ];
        let slit: Vec<Vec3> = chain
            .iter()
            .chain(chain[1..3].iter().rev())
            .copied()
            .collect();
        assert!(encloses_no_area(&slit));
        // Collinear points (one a rounded interpolation, so not exactly on the line).
        let (a, b) = (Vec3::new(0.1, 0.7, 0.3), Vec3::new(0.9, 0.2, 0.6));
        assert!(encloses_no_area(&[a, b, a + (b - a) * 0.3]));
        // Ordinary holes, and a thin slot, do enclose area.
        assert!(!encloses_no_area(&circle(40)));
        assert!(!encloses_no_area(&[
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(10.0, 1e-6, 0.0),
            Vec3::new(0.0, 1e-6, 0.0),
        ]));
        // A loop with zero vector area that still spans a surface: a figure of eight,
        // whose two lobes cancel in the vector area, so the triangulation decides.
        let eight: Vec<Vec3> = (0..64)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 64.0;
                Vec3::new(t.sin(), (2.0 * t).sin() / 2.0, 0.0)
            })
            .collect();
        let o = eight[0];
        let vector_area = (1..63)
            .map(|i| (eight[i] - o).cross(&(eight[i + 1] - o)))
            .fold(Vec3::zeros(), |s, c| s + c);
        assert!(vector_area.norm() < 1e-12, "{vector_area}");
        assert!(!encloses_no_area(&eight));
    }
}
