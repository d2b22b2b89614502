//! The Delaunay search space of the hole triangulation: which triangles on loop vertices
//! are faces of the 3D Delaunay tetrahedralisation of the loop.
//!
//! Liepa's dynamic program (`holes::dp`) may choose any triangle on three loop vertices.
//! CGAL's `triangulate_hole` by default first restricts the choice to the faces of the
//! Delaunay tetrahedralisation of the loop's vertices (falling back to all triangles when
//! that space holds no triangulation of the loop);
//! [`super::triangulate::TriangulationOptions::delaunay_search_space`] does the same. The
//! coarse triangulation sets the connectivity the refinement and the fairing start from,
//! and on real meshes the fill is sensitive to it: the restriction takes single holes of
//! the real-mesh benchmark up to 2× closer to the removed surface or 2× farther, and moves
//! the sum over 54 holes by under 1 % (docs/holes.md, ninth round). Together with the
//! flattened operator of the final solve it is the default for loops of at most 100
//! vertices: the two take 432 held-out cut holes from 209.8 to 199.4 summed RMS (fifteenth
//! round).
//!
//! A triangle is a Delaunay face when some sphere through its three corners has no other
//! point inside ([`has_empty_sphere`]). The centres of the spheres through the corners lie
//! on the line through the triangle's circumcentre `c₀` along its unit normal `n`,
//! `s(t) = c₀ + t·n`, with squared radius `R₀² + t²`. A point `p` is outside the sphere
//! `s(t)` when `|c₀ − p|² − R₀² − 2t·n·(p − a) ≥ 0` (`a` any corner): linear in t. So each
//! point bounds t from one side, and the triangle is a face when the bounds leave an
//! interval, an O(k) test needing no tetrahedralisation. Points in the triangle's plane
//! impose `|c₀ − p| ≥ R₀`, the 2D empty-circle test.

use crate::Vec3;

/// Relative slack of [`has_empty_sphere`]: a point within this fraction of the squared
/// circumradius of the sphere counts as on it, so cospherical (and cocircular) points keep
/// every triangle among them, a superset of the space in degenerate position.
const SLACK: f64 = 1e-9;

/// Whether some sphere through `p[a]`, `p[b]`, `p[c]` has none of the other points `p`
/// strictly inside (within a relative slack of 1e-9 of the squared circumradius): the
/// triangle is a face of the Delaunay tetrahedralisation of `p` (in general position). A
/// degenerate triangle (collinear corners) has no circumcircle and is reported as a face,
/// so the dynamic program's own rule for degenerate triangles decides.
pub fn has_empty_sphere(p: &[Vec3], a: usize, b: usize, c: usize) -> bool {
    has_empty_sphere_testing_first(p, a, b, c, &[])
}

/// [`has_empty_sphere`], testing the points `first` (indices into `p`) before the scan of
/// all of them: a point that rules the triangle out is usually near it (a polygon
/// neighbour of a corner), and the answer is the same whatever is tested first (the
/// bounds are exact minima and maxima).
pub fn has_empty_sphere_testing_first(
    p: &[Vec3],
    a: usize,
    b: usize,
    c: usize,
    first: &[usize],
) -> bool {
    let Some(family) = SphereFamily::new(p, a, b, c) else {
        return true;
    };
    let mut bounds = (f64::NEG_INFINITY, f64::INFINITY);
    let inside = first.iter().fold(false, |inside, &k| {
        inside | family.bound(&p[k], &mut bounds)
    });
    if inside || bounds.0 > bounds.1 {
        return false;
    }
    // Branch-free over chunks (the corners themselves give alpha = slack > 0 and beta ≈ 0,
    // no bound), with an early exit between chunks.
    for chunk in p.chunks(8) {
        let inside = chunk.iter().fold(false, |inside, point| {
            inside | family.bound(point, &mut bounds)
        });
        if inside || bounds.0 > bounds.1 {
            return false;
        }
    }
    true
}

/// The spheres through three points: centres `c₀ + t·n` on the line through the
/// circumcentre along the unit normal, squared radii `R₀² + t²`.
struct SphereFamily {
    corner: Vec3,
    centre: Vec3,
    r2: f64,
    unit: Vec3,
    slack: f64,
    flat: f64,
}

