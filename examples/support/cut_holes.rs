//! Seeded disc-shaped holes cut from a closed mesh, with the removed surface kept as ground
//! truth: shared by `examples/holes_real.rs` and `tests/holes_real.rs` (included with
//! `#[path]`).

use fair::mesh::union_find::UnionFind;
use fair::mesh::{PointToMesh, Topology};
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};

/// One cut hole: its ground truth and its loop in the cut mesh's numbering.
pub struct CutHole {
    /// The hole's area as a fraction of the mesh's.
    pub fraction: f64,
    /// Distance to the removed faces.
    pub truth: PointToMesh,
    /// The loop (cut mesh indices), the remaining mesh on its left.
    pub loop_vertices: Vec<usize>,
}

/// Faces adjacent to each face (through shared edges).
fn face_neighbours(topology: &Topology, f: usize) -> impl Iterator<Item = usize> + '_ {
    (0..3).filter_map(move |k| {
        let t = topology.twin[3 * f + k];
        (t != fair::mesh::topology::NONE).then_some(t / 3)
    })
}

fn centroid(mesh: &TriMesh, f: usize) -> Vec3 {
    let [a, b, c] = mesh.triangle(f);
    (a + b + c) / 3.0
}

/// Grow a region from face `seed` in order of distance from its centroid until it covers
/// `area`, through faces not `blocked`; then add the pockets of unblocked faces it encloses.
fn grow_region(
    mesh: &TriMesh,
    topology: &Topology,
    seed: usize,
    area: f64,
    blocked: &[bool],
) -> Vec<usize> {
    let origin = centroid(mesh, seed);
    let key = |f: usize| (centroid(mesh, f) - origin).norm();
    let mut in_region = vec![false; mesh.num_faces()];
    let mut queued = vec![false; mesh.num_faces()];
    let mut heap = BinaryHeap::new();
    heap.push((Reverse(ordered(key(seed))), seed));
    queued[seed] = true;
    let mut covered = 0.0;
    while let Some((_, f)) = heap.pop() {
        if covered >= area {
            break;
        }
        in_region[f] = true;
        covered += mesh.face_area(f);
        for g in face_neighbours(topology, f) {
            if !queued[g] && !blocked[g] {
                queued[g] = true;
                heap.push((Reverse(ordered(key(g))), g));
            }
        }
    }
    for _ in 0..10 {
        if !tidy(mesh, topology, &mut in_region, blocked) {
            break;
        }
    }
    if !close_pockets(mesh, topology, &mut in_region, blocked) {
        return Vec::new();
    }
    (0..mesh.num_faces()).filter(|&f| in_region[f]).collect()
}

/// Smooth the region's rim: add the faces with two or more edges on the region, and the
/// faces around a vertex where the region touches itself (two region fans). Returns
/// whether anything was added.
fn tidy(mesh: &TriMesh, topology: &Topology, in_region: &mut [bool], blocked: &[bool]) -> bool {
    let mut add: Vec<usize> = (0..mesh.num_faces())
        .filter(|&f| !in_region[f] && !blocked[f])
        .filter(|&f| {
            face_neighbours(topology, f)
                .filter(|&g| in_region[g])
                .count()
                >= 2
        })
        .collect();
    for v in 0..mesh.num_vertices() {
        let faces = topology.vertex_faces.of(v);
        let inside = faces.iter().filter(|&&f| in_region[f]).count();
        if inside == 0 || inside == faces.len() {
            continue;
        }
        // Count the region fans around v: region faces with no region neighbour before
        // them in the fan are starts; more than one start means v is pinched.
        let starts = faces
            .iter()
            .filter(|&&f| in_region[f])
            .filter(|&&f| {
                let k = mesh.faces[f].iter().position(|&w| w == v).unwrap_or(0);
                // The edge (prev corner, v) is shared with the previous face of the fan.
                let t = topology.twin[3 * f + (k + 2) % 3];
                t == fair::mesh::topology::NONE || !in_region[t / 3]
            })
            .count();
        if starts > 1 {
            add.extend(
                faces
                    .iter()
                    .copied()
                    .filter(|&f| !in_region[f] && !blocked[f]),
            );
        }
    }
    add.iter().for_each(|&f| in_region[f] = true);
    !add.is_empty()
}

