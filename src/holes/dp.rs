//! Liepa's (2003) dynamic program over the triangulations of a polygon: minimise the
//! largest dihedral angle between adjacent triangles (the mesh faces along the loop
//! included), then the total area. O(k³) time, O(k²) memory.
//!
//! Exact pruning makes the cubic term cheap: an apex `m` of the sub-polygon `i..=j` has at
//! least the badness of its two sides (`prior`) and more than their area, so once some
//! candidate of the cell has the value (B, A), only the apexes with `prior < B`, or
//! `prior = B` and the sides' area at most A, can still win. The bound comes from the
//! apexes the two neighbouring cells (i, j − 1) and (i + 1, j) chose (the optimal apex
//! moves little between them); on the benchmark's loops it leaves 10–30 % of the apexes
//! to evaluate. The sides' badness and area are read from row `i` of the table and from
//! row `j` of its transpose, both contiguous in `m`, and the rows are filled from the
//! last up, each left to right, so that both stay in cache. The winner is the first apex
//! in order of `m` with the lowest (badness, area), as in the plain program (the test
//! `matches_the_scalar_program` compares the triangulations).

use super::delaunay::{all_on_one_sphere, has_empty_sphere, has_empty_sphere_testing_first};
use super::triangulate::LoopConstraints;
use crate::Vec3;

/// Badness of a degenerate (zero-area) triangle: worse than any fold (at most 2).
const DEGENERATE: f64 = 4.0;

/// Largest badness counted for a dihedral angle with a mesh face along the loop
/// (`1 − cos 150°`).
const BOUNDARY_CAP: f64 = 1.866_025_403_784_438_6;

/// Badness above which a triangle on a loop edge is folded onto the mesh face there
/// (`1 − cos 170°`).
const FOLD: f64 = 1.984_807_753_012_208;

/// The penalty per folded loop edge added to a candidate's area: more than the area of
/// any triangulation of the polygon (each of its n − 2 triangles spans less than half the
/// squared diagonal of the polygon's bounding box), so that among the triangulations of
/// the least largest dihedral the program takes the fewest triangles folded onto the mesh
/// faces along the loop, then the least area. The capped maximum does not see such a
/// fold once a larger angle elsewhere sets it: a jagged loop's mesh ears (faces with two
/// loop edges) got the patch's ear laid on top of them (plane cuts of subdivided meshes,
/// 1–6 inverted triangles a mesh). Where every triangulation folds alike (a flat sheet's
/// border filled on top of the sheet), the counts tie and the area decides as before; where
/// none folds, the areas are the same numbers as without it.
fn fold_penalty(p: &[Vec3]) -> f64 {
    let (lo, hi) = crate::mesh::bounding_box_of(p);
    (p.len() as f64 + 1.0) * (hi - lo).norm_squared()
}

/// Folded loop edges of a triangle with unit normal `normal` against the mesh normals
/// `on_loop` of its loop edges (the dihedrals the program reads there).
#[inline]
fn folds(normal: &Vec3, on_loop: [Option<&Option<Vec3>>; 3]) -> u32 {
    on_loop
        .iter()
        .flatten()
        .filter(|m| m.as_ref().is_some_and(|m| dihedral(normal, m) > FOLD))
        .count() as u32
}

/// The program's cells: `[i * n + j]` holds the sub-polygon `i..=j`, and the transposed
/// arrays hold it at `[j * n + i]`. Badness is the largest `1 − cos(dihedral)` (infinite
/// when infeasible); the normal is that of the cell's triangle on edge (i, j) (zero when
/// it is degenerate or the cell infeasible; for an edge `i, i + 1`, the mesh face's).
struct Tables {
    n: usize,
    bad: Vec<f64>,
    area: Vec<f64>,
    bad_t: Vec<f64>,
    area_t: Vec<f64>,
    normal: Vec<Vec3>,
    normal_t: Vec<Vec3>,
    split: Vec<u32>,
}

impl Tables {
    fn new(n: usize) -> Tables {
        let inf = || vec![f64::INFINITY; n * n];
        Tables {
            n,
            bad: inf(),
            area: inf(),
            bad_t: inf(),
            area_t: inf(),
            normal: vec![Vec3::zeros(); n * n],
            normal_t: vec![Vec3::zeros(); n * n],
            split: vec![u32::MAX; n * n],
        }
    }

