//! Exact point-to-triangle-mesh distance: a bounding-volume hierarchy over the triangles and
//! Ericson's closest point on a triangle (Real-Time Collision Detection, §5.1.5).
//!
//! The distance is exact (up to rounding) for any query point, near the surface or far from
//! it: the traversal visits every box that could hold a closer triangle than the best found,
//! nearer child first. Degenerate (zero-area) triangles are handled as their three edges.

use super::Vec3;
use rayon::prelude::*;

/// Triangles per leaf of the hierarchy.
const LEAF_SIZE: usize = 4;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    fn empty() -> Self {
        Aabb {
            lo: Vec3::repeat(f64::INFINITY),
            hi: Vec3::repeat(f64::NEG_INFINITY),
        }
    }

    fn grow(&mut self, p: &Vec3) {
        self.lo = self.lo.inf(p);
        self.hi = self.hi.sup(p);
    }

    /// Squared distance from `p` to the box (0 inside).
    fn distance_squared(&self, p: &Vec3) -> f64 {
        (0..3)
            .map(|k| {
                let d = (self.lo[k] - p[k]).max(0.0).max(p[k] - self.hi[k]);
                d * d
            })
            .sum()
    }
}

/// A node of the hierarchy: a box and either two children or a range of triangles.
#[derive(Clone, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: `start..start + count` in `PointToMesh::order`; inner: `count == 0` and the
    /// children are `start` and `start + 1`.
    start: usize,
    count: usize,
}

/// Exact distance queries from points to a triangle mesh (a BVH over its triangles).
#[derive(Clone, Debug)]
pub struct PointToMesh {
    triangles: Vec<[Vec3; 3]>,
    /// Triangle indices in leaf order.
    order: Vec<usize>,
    nodes: Vec<Node>,
}

impl PointToMesh {
    /// Builds the hierarchy over `faces` (indices into `positions`). An empty face list gives
    /// a structure whose distances are all infinite.
    pub fn new(positions: &[Vec3], faces: &[[usize; 3]]) -> Self {
        let triangles: Vec<[Vec3; 3]> = faces
            .iter()
            .map(|&[a, b, c]| [positions[a], positions[b], positions[c]])
            .collect();
        let centroids: Vec<Vec3> = triangles
            .iter()
            .map(|t| (t[0] + t[1] + t[2]) / 3.0)
            .collect();
        let mut order: Vec<usize> = (0..triangles.len()).collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            nodes.push(Node {
                bounds: Aabb::empty(),
                start: 0,
                count: 0,
            });
            build_node(
                &triangles,
                &centroids,
                &mut order,
                &mut nodes,
                0,
                0,
                triangles.len(),
            );
        }
        PointToMesh {
            triangles,
            order,
            nodes,
        }
    }

    /// Distance from `p` to the nearest triangle and that triangle's index (the first of
    /// equally near ones in traversal order); `(∞, usize::MAX)` for an empty mesh.
    pub fn closest(&self, p: &Vec3) -> (f64, usize) {
        let mut best = (f64::INFINITY, usize::MAX);
        if self.nodes.is_empty() {
            return best;
        }
        let mut stack = vec![(0usize, self.nodes[0].bounds.distance_squared(p))];
        while let Some((n, box_d2)) = stack.pop() {
            if box_d2 >= best.0 {
                continue;
            }
            let node = &self.nodes[n];
            if node.count > 0 {
                self.scan_leaf(node, p, &mut best);
                continue;
            }
            let (a, b) = (node.start, node.start + 1);
            let (da, db) = (
                self.nodes[a].bounds.distance_squared(p),
                self.nodes[b].bounds.distance_squared(p),
            );
            // Push the farther child first so the nearer one is searched first.
            if da <= db {
                stack.push((b, db));
                stack.push((a, da));
            } else {
                stack.push((a, da));
                stack.push((b, db));
            }
        }
        (best.0.sqrt(), best.1)
    }

    /// The point of the mesh nearest to `p` (`None` for an empty mesh or a query with a
    /// NaN coordinate).
    pub fn closest_point(&self, p: &Vec3) -> Option<Vec3> {
        let (_, f) = self.closest(p);
        let [a, b, c] = self.triangles.get(f)?;
        Some(closest_point_on_triangle(p, a, b, c))
    }

    /// Distance from `p` to the mesh (∞ for an empty mesh).
    pub fn distance(&self, p: &Vec3) -> f64 {
        self.closest(p).0
    }

    /// Distances of many points, computed in parallel, in the order of `points`.
    pub fn distances(&self, points: &[Vec3]) -> Vec<f64> {
        points.par_iter().map(|p| self.distance(p)).collect()
    }

    /// Updates `best` (squared distance, face) with the triangles of a leaf.
    fn scan_leaf(&self, node: &Node, p: &Vec3, best: &mut (f64, usize)) {
        for &f in &self.order[node.start..node.start + node.count] {
            let [a, b, c] = &self.triangles[f];
            let d2 = (closest_point_on_triangle(p, a, b, c) - p).norm_squared();
            if d2 < best.0 {
                *best = (d2, f);
            }
        }
    }
}

