//! `FlowOptions::normal_only`: every free vertex moves along its area-weighted normal (taken
//! at the start of each step), and the flow still descends.

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, FlowOptions, ImplicitFlow, Recorder};
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::TriMesh;

#[test]
fn normal_only_steps_move_each_vertex_along_its_normal_and_descend() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.02, NoiseKind::Radial, 4);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let edge = fair::mesh::measures::mean_edge_length(&mesh, &topology);
    let mut options = FlowOptions::for_scale(edge, 1.0);
    options.normal_only = true;
    options.rel_tol = 0.0;
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();

    // One step at a time: the displacement of every vertex is parallel to its normal at
    // the start of the step.
    let mut x = mesh.positions.clone();
    let mut energies = vec![energy.value(&x)];
    for _ in 0..5 {
        let start = TriMesh::new(x.clone(), mesh.faces.clone());
        let normals = start.vertex_normals();
        options.max_steps = 1;
        let mut recorder = Recorder::new();
        let report = flow
            .run(&mut x, &mut energy, &options, None, &mut recorder)
            .unwrap();
        assert_eq!(report.steps, 1);
        let mut moved = 0;
        for (v, (p, q)) in start.positions.iter().zip(&x).enumerate() {
            let d = q - p;
            let tangential = (d - normals[v] * normals[v].dot(&d)).norm();
            assert!(
                tangential <= 1e-12 * (1.0 + d.norm()),
                "vertex {v}: tangential motion {tangential:e} of {:e}",
                d.norm()
            );
            moved += usize::from(d.norm() > 0.0);
        }
        if report.accepted_steps == 1 {
            assert!(
                moved > mesh.num_vertices() / 2,
                "only {moved} vertices moved"
            );
        }
        energies.push(energy.value(&x));
    }
    assert!(
        energies.windows(2).all(|w| w[1] <= w[0]),
        "energy went up: {energies:?}"
    );
    assert!(energies[5] < 0.5 * energies[0], "{energies:?}");

    // Without the option the first step has a tangential part.
    options.normal_only = false;
    let mut y = mesh.positions.clone();
    flow.run(&mut y, &mut energy, &options, None, &mut Recorder::new())
        .unwrap();
    let normals = mesh.vertex_normals();
    let tangential: f64 = mesh
        .positions
        .iter()
        .zip(&y)
        .enumerate()
        .map(|(v, (p, q))| {
            let d = q - p;
            (d - normals[v] * normals[v].dot(&d)).norm()
        })
        .fold(0.0, f64::max);
    assert!(tangential > 1e-6 * edge, "{tangential:e}");
}
