//! Benchmark of the operators on icospheres (issue 3): index build, Φ application,
//! 𝐇 and W_h, cotan assembly.
//!
//! `cargo run --release --example operators_bench [-- --max-level L]`
use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::mesh::measures::mesh_size;
use fair::operators::laplacian::stiffness_times;
use fair::operators::{
    boundary_vertices, cotan_stiffness, lumped_mass, HatOperator, LaplacianKind, RadiusRule,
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
    (best, out.unwrap())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let max_level: u32 = args
        .iter()
        .position(|a| a == "--max-level")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    if let Some(i) = args.iter().position(|a| a == "--energy-only") {
        let level: u32 = args[i + 1].parse().unwrap();
        let mesh = icosphere(level);
        let opts = WillmoreOptions::new(LaplacianKind::Hp);
        let (t, w) = best(5, || willmore_energy(&mesh, &opts).unwrap());
        println!(
            "energy-only level {level}: {:.1} ms W={}",
            t * 1e3,
            w.energy
        );
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--simd-compare") {
        use fair::operators::grid::{HatKernel, SimdLevel};
        let level: u32 = args[i + 1].parse().unwrap();
        let mesh = icosphere(level);
        let mass = lumped_mass(&mesh);
        let r = RadiusRule::default().radius(&mesh);
        let n = mesh.num_vertices();
        let hats =
            HatOperator::new(&mesh.positions, &mass, &vec![false; n], &vec![true; n], r).unwrap();
        let g = hats.grid();
        let cols: Vec<Vec<f64>> = (0..5)
            .map(|k| (0..g.len()).map(|s| (s * (k + 1)) as f64).collect())
            .collect();
        let c: [&[f64]; 5] = std::array::from_fn(|k| &cols[k][..]);
        let kernel = HatKernel::new(r);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        for lvl in [SimdLevel::Portable, SimdLevel::Avx2] {
            let (t, v) = pool.install(|| best(7, || g.kernel_sums_all_at(lvl, &kernel, &c)));
            println!(
                "{lvl:?}: {:.1} ms (1 thread), check {}",
                t * 1e3,
                v[17].0[2]
            );
        }
        return;
    }
    println!("| vertices | h | r | mean neighbours | cotan S | mass+h+boundary | index | apply Φ | 𝐇 = −ΦSX, W_h (total) | W_h |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for level in 5..=max_level {
        let mesh = icosphere(level);
        let n = mesh.num_vertices();
        let reps = if level >= 8 { 2 } else { 3 };
        let (t_cot, s) = best(reps, || cotan_stiffness(&mesh));
        let (t_misc, (mass, h, bnd, refd)) = best(reps, || {
            (
                lumped_mass(&mesh),
                mesh_size(&mesh),
                boundary_vertices(&mesh),
                mesh.referenced_vertices(),
            )
        });
        let r = RadiusRule::default().radius(&mesh);
        let (t_index, hats) = best(reps, || {
            HatOperator::new(&mesh.positions, &mass, &bnd, &refd, r).unwrap()
        });
        let y = stiffness_times(&s.matrix, &mesh.positions);
        let nb = hats.normalisers().mean_neighbours();
        eprintln!(
            "candidates per row {:.0}, cell {:?}",
            candidates(&hats),
            hats.grid().cell_size()
        );
        let (t_apply, _) = best(reps, || hats.apply(&y));
        let opts = WillmoreOptions::new(LaplacianKind::Hp);
        let (t_total, w) = best(reps, || willmore_energy(&mesh, &opts).unwrap());
        println!(
            "| {n} | {h:.5} | {r:.4} | {nb:.0} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.6} |",
            t_cot * 1e3, t_misc * 1e3, t_index * 1e3, t_apply * 1e3, t_total * 1e3, w.energy
        );
    }
}
#[allow(dead_code)]
pub fn candidates(h: &HatOperator) -> f64 {
    let g = h.grid();
    let mut total = 0usize;
    for s in 0..g.len() {
        g.for_each_run(g.position(s), h.radius(), |a, b| total += b - a);
    }
    total as f64 / g.len() as f64
}