/// A total order key for a non-negative distance.
fn ordered(d: f64) -> u64 {
    d.to_bits()
}

/// Add to the region every component of the remaining faces except the largest; false when
/// such a pocket holds a blocked face (the region encircles an earlier hole).
fn close_pockets(
    mesh: &TriMesh,
    topology: &Topology,
    in_region: &mut [bool],
    blocked: &[bool],
) -> bool {
    let n = mesh.num_faces();
    let mut uf = UnionFind::new(n);
    let outside = |f: usize| !in_region[f];
    for f in (0..n).filter(|&f| outside(f)) {
        for g in face_neighbours(topology, f).filter(|&g| outside(g)) {
            uf.union(f, g);
        }
    }
    let mut sizes: HashMap<usize, usize> = HashMap::new();
    for f in (0..n).filter(|&f| outside(f)) {
        *sizes.entry(uf.find(f)).or_default() += 1;
    }
    let Some((&largest, _)) = sizes.iter().max_by_key(|(r, s)| (**s, Reverse(**r))) else {
        return false;
    };
    let pockets: Vec<usize> = (0..n)
        .filter(|&f| outside(f) && uf.find(f) != largest)
        .collect();
    if pockets.iter().any(|&f| blocked[f]) {
        return false;
    }
    pockets.into_iter().for_each(|f| in_region[f] = true);
    true
}

/// The region's boundary as one simple cycle if the region is a disc (Euler characteristic
/// 1, every boundary vertex on exactly two boundary edges, one cycle), else `None`.
fn disc_boundary(mesh: &TriMesh, region: &[usize]) -> Option<Vec<usize>> {
    let mut edge_count: HashMap<(usize, usize), i32> = HashMap::new();
    let mut directed: HashMap<usize, Vec<usize>> = HashMap::new();
    let mut vertices = HashSet::new();
    for &f in region {
        let face = mesh.faces[f];
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            vertices.insert(a);
            *edge_count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    for &f in region {
        let face = mesh.faces[f];
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            if edge_count[&(a.min(b), a.max(b))] == 1 {
                // The remaining mesh traverses b → a: walk the loop in that direction.
                directed.entry(b).or_default().push(a);
            }
        }
    }
    let chi = vertices.len() as i64 - edge_count.len() as i64 + region.len() as i64;
    if chi != 1 || directed.values().any(|v| v.len() != 1) {
        if std::env::var("HR_DEBUG").is_ok() {
            let pinched = directed.values().filter(|v| v.len() != 1).count();
            eprintln!(
                "reject: chi {chi}, {pinched} pinched, {} faces",
                region.len()
            );
        }
        return None;
    }
    let &start = directed.keys().min()?;
    let mut cycle = vec![start];
    let mut v = directed[&start][0];
    while v != start {
        cycle.push(v);
        v = directed[&v][0];
        if cycle.len() > directed.len() {
            return None;
        }
    }
    (cycle.len() == directed.len()).then_some(cycle)
}

/// Mark the faces within `rings` vertex rings of `region` as blocked.
fn block_around(
    mesh: &TriMesh,
    topology: &Topology,
    region: &[usize],
    rings: usize,
    blocked: &mut [bool],
) {
    let mut frontier: HashSet<usize> = region.iter().flat_map(|&f| mesh.faces[f]).collect();
    let mut seen = frontier.clone();
    for _ in 0..=rings {
        let mut next = HashSet::new();
        for &v in &frontier {
            for &f in topology.vertex_faces.of(v) {
                blocked[f] = true;
                for w in mesh.faces[f] {
                    if seen.insert(w) {
                        next.insert(w);
                    }
                }
            }
        }
        frontier = next;
    }
}

