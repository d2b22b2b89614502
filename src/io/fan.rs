//! Fan triangulation of the polygons of OBJ, OFF, PLY and ASCII STL files.
//!
//! A polygon of n corners becomes the n − 2 triangles (r, r + k, r + k + 1) (corners
//! mod n, k = 1 … n − 2) around its apex r. The apex is corner 0 unless that fan has a
//! zero-area triangle (collinear corners: two quads merged into a hexagon, a T-junction
//! vertex on an edge, common in CAD exports) and the fan of another corner has none: the
//! first such corner whose triangles all face the polygon's way, else the first without a
//! zero-area triangle. A file whose fans from corner 0 draw no zero-area triangle is read
//! exactly as a plain fan reads it. Readers that need every position first (OBJ in chunks,
//! PLY whose faces may come before the vertices) fan from corner 0, note the polygons in
//! [`Runs`] and rotate the degenerate ones afterwards ([`Runs::refan`]); documents keep the
//! rotated polygons in [`Apices`] to map a triangle corner back to its polygon corner.

// The zero-area test `fair info` counts with.
use crate::mesh::validate::is_zero_area_triangle as zero_area;
use crate::Vec3;
use std::collections::BTreeMap;

/// Triangles the search for an apex may test for one polygon: a long polygon whose fans
/// all fail keeps the best apex found so far (corner 0 if none) instead of costing n².
const SEARCH_BUDGET: usize = 1 << 20;

/// The polygon corner (0 … n − 1) of corner `c` (0–2) of triangle `k` (1 … n − 2) of the
/// fan of an n-gon around `apex`: corners apex, apex + k, apex + k + 1 (mod n).
pub(crate) fn fan_corner(apex: usize, n: usize, k: usize, c: usize) -> usize {
    let j = if c == 0 { 0 } else { k + c - 1 };
    if apex == 0 {
        j
    } else {
        (apex + j) % n
    }
}

/// The apex of the fan of `polygon` (file vertices at `positions`; see the module notes):
/// 0 when its fan has no zero-area triangle or no other corner's fan avoids one.
pub(crate) fn choose_apex(positions: &[Vec3], polygon: &[usize]) -> usize {
    let n = polygon.len();
    let at = |j: usize| &positions[polygon[j % n]];
    if n < 4 || !(1..n - 1).any(|k| zero_area(at(0), at(k), at(k + 1))) {
        return 0;
    }
    // The polygon's (Newell) normal, about its first corner against cancellation.
    let origin = at(0);
    let normal = (1..n - 1).fold(Vec3::zeros(), |sum, j| {
        sum + (at(j) - origin).cross(&(at(j + 1) - origin))
    });
    let mut budget = SEARCH_BUDGET;
    // The first apex without a zero-area triangle (some triangle facing away).
    let mut fallback = None;
    for apex in 1..n {
        let (mut usable, mut folded) = (true, false);
        for k in 1..n - 1 {
            if budget == 0 {
                return fallback.unwrap_or(0);
            }
            budget -= 1;
            let (a, b, c) = (at(apex), at(apex + k), at(apex + k + 1));
            if zero_area(a, b, c) {
                usable = false;
                break;
            }
            if (b - a).cross(&(c - a)).dot(&normal) <= 0.0 {
                folded = true;
                if fallback.is_some() {
                    usable = false;
                    break;
                }
            }
        }
        match (usable, folded) {
            (true, false) => return apex,
            (true, true) => fallback = fallback.or(Some(apex)),
            _ => {}
        }
    }
    fallback.unwrap_or(0)
}

/// Append the fan of `polygon` around `apex` to `faces`.
pub(crate) fn push_fan(faces: &mut Vec<[usize; 3]>, polygon: &[usize], apex: usize) {
    let n = polygon.len();
    for k in 1..n - 1 {
        faces.push([0, 1, 2].map(|c| polygon[fan_corner(apex, n, k, c)]));
    }
}

/// Rewrite the per-corner values of one polygon's fan from corner 0 (`corners`: its 3(n − 2)
/// triangle corners in order) as the fan around `apex`.
pub(crate) fn rotate_fan<T: Copy>(corners: &mut [T], apex: usize) {
    let triangles = corners.len() / 3;
    let n = triangles + 2;
    let mut polygon = Vec::with_capacity(n);
    polygon.push(corners[0]);
    polygon.extend((0..triangles).map(|t| corners[3 * t + 1]));
    polygon.push(corners[3 * triangles - 1]);
    for (i, slot) in corners.iter_mut().enumerate() {
        *slot = polygon[fan_corner(apex, n, i / 3 + 1, i % 3)];
    }
}

