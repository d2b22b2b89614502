//! The operators themselves: hats against brute force and against each other (matrix-free,
//! CSR, transpose, point query, vector loops), the tiny-radius limit = cotan, the parallel
//! cotan assembly against the triplet reference, the radius rule, the heat kernel.

use fair::mesh::measures::{mesh_size, MeshSize};
use fair::mesh::Topology;
use fair::operators::cotan::cotan_stiffness_triplets;
use fair::operators::grid::{HatKernel, PointGrid, SimdLevel};
use fair::operators::laplacian::{stiffness_times, Laplacian, LaplacianKind, LaplacianOptions};
use fair::operators::{
    cotan_stiffness, cotan_stiffness_with_boundary, lumped_mass, BelkinOperator, HatOperator,
    HeatTime, RadiusRule, ReferenceLength,
};
use fair::scenes::{icosphere, sphere_without_cap, torus, TorusParams};
use fair::util::SplitMix64;
use fair::{Error, TriMesh, Vec3};

fn jittered_torus(nv: usize, jitter: f64) -> TriMesh {
    torus(&TorusParams {
        nu: 2 * nv,
        nv,
        jitter,
        seed: 3,
        ..Default::default()
    })
}

fn random_field(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()))
        .collect()
}

fn hats_of(mesh: &TriMesh, r: f64) -> HatOperator {
    let (_, boundary) = cotan_stiffness_with_boundary(mesh);
    HatOperator::new(
        &mesh.positions,
        &lumped_mass(mesh),
        &boundary,
        &mesh.referenced_vertices(),
        r,
    )
    .expect("hats")
}

