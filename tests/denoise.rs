//! The denoiser (`fair::denoise`, the default of `fair IN -o OUT`) piece by piece and as a
//! whole, on synthetic meshes whose truth is known. Real meshes: tests/denoise_real.rs.

mod flow_common;

use fair::denoise::guided::{guided_filter, GuidedScratch, PatchEdges};
use fair::denoise::local::local_noise;
use fair::denoise::normals::{
    bilateral_filter, mean_ring_distance, FaceGeometry, FaceRings, FilterWidths,
};
use fair::denoise::taubin::taubin_smooth;
use fair::denoise::vertex_update::{update_vertices, update_vertices_along_edges, vertex_normals};
use fair::denoise::{
    denoise, denoise_mesh, denoise_with_guide, guide_flatness, guide_shape,
    noise::{inflation_noise, noise_gauge, INFLATION_GUIDE_PASSES},
    plan, plan_denoising, plan_with_guide, DenoiseOptions, DenoiseRun, GuideShape, NormalFilter,
    VertexUpdate, CLEAN_GAUGE, CREASED_GUIDE, FLAT_BILATERAL_PASSES, FLAT_GUIDE, HEAVY_GAUGE,
    LIGHT_GAUGE,
};
use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, Recorder, StepKind};
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::scenes::{
    add_noise, grid_faces, icosphere, jittered_icosphere, sphere_without_cap, NoiseKind,
};
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};

/// An n × n grid of unit spacing folded by 90° along x = n/2: z = 0 on one side, a vertical
/// wall on the other. A crease the filter must keep.
fn folded_sheet(n: usize) -> TriMesh {
    let half = (n / 2) as f64;
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let x = i as f64;
            positions.push(if x <= half {
                Vec3::new(x, j as f64, 0.0)
            } else {
                Vec3::new(half, j as f64, x - half)
            });
        }
    }
    let id = |i: usize, j: usize| i * (n + 1) + j;
    let faces = grid_faces(n, n, |i, j| {
        [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]
    });
    TriMesh::new(positions, faces)
}

fn angle_deg(a: &Vec3, b: &Vec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
}

fn rms_z(mesh: &TriMesh) -> f64 {
    let n = mesh.num_vertices() as f64;
    (mesh.positions.iter().map(|p| p.z * p.z).sum::<f64>() / n).sqrt()
}

/// The folded sheet's topology, face rings and face geometry (its normals are the truth).
fn sheet_faces() -> (Topology, FaceRings, FaceGeometry) {
    let mesh = folded_sheet(16);
    let topology = Topology::build(&mesh);
    let rings = FaceRings::new(&mesh.faces, &topology.vertex_faces);
    let mut geometry = FaceGeometry::default();
    geometry.update(&mesh.positions, &mesh.faces);
    (topology, rings, geometry)
}

/// `truth` with each normal tilted by Gaussian noise of `amount` per component.
fn tilted(truth: &[Vec3], amount: f64, seed: u64) -> Vec<Vec3> {
    let mut rng = SplitMix64::new(seed);
    truth
        .iter()
        .map(|n| {
            let tilt = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * amount;
            (n + tilt).normalize()
        })
        .collect()
}

#[test]
fn bilateral_filter_smooths_noisy_normals_and_keeps_the_crease() {
    let (_, rings, geometry) = sheet_faces();
    let truth = geometry.normals.clone();
    let noisy = tilted(&truth, 0.15, 7);
    let worst = |normals: &[Vec3]| {
        normals
            .iter()
            .zip(&truth)
            .map(|(a, b)| angle_deg(a, b))
            .fold(0.0, f64::max)
    };
    let mean = |normals: &[Vec3]| {
        normals
            .iter()
            .zip(&truth)
            .map(|(a, b)| angle_deg(a, b))
            .sum::<f64>()
            / truth.len() as f64
    };
    let sigma_s = mean_ring_distance(&rings, &geometry.centroids);
    let run = |sigma_r: f64| {
        let (mut normals, mut scratch) = (noisy.clone(), Vec::new());
        bilateral_filter(
            &rings,
            &geometry,
            sigma_s,
            sigma_r,
            4,
            &mut normals,
            &mut scratch,
        );
        normals
    };
    let bilateral = run(0.3);
    let plain = run(1e6); // no range weight: a plain area- and distance-weighted mean
    assert!(
        mean(&bilateral) < 0.4 * mean(&noisy),
        "noise: {} → {} degrees",
        mean(&noisy),
        mean(&bilateral)
    );
    // Without the range weight the crease faces are averaged with the other side.
    assert!(
        worst(&plain) > 20.0,
        "plain filter: worst {}°",
        worst(&plain)
    );
    assert!(
        worst(&bilateral) < 12.0,
        "bilateral: worst {}°",
        worst(&bilateral)
    );
}