impl SphereFamily {
    /// `None` for a degenerate triangle (or NaN coordinates).
    fn new(p: &[Vec3], a: usize, b: usize, c: usize) -> Option<Self> {
        let (u, v) = (p[b] - p[a], p[c] - p[a]);
        let normal = u.cross(&v);
        let n2 = normal.norm_squared();
        let scale = u.norm_squared().max(v.norm_squared());
        // Also `None` for NaN coordinates (no ordering): the program rejects those itself.
        if n2.partial_cmp(&(1e-24 * scale * scale)) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        // Circumcentre relative to p[a]: ((|u|²v − |v|²u) × (u × v)) / (2|u × v|²).
        let offset = (v * u.norm_squared() - u * v.norm_squared()).cross(&normal) / (2.0 * n2);
        let r2 = offset.norm_squared();
        Some(SphereFamily {
            corner: p[a],
            centre: p[a] + offset,
            r2,
            unit: normal / n2.sqrt(),
            slack: SLACK * r2,
            flat: 1e-12 * r2.sqrt(),
        })
    }

    /// The power `alpha + beta·t` of `point` with respect to the sphere `s(t)`, as
    /// `(alpha, beta)`: negative inside.
    fn power(&self, point: &Vec3) -> (f64, f64) {
        let alpha = (self.centre - point).norm_squared() - self.r2;
        let beta = -2.0 * self.unit.dot(&(point - self.corner));
        (alpha, beta)
    }

    /// Narrow `(low, high)`, the range of t whose sphere has no point inside, by `point`
    /// (outside `s(t)` when `alpha + slack + beta·t ≥ 0`); true when the point is inside
    /// every sphere of the family (in the triangle's plane, inside its circumcircle).
    fn bound(&self, point: &Vec3, (low, high): &mut (f64, f64)) -> bool {
        let (alpha, beta) = self.power(point);
        let alpha = alpha + self.slack;
        let bound = -alpha / beta;
        *low = low.max(if beta > self.flat {
            bound
        } else {
            f64::NEG_INFINITY
        });
        *high = high.min(if beta < -self.flat {
            bound
        } else {
            f64::INFINITY
        });
        beta.abs() <= self.flat && alpha < 0.0
    }
}

