//! Size and quality measures: mesh size h (largest circumradius or enclosing radius), edge lengths, angles,
//! bounding box, area and volume.

use super::topology::Topology;
use super::validate::is_zero_area;
use crate::{TriMesh, Vec3};
use rayon::prelude::*;

/// Circumradius `abc / (4·area)` of a triangle; infinite for a degenerate one.
#[inline]
pub fn circumradius(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let (la, lb, lc) = ((b - c).norm(), (c - a).norm(), (a - b).norm());
    let twice_area = (b - a).cross(&(c - a)).norm();
    if twice_area > 0.0 {
        la * lb * lc / (2.0 * twice_area)
    } else {
        f64::INFINITY
    }
}

/// The three interior angles (radians) of a triangle, at `a`, `b` and `c`; zeros for a
/// triangle with a zero-length edge.
#[inline]
pub fn triangle_angles(a: &Vec3, b: &Vec3, c: &Vec3) -> [f64; 3] {
    let angle = |p: &Vec3, q: &Vec3, r: &Vec3| {
        let (u, v) = (q - p, r - p);
        u.cross(&v).norm().atan2(u.dot(&v))
    };
    [angle(a, b, c), angle(b, c, a), angle(c, a, b)]
}

/// Radius of the smallest circle enclosing a triangle: the circumradius when the triangle
/// is acute, half its longest edge when it is right or obtuse. It equals the circumradius on
/// well-shaped meshes, but a flat sliver (an angle near 180°, whose circumradius grows without
/// bound) contributes only half its longest edge. Infinite for a degenerate triangle.
#[inline]
pub fn enclosing_radius(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let mut sq = [
        (b - c).norm_squared(),
        (c - a).norm_squared(),
        (a - b).norm_squared(),
    ];
    sq.sort_by(f64::total_cmp);
    let [s0, s1, longest] = sq;
    if longest >= s0 + s1 {
        // Right or obtuse (law of cosines): the longest edge is a diameter.
        0.5 * longest.sqrt()
    } else {
        circumradius(a, b, c)
    }
}

/// Which per-triangle size the mesh size h is the largest of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MeshSize {
    /// The smallest enclosing circle's radius ([`enclosing_radius`], the default): the
    /// circumradius of acute triangles, half the longest edge of obtuse ones. One sliver
    /// cannot set it, so it cannot make the hats span the mesh.
    #[default]
    EnclosingRadius,
    /// The circumradius ([`circumradius`]): the paper's definition, under which its
    /// convergence rates are proved. One flat sliver can make it as large as the mesh.
    Circumradius,
}

impl MeshSize {
    /// `enclosing-radius` or `circumradius`.
    pub fn name(&self) -> &'static str {
        match self {
            MeshSize::EnclosingRadius => "enclosing-radius",
            MeshSize::Circumradius => "circumradius",
        }
    }

    /// The size of one triangle under this definition.
    #[inline]
    pub fn of_triangle(&self, a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
        match self {
            MeshSize::EnclosingRadius => enclosing_radius(a, b, c),
            MeshSize::Circumradius => circumradius(a, b, c),
        }
    }
}

/// Mesh size h: the largest triangle size ([`MeshSize`]) over the non-degenerate triangles.
/// Zero-area triangles in the sense of [`is_zero_area`] — the ones the cotan assembly skips —
/// are left out: a collinear triangle whose cross product is a rounding error has a finite
/// but astronomically large circumradius, which would make the hat radius cover the whole
/// mesh and the energy vanish. Zero for a mesh without a non-degenerate triangle.
pub fn mesh_size(mesh: &TriMesh, kind: MeshSize) -> f64 {
    (0..mesh.num_faces())
        .into_par_iter()
        .filter(|&f| !is_zero_area(mesh, f))
        .map(|f| {
            let [a, b, c] = mesh.triangle(f);
            kind.of_triangle(&a, &b, &c)
        })
        .filter(|r| r.is_finite())
        .reduce(|| 0.0, f64::max)
}

/// Mean length of the undirected edges.
pub fn mean_edge_length(mesh: &TriMesh, topology: &Topology) -> f64 {
    if topology.edges.is_empty() {
        return 0.0;
    }
    let total = crate::util::par_sum(topology.edges.len(), |e| {
        let [a, b] = topology.edges[e];
        (mesh.positions[a] - mesh.positions[b]).norm()
    });
    total / topology.edges.len() as f64
}

/// Size and quality figures of a mesh, as `fair info` reports them.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshMeasures {
    /// Largest circumradius over the non-degenerate triangles (the paper's h).
    pub mesh_size_h: f64,
    /// Largest smallest-enclosing-circle radius ([`MeshSize::EnclosingRadius`], the h of
    /// the default radius rule).
    pub enclosing_size_h: f64,
    /// Mean undirected edge length.
    pub mean_edge_length: f64,
    /// Smallest interior angle over all triangles, in degrees.
    pub min_angle_deg: f64,
    /// Bounding box corner with the smallest coordinates.
    pub bbox_min: Vec3,
    /// Bounding box corner with the largest coordinates.
    pub bbox_max: Vec3,
    /// Total area.
    pub area: f64,
    /// Signed enclosed volume (meaningful for closed meshes).
    pub signed_volume: f64,
}

impl MeshMeasures {
    /// Compute all measures (in parallel over faces and edges).
    pub fn compute(mesh: &TriMesh, topology: &Topology) -> Self {
        let min_angle = (0..mesh.num_faces())
            .into_par_iter()
            .map(|f| {
                let [a, b, c] = mesh.triangle(f);
                let t = triangle_angles(&a, &b, &c);
                t[0].min(t[1]).min(t[2])
            })
            .reduce(|| f64::INFINITY, f64::min);
        let (bbox_min, bbox_max) = mesh.bounding_box();
        MeshMeasures {
            mesh_size_h: mesh_size(mesh, MeshSize::Circumradius),
            enclosing_size_h: mesh_size(mesh, MeshSize::EnclosingRadius),
            mean_edge_length: mean_edge_length(mesh, topology),
            min_angle_deg: if min_angle.is_finite() {
                min_angle.to_degrees()
            } else {
                0.0
            },
            bbox_min,
            bbox_max,
            area: mesh.area(),
            signed_volume: mesh.signed_volume(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_size_ignores_collinear_triangles() {
        // A right triangle and a collinear one whose third vertex is the (rounded) midpoint
        // of an edge: its cross product is a rounding error, its circumradius ~1e15.
        let a = Vec3::new(0.1, 0.7, 0.3);
        let b = Vec3::new(0.9, 0.2, 0.6);
        let d = a + (b - a) * 0.3;
        let mesh = TriMesh::new(
            vec![a, b, Vec3::new(0.1, 0.7, 1.3), d],
            vec![[0, 1, 2], [0, 3, 1]],
        );
        let good = circumradius(&a, &b, &Vec3::new(0.1, 0.7, 1.3));
        assert!(is_zero_area(&mesh, 1));
        // The case the fix is about: finite, huge.
        let sliver = circumradius(&a, &d, &b);
        assert!(sliver.is_finite() && sliver > 1e6 * good, "{sliver}");
        assert_eq!(mesh_size(&mesh, MeshSize::Circumradius), good);
    }
}