    fn set(&mut self, i: usize, j: usize, value: Value, normal: Vec3, split: u32) {
        let (r, t) = (i * self.n + j, j * self.n + i);
        self.bad[r] = value.badness;
        self.bad_t[t] = value.badness;
        self.area[r] = value.area;
        self.area_t[t] = value.area;
        self.normal[r] = normal;
        self.normal_t[t] = normal;
        self.split[r] = split;
    }
}

/// A candidate's (or a cell's) badness and total area, compared lexicographically.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Value {
    badness: f64,
    area: f64,
}

impl Value {
    const INFEASIBLE: Value = Value {
        badness: f64::INFINITY,
        area: f64::INFINITY,
    };

    /// Strictly better: lower badness, or the same badness and less area.
    #[inline]
    fn beats(&self, other: &Value) -> bool {
        self.badness < other.badness || (self.badness == other.badness && self.area < other.area)
    }
}

/// `1 − t·m` for a nonzero neighbour normal `m`, else 0 (no dihedral counted).
#[inline]
fn dihedral(t: &Vec3, m: &Vec3) -> f64 {
    if m.norm_squared() > 0.0 {
        1.0 - t.dot(m)
    } else {
        0.0
    }
}

/// The dihedral with a mesh face along the loop, capped at 150° (along the loop the mesh
/// may fold back — a flat sheet's outer border meets every patch triangle at 180° — and
/// the cap keeps interior folds, which are worse, distinguishable).
#[inline]
fn boundary(t: &Vec3, m: &Option<Vec3>) -> f64 {
    m.as_ref().map_or(0.0, |m| dihedral(t, m)).min(BOUNDARY_CAP)
}

/// One polygon's program: its points, its search space, the mesh normals along it and the
/// table.
struct Program<'a> {
    p: Vec<Vec3>,
    space: SearchSpace,
    neighbours: &'a [Option<Vec3>],
    t: Tables,
    /// [`fold_penalty`] of the polygon.
    fold_penalty: f64,
}

