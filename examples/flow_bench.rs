//! Per-step cost of the implicit Willmore flow against one classical implicit
//! bi-Laplacian fairing step (`M + τ S M⁻¹ S`, same faer solver), on noisy icospheres of
//! about 10k, 40k and 160k vertices.
//!
//!     cargo run --release --example flow_bench [-- --quick] [-- --parallel]
//!
//! A flow step = W_cot and its gradient (one evaluation per line-search trial), recomputing
//! S and M and filling `M + τB`, a numeric Cholesky factorisation, and a solve for three
//! right-hand sides. The classical step = computing S, M and `S M⁻¹ S x` and filling the
//! matrix, a numeric factorisation, and a solve. The symbolic analysis is shared and done
//! once. `--quick` stops at 40k vertices; `--parallel` lets faer use rayon.

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, FlowOptions, ImplicitFlow, NoObserver, PhaseTimings};
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::Vec3;
use std::time::Instant;

fn per(t: f64, k: usize) -> f64 {
    t / k.max(1) as f64
}

fn main() -> fair::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let parallel = args.iter().any(|a| a == "--parallel");
    let levels: &[u32] = if quick { &[5, 6] } else { &[5, 6, 7] };
    println!(
        "faer {} factorisation, {} rayon threads for the rest",
        if parallel { "parallel" } else { "sequential" },
        rayon::current_num_threads()
    );
    println!();
    println!("| vertices | nnz(A) upper | nnz(L) | symbolic (once) | flow: E+∇E | flow: assembly | flow: numeric | flow: solve | flow step | classical: assembly | classical: numeric | classical: solve | classical step | flow / classical |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for &level in levels {
        let mut mesh = icosphere(level);
        add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
        let n = mesh.num_vertices();
        let topology = Topology::build(&mesh);
        let constraints = Constraints::new(&mesh, &topology);
        let edge = mean_edge_length(&mesh, &topology);
        let t = Instant::now();
        let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, parallel)?;
        let setup = t.elapsed().as_secs_f64();
        let symbolic = flow.timings().symbolic_factorization;
        let mut energy = CotanWillmore::new(&mesh, &topology)?;
        let steps = if level >= 7 { 3 } else { 5 };

        // Flow steps at a fixed, moderate τ (growth 1, no linear step).
        let mut options = FlowOptions::for_scale(edge, 1.0);
        options.tau0 = 4.0 * edge.powi(4);
        options.tau_growth = 1.0;
        options.max_steps = steps;
        options.rel_tol = 0.0;
        let mut x = mesh.positions.clone();
        let report = flow.run(&mut x, &mut energy, &options, None, &mut NoObserver)?;
        let k = report.steps;
        let ft = report.timings;
        let flow_step = per(
            ft.energy_and_gradient + ft.assembly + ft.numeric_factorization + ft.solve,
            k,
        );

        // Classical linear steps on the same solver.
        let before: PhaseTimings = flow.timings();
        let mut out = vec![Vec3::zeros(); n];
        let tau = 2.0 * options.tau0; // (M + τ S M⁻¹ S) = (M + 2τ·½ S M⁻¹ S)
        for _ in 0..steps {
            flow.linear_step(&mesh.positions, tau, &mut out)?;
        }
        let after = flow.timings();
        let ca = per(after.assembly - before.assembly, steps);
        let cn = per(
            after.numeric_factorization - before.numeric_factorization,
            steps,
        );
        let cs = per(after.solve - before.solve, steps);
        let classical = ca + cn + cs;
        println!(
            "| {n} | {} | {} | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.2}× |",
            flow.matrix_nnz(),
            flow.factor_nnz(),
            symbolic,
            per(ft.energy_and_gradient, k),
            per(ft.assembly, k),
            per(ft.numeric_factorization, k),
            per(ft.solve, k),
            flow_step,
            ca,
            cn,
            cs,
            classical,
            flow_step / classical
        );
        eprintln!(
            "  ({n} vertices: setup incl. symbolic {setup:.3} s; {k} flow steps, {} rejected, energy {:.4} -> {:.4})",
            report.rejected_steps, report.initial_energy, report.final_energy
        );
    }
    Ok(())
}
