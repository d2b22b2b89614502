//! The same input gives the same output bits on any number of threads: the denoiser (the
//! command's default), the flows (default
//! W_cot with the W_h monitor, and `mixed`) and the hole filling use only reductions with a
//! fixed order (`fair::util::par_sum`, per-row sums) and faer's sequential factorisation.

use fair::energy::willmore::WillmoreOptions;
use fair::flow::consistent_energy::{flow_energy, mixed_hat_options, FlowEnergyKind};
use fair::flow::{fair, ConsistentMonitor, Constraints, FairingOptions, NoObserver};
use fair::holes::{fill_holes, FillOptions};
use fair::mesh::Topology;
use fair::operators::laplacian::LaplacianKind;
use fair::scenes::{add_noise, icosphere, remove_caps, NoiseKind};
use fair::TriMesh;

fn on_threads<T: Send>(threads: usize, work: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(work)
}

fn faired(mesh: &TriMesh, kind: FlowEnergyKind) -> (Vec<u64>, u64) {
    let mut mesh = mesh.clone();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let mut energy = flow_energy(
        &mesh,
        &topology,
        kind,
        &mixed_hat_options(LaplacianKind::Hp),
    )
    .unwrap();
    let mut monitor =
        ConsistentMonitor::new(&mesh, WillmoreOptions::new(LaplacianKind::Hp)).unwrap();
    let (report, _) = fair(
        &mut mesh,
        &topology,
        &constraints,
        energy.as_mut(),
        &FairingOptions::default(),
        Some(&mut monitor),
        &mut NoObserver,
    )
    .unwrap();
    assert!(report.accepted_steps >= 2);
    let bits = mesh
        .positions
        .iter()
        .flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
        .collect();
    (bits, report.final_willmore_energy.unwrap().to_bits())
}

#[test]
fn fairing_is_bitwise_the_same_on_one_two_and_four_threads() {
    let mut mesh = icosphere(4);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 5);
    for kind in [FlowEnergyKind::Cotan, FlowEnergyKind::Mixed] {
        let one = on_threads(1, || faired(&mesh, kind));
        for threads in [2, 4] {
            let many = on_threads(threads, || faired(&mesh, kind));
            assert!(one == many, "{} on {threads} threads", kind.name());
        }
    }
}

#[test]
fn hole_filling_is_bitwise_the_same_on_one_and_four_threads() {
    let mut mesh = icosphere(4);
    assert_eq!(remove_caps(&mut mesh, 6, 0.3, 2), 6);
    let fill = |threads| {
        on_threads(threads, || {
            let mut m = mesh.clone();
            let report = fill_holes(&mut m, &FillOptions::default()).unwrap();
            assert_eq!(report.holes_filled, 6);
            m
        })
    };
    let (one, four) = (fill(1), fill(4));
    assert_eq!(one.faces, four.faces);
    let bits = |m: &TriMesh| -> Vec<u64> {
        m.positions
            .iter()
            .flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
            .collect()
    };
    assert!(bits(&one) == bits(&four));
}

/// The command's default (the denoiser) and a bounded flow (iterative step solves), through
/// the pipeline the command and the Python package share.
#[test]
fn default_command_and_bounded_flow_are_bitwise_the_same_on_one_two_and_four_threads() {
    use fair::pipeline::{fair_mesh, FairSettings};
    let mut mesh = icosphere(4);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 6);
    let bounded = FairSettings {
        smoothing_length: Some(1.5),
        ..FairSettings::default()
    };
    for settings in [FairSettings::default(), bounded] {
        let run = |threads| {
            on_threads(threads, || {
                let (done, _) = fair_mesh(mesh.clone(), &settings, None, None).unwrap();
                assert!(done.report.accepted_steps >= 1);
                let w = done.report.final_willmore_energy.unwrap().to_bits();
                let bits: Vec<u64> = done
                    .mesh
                    .positions
                    .iter()
                    .flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                    .collect();
                (bits, w, done.report.linear_solver)
            })
        };
        let one = run(1);
        for threads in [2, 4] {
            assert!(one == run(threads), "{settings:?} on {threads} threads");
        }
    }
}