fn max_diff(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

fn max_norm(a: &[Vec3]) -> f64 {
    a.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

fn min_edge(mesh: &TriMesh) -> f64 {
    let t = Topology::build(mesh);
    t.edges
        .iter()
        .map(|&[a, b]| (mesh.positions[a] - mesh.positions[b]).norm())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn tiny_radius_is_the_cotan_laplacian() {
    // Closed regular, closed irregular, and open meshes.
    for mesh in [
        icosphere(3),
        jittered_torus(24, 0.4),
        sphere_without_cap(3, 0.5),
    ] {
        let r = 0.5 * min_edge(&mesh);
        let cot = Laplacian::new(&mesh, &LaplacianOptions::new(LaplacianKind::Cotan)).unwrap();
        let h_cot = cot.mean_curvature_vectors(&mesh);
        for kind in [LaplacianKind::Hp, LaplacianKind::HpSym] {
            let opts = LaplacianOptions::new(kind).with_radius(RadiusRule::Absolute(r));
            let lap = Laplacian::new(&mesh, &opts).unwrap();
            let h = lap.mean_curvature_vectors(&mesh);
            let rel = max_diff(&h, &h_cot) / max_norm(&h_cot);
            assert!(rel <= 1e-12, "{kind}: relative difference {rel:e}");
            assert!(
                (lap.mean_neighbours() - 1.0).abs() < 1e-12,
                "only the vertex itself"
            );
            // And the boundary rule reduces to "not a boundary vertex".
            assert_eq!(lap.used_vertices(), cot.used_vertices());
        }
    }
}

#[test]
fn larger_radius_differs_from_cotan() {
    // The limit test above must be able to fail: with r above the edge lengths it does.
    let mesh = jittered_torus(24, 0.4);
    let r = 3.0 * min_edge(&mesh);
    let cot = Laplacian::new(&mesh, &LaplacianOptions::new(LaplacianKind::Cotan)).unwrap();
    let hp = Laplacian::new(
        &mesh,
        &LaplacianOptions::new(LaplacianKind::Hp).with_radius(RadiusRule::Absolute(r)),
    )
    .unwrap();
    let a = cot.mean_curvature_vectors(&mesh);
    let b = hp.mean_curvature_vectors(&mesh);
    assert!(max_diff(&a, &b) / max_norm(&a) > 1e-3);
}

#[test]
fn neighbourhoods_match_brute_force() {
    // Random points in a flat slab plus a cluster, radii from tiny to larger than the cloud.
    let mut rng = SplitMix64::new(11);
    let mut pts: Vec<Vec3> = (0..700)
        .map(|_| Vec3::new(rng.symmetric(), rng.symmetric(), 0.05 * rng.symmetric()))
        .collect();
    pts.extend((0..300).map(|_| {
        Vec3::new(0.3, -0.2, 0.0)
            + 0.01 * Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric())
    }));
    let n = pts.len();
    let mut include = vec![true; n];
    include[5] = false;
    let mass: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64 * 0.1).collect();
    let boundary: Vec<bool> = (0..n).map(|i| i % 97 == 0).collect();
    for r in [1e-4, 0.003, 0.07, 0.4, 5.0] {
        let hats = HatOperator::new(&pts, &mass, &boundary, &include, r).unwrap();
        let nb = hats.neighbourhoods();
        let norm = hats.normalisers();
        for i in 0..n {
            let (cols, dists) = nb.row(i);
            if !include[i] {
                assert!(cols.is_empty());
                assert_eq!(norm.normalisers[i], 0.0);
                continue;
            }
            let expect: Vec<(usize, f64)> = (0..n)
                .filter(|&j| include[j])
                .map(|j| (j, (pts[j] - pts[i]).norm()))
                .filter(|&(_, d)| d < r)
                .collect();
            assert_eq!(cols.len(), expect.len(), "row {i}, r = {r}");
            let mut d_expect = 0.0;
            let mut touches = false;
            for (k, &(j, d)) in expect.iter().enumerate() {
                assert_eq!(cols[k], j);
                assert!((dists[k] - d).abs() <= 1e-15 * (1.0 + d));
                d_expect += mass[j] * (1.0 - d / r);
                touches |= boundary[j];
            }
            assert!((norm.normalisers[i] - d_expect).abs() <= 1e-12 * d_expect);
            assert_eq!(norm.touches_boundary[i], touches, "row {i}, r = {r}");
            assert_eq!(norm.neighbour_counts[i] as usize, expect.len());
        }
    }
}

#[test]
fn stored_and_matrix_free_phi_agree() {
    let mesh = jittered_torus(20, 0.4);
    let n = mesh.num_vertices();
    let r = 0.6;
    let hats = hats_of(&mesh, r);
    let u = random_field(n, 5);
    let phi = hats.to_csr();
    let mass = lumped_mass(&mesh);
    // L¹ normalisation: Σ_j Φ_ij m_j = 1.
    for i in 0..n {
        let (c, v) = phi.row(i);
        let s: f64 = c.iter().zip(v).map(|(&j, &a)| a * mass[j]).sum();
        assert!((s - 1.0).abs() < 1e-12, "row {i}: Σ Φ m = {s}");
        assert!(c.windows(2).all(|w| w[0] < w[1]), "sorted columns");
    }
    let scale = max_norm(&phi.mul_vec3(&u));
    let a = hats.apply(&u);
    assert!(max_diff(&a, &phi.mul_vec3(&u)) <= 1e-12 * scale);
    let phit = phi.transpose();
    let b = hats.apply_transpose(&u);
    assert!(max_diff(&b, &phit.mul_vec3(&u)) <= 1e-12 * max_norm(&b));
    let sym = hats.apply_symmetric(&u);
    let expect: Vec<Vec3> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    assert!(max_diff(&sym, &expect) <= 1e-12 * max_norm(&sym));
    // Φ is not symmetric on an irregular mesh (so the transpose test means something).
    assert!(max_diff(&a, &b) > 1e-6 * scale);
    // A fresh operator (normalisers not cached yet) gives the same Φu through the fused pass.
    let fresh = hats_of(&mesh, r);
    assert!(max_diff(&fresh.apply(&u), &a) <= 1e-13 * scale);
}

#[test]
fn point_query_at_a_vertex_is_that_row() {
    let mesh = icosphere(4);
    let hats = hats_of(&mesh, 0.3);
    let u = random_field(mesh.num_vertices(), 9);
    let all = hats.apply(&u);
    for i in [0, 17, 1234, 2561] {
        let s = hats.apply_at(&mesh.positions[i], &u);
        assert!((s.value - all[i]).norm() <= 1e-12 * all[i].norm().max(1e-300));
        assert_eq!(s.neighbours, hats.normalisers().neighbour_counts[i]);
        assert!(!s.touches_boundary);
    }
}

#[test]
fn vector_loop_matches_portable_loop() {
    let mesh = jittered_torus(32, 0.4);
    let hats = hats_of(&mesh, 0.45);
    let g: &PointGrid = hats.grid();
    let mut rng = SplitMix64::new(2);
    let cols: Vec<Vec<f64>> = (0..4)
        .map(|_| (0..g.len()).map(|_| rng.symmetric()).collect())
        .collect();
    let c: [&[f64]; 4] = std::array::from_fn(|k| &cols[k][..]);
    let kernel = HatKernel::new(0.45);
    let a = g.kernel_sums_all_at(SimdLevel::Portable, &kernel, &c);
    let b = g.kernel_sums_all(&kernel, &c);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.1, y.1, "neighbour counts");
        for k in 0..4 {
            assert!((x.0[k] - y.0[k]).abs() <= 1e-12 * (1.0 + x.0[k].abs()));
        }
    }
}

