//! Wall-clock timing shared by the benchmarks.

use std::time::Instant;

/// Best wall-clock seconds of `reps` runs of `f`.
pub fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}