/// Cut seeded holes of the given area `fractions` (largest first is the easiest to place)
/// from a closed mesh, each a disc with a simple loop, at least three vertex rings apart;
/// returns the cut mesh (vertices renumbered in order) and its holes.
pub fn cut_holes(
    mesh: &TriMesh,
    fractions: &[f64],
    seed: u64,
) -> Result<(TriMesh, Vec<CutHole>), String> {
    let topology = Topology::build(mesh);
    let total = mesh.area();
    let mut rng = SplitMix64::new(seed);
    let mut blocked = vec![false; mesh.num_faces()];
    let mut removed = vec![false; mesh.num_faces()];
    let mut cuts: Vec<(f64, Vec<usize>, Vec<usize>)> = Vec::new();
    for &fraction in fractions {
        let mut found = None;
        for _ in 0..200 {
            let seed_face = (rng.next_u64() % mesh.num_faces() as u64) as usize;
            if blocked[seed_face] {
                continue;
            }
            let region = grow_region(mesh, &topology, seed_face, fraction * total, &blocked);
            if region.is_empty() {
                continue;
            }
            if let Some(cycle) = disc_boundary(mesh, &region) {
                found = Some((region, cycle));
                break;
            }
        }
        let (region, cycle) =
            found.ok_or_else(|| format!("no disc-shaped {:.0} % hole found", 100.0 * fraction))?;
        region.iter().for_each(|&f| removed[f] = true);
        block_around(mesh, &topology, &region, 3, &mut blocked);
        cuts.push((fraction, region, cycle));
    }
    let mut cut = mesh.clone();
    let old_of_new = cut.retain_faces(|f| !removed[f]);
    let mut new_of_old = vec![usize::MAX; mesh.num_vertices()];
    for (new, &old) in old_of_new.iter().enumerate() {
        new_of_old[old] = new;
    }
    let holes = cuts
        .into_iter()
        .map(|(fraction, region, cycle)| {
            let faces: Vec<[usize; 3]> = region.iter().map(|&f| mesh.faces[f]).collect();
            CutHole {
                fraction,
                truth: PointToMesh::new(&mesh.positions, &faces),
                loop_vertices: cycle.iter().map(|&v| new_of_old[v]).collect(),
            }
        })
        .collect();
    Ok((cut, holes))
}

/// Cut a closed mesh below a plane: the faces whose centroid lies in the lowest `fraction`
/// of the vertices' coordinates along `axis` (0, 1, 2; `None`: the bounding box's longest
/// axis) go, and with them
/// every component of the rest but the largest. Each boundary loop left (mesh on its left)
/// is a hole whose ground truth is the whole removed surface. Unlike the discs of
/// [`cut_holes`] these are long loops across the model's features (a figure's feet, a
/// part's base), the kind of hole a scan's open underside leaves. `Err` when two loops
/// touch or a loop touches itself.
pub fn cut_below_plane(
    mesh: &TriMesh,
    fraction: f64,
    axis: Option<usize>,
) -> Result<(TriMesh, Vec<CutHole>), String> {
    let (lo, hi) = mesh.bounding_box();
    let extent = hi - lo;
    let longest = (0..3).max_by(|&a, &b| extent[a].total_cmp(&extent[b]));
    let axis = axis.or(longest).unwrap_or(2).min(2);
    let mut coordinates: Vec<f64> = mesh.positions.iter().map(|p| p[axis]).collect();
    coordinates.sort_by(f64::total_cmp);
    let level = coordinates[(fraction.clamp(0.0, 1.0) * (coordinates.len() - 1) as f64) as usize];
    let below: Vec<bool> = (0..mesh.num_faces())
        .map(|f| centroid(mesh, f)[axis] <= level)
        .collect();
    let topology = Topology::build(mesh);
    let mut components = UnionFind::new(mesh.num_faces());
    for f in (0..mesh.num_faces()).filter(|&f| !below[f]) {
        for g in face_neighbours(&topology, f).filter(|&g| !below[g]) {
            components.union(f, g);
        }
    }
    let mut sizes: HashMap<usize, usize> = HashMap::new();
    for f in (0..mesh.num_faces()).filter(|&f| !below[f]) {
        *sizes.entry(components.find(f)).or_default() += 1;
    }
    let largest = sizes
        .iter()
        .max_by_key(|&(&root, &size)| (size, Reverse(root)))
        .map(|(&root, _)| root)
        .ok_or("nothing is left above the plane")?;
    let removed: Vec<bool> = (0..mesh.num_faces())
        .map(|f| below[f] || components.find(f) != largest)
        .collect();
    let truth_faces: Vec<[usize; 3]> = (0..mesh.num_faces())
        .filter(|&f| removed[f])
        .map(|f| mesh.faces[f])
        .collect();
    let removed_area: f64 = (0..mesh.num_faces())
        .filter(|&f| removed[f])
        .map(|f| mesh.face_area(f))
        .sum();
    let mut cut = mesh.clone();
    cut.retain_faces(|f| !removed[f]);
    let loops = Topology::build(&cut).boundary_loops(&cut);
    let mut seen = HashSet::new();
    if !loops.iter().flatten().all(|&v| seen.insert(v)) {
        return Err("the plane cut leaves loops that touch".into());
    }
    // Every loop shares the one truth: build its hierarchy once.
    let truth = PointToMesh::new(&mesh.positions, &truth_faces);
    let fraction = removed_area / mesh.area();
    let holes = loops
        .into_iter()
        .map(|loop_vertices| CutHole {
            fraction,
            truth: truth.clone(),
            loop_vertices,
        })
        .collect();
    Ok((cut, holes))
}