/// Mean and worst angle (degrees) between `normals` and `truth`.
fn angle_errors(normals: &[Vec3], truth: &[Vec3]) -> (f64, f64) {
    let angles: Vec<f64> = normals
        .iter()
        .zip(truth)
        .map(|(a, b)| angle_deg(a, b))
        .collect();
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    (mean, angles.iter().copied().fold(0.0, f64::max))
}

#[test]
fn guided_filter_keeps_the_crease_sharper_than_the_bilateral_filter() {
    let (topology, rings, geometry) = sheet_faces();
    let edges = PatchEdges::new(&rings, &topology.twin);
    let truth = geometry.normals.clone();
    let noisy = tilted(&truth, 0.3, 11);
    let sigma_s = mean_ring_distance(&rings, &geometry.centroids);
    let (mut bilateral, mut scratch) = (noisy.clone(), Vec::new());
    bilateral_filter(
        &rings,
        &geometry,
        sigma_s,
        0.4,
        5,
        &mut bilateral,
        &mut scratch,
    );
    let mut guided = noisy.clone();
    guided_filter(
        &rings,
        &edges,
        &geometry,
        FilterWidths::new(sigma_s, 0.4),
        5,
        &mut guided,
        &mut GuidedScratch::default(),
    );
    let (noisy_mean, _) = angle_errors(&noisy, &truth);
    let (b_mean, b_worst) = angle_errors(&bilateral, &truth);
    let (g_mean, g_worst) = angle_errors(&guided, &truth);
    assert!(
        g_mean < 0.3 * noisy_mean,
        "guided: {noisy_mean}° → {g_mean}°"
    );
    assert!(
        g_mean < b_mean && g_worst < b_worst,
        "guided mean / worst {g_mean:.2}° / {g_worst:.2}°, bilateral {b_mean:.2}° / {b_worst:.2}°"
    );
}

#[test]
fn guide_flatness_picks_the_guided_filter_on_flat_shapes_only() {
    // A folded sheet is flat but for one crease; a coarse sphere turns by about 0.2 rad
    // per edge, where patch averages would flatten it.
    let sheet = folded_sheet(16);
    let flat = guide_flatness(&sheet, &Topology::build(&sheet), 10);
    assert!(flat < 0.5 * FLAT_GUIDE, "folded sheet: {flat}");
    let mut sphere = icosphere(2);
    let curved = guide_flatness(&sphere, &Topology::build(&sphere), 10);
    assert!(curved > 1.5 * FLAT_GUIDE, "coarse sphere: {curved}");
    add_noise(&mut sphere, 0.5, NoiseKind::Normal, 3);
    let planned = plan(
        &sphere,
        &Topology::build(&sphere),
        &DenoiseOptions::default(),
    )
    .unwrap();
    assert!(planned.iterations > 0, "gauge {}", planned.noise_gauge);
    assert_eq!(planned.normal_filter, NormalFilter::Bilateral);
    let mut noisy_sheet = folded_sheet(16);
    add_noise(&mut noisy_sheet, 0.5, NoiseKind::Normal, 3);
    let options = DenoiseOptions {
        iterations: Some(1),
        ..DenoiseOptions::default()
    };
    let topology = Topology::build(&noisy_sheet);
    let planned = plan(&noisy_sheet, &topology, &options).unwrap();
    assert_eq!(planned.normal_filter, NormalFilter::Guided);
}

#[test]
fn a_flat_guide_without_creases_gets_more_bilateral_passes_not_the_guided_filter() {
    // A finely tessellated sphere is flat at its resolution (small turning per edge) but has
    // no creases: the guided filter's patches would not help, more bilateral passes do. The
    // folded sheet's crease is a large jump on a few edges.
    let sheet = folded_sheet(16);
    let creased = guide_shape(&sheet, &Topology::build(&sheet), 10);
    assert!(creased.crease_fraction > CREASED_GUIDE, "{creased:?}");
    let mut sphere = icosphere(5);
    add_noise(&mut sphere, 0.3, NoiseKind::Normal, 5);
    let topology = Topology::build(&sphere);
    let planned = plan(&sphere, &topology, &DenoiseOptions::default()).unwrap();
    assert!(planned.iterations > 0, "gauge {}", planned.noise_gauge);
    assert!(
        planned.guide_flatness < FLAT_GUIDE && planned.guide_crease_fraction < CREASED_GUIDE,
        "{planned:?}"
    );
    assert_eq!(planned.normal_filter, NormalFilter::Bilateral);
    assert_eq!(planned.normal_passes, FLAT_BILATERAL_PASSES);
    let coarse = plan(
        &{
            let mut s = icosphere(2);
            add_noise(&mut s, 0.3, NoiseKind::Normal, 5);
            s
        },
        &Topology::build(&icosphere(2)),
        &DenoiseOptions::default(),
    )
    .unwrap();
    assert!(coarse.normal_passes < FLAT_BILATERAL_PASSES, "{coarse:?}");
}

