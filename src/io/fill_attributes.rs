//! What the formats share for the elements hole filling adds (decided when a document is
//! written, after `fair::holes::fill_holes` returns): the patches of new faces with the
//! input corners around them, the majority of a face property along a loop, and the
//! discrete harmonic extension of per-vertex values from a loop into its patch.
//!
//! **Harmonic extension.** The values of the loop vertices are fixed and every new vertex
//! gets the value that minimises the Dirichlet energy over the patch, with cotan edge
//! weights clamped at 0 (plus 1e-12, so the graph stays connected) so that the maximum
//! principle holds: every interpolated value lies within the loop's range. The system is
//! solved by conjugate gradients to a relative residual of 1e-12.

use super::document::Update;
use crate::mesh::union_find::UnionFind;
use crate::operators::cotan::half_cotangents;
use crate::TriMesh;
use std::collections::HashMap;
use std::hash::Hash;

/// One patch: the new faces that share vertices, and the input corners on it.
pub(crate) struct FillPatch {
    /// Indices of its new faces in the result's faces.
    pub faces: Vec<usize>,
    /// (input triangle, corner 0–2) of every input corner whose vertex lies on the patch
    /// (the loop's corners, or a split pinched vertex's).
    pub corners: Vec<(usize, usize)>,
}

/// The patches of `result`'s faces after the first `old` (the input's).
pub(crate) fn fill_patches(result: &TriMesh, old: usize) -> Vec<FillPatch> {
    let mut sets = UnionFind::new(result.num_vertices());
    for f in &result.faces[old..] {
        sets.union(f[0], f[1]);
        sets.union(f[1], f[2]);
    }
    // Patch numbers by union–find root and by vertex, in vectors over the vertices: the
    // corner scan below looks up every input corner (a hash map's lookups were half the
    // cost of writing a filled scan).
    const NONE: usize = usize::MAX;
    let mut index = vec![NONE; result.num_vertices()];
    let mut patches: Vec<FillPatch> = Vec::new();
    let mut on_patch = vec![NONE; result.num_vertices()];
    for (i, f) in result.faces.iter().enumerate().skip(old) {
        let root = sets.find(f[0]);
        if index[root] == NONE {
            index[root] = patches.len();
            patches.push(FillPatch {
                faces: Vec::new(),
                corners: Vec::new(),
            });
        }
        let p = index[root];
        patches[p].faces.push(i);
        for &v in f {
            on_patch[v] = p;
        }
    }
    for (t, f) in result.faces[..old].iter().enumerate() {
        for (c, &v) in f.iter().enumerate() {
            if on_patch[v] != NONE {
                patches[on_patch[v]].corners.push((t, c));
            }
        }
    }
    patches
}

/// The most frequent of `keys` (ties: the smallest key, i.e. the first in the file for keys
/// numbered in file order); `None` when there are none.
pub(crate) fn majority<K: Hash + Eq + Ord + Copy>(keys: impl IntoIterator<Item = K>) -> Option<K> {
    let mut votes: HashMap<K, usize> = HashMap::new();
    for k in keys {
        *votes.entry(k).or_default() += 1;
    }
    votes
        .into_iter()
        .max_by_key(|&(k, n)| (n, std::cmp::Reverse(k)))
        .map(|(k, _)| k)
}

/// The harmonic extension (module documentation) of the `fixed` values (result vertex →
/// values, all of one width) into the other vertices of the patch made of `faces` (indices
/// into `result.faces`). Returns the values of every patch vertex, the fixed ones included.
pub(crate) fn harmonic_extension(
    result: &TriMesh,
    faces: &[usize],
    fixed: HashMap<usize, Vec<f64>>,
) -> HashMap<usize, Vec<f64>> {
    let width = fixed.values().next().map_or(0, Vec::len);
    if width == 0 {
        return fixed;
    }
    let weights = clamped_cotan_weights(result, faces);
    let mut free: Vec<usize> = faces
        .iter()
        .flat_map(|&i| result.faces[i])
        .filter(|v| !fixed.contains_key(v))
        .collect();
    free.sort_unstable();
    free.dedup();
    let slot: HashMap<usize, usize> = free.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let n = free.len();
    let mut diag = vec![0.0; n];
    let mut off: Vec<(usize, usize, f64)> = Vec::new();
    let mut rhs = vec![vec![0.0; n]; width];
    for (&(p, q), &w) in &weights {
        for (a, b) in [(p, q), (q, p)] {
            let Some(&i) = slot.get(&a) else { continue };
            diag[i] += w;
            match slot.get(&b) {
                Some(&j) => off.push((i, j, w)),
                None => {
                    for (d, r) in rhs.iter_mut().enumerate() {
                        r[i] += w * fixed[&b][d];
                    }
                }
            }
        }
    }
    let apply = |x: &[f64], y: &mut [f64]| {
        for i in 0..n {
            y[i] = diag[i] * x[i];
        }
        for &(i, j, w) in &off {
            y[i] -= w * x[j];
        }
    };
    let columns: Vec<Vec<f64>> = rhs.iter().map(|b| conjugate_gradients(&apply, b)).collect();
    let mut out: HashMap<usize, Vec<f64>> = free
        .iter()
        .enumerate()
        .map(|(k, &v)| (v, columns.iter().map(|c| c[k]).collect()))
        .collect();
    out.extend(fixed);
    out
}

