//! Per-step cost of the implicit Willmore flow against one classical implicit
//! bi-Laplacian fairing step (`M + τ S M⁻¹ S`, same faer solver), on noisy icospheres of
//! about 10k, 40k and 160k vertices.
//!
//!     cargo run --release --example flow_bench [-- --quick] [-- --parallel]
//!         [-- --levels 8 --steps 2]
//!
//! A flow step = W_cot and its gradient (one evaluation per line-search trial), recomputing
//! S and M and filling `M + τB`, a numeric Cholesky factorisation, and a solve for three
//! right-hand sides. The classical step = computing S, M and `S M⁻¹ S x` and filling the
//! matrix, a numeric factorisation, and a solve. The symbolic analysis is shared and done
//! once. Each phase is timed per step and the minimum over 4–6 steps is printed (robust
//! against other load on the machine). `--quick` stops at 40k vertices; `--parallel` lets
//! faer use rayon; `--levels 8` (655k vertices) and `--steps N` choose the icosphere levels
//! and the number of steps (the "classical: numeric" column is then the refactorisation to
//! set beside CHOLMOD's, `scale_bench`'s "CHOLMOD refactor").

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, FlowOptions, ImplicitFlow, NoObserver, PhaseTimings};
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::Vec3;
use std::time::Instant;

fn main() -> fair::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let parallel = args.iter().any(|a| a == "--parallel");
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let levels: Vec<u32> = match value("--levels") {
        Some(list) => list
            .split(',')
            .map(|l| l.parse().expect("--levels 7,8"))
            .collect(),
        None if quick => vec![5, 6],
        None => vec![5, 6, 7],
    };
    let steps_override: Option<usize> = value("--steps").map(|s| s.parse().expect("--steps N"));
    println!(
        "faer {} factorisation, {} rayon threads for the rest",
        if parallel { "parallel" } else { "sequential" },
        rayon::current_num_threads()
    );
    println!();
    println!("| vertices | nnz(A) upper | nnz(L) | symbolic (once) | flow: E+∇E | flow: assembly | flow: numeric | flow: solve | flow step | classical: assembly | classical: numeric | classical: solve | classical step | flow / classical |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for &level in &levels {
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
        let steps = steps_override.unwrap_or(if level >= 7 { 4 } else { 6 });

        // Flow steps at a fixed, moderate τ (growth 1, no linear step), one step per run so
        // each phase can be timed per step; the minimum over the steps is reported (robust
        // against other load on the machine).
        let mut options = FlowOptions::for_scale(edge, 1.0);
        options.tau0 = 4.0 * edge.powi(4);
        options.tau_growth = 1.0;
        options.max_steps = 1;
        options.rel_tol = 0.0;
        let mut x = mesh.positions.clone();
        let (e0, mut e1, mut rejected) = (energy.value(&x), 0.0, 0);
        let mut best = [f64::INFINITY; 4];
        let mut out = vec![Vec3::zeros(); n];
        let tau = 2.0 * options.tau0; // (M + τ S M⁻¹ S) = (M + 2τ·½ S M⁻¹ S)
        let mut classical_best = [f64::INFINITY; 3];
        // Flow and classical steps alternate, so both see the same machine load.
        for _ in 0..steps {
            let report = flow.run(&mut x, &mut energy, &options, None, &mut NoObserver)?;
            let t = report.timings;
            for (b, v) in best.iter_mut().zip([
                t.energy_and_gradient,
                t.assembly,
                t.numeric_factorization,
                t.solve,
            ]) {
                *b = b.min(v);
            }
            e1 = report.final_energy;
            rejected += report.rejected_steps;

            // One classical linear step on the same solver.
            let before: PhaseTimings = flow.timings();
            flow.linear_step(&mesh.positions, tau, &mut out)?;
            let after = flow.timings();
            for (b, v) in classical_best.iter_mut().zip([
                after.assembly - before.assembly,
                after.numeric_factorization - before.numeric_factorization,
                after.solve - before.solve,
            ]) {
                *b = b.min(v);
            }
        }
        let flow_step: f64 = best.iter().sum();
        let [ca, cn, cs] = classical_best;
        let classical = ca + cn + cs;
        println!(
            "| {n} | {} | {} | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.2}× |",
            flow.matrix_nnz(),
            flow.factor_nnz(),
            symbolic,
            best[0],
            best[1],
            best[2],
            best[3],
            flow_step,
            ca,
            cn,
            cs,
            classical,
            flow_step / classical
        );
        eprintln!(
            "  ({n} vertices: setup incl. symbolic {setup:.3} s; {steps} flow steps, {rejected} rejected, energy {e0:.4} -> {e1:.4})"
        );
    }
    Ok(())
}