impl Program<'_> {
    /// The value of apex `m` for cell (i, j) (`closing`: the cell of the whole polygon).
    fn evaluate(&self, i: usize, m: usize, j: usize, closing: bool) -> Value {
        let (t, n) = (&self.t, self.t.n);
        let (left, right) = (i * n + m, j * n + m);
        let (left_bad, right_bad) = (t.bad[left], t.bad_t[right]);
        if !left_bad.is_finite() || !right_bad.is_finite() {
            return Value::INFEASIBLE;
        }
        let p = &self.p;
        let c = (p[m] - p[j]).cross(&(p[i] - p[j]));
        let len = c.norm();
        let mut area = t.area[left] + t.area_t[right] + 0.5 * len;
        let d2 = |a: usize, b: usize| (p[a] - p[b]).norm_squared();
        let longest = d2(m, j).max(d2(i, j)).max(d2(i, m));
        let bad = if len > 1e-300 && len.is_finite() && len > 1e-10 * longest {
            let normal = c * (1.0 / len);
            let nb = self.neighbours;
            let folded = folds(
                &normal,
                [
                    (m == i + 1).then(|| &nb[i]),
                    (j == m + 1).then(|| &nb[m]),
                    closing.then(|| &nb[n - 1]),
                ],
            );
            if folded > 0 {
                area += self.fold_penalty * folded as f64;
            }
            self.dihedrals(&normal, i, m, j, closing)
        } else {
            DEGENERATE
        };
        Value {
            badness: left_bad.max(right_bad).max(bad),
            area,
        }
    }

    /// True when apex `m` of cell (i, j) is certainly worse than `threshold` (a value some
    /// apex of the cell reaches): its sides are worse already, or they tie its badness and
    /// the triangle's area takes the total past the threshold's by more than rounding
    /// (`1e-12` of it). The area test compares squared lengths, so the apexes it rejects
    /// cost no square root and no dihedral; the ones it keeps are evaluated exactly, so
    /// the program's choice is the same.
    #[inline]
    fn cannot_beat(&self, i: usize, m: usize, j: usize, threshold: &Value) -> bool {
        let (t, n) = (&self.t, self.t.n);
        let (left, right) = (i * n + m, j * n + m);
        let prior = t.bad[left].max(t.bad_t[right]);
        if prior != threshold.badness {
            return prior > threshold.badness;
        }
        let room = threshold.area - (t.area[left] + t.area_t[right]) + 1e-12 * threshold.area;
        if room < 0.0 {
            return true;
        }
        let p = &self.p;
        let c = (p[m] - p[j]).cross(&(p[i] - p[j]));
        c.norm_squared() > 4.0 * room * room
    }

    /// The worst dihedral of the triangle with unit normal `normal` on apex `m` of cell
    /// (i, j) against its two sides' triangles (the mesh's, capped, on loop edges).
    fn dihedrals(&self, normal: &Vec3, i: usize, m: usize, j: usize, closing: bool) -> f64 {
        let (t, n, nb) = (&self.t, self.t.n, self.neighbours);
        let bl = if m == i + 1 {
            boundary(normal, &nb[i])
        } else {
            dihedral(normal, &t.normal[i * n + m])
        };
        let br = if j == m + 1 {
            boundary(normal, &nb[m])
        } else {
            dihedral(normal, &t.normal_t[j * n + m])
        };
        let bad = bl.max(br);
        if closing {
            bad.max(boundary(normal, &nb[n - 1]))
        } else {
            bad
        }
    }

    /// The unit normal of the patch face `[j, m, i]`, zero when it is degenerate.
    fn normal(&self, i: usize, m: usize, j: usize) -> Vec3 {
        let p = &self.p;
        let c = (p[m] - p[j]).cross(&(p[i] - p[j]));
        let len = c.norm();
        let d2 = |a: usize, b: usize| (p[a] - p[b]).norm_squared();
        let longest = d2(m, j).max(d2(i, j)).max(d2(i, m));
        if len > 1e-300 && len.is_finite() && len > 1e-10 * longest {
            c * (1.0 / len)
        } else {
            Vec3::zeros()
        }
    }

    /// Whether the triangle (i, m, j) is a face of the polygon's Delaunay
    /// tetrahedralisation, testing the corners' polygon neighbours first.
    fn is_delaunay_face(&self, i: usize, m: usize, j: usize) -> bool {
        let n = self.p.len();
        let first = [(i + n - 1) % n, i + 1, m - 1, m + 1, j - 1, (j + 1) % n];
        has_empty_sphere_testing_first(&self.p, i, m, j, &first)
    }

    /// Fill cell (i, j): the first apex in order of `m` with the lowest value, skipping
    /// apexes whose face the mesh has (`face_exists`) or that are outside the search space;
    /// `survivors` is scratch.
    fn solve_cell(
        &mut self,
        i: usize,
        j: usize,
        closing: bool,
        face_exists: impl Fn(usize) -> bool,
        survivors: &mut Vec<u32>,
    ) {
        let n = self.t.n;
        let excluded = |m: usize| {
            face_exists(m)
                || (self.space == SearchSpace::Delaunay && !self.is_delaunay_face(i, m, j))
        };
        // The bound: the better of the neighbouring cells' apexes, if valid here.
        let mut bound = Value::INFEASIBLE;
        for g in [self.t.split[i * n + j - 1], self.t.split[(i + 1) * n + j]] {
            let g = g as usize;
            if g > i && g < j {
                let v = self.evaluate(i, g, j, closing);
                if v.beats(&bound) && !excluded(g) {
                    bound = v;
                }
            }
        }
        survivors.clear();
        let t = &self.t;
        let (lo, hi) = (i + 1, j);
        let (lb, la) = (
            &t.bad[i * n + lo..i * n + hi],
            &t.area[i * n + lo..i * n + hi],
        );
        let (rb, ra) = (
            &t.bad_t[j * n + lo..j * n + hi],
            &t.area_t[j * n + lo..j * n + hi],
        );
        for (q, (((lb, la), rb), ra)) in lb.iter().zip(la).zip(rb).zip(ra).enumerate() {
            let prior = lb.max(*rb);
            // Strictly worse than the bound's apex otherwise (a finite bound also keeps
            // out the infeasible sides, of infinite badness).
            if prior < bound.badness || (prior == bound.badness && la + ra <= bound.area) {
                survivors.push((lo + q) as u32);
            }
        }
        let mut best: Option<(usize, Value)> = None;
        for &m in survivors.iter() {
            let m = m as usize;
            let threshold = match best {
                Some((_, b)) if b.beats(&bound) => b,
                _ => bound,
            };
            if self.cannot_beat(i, m, j, &threshold) {
                continue;
            }
            let value = self.evaluate(i, m, j, closing);
            if !value.badness.is_finite() {
                continue;
            }
            if best.is_none_or(|(_, b)| value.beats(&b)) && !excluded(m) {
                best = Some((m, value));
            }
        }
        if let Some((m, value)) = best {
            let normal = self.normal(i, m, j);
            self.t.set(i, j, value, normal, m as u32);
        }
    }
}