#[test]
fn vertex_update_fits_the_vertices_to_given_normals() {
    // A noisy plane with its true normals: the update flattens it (moves along z only).
    let n = 12;
    let mut positions = Vec::new();
    let mut rng = SplitMix64::new(3);
    for i in 0..=n {
        for j in 0..=n {
            positions.push(Vec3::new(i as f64, j as f64, 0.2 * rng.symmetric()));
        }
    }
    let id = |i: usize, j: usize| i * (n + 1) + j;
    let mesh = TriMesh::new(
        positions,
        grid_faces(n, n, |i, j| {
            [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]
        }),
    );
    let topology = Topology::build(&mesh);
    let held = vec![false; mesh.num_vertices()];
    let normals = vec![Vec3::z(); mesh.num_faces()];
    let before = mesh.clone();
    let (mut geometry, mut next) = (FaceGeometry::default(), Vec::new());
    let mut x = mesh.positions.clone();
    update_vertices(
        &mut x,
        &mesh.faces,
        &topology.vertex_faces,
        &normals,
        &held,
        30,
        &mut geometry,
        &mut next,
    );
    let after = TriMesh::new(x, mesh.faces.clone());
    let mean_z = after.positions.iter().map(|p| p.z).sum::<f64>() / after.num_vertices() as f64;
    let spread = TriMesh::new(
        after
            .positions
            .iter()
            .map(|p| Vec3::new(p.x, p.y, p.z - mean_z))
            .collect(),
        vec![],
    );
    assert!(
        rms_z(&spread) < 0.3 * rms_z(&before),
        "{} → {}",
        rms_z(&before),
        rms_z(&spread)
    );
    for (p, q) in before.positions.iter().zip(&after.positions) {
        assert_eq!((p.x, p.y), (q.x, q.y), "moved along the normals only");
    }
}

#[test]
fn heavy_noise_on_the_bilateral_path_takes_the_edge_update() {
    let curved = GuideShape {
        flatness: 0.12,
        crease_fraction: 0.01,
    };
    let creased = GuideShape {
        flatness: 0.07,
        crease_fraction: 0.06,
    };
    let options = DenoiseOptions::default();
    let update =
        |g: f64, shape: GuideShape| plan_denoising(g, 0.0, shape, 1.0, &options).vertex_update;
    assert_eq!(update(LIGHT_GAUGE, curved), VertexUpdate::Faces);
    assert_eq!(update(0.99 * HEAVY_GAUGE, curved), VertexUpdate::Faces);
    assert_eq!(update(HEAVY_GAUGE, curved), VertexUpdate::Edges);
    assert_eq!(
        update(HEAVY_GAUGE, creased),
        VertexUpdate::Faces,
        "guided keeps creases"
    );
    let forced = DenoiseOptions {
        vertex_update: Some(VertexUpdate::Faces),
        ..DenoiseOptions::default()
    };
    assert_eq!(
        plan_denoising(HEAVY_GAUGE, 0.0, curved, 1.0, &forced).vertex_update,
        VertexUpdate::Faces
    );
}