/// The polygons of a file fanned around another corner than their first: first triangle →
/// (apex, corners). Empty for nearly every file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Apices(BTreeMap<usize, (usize, usize)>);

impl Apices {
    /// Note that the n-gon whose first triangle is `first` is fanned around `apex`.
    pub(crate) fn insert(&mut self, first: usize, apex: usize, n: usize) {
        if apex != 0 {
            self.0.insert(first, (apex, n));
        }
    }

    /// The polygon corner of corner `c` of triangle `k` (1 … n − 2) of the polygon whose
    /// first triangle is `first`.
    pub(crate) fn corner(&self, first: usize, k: usize, c: usize) -> usize {
        match self.0.get(&first) {
            Some(&(apex, n)) => fan_corner(apex, n, k, c),
            None => fan_corner(0, 0, k, c),
        }
    }
}

/// Which triangles of a reader's list continue the polygon of the triangle before them
/// (one bit each; no words while every polygon is a triangle), for [`Runs::refan`].
#[derive(Clone, Debug, Default)]
pub(crate) struct Runs {
    bits: Vec<u64>,
}

impl Runs {
    /// Note the n-gon fanned from corner 0 into triangles `first` … `first + n − 3`.
    pub(crate) fn polygon(&mut self, first: usize, n: usize) {
        if n < 4 {
            return;
        }
        let end = first + n - 2;
        if self.bits.len() * 64 < end {
            self.bits.resize(end.div_ceil(64), 0);
        }
        for t in first + 1..end {
            self.bits[t / 64] |= 1 << (t % 64);
        }
    }

    /// True when triangle `t` continues the polygon of triangle `t − 1`.
    fn continues(&self, t: usize) -> bool {
        self.bits
            .get(t / 64)
            .is_some_and(|w| w >> (t % 64) & 1 == 1)
    }

    /// Choose the apex of every polygon noted in `faces` (fanned from corner 0, file
    /// vertices at `positions`) and rotate the fans in place; returns (first triangle, apex,
    /// corners) of each rotated polygon, in order.
    pub(crate) fn refan(
        &self,
        positions: &[Vec3],
        faces: &mut [[usize; 3]],
    ) -> Vec<(usize, usize, usize)> {
        let mut rotated = Vec::new();
        if self.bits.is_empty() {
            return rotated;
        }
        let mut polygon = Vec::new();
        let mut t = 0;
        while t < faces.len() {
            let mut end = t + 1;
            while end < faces.len() && self.continues(end) {
                end += 1;
            }
            if end - t >= 2 {
                let fan = &mut faces[t..end];
                polygon.clear();
                polygon.push(fan[0][0]);
                polygon.extend(fan.iter().map(|f| f[1]));
                polygon.push(fan[fan.len() - 1][2]);
                let apex = choose_apex(positions, &polygon);
                if apex != 0 {
                    rotate_fan(fan.as_flattened_mut(), apex);
                    rotated.push((t, apex, polygon.len()));
                }
            }
            t = end;
        }
        rotated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 1 rectangle with the midpoints of its long sides: two quads merged.
    fn hexagon() -> Vec<Vec3> {
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ]
        .map(|[x, y, z]| Vec3::new(x, y, z))
        .to_vec()
    }