/// Whether all points lie on one sphere, or in one plane on one circle (within the
/// relative slack of [`has_empty_sphere`], a fraction of the squared circumradius of the
/// three points below): the loop of a sphere cap, the rim of a drilled hole. Then every
/// triangle on them is a (degenerate) Delaunay face, and the Delaunay search space is all
/// triangles; testing each of the k³/6 would scan all k points with no early exit. The
/// sphere is the one through three points a third of the list apart and the point
/// farthest from their plane. A nearly flat loop that is not on a circle is not on one
/// sphere either: the slack does not grow with the (huge) fitted sphere.
pub fn all_on_one_sphere(p: &[Vec3]) -> bool {
    let k = p.len();
    if k < 4 {
        return true;
    }
    let Some(family) = SphereFamily::new(p, 0, k / 3, 2 * k / 3) else {
        return false;
    };
    let farthest = p
        .iter()
        .map(|q| family.power(q))
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        .expect("k ≥ 4");
    // In the plane (every |beta| at most the farthest's): the circle, t = 0.
    let t = if farthest.1.abs() <= family.flat {
        0.0
    } else {
        -farthest.0 / farthest.1
    };
    p.iter().all(|q| {
        let (alpha, beta) = family.power(q);
        (alpha + beta * t).abs() <= family.slack
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A convex polygon in a plane (points on a circle with perturbed radii, so no four
    /// are cocircular): its 2D Delaunay triangulation has exactly k − 2 triangles, and they
    /// cover it.
    #[test]
    fn a_planar_convex_polygon_has_k_minus_2_delaunay_triangles() {
        for k in [4usize, 5, 7, 12] {
            let p: Vec<Vec3> = (0..k)
                .map(|i| {
                    let t = i as f64 * std::f64::consts::TAU / k as f64;
                    let r = 1.0 + 0.05 * ((i * 7 % 5) as f64);
                    Vec3::new(r * t.cos(), r * t.sin(), 0.0)
                })
                .collect();
            let mut count = 0;
            let mut area = 0.0;
            for a in 0..k {
                for b in a + 1..k {
                    for c in b + 1..k {
                        if has_empty_sphere(&p, a, b, c) {
                            count += 1;
                            area += 0.5 * (p[b] - p[a]).cross(&(p[c] - p[a])).norm();
                        }
                    }
                }
            }
            let polygon: f64 = (0..k).map(|i| 0.5 * p[i].cross(&p[(i + 1) % k]).z).sum();
            assert_eq!(count, k - 2, "k = {k}");
            assert!(
                (area - polygon).abs() < 1e-12,
                "k = {k}: {area} vs {polygon}"
            );
        }
    }

    /// Points of a circle and points of a sphere (the sphere cap's jagged loop) are
    /// recognised as such, and no set with one point moved 1e-6 off the circle in its
    /// plane, or off the sphere.
    #[test]
    fn points_on_one_circle_or_sphere_are_recognised() {
        let circle: Vec<Vec3> = (0..40)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 40.0;
                Vec3::new(0.3 + 2.0 * a.cos(), -1.0 + 2.0 * a.sin(), 0.7)
            })
            .collect();
        let sphere: Vec<Vec3> = (0..40)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 40.0;
                let z = 0.7 + 0.05 * (3.0 * a).sin();
                let r = (1.0 - z * z).sqrt();
                Vec3::new(1.5 + 3.0 * r * a.cos(), 3.0 * r * a.sin(), 3.0 * z)
            })
            .collect();
        let moved = |points: &[Vec3], offset: Vec3| {
            let mut moved = points.to_vec();
            moved[17] += offset;
            moved
        };
        let (radial, axial) = (Vec3::new(1e-6, 0.0, 0.0), Vec3::new(0.0, 0.0, 1e-6));
        assert!(all_on_one_sphere(&circle));
        assert!(!all_on_one_sphere(&moved(&circle, radial)));
        // A circle and one point off its plane lie on one sphere.
        assert!(all_on_one_sphere(&moved(&circle, axial)));
        assert!(all_on_one_sphere(&sphere));
        assert!(!all_on_one_sphere(&moved(&sphere, radial)));
        assert!(!all_on_one_sphere(&moved(&sphere, axial)));
        assert!(!all_on_one_sphere(&[
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.5, 1.5, 0.1),
            Vec3::new(0.0, 2.0, 0.0),
        ]));
        // A flat trapezoid is on no circle (four points suffice to decide).
        assert!(!all_on_one_sphere(&[
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(0.5, 1.0, 0.0),
        ]));
        // A nearly flat ellipse (heights up to 1e-6, as a flat CAD face written with six
        // decimals) is on no sphere: the fitted sphere is huge, the slack is not.
        let ellipse: Vec<Vec3> = (0..20)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 20.0;
                let h = 1e-6 * ((7 * i) % 11) as f64 / 10.0;
                Vec3::new(1.0 * a.cos(), 0.5 * a.sin(), h)
            })
            .collect();
        assert!(!all_on_one_sphere(&ellipse));
    }

    /// Testing some points first never changes the answer of the empty-sphere test.
    #[test]
    fn testing_points_first_gives_the_same_answer() {
        let mut rng = crate::util::SplitMix64::new(11);
        for _ in 0..40 {
            let p: Vec<Vec3> = (0..12)
                .map(|_| Vec3::new(rng.symmetric(), rng.symmetric(), 0.3 * rng.symmetric()))
                .collect();
            let (mut faces, mut rejected) = (0, 0);
            for a in 0..12 {
                for b in a + 1..12 {
                    for c in b + 1..12 {
                        let first: Vec<usize> = (0..3)
                            .map(|_| (rng.uniform() * 12.0) as usize % 12)
                            .collect();
                        let plain = has_empty_sphere(&p, a, b, c);
                        assert_eq!(has_empty_sphere_testing_first(&p, a, b, c, &first), plain);
                        (faces, rejected) = if plain {
                            (faces + 1, rejected)
                        } else {
                            (faces, rejected + 1)
                        };
                    }
                }
            }
            assert!(faces > 0 && rejected > 0);
        }
    }

    /// A thin rhombus: the short diagonal's two triangles are Delaunay, the long one's are
    /// not (its circumcircle holds the other two corners).
    #[test]
    fn a_rhombus_keeps_its_short_diagonal() {
        let p = [
            Vec3::new(-2.0, 0.0, 0.0),
            Vec3::new(0.0, -0.5, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ];
        assert!(has_empty_sphere(&p, 0, 1, 3));
        assert!(has_empty_sphere(&p, 1, 2, 3));
        assert!(!has_empty_sphere(&p, 0, 1, 2));
        assert!(!has_empty_sphere(&p, 0, 2, 3));
    }

    /// Off the plane a sphere can avoid a point the circumsphere holds: every face of a
    /// tetrahedron is a hull face, hence Delaunay, with a point near its centroid inside.
    /// Two points close to a triangle's centroid on either side of its plane leave no empty
    /// sphere through it (the segment between them pierces it), while a triangle on one of
    /// them and an edge stays a face.
    #[test]
    fn hull_faces_are_delaunay_and_an_enclosed_face_is_not() {
        let p = [
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(0.05, 0.02, -0.03),
        ];
        for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            assert!(has_empty_sphere(&p, f[0], f[1], f[2]), "{f:?}");
        }
        // Two points far on either side of triangle 0-1-2's plane, near its axis, enclose
        // it: every sphere through its corners holds one of them.
        let mut q = p.to_vec();
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        let n = (p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
        q[3] = centroid + n * 0.1;
        q[4] = centroid - n * 0.1;
        assert!(!has_empty_sphere(&q, 0, 1, 2));
        assert!(has_empty_sphere(&q, 0, 1, 3));
    }
}