#[test]
fn edge_update_keeps_an_irregular_sphere_where_the_face_update_moves_it() {
    // With the exact normals (radial at the vertices, and at the centroids for the face
    // form) the edge form's fixed point is the sphere for any triangulation:
    // (x_i + x_j)·(x_j − x_i) = 0. The face form asks each face to be orthogonal to the
    // smooth normal at its centroid, which an inscribed triangle is not.
    let sphere = jittered_icosphere(3, 0.3, 7);
    let topology = Topology::build(&sphere);
    let held = vec![false; sphere.num_vertices()];
    let e = mean_edge_length(&sphere, &topology);
    let radial: Vec<Vec3> = sphere.positions.iter().map(|p| p.normalize()).collect();
    let mut x = sphere.positions.clone();
    let mut next = Vec::new();
    update_vertices_along_edges(
        &mut x,
        &topology.vertex_neighbours,
        &radial,
        &held,
        30,
        &mut next,
    );
    let moved = |x: &[Vec3]| {
        x.iter()
            .zip(&sphere.positions)
            .map(|(p, q)| (p - q).norm() / e)
            .fold(0.0, f64::max)
    };
    let edge_moved = moved(&x);
    let mut geometry = FaceGeometry::default();
    geometry.update(&sphere.positions, &sphere.faces);
    let at_centroids: Vec<Vec3> = geometry.centroids.iter().map(|c| c.normalize()).collect();
    let mut y = sphere.positions.clone();
    update_vertices(
        &mut y,
        &sphere.faces,
        &topology.vertex_faces,
        &at_centroids,
        &held,
        30,
        &mut geometry,
        &mut next,
    );
    let face_moved = moved(&y);
    assert!(
        edge_moved < 1e-12,
        "edge form moved the sphere by {edge_moved} ē"
    );
    assert!(face_moved > 1e-3, "face form moved it by {face_moved} ē");
}

#[test]
fn edge_update_flattens_a_noisy_plane_along_its_normal_and_holds_vertices() {
    let n = 12;
    let mut rng = SplitMix64::new(5);
    let id = |i: usize, j: usize| i * (n + 1) + j;
    let positions: Vec<Vec3> = (0..=n)
        .flat_map(|i| (0..=n).map(move |j| (i, j)))
        .map(|(i, j)| Vec3::new(i as f64, j as f64, 0.0))
        .map(|p| p + Vec3::z() * (0.2 * rng.symmetric()))
        .collect();
    let mesh = TriMesh::new(
        positions,
        grid_faces(n, n, |i, j| {
            [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]
        }),
    );
    let topology = Topology::build(&mesh);
    let held = topology.is_boundary_vertex.clone();
    let mut normals = Vec::new();
    let areas = vec![1.0; mesh.num_faces()];
    vertex_normals(
        &topology.vertex_faces,
        &vec![Vec3::z(); mesh.num_faces()],
        &areas,
        &mut normals,
    );
    assert!(normals.iter().all(|m| (m - Vec3::z()).norm() < 1e-15));
    let mut x = mesh.positions.clone();
    update_vertices_along_edges(
        &mut x,
        &topology.vertex_neighbours,
        &normals,
        &held,
        200,
        &mut Vec::new(),
    );
    let interior_spread = |x: &[Vec3]| {
        let z: Vec<f64> = (0..x.len()).filter(|&v| !held[v]).map(|v| x[v].z).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        (z.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / z.len() as f64).sqrt()
    };
    let (before, after) = (interior_spread(&mesh.positions), interior_spread(&x));
    assert!(after < 0.5 * before, "{before} → {after}");
    for (v, (p, q)) in mesh.positions.iter().zip(&x).enumerate() {
        assert_eq!((p.x, p.y), (q.x, q.y), "moved along the normals only");
        if held[v] {
            assert_eq!(p, q, "held vertex {v} moved");
        }
    }
}

#[test]
fn taubin_guide_barely_changes_a_sphere_where_plain_smoothing_shrinks_it() {
    let sphere = icosphere(3);
    let topology = Topology::build(&sphere);
    let held = vec![false; sphere.num_vertices()];
    let mean_radius = |x: &[Vec3]| x.iter().map(|p| p.norm()).sum::<f64>() / x.len() as f64;
    let mut x = sphere.positions.clone();
    taubin_smooth(
        &mut x,
        &topology.vertex_neighbours,
        &held,
        30,
        &mut Vec::new(),
    );
    let taubin = (mean_radius(&x) - 1.0).abs();
    // The same 60 umbrella steps, all with λ: plain Laplacian smoothing.
    let mut y = sphere.positions.clone();
    for _ in 0..60 {
        y = (0..y.len())
            .map(|v| {
                let ring = topology.vertex_neighbours.of(v);
                let mean = ring.iter().fold(Vec3::zeros(), |s, &j| s + y[j]) / ring.len() as f64;
                y[v] + (mean - y[v]) * 0.5
            })
            .collect();
    }
    let plain = (mean_radius(&y) - 1.0).abs();
    assert!(
        taubin < 0.1 * plain,
        "radius change: λ|μ {taubin}, λ only {plain}"
    );
}

