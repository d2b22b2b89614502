//! The monitor's hat pass, old loop against new in one run (issue 12, target 3).
//!
//! ```text
//! cargo run --release --example hat_pass_bench                   # levels 6–8 (41k–655k)
//! cargo run --release --example hat_pass_bench -- --levels 7,8 --reps 5
//! ```
//!
//! Mesh: the noisy icosphere of `fair scene icosphere --level L --noise 0.01 --noise-kind
//! radial --seed 1`; radius: the default rule (α = ½). Columns: the monitor's four, `S X`
//! and the lumped masses, in slot order. For each level the per-centre AVX2 loop
//! ([`PointGrid::kernel_sums_all_per_centre`], the pass before this change) and the blocked
//! one ([`PointGrid::kernel_sums_all`]) run alternately on the same grid, all threads; the
//! table gives the median and best of the runs, the ratio of the medians, and checks that
//! both give the same neighbour counts and the same sums to 1e-12. The last column times
//! the monitor itself (`ConsistentMonitor::new`, i.e. the evaluator and the input's W_h,
//! then one evaluation at moved positions) with this process's pass: run the example once
//! more with `FAIR_HAT_PASS=per-centre` for the old figures.

use fair::energy::willmore::WillmoreOptions;
use fair::flow::{ConsistentMonitor, MonitorEnergy};
use fair::operators::grid::{HatKernel, PointGrid};
use fair::operators::laplacian::stiffness_times;
use fair::operators::laplacian::LaplacianKind;
use fair::operators::{cotan_stiffness, lumped_mass, RadiusRule};
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::{TriMesh, Vec3};
use std::time::Instant;

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .cloned()
}

/// Median and minimum of `times` (seconds).
fn median_min(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[0])
}

/// Largest relative difference of the sums, and whether the counts agree.
fn compare(a: &[([f64; 4], u32)], b: &[([f64; 4], u32)]) -> (f64, bool) {
    let mut worst = 0.0f64;
    let mut counts = true;
    for (x, y) in a.iter().zip(b) {
        counts &= x.1 == y.1;
        for k in 0..4 {
            worst = worst.max((x.0[k] - y.0[k]).abs() / (1.0 + x.0[k].abs()));
        }
    }
    (worst, counts)
}

/// Seconds of the monitor's first evaluation (`ConsistentMonitor::new`: the evaluator and
/// W_h of the input) and of a second one on moved positions, with the pass `FAIR_HAT_PASS`
/// selects (this process's: the blocked one unless the variable says otherwise).
fn monitor_seconds(mesh: &TriMesh) -> (f64, f64) {
    let t = Instant::now();
    let mut monitor =
        ConsistentMonitor::new(mesh, WillmoreOptions::new(LaplacianKind::Hp)).expect("monitor");
    let first = t.elapsed().as_secs_f64();
    let moved: Vec<Vec3> = mesh.positions.iter().map(|p| p * 0.999).collect();
    let t = Instant::now();
    let w = monitor.value(&moved);
    assert!(w.is_finite());
    (first, t.elapsed().as_secs_f64())
}

fn level_row(level: u32, reps: usize) {
    let mut mesh = icosphere(level);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
    let n = mesh.num_vertices();
    let r = RadiusRule::default().radius(&mesh);
    let t = Instant::now();
    let grid = PointGrid::build(&mesh.positions, None, r).expect("grid");
    let t_grid = t.elapsed().as_secs_f64();
    let y = stiffness_times(&cotan_stiffness(&mesh).matrix, &mesh.positions);
    let mass = lumped_mass(&mesh);
    let cols: Vec<Vec<f64>> = (0..4)
        .map(|k| grid.to_slots(|v| if k < 3 { y[v][k] } else { mass[v] }))
        .collect();
    let cols: [&[f64]; 4] = std::array::from_fn(|k| &cols[k][..]);
    let kernel = HatKernel::new(r);
    let (mut old, mut new) = (Vec::new(), Vec::new());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let t = Instant::now();
        a = grid.kernel_sums_all_per_centre(&kernel, &cols);
        old.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        b = grid.kernel_sums_all(&kernel, &cols);
        new.push(t.elapsed().as_secs_f64());
    }
    let (worst, counts) = compare(&a, &b);
    assert!(counts, "neighbour counts differ");
    assert!(worst <= 1e-12, "sums differ by {worst:e}");
    let neighbours = b.iter().map(|s| s.1 as f64).sum::<f64>() / n as f64;
    let mut candidates = 0usize;
    for s in 0..grid.len() {
        grid.for_each_run(grid.position(s), r, |a, b| candidates += b - a);
    }
    let (first, second) = monitor_seconds(&mesh);
    let ((old_med, old_min), (new_med, new_min)) = (median_min(&mut old), median_min(&mut new));
    println!(
        "| {n} | {neighbours:.0} | {:.0} | {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2}× | {worst:.0e} | {:.0} / {:.0} |",
        candidates as f64 / n as f64,
        t_grid * 1e3,
        old_med * 1e3,
        old_min * 1e3,
        new_med * 1e3,
        new_min * 1e3,
        old_med / new_med,
        first * 1e3,
        second * 1e3,
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let levels: Vec<u32> = arg(&args, "--levels")
        .map(|s| s.split(',').filter_map(|l| l.parse().ok()).collect())
        .unwrap_or(vec![6, 7, 8]);
    let reps: usize = arg(&args, "--reps")
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    println!(
        "threads: {}, runs per loop: {reps}",
        rayon::current_num_threads()
    );
    println!();
    println!("| vertices | neighbours/hat | candidates/hat (per centre) | grid build ms | per-centre ms (median / best) | blocked ms (median / best) | speed-up | max rel. diff | monitor: first / second W_h ms |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for level in levels {
        level_row(level, reps);
    }
}