/// Builds node `n` over `order[start..end]`: a leaf when small, else a median split of the
/// centroids along the box's longest axis.
fn build_node(
    triangles: &[[Vec3; 3]],
    centroids: &[Vec3],
    order: &mut [usize],
    nodes: &mut Vec<Node>,
    n: usize,
    start: usize,
    end: usize,
) {
    let mut bounds = Aabb::empty();
    let mut centre_box = Aabb::empty();
    for &f in &order[start..end] {
        triangles[f].iter().for_each(|v| bounds.grow(v));
        centre_box.grow(&centroids[f]);
    }
    nodes[n].bounds = bounds;
    if end - start <= LEAF_SIZE {
        nodes[n].start = start;
        nodes[n].count = end - start;
        return;
    }
    let extent = centre_box.hi - centre_box.lo;
    let axis = extent.imax();
    let mid = start + (end - start) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |&x, &y| {
        centroids[x][axis].total_cmp(&centroids[y][axis])
    });
    let left = nodes.len();
    for _ in 0..2 {
        nodes.push(Node {
            bounds: Aabb::empty(),
            start: 0,
            count: 0,
        });
    }
    nodes[n].start = left;
    nodes[n].count = 0;
    build_node(triangles, centroids, order, nodes, left, start, mid);
    build_node(triangles, centroids, order, nodes, left + 1, mid, end);
}

/// The point of triangle `abc` closest to `p` (Ericson, RTCD §5.1.5: Voronoi regions of the
/// corners, then the edges, then the face). A degenerate triangle is treated as its edges.
pub fn closest_point_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let ab = b - a;
    let ac = c - a;
    if ab.cross(&ac).norm_squared() <= f64::EPSILON * ab.norm_squared() * ac.norm_squared() {
        return closest_on_degenerate(p, a, b, c);
    }
    let ap = p - a;
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The closest point to `p` on the three edges of a (near-)degenerate triangle.
fn closest_on_degenerate(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    [(a, b), (b, c), (c, a)]
        .into_iter()
        .map(|(s, t)| closest_point_on_segment(p, s, t))
        .min_by(|x, y| (x - p).norm_squared().total_cmp(&(y - p).norm_squared()))
        .expect("three edges")
}