#[test]
fn noise_gauge_grows_with_the_noise_and_reads_near_zero_on_a_clean_mesh() {
    let clean = icosphere(5);
    let edge = mean_edge_length(&clean, &Topology::build(&clean));
    let mut last = noise_gauge(&clean, edge).unwrap();
    assert!(last < 0.2 * CLEAN_GAUGE, "clean sphere: {last}");
    for a in [0.1, 0.3, 1.0] {
        let mut m = clean.clone();
        add_noise(&mut m, a, NoiseKind::Normal, 11);
        let g = noise_gauge(&m, edge).unwrap();
        assert!(g > last, "gauge {g} at ±{a} ē not above {last}");
        last = g;
    }
}

#[test]
fn inflation_noise_reads_heavy_noise_where_the_gauge_falls() {
    // Uniform ±a ē along the normals: the edge inflation reads a (low by at most a quarter at
    // ±3 ē, where the 10-pair guide keeps some noise) and grows with it, while the gauge
    // peaks near ±1 ē and falls beyond.
    let clean = icosphere(4);
    let topology = Topology::build(&clean);
    let edge = mean_edge_length(&clean, &topology);
    let inflation = |m: &TriMesh| {
        let mut guide = m.positions.clone();
        let held = vec![false; m.num_vertices()];
        taubin_smooth(
            &mut guide,
            &topology.vertex_neighbours,
            &held,
            INFLATION_GUIDE_PASSES,
            &mut Vec::new(),
        );
        inflation_noise(m, &topology, &guide, &held)
    };
    assert!(inflation(&clean) < 0.05, "clean: {}", inflation(&clean));
    let (mut last_inflation, mut last_gauge) = (0.0, f64::INFINITY);
    for a in [0.3, 1.0, 1.5, 2.0, 3.0] {
        let mut m = clean.clone();
        add_noise(&mut m, a, NoiseKind::Normal, 3);
        let (i, g) = (inflation(&m), noise_gauge(&m, edge).unwrap());
        assert!((0.7 * a..=1.05 * a).contains(&i), "inflation {i} at ±{a} ē");
        assert!(
            i > last_inflation,
            "inflation {i} at ±{a} ē not above {last_inflation}"
        );
        if a > 1.0 {
            assert!(g < last_gauge, "gauge {g} at ±{a} ē not below {last_gauge}");
        }
        (last_inflation, last_gauge) = (i, g);
    }
}

#[test]
fn heavy_noise_is_removed_not_left_as_it_is() {
    // ±4 ē along the normals folds the triangles: the gauge reads light noise (0.08), and its
    // light schedule raised the cotan energy and was rejected, leaving the mesh as it was.
    let mut mesh = icosphere(4);
    add_noise(&mut mesh, 4.0, NoiseKind::Normal, 9);
    let noisy = mesh.clone();
    let (report, plan) = denoise_mesh(&mut mesh, &DenoiseOptions::default()).unwrap();
    assert!(
        plan.measured_gauge < LIGHT_GAUGE,
        "gauge {}",
        plan.measured_gauge
    );
    assert!(
        plan.inflation_noise > 2.0,
        "inflation {}",
        plan.inflation_noise
    );
    assert!(plan.noise_gauge > HEAVY_GAUGE);
    assert!(plan.guide_passes > 30 && plan.vertex_passes > 30);
    assert_eq!(report.accepted_steps, 1);
    let ratio = flow_common::radial_spread(&mesh) / flow_common::radial_spread(&noisy);
    assert!(ratio < 0.3, "radial spread after / before {ratio}");
}

#[test]
fn the_planned_guide_gives_the_same_denoising_bitwise() {
    let mut mesh = sphere_without_cap(4, 0.6);
    add_noise(&mut mesh, 1.5, NoiseKind::Normal, 21);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let held = constraints.held();
    let options = DenoiseOptions::default();
    let (planned, guide) = plan_with_guide(&mesh, &topology, held, &options).unwrap();
    assert_eq!(
        planned.guide_passes,
        plan(&mesh, &topology, &options).unwrap().guide_passes
    );
    let run = |first_guide: Option<Vec<Vec3>>| {
        let mut m = mesh.clone();
        let mut energy = CotanWillmore::new(&m, &topology).unwrap();
        let run = DenoiseRun {
            topology: &topology,
            held,
            plan: &planned,
            first_guide,
        };
        let report =
            denoise_with_guide(&mut m, run, &mut energy, None, &mut fair::flow::NoObserver)
                .unwrap();
        assert_eq!(report.accepted_steps, 1);
        m
    };
    let with_guide = run(Some(guide.clone()));
    assert_eq!(with_guide, run(None));
    // The guide is what the first iteration filters: a stretched one (other normals) gives
    // another result.
    let mut stretched = guide;
    for p in &mut stretched {
        p.z *= 1.2;
    }
    let other = run(Some(stretched));
    let moved = flow_common::max_displacement(&other, &with_guide);
    assert!(
        moved > 1e-3,
        "a stretched guide moved the result by only {moved}"
    );
    let mut m = mesh.clone();
    let mut energy = CotanWillmore::new(&m, &topology).unwrap();
    let short = DenoiseRun {
        topology: &topology,
        held,
        plan: &planned,
        first_guide: Some(vec![Vec3::zeros(); 3]),
    };
    assert!(denoise_with_guide(
        &mut m,
        short,
        &mut energy,
        None,
        &mut fair::flow::NoObserver
    )
    .is_err());
}