/// Cotan weight of every edge of the patch, clamped at 0, plus 1e-12.
fn clamped_cotan_weights(result: &TriMesh, faces: &[usize]) -> HashMap<(usize, usize), f64> {
    let mut weights: HashMap<(usize, usize), f64> = HashMap::new();
    for &i in faces {
        let f = result.faces[i];
        let [a, b, c] = f.map(|v| result.positions[v]);
        let cot = half_cotangents(&a, &b, &c);
        for k in 0..3 {
            let (p, q) = (f[(k + 1) % 3], f[(k + 2) % 3]);
            let w = if cot[k].is_finite() {
                cot[k].max(0.0)
            } else {
                0.0
            };
            *weights.entry((p.min(q), p.max(q))).or_default() += w + 1e-12;
        }
    }
    weights
}

/// Solve `A x = b` for the symmetric positive definite `A` given by `apply`.
fn conjugate_gradients(apply: &dyn Fn(&[f64], &mut [f64]), b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let mut ap = vec![0.0; n];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut rr = dot(&r, &r);
    let stop = 1e-24 * rr.max(f64::MIN_POSITIVE);
    for _ in 0..10 * n + 10 {
        if rr <= stop {
            break;
        }
        apply(&p, &mut ap);
        let alpha = rr / dot(&p, &ap);
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let next = dot(&r, &r);
        for i in 0..n {
            p[i] = r[i] + next / rr * p[i];
        }
        rr = next;
    }
    x
}

/// The values of `patch`'s vertices extended from its loop, by result vertex, and whether
/// the loop crosses a seam. `corner_value(t, c)` is the value at corner `c` of input triangle
/// `t` (`None`: it has none). When every loop vertex has exactly one value (the loop lies in
/// one chart) and `interpolate` is set, the values are the [`harmonic_extension`]; otherwise
/// each patch vertex copies the value of the loop vertex it is reached from (breadth first
/// over the patch's faces).
pub(crate) fn extend_from_loop(
    result: &TriMesh,
    patch: &FillPatch,
    corner_value: &dyn Fn(usize, usize) -> Option<Vec<f64>>,
    interpolate: bool,
) -> (HashMap<usize, Vec<f64>>, bool) {
    let mut seen: HashMap<usize, Vec<Vec<f64>>> = HashMap::new();
    for &(t, c) in &patch.corners {
        let list = seen.entry(result.faces[t][c]).or_default();
        if let Some(row) = corner_value(t, c) {
            if !list.contains(&row) {
                list.push(row);
            }
        }
    }
    let seam = seen.values().any(|l| l.len() != 1);
    let width = seen.values().flatten().next().map_or(0, Vec::len);
    let fixed: HashMap<usize, Vec<f64>> = seen
        .into_iter()
        .filter_map(|(w, mut l)| (!l.is_empty()).then(|| (w, l.swap_remove(0))))
        .filter(|(_, row)| row.len() == width)
        .collect();
    let values = if !seam && interpolate {
        harmonic_extension(result, &patch.faces, fixed)
    } else {
        reached_copies(result, &patch.faces, fixed)
    };
    (values, seam)
}

/// Each patch vertex without a value copies the value of the vertex it is reached from
/// (breadth first over `faces`); unreached vertices get nothing.
fn reached_copies(
    result: &TriMesh,
    faces: &[usize],
    fixed: HashMap<usize, Vec<f64>>,
) -> HashMap<usize, Vec<f64>> {
    let mut out = fixed;
    loop {
        let mut grew = false;
        for &i in faces {
            let f = result.faces[i];
            let Some(known) = f.iter().find_map(|v| out.get(v).cloned()) else {
                continue;
            };
            for v in f {
                if let std::collections::hash_map::Entry::Vacant(slot) = out.entry(v) {
                    slot.insert(known.clone());
                    grew = true;
                }
            }
        }
        if !grew {
            return out;
        }
    }
}

/// Per vertex added by hole filling, its values extended from the loop of its patch
/// (`corner_value(t, c)`: the value at an input corner); a warning naming `what` for each
/// hole that crosses a seam (whose vertices then copy a loop vertex's values).
pub(crate) fn loop_rows(
    update: &Update,
    corner_value: &dyn Fn(usize, usize) -> Option<Vec<f64>>,
    what: &str,
    warnings: &mut Vec<String>,
) -> Vec<Option<Vec<f64>>> {
    let welded = update.weld.num_welded();
    let mut rows = vec![None; update.new_positions.len()];
    for (k, patch) in fill_patches(update.result, update.file_faces.len())
        .iter()
        .enumerate()
    {
        let (values, seam) = extend_from_loop(update.result, patch, corner_value, true);
        if seam {
            warnings.push(format!(
                "{}: filled hole {k} crosses a seam of the {what} (a loop vertex has several \
                 values): its new vertices copy the values of the loop vertex they are \
                 reached from",
                update.output.display()
            ));
        }
        for (w, row) in values {
            if w >= welded {
                rows[w - welded] = Some(row);
            }
        }
    }
    rows
}
