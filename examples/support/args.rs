//! Command-line flags shared by the hole benchmarks.

use fair::holes::FillOptions;

/// The value after `flag` on the command line, parsed.
pub fn flag_value<T: std::str::FromStr>(flag: &str) -> Option<T> {
    let args: Vec<String> = std::env::args().collect();
    let i = args.iter().position(|a| a == flag)?;
    args.get(i + 1)?.parse().ok()
}

/// Whether `flag` is on the command line.
pub fn has_flag(flag: &str) -> bool {
    std::env::args().any(|a| a == flag)
}

/// `--no-delaunay` (`TriangulationOptions::delaunay_search_space` off),
/// `--delaunay-max K` (`delaunay_max_vertices`), `--flattening T`
/// (`FillOptions::operator_flattening`) and `--graded-remesh N`
/// (`RefineOptions::graded_remesh_iterations`).
pub fn apply_triangulation_flags(options: &mut FillOptions) {
    if has_flag("--no-delaunay") {
        options.triangulation.delaunay_search_space = false;
    }
    if let Some(k) = flag_value("--delaunay-max") {
        options.triangulation.delaunay_max_vertices = k;
    }
    if let Some(t) = flag_value("--flattening") {
        options.operator_flattening = t;
    }
    if let Some(n) = flag_value("--graded-remesh") {
        options.refine_options.graded_remesh_iterations = n;
    }
}