#[test]
fn the_inflation_raises_the_schedule_from_one_mean_edge_of_noise_on() {
    let shape = GuideShape {
        flatness: 0.12,
        crease_fraction: 0.01,
    };
    let options = DenoiseOptions::default();
    let at = |gauge: f64, inflation: f64| plan_denoising(gauge, inflation, shape, 1.0, &options);
    // Below ±1 ē of inflation noise the gauge is kept (coarse clean meshes read up to 0.6).
    let light = at(LIGHT_GAUGE, 0.9);
    assert_eq!((light.noise_gauge, light.guide_passes), (LIGHT_GAUGE, 10));
    // From ±1 ē on it follows 0.17 a, with 30 a² passes, at most 180.
    let heavy = at(0.08, 1.5);
    assert!((heavy.noise_gauge - 1.5 * HEAVY_GAUGE).abs() < 1e-12);
    assert_eq!((heavy.guide_passes, heavy.vertex_passes), (68, 68));
    assert_eq!(heavy.vertex_update, VertexUpdate::Edges);
    assert_eq!(at(0.08, 5.0).guide_passes, 180);
    // A clean gauge stays clean whatever the inflation.
    assert_eq!(at(0.5 * CLEAN_GAUGE, 3.0).iterations, 0);
}

#[test]
fn the_planned_guide_is_the_runs_own_with_extra_held_vertices_and_iterations() {
    // Light and heavy noise (fewer and more passes than the inflation's 10-pair guide), two
    // iterations, and every 7th vertex held besides the boundary.
    for (noise, iterations) in [(0.3, Some(2)), (1.5, Some(2)), (0.3, None)] {
        let mut mesh = sphere_without_cap(4, 0.6);
        add_noise(&mut mesh, noise, NoiseKind::Normal, 5);
        let topology = Topology::build(&mesh);
        let constraints = Constraints::new(&mesh, &topology);
        let held: Vec<bool> = (0..mesh.num_vertices())
            .map(|v| constraints.held()[v] || v % 7 == 0)
            .collect();
        let options = DenoiseOptions {
            iterations,
            ..DenoiseOptions::default()
        };
        let (planned, guide) = plan_with_guide(&mesh, &topology, &held, &options).unwrap();
        let run = |first_guide: Option<Vec<Vec3>>| {
            let mut m = mesh.clone();
            let mut energy = CotanWillmore::new(&m, &topology).unwrap();
            let run = DenoiseRun {
                topology: &topology,
                held: &held,
                plan: &planned,
                first_guide,
            };
            let report =
                denoise_with_guide(&mut m, run, &mut energy, None, &mut fair::flow::NoObserver)
                    .unwrap();
            (m, report.accepted_steps)
        };
        let (with_guide, accepted) = run(Some(guide));
        assert!(accepted >= 1, "±{noise} ē: nothing accepted");
        assert_eq!(
            with_guide,
            run(None).0,
            "±{noise} ē, {iterations:?} iterations"
        );
        assert_kept(&with_guide, &mesh, |v| held[v], "held");
    }
}

