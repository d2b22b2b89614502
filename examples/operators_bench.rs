//! Benchmark of the operators on icospheres (issue 3): r = h^{1/3}·ℓ^{2/3} with ℓ = the object
//! size √(area/4π) (= 1 here), the default rule.
//!
//! ```text
//! cargo run --release --example operators_bench                    # levels 5–8 (10k–655k)
//! cargo run --release --example operators_bench -- --max-level 7
//! cargo run --release --example operators_bench -- --simd 6        # vector loops alone
//! ```
//!
//! Columns: mean neighbours per hat; candidates visited per row by the grid; cotan assembly
//! (S and boundary flags); the spatial index (grid build and boundary contacts); one
//! matrix-free application of Φ to a per-vertex vector field (normalisers known); 𝐇 and W_h
//! from scratch (everything: S, masses, h, index, the fused Φ pass, normals, energy); for
//! the smaller meshes also building Φ as a stored CSR matrix and one product with it.
//! Best of several runs, wall clock, all threads of the machine.

use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::operators::grid::{HatKernel, SimdLevel};
use fair::operators::laplacian::stiffness_times;
use fair::operators::{
    cotan_stiffness_with_boundary, lumped_mass, HatOperator, LaplacianKind, RadiusRule,
};
use fair::scenes::icosphere;
use std::time::Instant;

fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.expect("at least one run"))
}

/// Mean number of grid slots visited per row (candidates for the kernel).
fn candidates(h: &HatOperator) -> f64 {
    let g = h.grid();
    let mut total = 0usize;
    for s in 0..g.len() {
        g.for_each_run(g.position(s), h.radius(), |a, b| total += b - a);
    }
    total as f64 / g.len().max(1) as f64
}

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
}

/// The vector loops alone, one thread, on one icosphere level.
fn simd(level: u32) {
    let mesh = icosphere(level);
    let n = mesh.num_vertices();
    let r = RadiusRule::default().radius(&mesh);
    let hats = HatOperator::new(
        &mesh.positions,
        &lumped_mass(&mesh),
        &vec![false; n],
        &vec![true; n],
        r,
    )
    .expect("hats");
    let g = hats.grid();
    let cols: Vec<Vec<f64>> = (0..8)
        .map(|k| (0..g.len()).map(|s| ((s * (k + 1)) % 17) as f64).collect())
        .collect();
    let kernel = HatKernel::new(r);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    println!("| loop | columns | ms (1 thread) | ns per candidate |");
    println!("|---|---|---|---|");
    let cand = candidates(&hats) * n as f64;
    for level in [SimdLevel::Portable, SimdLevel::Avx2] {
        let c1: [&[f64]; 1] = [&cols[0]];
        let c4: [&[f64]; 4] = std::array::from_fn(|k| &cols[k][..]);
        let c8: [&[f64]; 8] = std::array::from_fn(|k| &cols[k][..]);
        let t1 = pool.install(|| best(5, || g.kernel_sums_all_at(level, &kernel, &c1)).0);
        let t4 = pool.install(|| best(5, || g.kernel_sums_all_at(level, &kernel, &c4)).0);
        let t8 = pool.install(|| best(5, || g.kernel_sums_all_at(level, &kernel, &c8)).0);
        for (cols, t) in [(1, t1), (4, t4), (8, t8)] {
            println!(
                "| {level:?} | {cols} | {:.1} | {:.2} |",
                t * 1e3,
                t * 1e9 / cand
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(level) = arg::<u32>(&args, "--simd") {
        simd(level);
        return;
    }
    let max_level: u32 = arg(&args, "--max-level").unwrap_or(8);
    println!(
        "threads: {}, vector loop: {:?}",
        rayon::current_num_threads(),
        SimdLevel::detect()
    );
    println!();
    println!("| vertices | h | r | neighbours/hat | candidates/row | cotan S | index | apply Φ | 𝐇 and W_h | W_h/4π | Φ as CSR: build | CSR Φu |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for level in 5..=max_level {
        let mesh = icosphere(level);
        let n = mesh.num_vertices();
        let reps = if level >= 8 { 2 } else { 4 };
        let (t_cot, (s, boundary)) = best(reps, || cotan_stiffness_with_boundary(&mesh));
        let mass = lumped_mass(&mesh);
        let referenced = mesh.referenced_vertices();
        let r = RadiusRule::default().radius(&mesh);
        let h = RadiusRule::default().mesh_size(&mesh);
        let (t_index, hats) = best(reps, || {
            HatOperator::new(&mesh.positions, &mass, &boundary, &referenced, r).expect("hats")
        });
        let y = stiffness_times(&s.matrix, &mesh.positions);
        let nb = hats.normalisers().mean_neighbours();
        let cand = candidates(&hats);
        let (t_apply, _) = best(reps, || hats.apply(&y));
        let opts = WillmoreOptions::new(LaplacianKind::Hp);
        let (t_total, w) = best(reps, || willmore_energy(&mesh, &opts).expect("energy"));
        let (csr_build, csr_apply) = if level <= 6 {
            let (tb, phi) = best(2, || hats.to_csr());
            let (ta, _) = best(reps, || phi.mul_vec3(&y));
            (format!("{:.1} ms", tb * 1e3), format!("{:.1} ms", ta * 1e3))
        } else {
            ("—".into(), "—".into())
        };
        println!(
            "| {n} | {h:.5} | {r:.4} | {nb:.0} | {cand:.0} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.6} | {csr_build} | {csr_apply} |",
            t_cot * 1e3,
            t_index * 1e3,
            t_apply * 1e3,
            t_total * 1e3,
            w.energy / (4.0 * std::f64::consts::PI),
        );
    }
}
