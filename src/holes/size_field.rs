//! The graded size field of a hole's patch: at a point x, `min_i (σ_i + g·|x − p_i|)` over
//! the loop vertices `p_i` with their target sizes `σ_i` and the gradation g
//! ([`super::refine::RefineOptions::gradation`]).
//!
//! Evaluated directly it is a pass over the whole loop per query, and Liepa's refinement
//! asks it once per face: on a scan's 1,406-edge border that pass was a few milliseconds of
//! the fill. A bounding-box tree over the loop vertices, each node with the smallest size
//! below it, bounds a node's terms from below by `σ_min + g·dist(x, box)`, so a query
//! visits the few nodes that can hold the minimum. The value is the same minimum of the
//! same terms (each computed as the direct pass computes it), bit for bit.

use crate::Vec3;

/// Loop vertices per leaf of the tree.
const LEAF_SIZE: usize = 8;

/// A node's lower bound is scaled by this before it is compared with the best term found,
/// so that rounding in the box distance can never prune a node holding a smaller term.
const BOUND_SAFETY: f64 = 1.0 - 1e-12;

/// The field `x ↦ min_i (σ_i + g·|x − p_i|)` over a fixed set of points (see the module
/// documentation).
#[derive(Clone, Debug)]
pub(crate) struct GradedSizeField {
    gradation: f64,
    points: Vec<Vec3>,
    sizes: Vec<f64>,
    nodes: Vec<Node>,
}

/// A box of the tree over `points[start..end]` (in the tree's order), with the smallest
/// size there; `children` are node indices (none for a leaf).
#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    min_size: f64,
    start: usize,
    end: usize,
    children: Option<(usize, usize)>,
}

impl GradedSizeField {
    /// The field of `points` with sizes `sizes` (the same length) and gradation `g`.
    pub(crate) fn new(points: &[Vec3], sizes: &[f64], g: f64) -> Self {
        let mut order: Vec<usize> = (0..points.len()).collect();
        let mut nodes = Vec::with_capacity(2 * points.len() / LEAF_SIZE + 1);
        if !points.is_empty() {
            build(points, sizes, &mut order, 0, &mut nodes);
        }
        GradedSizeField {
            gradation: g,
            points: order.iter().map(|&i| points[i]).collect(),
            sizes: order.iter().map(|&i| sizes[i]).collect(),
            nodes,
        }
    }

    /// `min_i (σ_i + g·|x − p_i|)`; infinity without points.
    pub(crate) fn at(&self, x: &Vec3) -> f64 {
        let mut best = f64::INFINITY;
        if self.nodes.is_empty() {
            return best;
        }
        // Depth-first without allocating: the stack holds at most one pending sibling per
        // level and the two children just pushed, and a median split has at most 64 levels.
        let mut stack = [0usize; 2 * usize::BITS as usize];
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let node = &self.nodes[stack[len]];
            if self.lower_bound(node, x) >= best {
                continue;
            }
            match node.children {
                None => {
                    for i in node.start..node.end {
                        let term = self.sizes[i] + self.gradation * (x - self.points[i]).norm();
                        best = best.min(term);
                    }
                }
                Some((a, b)) => {
                    // The nearer child last, so that it is searched first.
                    let (la, lb) = (
                        self.lower_bound(&self.nodes[a], x),
                        self.lower_bound(&self.nodes[b], x),
                    );
                    let (first, second) = if la <= lb { (a, b) } else { (b, a) };
                    stack[len] = second;
                    stack[len + 1] = first;
                    len += 2;
                }
            }
        }
        best
    }

    /// A lower bound of every term of `node` at `x`, shrunk by [`BOUND_SAFETY`].
    fn lower_bound(&self, node: &Node, x: &Vec3) -> f64 {
        let mut d2 = 0.0;
        for c in 0..3 {
            let gap = (node.lo[c] - x[c]).max(x[c] - node.hi[c]).max(0.0);
            d2 += gap * gap;
        }
        (node.min_size + self.gradation * d2.sqrt()) * BOUND_SAFETY
    }
}

/// Build the subtree over `order[..]` (indices into `points`, reordered in place; the
/// subtree's slots start at `offset` in the tree's order) into `nodes`; returns its index.
fn build(
    points: &[Vec3],
    sizes: &[f64],
    order: &mut [usize],
    offset: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let (mut lo, mut hi) = (points[order[0]], points[order[0]]);
    let mut min_size = f64::INFINITY;
    for &i in order.iter() {
        lo = lo.inf(&points[i]);
        hi = hi.sup(&points[i]);
        min_size = min_size.min(sizes[i]);
    }
    let id = nodes.len();
    nodes.push(Node {
        lo,
        hi,
        min_size,
        start: offset,
        end: offset + order.len(),
        children: None,
    });
    if order.len() > LEAF_SIZE {
        let extent = hi - lo;
        let axis = (0..3)
            .max_by(|&a, &b| extent[a].total_cmp(&extent[b]))
            .unwrap_or(0);
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
        let (left, right) = order.split_at_mut(mid);
        let a = build(points, sizes, left, offset, nodes);
        let b = build(points, sizes, right, offset + mid, nodes);
        nodes[id].children = Some((a, b));
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(points: &[Vec3], sizes: &[f64], g: f64, x: &Vec3) -> f64 {
        points
            .iter()
            .zip(sizes)
            .map(|(p, s)| s + g * (x - p).norm())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_tree_gives_the_direct_minimum_bit_for_bit() {
        // A jagged ring of 500 points with sizes of both scales, queried inside and out.
        let mut points = Vec::new();
        let mut sizes = Vec::new();
        for i in 0..500 {
            let t = i as f64 / 500.0 * std::f64::consts::TAU;
            let r = 1.0 + 0.05 * ((7 * i) % 11) as f64 / 11.0;
            points.push(Vec3::new(r * t.cos(), r * t.sin(), 0.1 * (3.0 * t).sin()));
            sizes.push(0.01 + 0.04 * ((13 * i) % 17) as f64 / 17.0);
        }
        for g in [0.2, 0.5, 2.0] {
            let field = GradedSizeField::new(&points, &sizes, g);
            for k in 0..400 {
                let s = k as f64 * 0.37;
                let x = Vec3::new(1.3 * s.sin(), 1.1 * (1.7 * s).cos(), 0.3 * (0.5 * s).sin());
                let want = direct(&points, &sizes, g, &x);
                assert_eq!(field.at(&x).to_bits(), want.to_bits(), "g {g}, x {x:?}");
            }
        }
    }

    #[test]
    fn no_points_give_an_infinite_size_and_one_point_its_cone() {
        let empty = GradedSizeField::new(&[], &[], 0.5);
        assert_eq!(empty.at(&Vec3::zeros()), f64::INFINITY);
        let one = GradedSizeField::new(&[Vec3::new(1.0, 0.0, 0.0)], &[0.25], 0.5);
        assert_eq!(one.at(&Vec3::new(1.0, 2.0, 0.0)), 0.25 + 0.5 * 2.0);
    }
}