#[test]
fn noise_on_part_of_a_mesh_is_removed_there_and_the_rest_kept_bitwise() {
    // ±1 ē on the vertices with x > 0.2 (40 % of the sphere): the median gauge reads clean
    // (it left the mesh as it was), the two-ring medians find the noisy part.
    let clean = icosphere(4);
    let mut noisy = clean.clone();
    add_noise(&mut noisy, 1.0, NoiseKind::Normal, 13);
    let mut mesh = clean.clone();
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        if clean.positions[v].x > 0.2 {
            *p = noisy.positions[v];
        }
    }
    let input = mesh.clone();
    let (report, plan) = denoise_mesh(&mut mesh, &DenoiseOptions::default()).unwrap();
    assert!(
        plan.measured_gauge < CLEAN_GAUGE,
        "gauge {}",
        plan.measured_gauge
    );
    assert!(plan.local_weights.is_some(), "the noisy part not found");
    let fraction = plan.noisy_fraction;
    assert!((0.25..0.5).contains(&fraction), "noisy fraction {fraction}");
    assert!(plan.noise_gauge > LIGHT_GAUGE && plan.guide_passes > 10);
    assert_eq!(report.accepted_steps, 1);
    let radial_error = |m: &TriMesh, part: &dyn Fn(usize) -> bool| {
        let e: Vec<f64> = (0..m.num_vertices())
            .filter(|&v| part(v))
            .map(|v| m.positions[v].norm() - 1.0)
            .collect();
        (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
    };
    let noisy_part = |v: usize| clean.positions[v].x > 0.2;
    let (before, after) = (
        radial_error(&input, &noisy_part),
        radial_error(&mesh, &noisy_part),
    );
    assert!(after < 0.4 * before, "noisy part: {before} -> {after}");
    assert_kept(&mesh, &input, |v| clean.positions[v].x < -0.2, "clean");
}

/// The vertices `which` of `after` are bitwise where they are in `before`.
fn assert_kept(after: &TriMesh, before: &TriMesh, which: impl Fn(usize) -> bool, what: &str) {
    for v in (0..before.num_vertices()).filter(|&v| which(v)) {
        assert_eq!(
            after.positions[v], before.positions[v],
            "{what} vertex {v} moved"
        );
    }
}

#[test]
fn local_noise_needs_a_noisy_part_and_weighs_it_fully() {
    let sphere = icosphere(3);
    let topology = Topology::build(&sphere);
    let n = sphere.num_vertices();
    let at = |s: f64| vec![Some(s); n];
    // The whole mesh reading clean (gauge 0), as a mesh noisy in part does.
    let part = |estimates: &[Option<f64>]| local_noise(estimates, &topology.vertex_neighbours, 0.0);
    assert_eq!(part(&vec![None; n]), None);
    assert_eq!(part(&at(0.5 * CLEAN_GAUGE)), None);
    let all = part(&at(0.2)).unwrap();
    assert_eq!((all.gauge, all.fraction), (0.2, 1.0));
    assert!(all.weights.iter().all(|&w| w == 1.0));
    // One noisy vertex in a clean two-ring is outvoted.
    let mut one = at(0.01);
    one[0] = Some(1.0);
    assert_eq!(part(&one), None);
    // Noise all over (the whole mesh's gauge near the part's) is the global schedule's.
    assert_eq!(
        local_noise(&at(0.2), &topology.vertex_neighbours, 0.2),
        None
    );
}

#[test]
fn a_given_gauge_is_followed_without_the_inflation() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 3.0, NoiseKind::Normal, 9);
    let topology = Topology::build(&mesh);
    let given = DenoiseOptions {
        noise: Some(LIGHT_GAUGE),
        ..DenoiseOptions::default()
    };
    let p = plan(&mesh, &topology, &given).unwrap();
    assert_eq!(
        (p.noise_gauge, p.inflation_noise, p.guide_passes),
        (LIGHT_GAUGE, 0.0, 10)
    );
}

#[test]
fn a_clean_mesh_is_left_bitwise_unchanged() {
    let mut sphere = icosphere(4);
    let before = sphere.clone();
    let (report, plan) = denoise_mesh(&mut sphere, &DenoiseOptions::default()).unwrap();
    assert_eq!(plan.iterations, 0);
    assert_eq!(report.steps, 0);
    assert_eq!(sphere, before);
}