/// Sums and counts of `b` equal `a`'s (sums to 1e-12).
fn assert_same_sums(a: &[([f64; 4], u32)], b: &[([f64; 4], u32)], what: &str) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.1, y.1, "{what}: neighbour counts");
        for k in 0..4 {
            assert!(
                (x.0[k] - y.0[k]).abs() <= 1e-12 * (1.0 + x.0[k].abs()),
                "{what}: {} vs {}",
                x.0[k],
                y.0[k]
            );
        }
    }
}

#[test]
fn blocked_hat_pass_matches_the_per_centre_and_portable_loops_and_brute_force() {
    // 41k vertices, grid radius 0.3: cells of 0.1 hold more than one block of centres,
    // and many runs are long enough to be trimmed to each centre's chord.
    let mesh = icosphere(6);
    let grid = PointGrid::build(&mesh.positions, None, 0.3).expect("grid");
    let mut rng = SplitMix64::new(5);
    let cols: Vec<Vec<f64>> = (0..4)
        .map(|_| (0..grid.len()).map(|_| rng.symmetric()).collect())
        .collect();
    let c: [&[f64]; 4] = std::array::from_fn(|k| &cols[k][..]);
    // The grid's own radius, a narrower hat, and a wider one (more rows than a block holds).
    for radius in [0.3, 0.17, 0.5] {
        let kernel = HatKernel::new(radius);
        let blocked = grid.kernel_sums_all(&kernel, &c);
        let per_centre = grid.kernel_sums_all_per_centre(&kernel, &c);
        let portable = grid.kernel_sums_all_at(SimdLevel::Portable, &kernel, &c);
        assert_same_sums(&per_centre, &blocked, "per-centre vs blocked");
        assert_same_sums(&portable, &blocked, "portable vs blocked");
        for s in (0..grid.len()).step_by(997) {
            let p = grid.position(s);
            let mut sum = [0.0; 4];
            let mut count = 0;
            for t in 0..grid.len() {
                let q = grid.position(t);
                let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
                let w = (1.0 - d2.sqrt() / radius).max(0.0);
                count += (w > 0.0) as u32;
                for (acc, col) in sum.iter_mut().zip(&c) {
                    *acc += w * col[t];
                }
            }
            assert_same_sums(
                &[(sum, count)],
                &blocked[s..s + 1],
                "brute force vs blocked",
            );
        }
    }
}

#[test]
fn grid_rebuild_keeps_every_point_once_in_slot_order() {
    let mesh = jittered_torus(24, 0.4);
    let grid = PointGrid::build(&mesh.positions, None, 0.37).expect("grid");
    let mut seen = vec![false; mesh.num_vertices()];
    for (s, &v) in grid.order().iter().enumerate() {
        assert!(!seen[v], "vertex {v} twice");
        seen[v] = true;
        assert_eq!(grid.slot_of()[v], s);
        let p = mesh.positions[v];
        assert_eq!(grid.position(s), [p.x, p.y, p.z]);
    }
    assert!(seen.iter().all(|&b| b));
}

