//! Read-time benchmark of the mesh formats on a ~1M-triangle torus.
//!
//! Writes the mesh as binary PLY, OBJ, OFF, binary STL and GLB into a temporary folder,
//! reads each back three times through `fair::io::read_mesh` (parse and validation, as the
//! command line does) and prints the median time, the triangle rate, and the peak
//! resident memory of the process (`VmHWM`).
//!
//! ```text
//! cargo run --release --example io_bench [-- NU NV]
//! ```
//!
//! The default grid (1000 × 500) gives 500,000 vertices and 1,000,000 triangles.

use fair::io::{read_mesh, write_mesh};
use fair::scenes::{torus, TorusParams};
use std::time::Instant;

/// A `VmHWM:` or `VmRSS:` figure of this process in MiB, from /proc/self/status.
fn status_mib(key: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Reset the peak-RSS mark to the current RSS (Linux: write 5 to /proc/self/clear_refs).
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn mib(x: Option<f64>) -> String {
    x.map_or("-".into(), |m| format!("{m:.0}"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let (nu, nv) = match args[..] {
        [nu, nv] => (nu, nv),
        [] => (1000, 500),
        _ => return Err("usage: io_bench [NU NV]".into()),
    };
    let mesh = torus(&TorusParams {
        nu,
        nv,
        jitter: 0.25,
        seed: 3,
        ..Default::default()
    });
    println!(
        "torus {nu} x {nv}: {} vertices, {} triangles",
        mesh.num_vertices(),
        mesh.num_faces()
    );
    let dir = tempfile::tempdir()?;
    let baseline = status_mib("VmRSS:");
    let mut overall_peak = status_mib("VmHWM:");
    println!(
        "resident before reading (the generated mesh): {} MiB",
        mib(baseline)
    );
    println!(
        "\n| format | file size | write s | read s (median of 3) | triangles/s | of which parse s | validate s | peak RSS while reading |\n\
         |---|---|---|---|---|---|---|---|"
    );
    for ext in ["ply", "obj", "off", "stl", "glb"] {
        let path = dir.path().join(format!("bench.{ext}"));
        let t = Instant::now();
        write_mesh(&path, &mesh)?;
        let write_s = t.elapsed().as_secs_f64();
        let size = std::fs::metadata(&path)?.len();
        let reset = reset_peak_rss();
        let mut times = Vec::new();
        for _ in 0..3 {
            let t = Instant::now();
            let read = read_mesh(&path)?;
            times.push(t.elapsed().as_secs_f64());
            assert_eq!(read.mesh.num_faces(), mesh.num_faces());
        }
        times.sort_by(f64::total_cmp);
        let median = times[1];
        // The format's parser alone, on bytes already in memory (no file read, no validation).
        let bytes = std::fs::read(&path)?;
        let source = path.display().to_string();
        let mut parse = Vec::new();
        let mut validate = Vec::new();
        for _ in 0..3 {
            let t = Instant::now();
            let parsed = match ext {
                "ply" => fair::io::ply::read(&bytes, &source),
                "obj" => fair::io::obj::read(&bytes, &source),
                "off" => fair::io::off::read(&bytes, &source),
                "stl" => fair::io::stl::read(&bytes, &source),
                _ => fair::io::gltf::read(&bytes, &source, dir.path()),
            }?;
            parse.push(t.elapsed().as_secs_f64());
            assert_eq!(parsed.num_faces(), mesh.num_faces());
            let t = Instant::now();
            fair::mesh::validate::validate(&parsed, &source)?;
            validate.push(t.elapsed().as_secs_f64());
        }
        drop(bytes);
        parse.sort_by(f64::total_cmp);
        validate.sort_by(f64::total_cmp);
        let peak = if reset { status_mib("VmHWM:") } else { None };
        if let Some(p) = peak.or_else(|| status_mib("VmHWM:")) {
            overall_peak = Some(overall_peak.map_or(p, |o| o.max(p)));
        }
        println!(
            "| {ext} | {:.1} MiB | {write_s:.3} | {median:.3} | {:.2e} | {:.3} | {:.3} | {} MiB |",
            size as f64 / (1024.0 * 1024.0),
            mesh.num_faces() as f64 / median,
            parse[1],
            validate[1],
            mib(peak)
        );
        std::fs::remove_file(&path)?;
    }
    println!(
        "\npeak RSS of the whole run (VmHWM, max over the resets): {} MiB",
        mib(overall_peak)
    );
    Ok(())
}