/// The triangles the program may choose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SearchSpace {
    /// Every triangle on three polygon vertices.
    All,
    /// Only the faces of the Delaunay tetrahedralisation of the polygon's vertices
    /// ([`has_empty_sphere`]), as CGAL's `triangulate_hole` by default.
    Delaunay,
}

/// Liepa's dynamic program on the polygon `poly` (loop-local indices, loop order) over
/// the Delaunay search space, or over all triangles when that space holds no
/// triangulation of it (as CGAL does) or only ones with a degenerate triangle, or when
/// the polygon's vertices lie on one sphere or circle (every triangle is a Delaunay face
/// then: [`all_on_one_sphere`]); `neighbours[e]` is the unit normal of the face beyond polygon
/// edge `e → e+1`.
pub(super) fn liepa_dp_delaunay_first(
    points: &[Vec3],
    poly: &[usize],
    neighbours: &[Option<Vec3>],
    constraints: &LoopConstraints,
) -> std::result::Result<Vec<[usize; 3]>, String> {
    let corners: Vec<Vec3> = poly.iter().map(|&v| points[v]).collect();
    if all_on_one_sphere(&corners) || !every_edge_on_a_delaunay_face(&corners) {
        return liepa_dp(points, poly, neighbours, constraints, SearchSpace::All);
    }
    liepa_dp(points, poly, neighbours, constraints, SearchSpace::Delaunay)
        .or_else(|_| liepa_dp(points, poly, neighbours, constraints, SearchSpace::All))
}

/// Whether every edge of the polygon with corners `p` (in loop order) lies on some
/// Delaunay face ([`has_empty_sphere`]) with a third polygon vertex: a necessary condition
/// for the Delaunay space to hold a triangulation (each polygon edge is a side of one of
/// its triangles). The candidates are tried nearest first along the polygon, so an edge
/// that passes usually costs a few tests.
fn every_edge_on_a_delaunay_face(p: &[Vec3]) -> bool {
    let n = p.len();
    (0..n).all(|i| {
        let j = (i + 1) % n;
        (1..n - 1).any(|d| {
            // Alternate after j and before i: j + 1, i − 1, j + 2, i − 2, …
            let step = d.div_ceil(2);
            let m = if d % 2 == 1 {
                (j + step) % n
            } else {
                (i + n - step) % n
            };
            m != i && m != j && has_empty_sphere(p, i, j, m)
        })
    })
}

/// Liepa's dynamic program on the polygon `poly` (loop-local indices, loop order) over
/// the triangles of `space`; `neighbours[e]` is the unit normal of the face beyond polygon
/// edge `e → e+1`.
pub(super) fn liepa_dp(
    points: &[Vec3],
    poly: &[usize],
    neighbours: &[Option<Vec3>],
    constraints: &LoopConstraints,
    space: SearchSpace,
) -> std::result::Result<Vec<[usize; 3]>, String> {
    let n = poly.len();
    if n < 3 {
        return Ok(Vec::new());
    }
    let p: Vec<Vec3> = poly.iter().map(|&v| points[v]).collect();
    let mut program = Program {
        fold_penalty: fold_penalty(&p),
        p,
        space,
        neighbours,
        t: Tables::new(n),
    };
    let edge = Value {
        badness: 0.0,
        area: 0.0,
    };
    for (i, normal) in neighbours.iter().enumerate().take(n - 1) {
        let normal = normal.unwrap_or(Vec3::zeros());
        program.t.set(i, i + 1, edge, normal, u32::MAX);
    }
    let mut survivors = Vec::with_capacity(n);
    // Rows from the last up, each left to right: cell (i, j) reads its own row (i, m < j),
    // just written, and the transposed rows of the cells (m > i, j), written by the rows
    // below.
    for i in (0..n - 2).rev() {
        for j in i + 2..n {
            let closing = i == 0 && j == n - 1;
            if !closing && constraints.edge_exists(poly[i], poly[j]) {
                continue;
            }
            let face_exists = |m: usize| constraints.face_exists(poly[i], poly[m], poly[j]);
            program.solve_cell(i, j, closing, face_exists, &mut survivors);
        }
    }
    if !program.t.bad[n - 1].is_finite() {
        return Err(format!(
            "no triangulation of a loop of {n} vertices avoids the mesh's existing edges"
        ));
    }
    if space == SearchSpace::Delaunay && program.t.bad[n - 1] >= DEGENERATE {
        return Err(format!(
            "the Delaunay triangulations of a loop of {n} vertices all hold a degenerate triangle"
        ));
    }
    Ok(extract(&program.t, poly))
}