#[test]
fn parallel_cotan_assembly_matches_triplets_and_topology() {
    // Open mesh with a zero-area face and an unreferenced vertex.
    let mut mesh = sphere_without_cap(3, 0.3);
    let a = mesh.positions[0];
    let b = mesh.positions[1];
    mesh.positions.push(0.5 * (a + b)); // on the segment ab: zero-area face (a, b, m)
    let m = mesh.positions.len() - 1;
    mesh.faces.push([0, 1, m]);
    mesh.positions.push(Vec3::new(9.0, 9.0, 9.0)); // unreferenced
    let (s, boundary) = cotan_stiffness_with_boundary(&mesh);
    let reference = cotan_stiffness_triplets(&mesh);
    assert_eq!(s.degenerate_faces, 1);
    assert_eq!(reference.degenerate_faces, 1);
    assert_eq!(s.matrix.row_offsets, reference.matrix.row_offsets);
    assert_eq!(s.matrix.col_indices, reference.matrix.col_indices);
    for (x, y) in s.matrix.values.iter().zip(&reference.matrix.values) {
        assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()));
        assert!(x.is_finite());
    }
    assert_eq!(boundary, Topology::build(&mesh).is_boundary_vertex);
    assert!(boundary.iter().any(|&b| b));
    assert_eq!(cotan_stiffness(&mesh).matrix, s.matrix);
    // S has zero row sums, so S X is unchanged by a translation.
    let shifted: Vec<Vec3> = mesh
        .positions
        .iter()
        .map(|p| p + Vec3::new(1e3, -2e3, 5e2))
        .collect();
    let y0 = stiffness_times(&s.matrix, &mesh.positions);
    let y1 = stiffness_times(&s.matrix, &shifted);
    assert!(max_diff(&y0, &y1) <= 1e-9 * max_norm(&y0));
}

