//! Benchmark of the hole fill's implicit continuation (`fair::holes::continuation`): the
//! time of one fit of the cubic radial basis function against one Bunch–Kaufman
//! factorisation of a dense symmetric matrix of the same size (faer's `lblt`, the solve the
//! fit used before its range-space Cholesky solve), and the time of one projection.
//!
//! ```text
//! cargo run --release --example continuation_bench
//! ```
//!
//! The samples are an irregular band of a torus (no quadric through it) with an offset
//! point at every third sample, as around a hole. Columns: the fit's unknowns (samples and
//! offset points), the fit's time, the factorisation's, their ratio, and the mean time of
//! a projection of a point near the band. Best of several runs, one thread.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt;
use faer::{Mat, Par};
use fair::holes::continuation::ImplicitSurface;
use fair::Vec3;
use timing::best_of;

#[path = "support/timing.rs"]
mod timing;

/// `count` points of an irregular band of the torus of radii 1 and 0.35, with their
/// normals at every third point.
fn torus_band(count: usize) -> (Vec<Vec3>, Vec<Option<Vec3>>) {
    let mut points = Vec::with_capacity(count);
    let mut normals = Vec::with_capacity(count);
    let per_turn = (count as f64).sqrt().ceil() as usize;
    for i in 0..count {
        let u = 1.5 * (i / per_turn) as f64 / per_turn as f64 + 0.003 * ((7 * i) % 5) as f64;
        let v = std::f64::consts::TAU * (i % per_turn) as f64 / per_turn as f64;
        let normal = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
        points.push(Vec3::new(u.cos(), u.sin(), 0.0) + 0.35 * normal);
        normals.push((i % 3 == 0).then_some(normal));
    }
    (points, normals)
}

/// One Bunch–Kaufman factorisation of the dense symmetric `a`, in place on one thread.
fn bunch_kaufman(mut a: Mat<f64>) {
    let n = a.nrows();
    let par = Par::Seq;
    let mut subdiagonal = Diag::<f64>::zeros(n);
    let (mut forward, mut inverse) = (vec![0usize; n], vec![0usize; n]);
    let mut memory = MemBuffer::new(lblt::factor::cholesky_in_place_scratch::<usize, f64>(
        n,
        par,
        Default::default(),
    ));
    lblt::factor::cholesky_in_place(
        a.as_mut(),
        subdiagonal.as_mut(),
        &mut forward,
        &mut inverse,
        par,
        MemStack::new(&mut memory),
        Default::default(),
    );
    std::hint::black_box(&a);
}

fn main() {
    println!(
        "| samples | unknowns | fit | Bunch–Kaufman of the same size | fit ÷ BK | projection |"
    );
    println!("|---|---|---|---|---|---|");
    for count in [60, 120, 240, 320, 480] {
        let (points, normals) = torus_band(count);
        let unknowns = count + normals.iter().flatten().count();
        let offset = 0.05;
        let fit = best_of(7, || {
            std::hint::black_box(ImplicitSurface::fit(&points, &normals, offset));
        });
        let kernel = Mat::<f64>::from_fn(unknowns, unknowns, |i, j| {
            let (p, q) = (points[i % count], points[j % count]);
            (p - q).norm().powi(3) + if i == j { 1e-3 } else { 0.0 }
        });
        let factor = best_of(7, || bunch_kaufman(kernel.clone()));
        let surface = ImplicitSurface::fit(&points, &normals, offset).expect("fit");
        let starts: Vec<Vec3> = points.iter().map(|p| p * 1.01).collect();
        let project = best_of(3, || {
            for s in &starts {
                std::hint::black_box(surface.project(s));
            }
        }) / starts.len() as f64;
        println!(
            "| {count} | {unknowns} | {:.3} ms | {:.3} ms | {:.2} | {:.2} µs |",
            fit * 1e3,
            factor * 1e3,
            fit / factor,
            project * 1e6
        );
    }
}