/// The point of segment `st` closest to `p`.
fn closest_point_on_segment(p: &Vec3, s: &Vec3, t: &Vec3) -> Vec3 {
    let d = t - s;
    let len2 = d.norm_squared();
    if len2 == 0.0 {
        return *s;
    }
    let u = ((p - s).dot(&d) / len2).clamp(0.0, 1.0);
    s + d * u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::SplitMix64;

    fn random_point(rng: &mut SplitMix64, scale: f64) -> Vec3 {
        Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * scale
    }

    /// The distance from `p` to the triangle by brute force: the face's plane projection if
    /// it lies inside, else the nearest point of the three edges.
    fn brute_triangle(p: &Vec3, t: &[Vec3; 3]) -> f64 {
        let [a, b, c] = t;
        let n = (b - a).cross(&(c - a));
        let edges = closest_on_degenerate(p, a, b, c);
        let mut best = (edges - p).norm();
        if n.norm_squared() > 0.0 {
            let n = n.normalize();
            let q = p - n * n.dot(&(p - a));
            let inside = [(a, b), (b, c), (c, a)]
                .iter()
                .all(|(s, e)| (*e - *s).cross(&(q - *s)).dot(&n) >= 0.0);
            if inside {
                best = best.min((q - p).norm());
            }
        }
        best
    }

    fn random_soup(rng: &mut SplitMix64, n: usize) -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let mut positions = Vec::new();
        let mut faces = Vec::new();
        for f in 0..n {
            let centre = random_point(rng, 1.0);
            for _ in 0..3 {
                positions.push(centre + random_point(rng, 0.1));
            }
            faces.push([3 * f, 3 * f + 1, 3 * f + 2]);
        }
        // A degenerate (collinear) triangle and a point triangle too.
        let base = positions.len();
        positions.push(Vec3::new(0.0, 0.0, 0.0));
        positions.push(Vec3::new(0.2, 0.1, 0.0));
        positions.push(Vec3::new(0.4, 0.2, 0.0));
        faces.push([base, base + 1, base + 2]);
        faces.push([base, base, base]);
        (positions, faces)
    }

    #[test]
    fn matches_brute_force_near_and_far() {
        let mut rng = SplitMix64::new(7);
        let (positions, faces) = random_soup(&mut rng, 300);
        let tree = PointToMesh::new(&positions, &faces);
        let triangles: Vec<[Vec3; 3]> = faces
            .iter()
            .map(|&[a, b, c]| [positions[a], positions[b], positions[c]])
            .collect();
        for scale in [0.5, 1.5, 100.0] {
            let points: Vec<Vec3> = (0..300).map(|_| random_point(&mut rng, scale)).collect();
            let batch = tree.distances(&points);
            for (p, &d_batch) in points.iter().zip(&batch) {
                let (brute, _) = triangles
                    .iter()
                    .enumerate()
                    .map(|(f, t)| (brute_triangle(p, t), f))
                    .min_by(|x, y| x.0.total_cmp(&y.0))
                    .unwrap();
                let (d, f) = tree.closest(p);
                assert!((d - brute).abs() <= 1e-12 * (1.0 + brute), "{d} vs {brute}");
                assert!((brute_triangle(p, &triangles[f]) - d).abs() <= 1e-12 * (1.0 + d));
                assert_eq!(d_batch, d);
                let q = tree.closest_point(p).expect("a point");
                assert!(((q - p).norm() - d).abs() <= 1e-12 * (1.0 + d));
                assert!(brute_triangle(&q, &triangles[f]) <= 1e-12 * (1.0 + d));
            }
        }
    }

    #[test]
    fn points_on_the_surface_have_zero_distance() {
        let mut rng = SplitMix64::new(3);
        let (positions, faces) = random_soup(&mut rng, 50);
        let tree = PointToMesh::new(&positions, &faces);
        for &[a, b, c] in &faces[..50] {
            let (u, v) = (rng.uniform(), rng.uniform());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let p = positions[a] * (1.0 - u - v) + positions[b] * u + positions[c] * v;
            assert!(tree.distance(&p) < 1e-14);
        }
    }

    #[test]
    fn corner_edge_and_face_regions() {
        let (a, b, c) = (
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        );
        let q = |x: f64, y: f64, z: f64| closest_point_on_triangle(&Vec3::new(x, y, z), &a, &b, &c);
        assert_eq!(q(-1.0, -1.0, 2.0), a);
        assert_eq!(q(2.0, -0.5, 0.0), b);
        assert_eq!(q(-0.1, 3.0, 1.0), c);
        assert_eq!(q(0.5, -2.0, 1.0), Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(q(1.0, 1.0, 0.0), Vec3::new(0.5, 0.5, 0.0));
        assert_eq!(q(0.25, 0.25, -3.0), Vec3::new(0.25, 0.25, 0.0));
    }

    #[test]
    fn empty_mesh_is_infinitely_far() {
        let tree = PointToMesh::new(&[], &[]);
        assert_eq!(tree.closest(&Vec3::zeros()), (f64::INFINITY, usize::MAX));
        assert_eq!(tree.closest_point(&Vec3::zeros()), None);
    }
}