#[test]
fn noisy_open_mesh_is_denoised_with_falling_energy_and_its_boundary_held() {
    let mut mesh = sphere_without_cap(4, 0.6);
    add_noise(&mut mesh, 0.5, NoiseKind::Normal, 5);
    let noisy = mesh.clone();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let plan = plan(&mesh, &topology, &DenoiseOptions::default()).unwrap();
    assert!(
        plan.iterations > 0,
        "noise not seen: gauge {}",
        plan.noise_gauge
    );
    let mut recorder = Recorder::new();
    let report = denoise(
        &mut mesh,
        &topology,
        constraints.held(),
        &mut energy,
        &plan,
        None,
        &mut recorder,
    )
    .unwrap();
    assert!(report.accepted_steps > 0);
    assert!(report.final_energy < report.initial_energy);
    let rows = &recorder.records;
    assert_eq!(rows.len(), report.steps + 1);
    for w in rows.windows(2) {
        assert_eq!(w[1].kind, StepKind::Denoise);
        if w[1].accepted {
            assert!(w[1].energy < w[0].energy);
        }
    }
    for v in 0..mesh.num_vertices() {
        if constraints.held()[v] {
            assert_eq!(
                mesh.positions[v], noisy.positions[v],
                "held vertex {v} moved"
            );
        }
    }
    // Closer to the unit sphere than the noisy input.
    let off = |m: &TriMesh| {
        m.positions
            .iter()
            .map(|p| (p.norm() - 1.0).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    assert!(
        off(&mesh) < 0.5 * off(&noisy),
        "{} → {}",
        off(&noisy),
        off(&mesh)
    );
    assert!(flow_common::min_angle_deg(&mesh) > 5.0);
}

#[test]
fn a_mesh_with_a_non_manifold_edge_is_denoised_and_the_edge_held() {
    let (clean, [a, b]) = flow_common::spheres_sharing_an_edge(&icosphere(3));
    let topology = Topology::build(&clean);
    assert_eq!(topology.non_manifold_edges.len(), 1);
    assert_eq!(
        topology.non_manifold_edge_vertices(),
        vec![a.min(b), a.max(b)]
    );
    assert!(topology.require_manifold_edges("fairing").is_err());
    assert!(topology.require_consistent_orientation("denoising").is_ok());
    let held = Constraints::new(&clean, &topology);
    assert!(held.held()[a] && held.held()[b]);
    let mut mesh = clean.clone();
    add_noise(&mut mesh, 0.5, NoiseKind::Normal, 11);
    let noisy = mesh.clone();
    let (report, plan) = denoise_mesh(&mut mesh, &DenoiseOptions::default()).unwrap();
    assert!(plan.iterations > 0 && report.accepted_steps > 0);
    for v in [a, b] {
        assert_eq!(mesh.positions[v], noisy.positions[v], "vertex {v} moved");
    }
    // Closer to the clean spheres than the noisy input.
    let off = |m: &TriMesh| {
        (0..m.num_vertices())
            .filter(|&v| v != a && v != b)
            .map(|v| (clean.positions[v] - m.positions[v]).norm_squared())
            .sum::<f64>()
            .sqrt()
    };
    assert!(
        off(&mesh) < 0.5 * off(&noisy),
        "{} → {}",
        off(&noisy),
        off(&mesh)
    );
}

#[test]
fn no_vertex_moves_farther_than_the_plans_bound() {
    // A unit icosphere with one vertex drawn out 30 mean edge lengths into a spike, whose
    // faces are levers for the vertex update; then noise of ±0.5 ē.
    let mut clean = icosphere(4);
    let edge = mean_edge_length(&clean, &Topology::build(&clean));
    clean.positions[0] *= 1.0 + 30.0 * edge;
    let mut mesh = clean.clone();
    add_noise(&mut mesh, 0.5, NoiseKind::Normal, 3);
    let noisy = mesh.clone();
    let (report, plan) = denoise_mesh(&mut mesh, &DenoiseOptions::default()).unwrap();
    assert!(report.accepted_steps > 0);
    let bound = plan.move_bound * plan.mean_edge_length;
    assert!(
        plan.move_bound > 1.0 && plan.move_bound < 4.0,
        "bound {} ē at gauge {} and inflation {}",
        plan.move_bound,
        plan.noise_gauge,
        plan.inflation_noise
    );
    let moves: Vec<f64> = (0..mesh.num_vertices())
        .map(|v| (mesh.positions[v] - noisy.positions[v]).norm())
        .collect();
    let longest = moves.iter().copied().fold(0.0, f64::max);
    assert!(longest <= bound * (1.0 + 1e-12), "{longest} > {bound}");
    // The spike's tip is what the bound stops (it would slide ~26 ē down its spike).
    assert!(moves[0] > 0.99 * bound, "tip moved {} of {bound}", moves[0]);
    // Away from the spike the noise is removed as before.
    let off = |m: &TriMesh| {
        (1..m.num_vertices())
            .map(|v| (m.positions[v].norm() - 1.0).powi(2))
            .sum::<f64>()
    };
    assert!(
        off(&mesh) < 0.25 * off(&noisy),
        "{} → {}",
        off(&noisy),
        off(&mesh)
    );
}