/// The two loop edges at each corner of a closed loop, as vectors from the corner to its
/// previous and next vertex.
fn loop_corners<'a>(mesh: &'a TriMesh, lp: &'a [usize]) -> impl Iterator<Item = (Vec3, Vec3)> + 'a {
    let k = lp.len();
    (0..k).map(move |i| {
        let v = mesh.positions[lp[i]];
        (
            mesh.positions[lp[(i + k - 1) % k]] - v,
            mesh.positions[lp[(i + 1) % k]] - v,
        )
    })
}

/// Smallest angle (degrees) between two consecutive edges of a closed loop: no triangle at
/// that corner can have a larger angle there.
pub fn forced_angle_deg(mesh: &TriMesh, lp: &[usize]) -> f64 {
    loop_corners(mesh, lp)
        .map(|(a, b)| a.angle(&b).to_degrees())
        .fold(180.0, f64::min)
}

/// The largest smallest angle (degrees) a fan of flat triangles can have at a loop corner
/// of angle `theta` (degrees) between loop edges whose lengths differ by the factor
/// `ratio` ≥ 1: the fan's `m` triangles split the angle and must grow the spoke from the
/// short edge to the long one. With equal shares (angle θ/m, spoke ratio ρ^{1/m} per
/// triangle) the smallest angle of a triangle with sides 1 and q around φ is
/// `min(φ, asin(sin φ / √(1 + q² − 2q cos φ)))`; the best m is taken (m ≤ 12). The
/// Stanford bunny's 22-edge hole has a 55.1° corner between edges 8.8× apart: 15.75° at
/// best (three triangles; a numerical search over unequal shares gives the same).
pub fn fan_bound_deg(theta: f64, ratio: f64) -> f64 {
    let theta = theta.to_radians();
    (1..=12)
        .map(|m| {
            let phi = theta / m as f64;
            let q = ratio.max(1.0).powf(1.0 / m as f64);
            let c = (1.0 + q * q - 2.0 * q * phi.cos()).max(0.0).sqrt();
            let opposite = if c > 0.0 {
                (phi.sin() / c).clamp(-1.0, 1.0).asin()
            } else {
                0.0
            };
            phi.min(opposite).min(std::f64::consts::PI - phi - opposite)
        })
        .fold(0.0, f64::max)
        .to_degrees()
}

/// The smallest [`fan_bound_deg`] over the corners of a closed loop: a flat patch cannot
/// have all its angles above it (a patch that bulges at a corner can, by turning its fan
/// out of the plane of the two loop edges). Never above [`forced_angle_deg`].
pub fn fan_forced_angle_deg(mesh: &TriMesh, lp: &[usize]) -> f64 {
    loop_corners(mesh, lp)
        .map(|(a, b)| {
            let (la, lb) = (a.norm(), b.norm());
            let ratio = if la.min(lb) > 0.0 {
                la.max(lb) / la.min(lb)
            } else {
                1.0
            };
            fan_bound_deg(a.angle(&b).to_degrees(), ratio)
        })
        .fold(180.0, f64::min)
}