    fn area(positions: &[Vec3], faces: &[[usize; 3]]) -> f64 {
        faces
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (positions[a], positions[b], positions[c]);
                0.5 * (b - a).cross(&(c - a)).z
            })
            .sum()
    }

    #[test]
    fn merged_quads_get_an_apex_without_zero_area_triangles() {
        let p = hexagon();
        let polygon: Vec<usize> = (0..6).collect();
        let apex = choose_apex(&p, &polygon);
        assert_eq!(apex, 1);
        let mut faces = Vec::new();
        push_fan(&mut faces, &polygon, apex);
        assert_eq!(faces, [[1, 2, 3], [1, 3, 4], [1, 4, 5], [1, 5, 0]]);
        assert!(faces
            .iter()
            .all(|&[a, b, c]| !zero_area(&p[a], &p[b], &p[c])));
        assert_eq!(area(&p, &faces), 2.0);
    }

    #[test]
    fn clean_polygons_keep_corner_zero() {
        let p = hexagon();
        // A square and the hexagon started at its midpoint: corner 0's fan is clean.
        assert_eq!(choose_apex(&p, &[0, 2, 3, 5]), 0);
        assert_eq!(choose_apex(&p, &[1, 2, 3, 4, 5, 0]), 0);
        // All corners collinear: no apex helps.
        let line: Vec<Vec3> = (0..5).map(|x| Vec3::new(x as f64, 0.0, 0.0)).collect();
        assert_eq!(choose_apex(&line, &[0, 1, 2, 3, 4]), 0);
        let mut faces = Vec::new();
        push_fan(&mut faces, &[7, 8, 9, 10, 11], 0);
        assert_eq!(faces, [[7, 8, 9], [7, 9, 10], [7, 10, 11]]);
    }

    #[test]
    fn a_long_straight_side_takes_the_first_corner_off_it() {
        // Four corners on the bottom side: only the top corners see no collinear edge.
        let p: Vec<Vec3> = [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [0, 1]]
            .map(|[x, y]| Vec3::new(x as f64, y as f64, 0.0))
            .to_vec();
        let polygon: Vec<usize> = (0..6).collect();
        let apex = choose_apex(&p, &polygon);
        assert_eq!(apex, 4);
        let mut faces = Vec::new();
        push_fan(&mut faces, &polygon, apex);
        assert!(faces
            .iter()
            .all(|&[a, b, c]| !zero_area(&p[a], &p[b], &p[c])));
        assert_eq!(area(&p, &faces), 3.0);
    }

    #[test]
    fn a_concave_polygon_prefers_an_apex_that_does_not_fold() {
        // An L with a T-junction corner (1) on its bottom side: the fans of 0, 1 and 2
        // have zero-area triangles, 3's folds over the notch, the inner corner 4's not.
        let p: Vec<Vec3> = [[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]
            .map(|[x, y]| Vec3::new(x as f64, y as f64, 0.0))
            .to_vec();
        let polygon: Vec<usize> = (0..7).collect();
        let apex = choose_apex(&p, &polygon);
        assert_eq!(apex, 4);
        let mut faces = Vec::new();
        push_fan(&mut faces, &polygon, apex);
        assert!(faces
            .iter()
            .all(|&[a, b, c]| !zero_area(&p[a], &p[b], &p[c])));
        let signed: Vec<f64> = faces.iter().map(|f| area(&p, &[*f])).collect();
        assert!(signed.iter().all(|&a| a > 0.0), "apex {apex}: {signed:?}");
        assert_eq!(area(&p, &faces), 3.0);
    }

    #[test]
    fn rotation_and_corner_map_agree_with_the_fan() {
        for n in 4..9 {
            let polygon: Vec<usize> = (100..100 + n).collect();
            for apex in 0..n {
                let mut zero = Vec::new();
                push_fan(&mut zero, &polygon, 0);
                rotate_fan(zero.as_flattened_mut(), apex);
                let mut direct = Vec::new();
                push_fan(&mut direct, &polygon, apex);
                assert_eq!(zero, direct, "n {n} apex {apex}");
                let mut apices = Apices::default();
                apices.insert(40, apex, n);
                for (k, f) in direct.iter().enumerate() {
                    for (c, &v) in f.iter().enumerate() {
                        assert_eq!(polygon[apices.corner(40, k + 1, c)], v);
                    }
                }
            }
        }
    }

    #[test]
    fn runs_refan_only_the_degenerate_polygons() {
        let mut p = hexagon();
        p.push(Vec3::new(0.5, 0.5, 1.0));
        let mut faces = vec![[0, 1, 6]];
        let mut runs = Runs::default();
        for polygon in [
            &[0usize, 1, 2, 3, 4, 5][..],
            &[0, 2, 3, 5],
            &[5, 0, 1, 2, 3, 4],
        ] {
            runs.polygon(faces.len(), polygon.len());
            push_fan(&mut faces, polygon, 0);
        }
        faces.push([0, 1, 6]);
        let rotated = runs.refan(&p, &mut faces);
        assert_eq!(rotated, [(1, 1, 6), (7, 2, 6)]);
        assert_eq!(faces[0], [0, 1, 6]);
        assert_eq!(&faces[1..5], [[1, 2, 3], [1, 3, 4], [1, 4, 5], [1, 5, 0]]);
        assert_eq!(&faces[5..7], [[0, 2, 3], [0, 3, 5]]);
        assert_eq!(&faces[7..11], [[1, 2, 3], [1, 3, 4], [1, 4, 5], [1, 5, 0]]);
        assert_eq!(faces[11], [0, 1, 6]);
    }
}