#[test]
fn radius_rule_values_and_errors() {
    let mesh = icosphere(3);
    let h = mesh_size(&mesh, MeshSize::EnclosingRadius);
    let h_paper = mesh_size(&mesh, MeshSize::Circumradius);
    let area = mesh.area();
    let l = (area / (4.0 * std::f64::consts::PI)).sqrt();
    let r = RadiusRule::default().radius(&mesh);
    assert!((r - l * (h / l).powf(0.5)).abs() < 1e-15);
    assert!((RadiusRule::paper(0.5).radius(&mesh) - h_paper.sqrt()).abs() < 1e-15);
    let third = RadiusRule::with_exponent(1.0 / 3.0).with_mesh_size(MeshSize::Circumradius);
    assert!((third.radius(&mesh) - l * (h_paper / l).powf(1.0 / 3.0)).abs() < 1e-15);
    let custom = RadiusRule::Scaled {
        exponent: 0.25,
        scale: 2.0,
        reference_length: ReferenceLength::Fixed(3.0),
        mesh_size: MeshSize::EnclosingRadius,
    };
    assert!((custom.radius(&mesh) - 2.0 * 3.0 * (h / 3.0).powf(0.25)).abs() < 1e-14);
    assert_eq!(RadiusRule::Absolute(0.7).radius(&mesh), 0.7);
    // Scale invariance of the default rule: scaling the mesh scales r.
    let mut big = mesh.clone();
    for p in &mut big.positions {
        *p *= 7.5;
    }
    let rb = RadiusRule::default().radius(&big);
    assert!((rb / r - 7.5).abs() < 1e-12);
    // Bad parameters.
    for bad in [
        RadiusRule::Absolute(0.0),
        RadiusRule::Absolute(f64::NAN),
        RadiusRule::Absolute(-1.0),
        RadiusRule::Scaled {
            exponent: f64::INFINITY,
            scale: 1.0,
            reference_length: ReferenceLength::SphereEquivalent,
            mesh_size: MeshSize::EnclosingRadius,
        },
        RadiusRule::Scaled {
            exponent: 0.3,
            scale: 0.0,
            reference_length: ReferenceLength::SphereEquivalent,
            mesh_size: MeshSize::EnclosingRadius,
        },
        RadiusRule::Scaled {
            exponent: 0.3,
            scale: 1.0,
            reference_length: ReferenceLength::Fixed(-2.0),
            mesh_size: MeshSize::EnclosingRadius,
        },
    ] {
        assert!(
            matches!(bad.try_radius(&mesh), Err(Error::BadInput(_))),
            "{bad:?}"
        );
        assert_eq!(bad.radius(&mesh), 0.0);
    }
    // A mesh without a non-degenerate triangle has no h.
    let flat = TriMesh::new(
        vec![
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    assert!(RadiusRule::default().try_radius(&flat).is_err());
}

#[test]
fn heat_kernel_laplacian_annihilates_constants_and_converges_on_spheres() {
    let mut errors = Vec::new();
    for level in [3, 4, 5] {
        let mesh = icosphere(level);
        let n = mesh.num_vertices();
        let opts = LaplacianOptions::new(LaplacianKind::Belkin)
            .with_radius(RadiusRule::paper(1.0 / 3.0))
            .with_heat(HeatTime::MatchHat);
        let lap = Laplacian::new(&mesh, &opts).unwrap();
        let ones = vec![Vec3::new(1.0, -2.0, 3.0); n];
        assert!(max_norm(&lap.apply(&ones)) < 1e-9);
        let h = lap.mean_curvature_vectors(&mesh);
        let err = h
            .iter()
            .zip(&mesh.positions)
            .map(|(hv, x)| (hv + 2.0 * x).norm())
            .fold(0.0, f64::max);
        errors.push(err);
        // The operator object agrees with the point query.
        let (_, boundary) = cotan_stiffness_with_boundary(&mesh);
        let op = BelkinOperator::new(
            &mesh.positions,
            &lumped_mass(&mesh),
            &boundary,
            &vec![true; n],
            lap.heat_t.unwrap(),
        )
        .unwrap();
        let x = mesh.positions[7];
        let (at, touches) = op.apply_at(&x, &x, &mesh.positions);
        assert!(!touches);
        assert!((at - h[7]).norm() < 1e-9 * h[7].norm());
    }
    assert!(errors[2] < 0.7 * errors[0], "heat-kernel errors {errors:?}");
}

#[test]
fn operators_reject_bad_input() {
    let mut mesh = icosphere(1);
    for kind in LaplacianKind::ALL {
        let opts = LaplacianOptions::new(kind);
        let mut nan = mesh.clone();
        nan.positions[3].y = f64::NAN;
        assert!(matches!(
            Laplacian::new(&nan, &opts),
            Err(Error::BadInput(_))
        ));
        let empty = TriMesh::new(mesh.positions.clone(), vec![]);
        assert!(matches!(
            Laplacian::new(&empty, &opts),
            Err(Error::BadInput(_))
        ));
        let mut out_of_range = mesh.clone();
        out_of_range.faces.push([0, 1, 999]);
        assert!(matches!(
            Laplacian::new(&out_of_range, &opts),
            Err(Error::BadInput(_))
        ));
    }
    let opts = LaplacianOptions::new(LaplacianKind::Hp).with_radius(RadiusRule::Absolute(-1.0));
    assert!(matches!(
        Laplacian::new(&mesh, &opts),
        Err(Error::BadInput(_))
    ));
    let opts = LaplacianOptions::new(LaplacianKind::Belkin).with_heat(HeatTime::Absolute(0.0));
    assert!(matches!(
        Laplacian::new(&mesh, &opts),
        Err(Error::BadInput(_))
    ));
    // A NaN in an unreferenced vertex is harmless.
    mesh.positions.push(Vec3::new(f64::NAN, 0.0, 0.0));
    let lap = Laplacian::new(&mesh, &LaplacianOptions::default()).unwrap();
    let h = lap.mean_curvature_vectors(&mesh);
    assert!(h.iter().all(|v| v.iter().all(|c| c.is_finite())));
    assert_eq!(h.last().copied(), Some(Vec3::zeros()));
}