/// The faces of the optimal triangulation, `[j, m, i]` per cell (reversed loop order).
fn extract(t: &Tables, poly: &[usize]) -> Vec<[usize; 3]> {
    let n = t.n;
    let mut faces = Vec::with_capacity(n - 2);
    let mut todo = vec![(0usize, n - 1)];
    while let Some((i, j)) = todo.pop() {
        if j < i + 2 {
            continue;
        }
        let m = t.split[i * n + j] as usize;
        faces.push([poly[j], poly[m], poly[i]]);
        todo.push((i, m));
        todo.push((m, j));
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scalar program this module replaced (fourth round), kept as the reference.
    /// Per-cell state of the dynamic program for the sub-polygon `i..=j`.
    #[derive(Clone, Copy)]
    struct Cell {
        /// Largest `1 − cos(dihedral)` (monotone in the angle); infinite when infeasible.
        badness: f64,
        /// Total area.
        area: f64,
        /// Apex of the triangle on edge (i, j).
        split: u32,
        /// Unit normal of that triangle.
        normal: Vec3,
    }

    const INFEASIBLE: Cell = Cell {
        badness: f64::INFINITY,
        area: f64::INFINITY,
        split: u32::MAX,
        normal: Vec3::new(0.0, 0.0, 0.0),
    };

    /// `v / len` (`len` its length), or `None` for a zero or non-finite length.
    #[inline]
    fn unit_of(v: Vec3, len: f64) -> Option<Vec3> {
        (len > 1e-300 && len.is_finite()).then(|| v * (1.0 / len))
    }

    /// The oracle: every apex of every cell in turn, with the sequential pruning of the
    /// fourth round.
    fn scalar_dp(
        points: &[Vec3],
        poly: &[usize],
        neighbours: &[Option<Vec3>],
        constraints: &LoopConstraints,
    ) -> std::result::Result<Vec<[usize; 3]>, String> {
        let (n, p): (usize, Vec<Vec3>) = (poly.len(), poly.iter().map(|&v| points[v]).collect());
        if n < 3 {
            return Ok(Vec::new());
        }
        let idx = |i: usize, j: usize| i * n + j;
        // Squared distances between polygon vertices, read by the degeneracy test.
        let d2: Vec<f64> = (0..n * n)
            .map(|c| (p[c / n] - p[c % n]).norm_squared())
            .collect();
        // `cells[idx(i, j)]` for the sub-polygon i..=j, and its transpose `by_end[idx(j, i)]`,
        // so that the inner loop over m reads both (i, m) and (m, j) contiguously.
        let mut cells = vec![INFEASIBLE; n * n];
        let mut by_end = vec![INFEASIBLE; n * n];
        // Their (badness, area) alone, 16 bytes a cell: the pruning test of the inner loop
        // reads only these, the normals only for the candidates that pass it.
        let mut score = vec![[f64::INFINITY; 2]; n * n];
        let mut score_t = vec![[f64::INFINITY; 2]; n * n];
        for i in 0..n - 1 {
            score[idx(i, i + 1)] = [0.0; 2];
            score_t[idx(i + 1, i)] = [0.0; 2];
            let edge = Cell {
                badness: 0.0,
                area: 0.0,
                split: u32::MAX,
                normal: neighbours[i].unwrap_or(Vec3::zeros()),
            };
            cells[idx(i, i + 1)] = edge;
            by_end[idx(i + 1, i)] = edge;
        }
        let dihedral = |t: &Vec3, nb: &Option<Vec3>| match nb {
            Some(m) if m.norm_squared() > 0.0 => 1.0 - t.dot(m),
            _ => 0.0,
        };
        // Along the loop the mesh may fold back (a flat sheet's outer border: every patch
        // triangle meets it at 180°); capping the loop's dihedrals at 150° keeps interior
        // folds, which are worse, distinguishable.
        let boundary = |t: &Vec3, nb: &Option<Vec3>| dihedral(t, nb).min(BOUNDARY_CAP);
        let penalty = fold_penalty(&p);
        for gap in 2..n {
            for i in 0..n - gap {
                let j = i + gap;
                let closing = i == 0 && j == n - 1;
                if !closing && constraints.edge_exists(poly[i], poly[j]) {
                    continue;
                }
                let mut best = INFEASIBLE;
                let chord = d2[idx(i, j)];
                for m in i + 1..j {
                    let ([left_bad, left_area], [right_bad, right_area]) =
                        (score[idx(i, m)], score_t[idx(j, m)]);
                    if !left_bad.is_finite() || !right_bad.is_finite() {
                        continue;
                    }
                    let prior = left_bad.max(right_bad);
                    // The candidate's badness is at least `prior` and its area more than the
                    // two sides': it cannot beat `best` when both already lose or tie.
                    if prior > best.badness
                        || (prior == best.badness && left_area + right_area >= best.area)
                    {
                        continue;
                    }
                    let (left, right) = (&cells[idx(i, m)], &by_end[idx(j, m)]);
                    // Patch face [j, m, i] (reversed loop order).
                    let c = (p[m] - p[j]).cross(&(p[i] - p[j]));
                    let len = c.norm();
                    let area = 0.5 * len;
                    let mut total_area = left.area + right.area + area;
                    let longest = d2[idx(m, j)].max(chord).max(d2[idx(i, m)]);
                    let (normal, mut bad) = match unit_of(c, len) {
                        Some(t) if len > 1e-10 * longest => (t, 0.0),
                        _ => (Vec3::zeros(), DEGENERATE),
                    };
                    if bad == 0.0 {
                        let on_loop = [
                            (m == i + 1).then(|| &neighbours[i]),
                            (j == m + 1).then(|| &neighbours[m]),
                            closing.then(|| &neighbours[n - 1]),
                        ];
                        let folded = folds(&normal, on_loop);
                        if folded > 0 {
                            total_area += penalty * folded as f64;
                        }
                        let bl = if m == i + 1 {
                            boundary(&normal, &neighbours[i])
                        } else {
                            dihedral(&normal, &Some(left.normal))
                        };
                        let br = if j == m + 1 {
                            boundary(&normal, &neighbours[m])
                        } else {
                            dihedral(&normal, &Some(right.normal))
                        };
                        bad = bl.max(br);
                        if closing {
                            bad = bad.max(boundary(&normal, &neighbours[n - 1]));
                        }
                    }
                    let badness = prior.max(bad);
                    if badness < best.badness || (badness == best.badness && total_area < best.area)
                    {
                        if constraints.face_exists(poly[i], poly[m], poly[j]) {
                            continue;
                        }
                        best = Cell {
                            badness,
                            area: total_area,
                            split: m as u32,
                            normal,
                        };
                    }
                }
                cells[idx(i, j)] = best;
                by_end[idx(j, i)] = best;
                score[idx(i, j)] = [best.badness, best.area];
                score_t[idx(j, i)] = [best.badness, best.area];
            }
        }
        if !cells[idx(0, n - 1)].badness.is_finite() {
            return Err(format!(
                "no triangulation of a loop of {n} vertices avoids the mesh's existing edges"
            ));
        }
        let mut faces = Vec::with_capacity(n - 2);
        let mut todo = vec![(0usize, n - 1)];
        while let Some((i, j)) = todo.pop() {
            if j < i + 2 {
                continue;
            }
            let m = cells[idx(i, j)].split as usize;
            faces.push([poly[j], poly[m], poly[i]]);
            todo.push((i, m));
            todo.push((m, j));
        }
        Ok(faces)
    }

    /// A wavy loop of `k` vertices with pseudo-random jitter (`seed`), and mesh normals
    /// along it tilted outwards.
    fn wavy_loop(k: usize, seed: u64) -> (Vec<Vec3>, Vec<Option<Vec3>>) {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut rand = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let points: Vec<Vec3> = (0..k)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / k as f64;
                let r = 1.0 + 0.3 * (2.0 * t).cos() + 0.05 * rand();
                Vec3::new(
                    r * t.cos(),
                    0.6 * r * t.sin(),
                    0.4 * (3.0 * t).sin() + 0.05 * rand(),
                )
            })
            .collect();
        let normals = (0..k)
            .map(|i| {
                let t = std::f64::consts::TAU * (i as f64 + 0.5) / k as f64;
                (i % 7 != 3).then(|| Vec3::new(t.cos(), t.sin(), 1.0 + rand()).normalize())
            })
            .collect();
        (points, normals)
    }

    /// Every triangulation of the polygon `0..n` (faces `[j, m, i]` as the program makes).
    fn all_triangulations(i: usize, j: usize) -> Vec<Vec<[usize; 3]>> {
        if j < i + 2 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for m in i + 1..j {
            for left in all_triangulations(i, m) {
                for right in all_triangulations(m, j) {
                    let mut faces = vec![[j, m, i]];
                    faces.extend(left.iter().copied());
                    faces.extend(right.iter().copied());
                    out.push(faces);
                }
            }
        }
        out
    }

    /// (largest badness, folded loop edges, area) of a triangulation, measured afresh: every
    /// interior edge's dihedral, every loop edge's against the mesh (capped), a degenerate
    /// triangle as [`DEGENERATE`].
    fn measure(p: &[Vec3], normals: &[Option<Vec3>], faces: &[[usize; 3]]) -> (f64, u32, f64) {
        let n = p.len();
        let unit = |f: &[usize; 3]| {
            let c = (p[f[1]] - p[f[0]]).cross(&(p[f[2]] - p[f[0]]));
            (c.norm() > 1e-12).then(|| c.normalize())
        };
        let (mut bad, mut folded, mut area) = (0.0f64, 0u32, 0.0);
        for (a, f) in faces.iter().enumerate() {
            area += 0.5 * (p[f[1]] - p[f[0]]).cross(&(p[f[2]] - p[f[0]])).norm();
            let Some(nf) = unit(f) else {
                bad = bad.max(DEGENERATE);
                continue;
            };
            for e in 0..3 {
                let (u, v) = (f[e], f[(e + 1) % 3]);
                if u == (v + 1) % n {
                    if let Some(m) = &normals[v] {
                        let d = 1.0 - nf.dot(m);
                        bad = bad.max(d.min(BOUNDARY_CAP));
                        folded += u32::from(d > FOLD);
                    }
                } else if let Some(g) = faces[a + 1..]
                    .iter()
                    .find(|g| (0..3).any(|k| g[k] == v && g[(k + 1) % 3] == u))
                {
                    if let Some(ng) = unit(g) {
                        bad = bad.max(1.0 - nf.dot(&ng));
                    }
                }
            }
        }
        (bad, folded, area)
    }

    /// Among the triangulations of the least largest dihedral the program takes one with
    /// the fewest triangles folded onto the mesh faces along the loop: checked against all
    /// triangulations of small jagged loops whose mesh faces point up or down at random
    /// (which makes some folds unavoidable and others not). Without the fold penalty, the
    /// least area picks more folds on some of these loops.
    #[test]
    fn the_fewest_folds_among_the_least_largest_dihedral() {
        let mut state = 12345u64;
        let mut rand = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut traded = 0;
        for case in 0..300 {
            let n = 5 + case % 3;
            let p: Vec<Vec3> = (0..n)
                .map(|i| {
                    let t = -std::f64::consts::TAU * i as f64 / n as f64;
                    let r = 1.0 + 0.8 * rand();
                    Vec3::new(r * t.cos(), r * t.sin(), 0.3 * rand())
                })
                .collect();
            let normals: Vec<Option<Vec3>> = (0..n)
                .map(|_| {
                    let up = if rand() < 0.2 { -1.0 } else { 1.0 };
                    Some(Vec3::new(0.3 * rand(), 0.3 * rand(), up).normalize())
                })
                .collect();
            let poly: Vec<usize> = (0..n).collect();
            let got = liepa_dp(
                &p,
                &poly,
                &normals,
                &LoopConstraints::none(),
                SearchSpace::All,
            )
            .unwrap();
            let (bad, folded, _) = measure(&p, &normals, &got);
            let all: Vec<(f64, u32, f64)> = all_triangulations(0, n - 1)
                .iter()
                .map(|t| measure(&p, &normals, t))
                .collect();
            let least_bad = all.iter().map(|m| m.0).fold(f64::INFINITY, f64::min);
            assert!(
                (bad - least_bad).abs() < 1e-9,
                "case {case}: {bad} vs {least_bad}"
            );
            let ties: Vec<&(f64, u32, f64)> = all
                .iter()
                .filter(|m| (m.0 - least_bad).abs() < 1e-9)
                .collect();
            let fewest = ties.iter().map(|m| m.1).min().unwrap();
            assert_eq!(folded, fewest, "case {case}");
            // Would the least area alone have folded more?
            let by_area = ties
                .iter()
                .min_by(|a, b| a.2.total_cmp(&b.2))
                .map(|m| m.1)
                .unwrap();
            traded += usize::from(by_area > fewest);
        }
        assert!(traded > 0, "no loop where the least area folds more");
    }

    /// The structure-of-arrays program gives the scalar one's triangulations, on loops
    /// with and without mesh faces along them, with degenerate (repeated) vertices, and
    /// with existing chords that the patch must avoid.
    #[test]
    fn matches_the_scalar_program() {
        for (k, seed) in [(3, 1), (4, 2), (5, 3), (12, 4), (31, 5), (64, 6), (97, 7)] {
            let (mut points, normals) = wavy_loop(k, seed);
            if k > 10 {
                points[k / 2] = points[k / 2 + 1];
            }
            let poly: Vec<usize> = (0..k).collect();
            let mut constraints = LoopConstraints::none();
            if k > 10 {
                constraints.add_edge(1, k / 3);
                constraints.add_face(2, 3, 4);
            }
            let fast = liepa_dp(&points, &poly, &normals, &constraints, SearchSpace::All);
            let slow = scalar_dp(&points, &poly, &normals, &constraints);
            assert_eq!(fast, slow, "k = {k}");
            assert_eq!(fast.map(|f| f.len()), Ok(k - 2));
            let none = vec![None; k];
            let free = LoopConstraints::none();
            assert_eq!(
                liepa_dp(&points, &poly, &none, &free, SearchSpace::All),
                scalar_dp(&points, &poly, &none, &free)
            );
        }
    }

    /// A planar convex polygon (perturbed radii, no four points cocircular): every
    /// triangulation has the same area and no dihedral, so over all triangles the program
    /// keeps the first apexes (a fan-like triangulation that is not Delaunay), while the
    /// Delaunay space gives exactly the Delaunay triangulation.
    #[test]
    fn the_delaunay_space_gives_the_delaunay_triangulation_of_a_planar_polygon() {
        let k = 9;
        let points: Vec<Vec3> = (0..k)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / k as f64;
                let r = 1.0 + 0.02 * ((i * 5 % 7) as f64);
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        let poly: Vec<usize> = (0..k).collect();
        let normals = vec![None; k];
        let free = LoopConstraints::none();
        let sorted = |faces: Vec<[usize; 3]>| {
            let mut f: Vec<[usize; 3]> = faces
                .into_iter()
                .map(|mut t| {
                    t.sort_unstable();
                    t
                })
                .collect();
            f.sort_unstable();
            f
        };
        let mut delaunay = Vec::new();
        for a in 0..k {
            for b in a + 1..k {
                for c in b + 1..k {
                    if has_empty_sphere(&points, a, b, c) {
                        delaunay.push([a, b, c]);
                    }
                }
            }
        }
        let restricted = liepa_dp_delaunay_first(&points, &poly, &normals, &free).unwrap();
        assert_eq!(sorted(restricted), delaunay);
        let all = liepa_dp(&points, &poly, &normals, &free, SearchSpace::All).unwrap();
        assert_ne!(sorted(all), delaunay);
    }

    /// A thin rhombus whose short diagonal the mesh already has: the Delaunay space (the
    /// two triangles on that diagonal) holds no triangulation, so the program falls back
    /// to all triangles and takes the long diagonal.
    #[test]
    fn the_delaunay_space_falls_back_when_it_holds_no_triangulation() {
        let points = [
            Vec3::new(-2.0, 0.0, 0.0),
            Vec3::new(0.0, -0.5, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ];
        let poly = [0, 1, 2, 3];
        let normals = vec![None; 4];
        let free = LoopConstraints::none();
        let faces = liepa_dp_delaunay_first(&points, &poly, &normals, &free).unwrap();
        assert!(
            faces.iter().all(|f| f.contains(&1) && f.contains(&3)),
            "{faces:?}"
        );
        let mut blocked = LoopConstraints::none();
        blocked.add_edge(1, 3);
        let faces = liepa_dp_delaunay_first(&points, &poly, &normals, &blocked).unwrap();
        assert_eq!(faces.len(), 2);
        assert!(
            faces.iter().all(|f| f.contains(&0) && f.contains(&2)),
            "{faces:?}"
        );
    }
}
