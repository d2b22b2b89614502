//! A uniform grid over mesh vertices answering fixed-radius queries, and the kernel sums
//! over it that the hat and heat-kernel operators are made of.
//!
//! The points are stored sorted by cell (cells numbered with x fastest), positions as
//! separate x, y, z arrays. A query ball of radius r around p covers a box of cells; for
//! each (y, z) row of cells the cells along x are consecutive in that order, so a query is
//! a handful of contiguous slot ranges ("runs"), each summed by a branch-free loop that the
//! compiler vectorises. Rows whose (y, z) rectangle lies farther than r from p are skipped.
//!
//! Slot order (the sorted order) is also the order in which whole-mesh passes visit their
//! rows, so consecutive rows touch nearly the same memory.

use crate::{Error, Result, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Marks a vertex that is not in the grid (for example one no face uses).
pub const NOT_IN_GRID: usize = usize::MAX;

/// One flag per grid slot, set in parallel ([`PointGrid::reached_by_into`]); kept between
/// calls so that a flow does not allocate it at every evaluation.
#[derive(Debug, Default)]
pub struct SlotFlags(Vec<AtomicBool>);

impl SlotFlags {
    /// The flag of slot `s`.
    #[inline]
    pub fn get(&self, s: usize) -> bool {
        self.0[s].load(Ordering::Relaxed)
    }

    /// Number of flags.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when there is no flag.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `len` flags, all false (reusing the buffer).
    fn reset(&mut self, len: usize) {
        self.0.truncate(len);
        for h in &mut self.0 {
            *h.get_mut() = false;
        }
        self.0.resize_with(len, || AtomicBool::new(false));
    }
}

impl Clone for SlotFlags {
    fn clone(&self) -> Self {
        SlotFlags(
            self.0
                .iter()
                .map(|h| AtomicBool::new(h.load(Ordering::Relaxed)))
                .collect(),
        )
    }
}

/// A radial weight `w(d²)` with bounded support: the kernel of a fixed-radius operator.
pub trait RadialKernel: Sync {
    /// The weight at squared distance `d2`; must be 0 for `d2 ≥ cutoff²` and finite.
    fn weight(&self, d2: f64) -> f64;
    /// The support radius: weights vanish at and beyond it.
    fn cutoff(&self) -> f64;
    /// `Some(1/r)` when this is the hat `max(0, 1 − d/r)`, which has a hand-vectorised
    /// AVX2 loop; `None` (the default) for kernels summed by the portable loop.
    fn hat_inverse_radius(&self) -> Option<f64> {
        None
    }
}

/// The extrinsic hat `max(0, 1 − d/r)`.
#[derive(Clone, Copy, Debug)]
pub struct HatKernel {
    /// The radius r.
    pub radius: f64,
    inv_radius: f64,
}

impl HatKernel {
    /// The hat of radius `radius` (positive and finite; checked by the callers).
    pub fn new(radius: f64) -> Self {
        HatKernel {
            radius,
            inv_radius: 1.0 / radius,
        }
    }
}

impl RadialKernel for HatKernel {
    #[inline(always)]
    fn weight(&self, d2: f64) -> f64 {
        (1.0 - d2.sqrt() * self.inv_radius).max(0.0)
    }
    fn cutoff(&self) -> f64 {
        self.radius
    }
    fn hat_inverse_radius(&self) -> Option<f64> {
        Some(self.inv_radius)
    }
}

/// The Gaussian `exp(−d²/4t)` cut off where it falls below `exp(−GAUSS_CUTOFF_EXPONENT)`.
#[derive(Clone, Copy, Debug)]
pub struct GaussKernel {
    /// The heat parameter t.
    pub t: f64,
    inv_4t: f64,
    cut2: f64,
}

/// The Gaussian heat kernel is truncated at `exp(−d²/4t) = exp(−27.6) ≈ 1e-12`.
pub const GAUSS_CUTOFF_EXPONENT: f64 = 27.631_021_115_928_547;

impl GaussKernel {
    /// The Gaussian with heat parameter `t` (positive and finite; checked by the callers).
    pub fn new(t: f64) -> Self {
        GaussKernel {
            t,
            inv_4t: 0.25 / t,
            cut2: 4.0 * t * GAUSS_CUTOFF_EXPONENT,
        }
    }
}

impl RadialKernel for GaussKernel {
    #[inline(always)]
    fn weight(&self, d2: f64) -> f64 {
        if d2 < self.cut2 {
            (-d2 * self.inv_4t).exp()
        } else {
            0.0
        }
    }
    fn cutoff(&self) -> f64 {
        self.cut2.sqrt()
    }
}

/// The vector loops of the hat sums, narrowest first.
///
/// Measured on this project's 2-core Xeon (Sapphire Rapids): the AVX2 loop is 2.4× the
/// portable one; AVX-512 variants (eight lanes, with `vsqrtpd` or a Newton-refined
/// `vrsqrt14pd`) were 1.3–2.6× *slower* than AVX2 there, so there is none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Plain Rust, whatever the compiler makes of it (SSE2 on x86-64).
    Portable,
    /// AVX2 + FMA, four lanes.
    Avx2,
}

impl SimdLevel {
    /// The widest level this processor runs.
    pub fn detect_hardware() -> SimdLevel {
        static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    return SimdLevel::Avx2;
                }
            }
            SimdLevel::Portable
        })
    }

    /// The level used by default: the hardware's, lowered by the environment variable
    /// `FAIR_SIMD=portable` if set.
    pub fn detect() -> SimdLevel {
        static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            let hw = SimdLevel::detect_hardware();
            match std::env::var("FAIR_SIMD").ok().as_deref() {
                Some("portable") => SimdLevel::Portable,
                _ => hw,
            }
        })
    }
}

/// Points bucketed in a uniform grid, sorted by cell.
#[derive(Clone, Debug)]
pub struct PointGrid {
    origin: Vec3,
    cell: f64,
    inv_cell: f64,
    dims: [usize; 3],
    /// Slot range of cell c: `cell_start[c]..cell_start[c + 1]`.
    cell_start: Vec<usize>,
    /// Vertex index of each slot.
    order: Vec<usize>,
    /// Slot of each vertex, or [`NOT_IN_GRID`].
    slot_of: Vec<usize>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
}

/// How many grid cells span one query radius. On icospheres with hundreds to thousands of
/// neighbours per query (`examples/operators_bench.rs`), the candidates visited per hit
/// were 3.4 / 2.1 / 1.84 / 1.70 with 1 / 2 / 3 / 4 cells per radius; 3 was fastest
/// overall (more cells mean more, shorter runs).
pub const CELLS_PER_RADIUS: f64 = 3.0;

/// Centres per block of the blocked hat pass ([`PointGrid::kernel_sums_all`]): their
/// accumulators (9 KiB for four columns) and one chunk stay in L1 together.
pub const BLOCK: usize = 32;

/// Slots per chunk of a run in the blocked hat pass: 192 slots of x, y, z and four columns
/// are 10.5 KiB.
pub const CHUNK: usize = 192;

/// Runs at least this long are trimmed to each centre's chord in the blocked pass; shorter
/// ones are summed whole (the search would cost more than the slots it saves).
const TRIM_MIN: usize = 64;

/// Room for a block's runs: `(2·reach + 1)²` rows with reach 4, the most a hat of the
/// grid's own radius needs (cells are at least a third of it wide).
const MAX_RUNS: usize = 81;

/// Which AVX2 pass the hat sums take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HatPass {
    /// Each centre over its own runs.
    PerCentre,
    /// The centres of a cell together over the union of their runs.
    Blocked,
}

impl HatPass {
    /// The blocked pass, or the per-centre one when the environment variable
    /// `FAIR_HAT_PASS=per-centre` is set (to time a whole command with the old pass).
    fn detect() -> HatPass {
        static PASS: std::sync::OnceLock<HatPass> = std::sync::OnceLock::new();
        *PASS.get_or_init(|| match std::env::var("FAIR_HAT_PASS").ok().as_deref() {
            Some("per-centre") => HatPass::PerCentre,
            _ => HatPass::Blocked,
        })
    }
}

/// One run of a block: slots `start..end`, the row of cells `(cy, cz)` they lie in.
#[derive(Clone, Copy, Debug, Default)]
struct BlockRun {
    start: usize,
    end: usize,
    cy: usize,
    cz: usize,
}

impl PointGrid {
    /// Bucket the vertices `positions[v]` with `include[v]` (all when `include` is `None`)
    /// for queries of radius up to `radius`. Cells are `radius / CELLS_PER_RADIUS` wide,
    /// enlarged when that would make more than about 4 cells per point (tiny radii), which
    /// keeps the grid's memory linear in the number of points.
    ///
    /// Errors on a non-positive or non-finite radius and on non-finite positions.
    pub fn build(positions: &[Vec3], include: Option<&[bool]>, radius: f64) -> Result<Self> {
        let mut grid = PointGrid {
            origin: Vec3::zeros(),
            cell: 1.0,
            inv_cell: 1.0,
            dims: [1, 1, 1],
            cell_start: Vec::new(),
            order: Vec::new(),
            slot_of: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            zs: Vec::new(),
        };
        grid.rebuild(positions, include, radius)?;
        Ok(grid)
    }

    /// [`PointGrid::build`] into this grid's own buffers: the same grid, bitwise, with no
    /// allocation once the buffers are large enough (a flow rebuilds the grid of its hats
    /// at every evaluation). On error the grid is left unchanged.
    pub fn rebuild(
        &mut self,
        positions: &[Vec3],
        include: Option<&[bool]>,
        radius: f64,
    ) -> Result<()> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(Error::BadInput(format!(
                "query radius must be positive and finite, got {radius}"
            )));
        }
        let n = positions.len();
        let included = |v: usize| include.is_none_or(|inc| inc[v]);
        let (lo, hi, count) = bounding_box(positions, include)?;
        let max_cells = 4 * count + 64;
        let (cell, dims) = cell_layout(hi - lo, radius, max_cells);
        let inv_cell = 1.0 / cell;
        let cell_of = |p: &Vec3| -> usize {
            let c = |x: f64, o: f64, d: usize| (((x - o) * inv_cell) as usize).min(d - 1);
            let (cx, cy, cz) = (
                c(p.x, lo.x, dims[0]),
                c(p.y, lo.y, dims[1]),
                c(p.z, lo.z, dims[2]),
            );
            (cz * dims[1] + cy) * dims[0] + cx
        };
        let ncells = dims[0] * dims[1] * dims[2];
        // Counting sort by cell, stable in vertex order. Counts go to cell_start[c + 1];
        // after the prefix sum cell_start[c] is the first slot of cell c and serves as the
        // insertion cursor, which leaves it at the cell's end, i.e. the next cell's start;
        // one shift by one cell restores the starts. The cell of a vertex is computed again
        // in the second pass (the same arithmetic) instead of being stored.
        let cell_start = &mut self.cell_start;
        cell_start.clear();
        if cell_start.capacity() < ncells + 1 {
            // A first build takes what it needs; a rebuild that needs more grows once to
            // the bound on the cell count, so that a moving point set does not grow the
            // buffer again and again.
            let first = cell_start.capacity() == 0;
            cell_start.reserve_exact(if first { ncells + 1 } else { max_cells + 1 });
        }
        cell_start.resize(ncells + 1, 0);
        for (v, p) in positions.iter().enumerate() {
            if included(v) {
                cell_start[cell_of(p) + 1] += 1;
            }
        }
        for c in 0..ncells {
            cell_start[c + 1] += cell_start[c];
        }
        self.order.clear();
        self.order.resize(count, 0);
        self.slot_of.clear();
        self.slot_of.resize(n, NOT_IN_GRID);
        for (v, p) in positions.iter().enumerate() {
            if included(v) {
                let c = cell_of(p);
                let s = cell_start[c];
                self.order[s] = v;
                cell_start[c] = s + 1;
            }
        }
        for c in (0..ncells).rev() {
            cell_start[c + 1] = cell_start[c];
        }
        cell_start[0] = 0;
        sort_cells_by_x(cell_start, &mut self.order, positions);
        for (s, &v) in self.order.iter().enumerate() {
            self.slot_of[v] = s;
        }
        for (col, axis) in [(&mut self.xs, 0), (&mut self.ys, 1), (&mut self.zs, 2)] {
            col.clear();
            col.extend(self.order.iter().map(|&v| positions[v][axis]));
        }
        self.origin = lo;
        self.cell = cell;
        self.inv_cell = inv_cell;
        self.dims = dims;
        Ok(())
    }

    /// Number of points in the grid.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when the grid holds no point.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Vertex index of each slot (the sorted order).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Slot of each vertex, or [`NOT_IN_GRID`].
    pub fn slot_of(&self) -> &[usize] {
        &self.slot_of
    }

    /// Position of the point in slot `s`.
    #[inline]
    pub fn position(&self, s: usize) -> [f64; 3] {
        [self.xs[s], self.ys[s], self.zs[s]]
    }

    /// Cell width and grid dimensions.
    pub fn cell_size(&self) -> (f64, [usize; 3]) {
        (self.cell, self.dims)
    }

    /// Reorder a per-vertex column into slot order.
    pub fn to_slots(&self, values: impl Fn(usize) -> f64 + Sync) -> Vec<f64> {
        self.order.par_iter().map(|&v| values(v)).collect()
    }

    /// Call `f(start, end)` for each contiguous slot range that may hold points within
    /// `radius` of `p`. Every point within `radius` is in exactly one range; ranges also hold
    /// points farther away, which the caller's kernel weighs 0.
    #[inline(always)]
    pub fn for_each_run(&self, p: [f64; 3], radius: f64, mut f: impl FnMut(usize, usize)) {
        if self.order.is_empty() {
            return;
        }
        let o = [self.origin.x, self.origin.y, self.origin.z];
        let mut range = [(0usize, 0usize); 3];
        for a in 0..3 {
            let lo = ((p[a] - radius - o[a]) * self.inv_cell).floor();
            let hi = ((p[a] + radius - o[a]) * self.inv_cell).floor();
            let top = (self.dims[a] - 1) as f64;
            if !(hi >= 0.0 && lo <= top) {
                return;
            }
            range[a] = (lo.max(0.0) as usize, hi.min(top) as usize);
        }
        let r2 = padded(radius).powi(2);
        let [dx, dy, _] = self.dims;
        for cz in range[2].0..=range[2].1 {
            let gz = axis_gap(p[2], o[2], cz, self.cell);
            let gz2 = gz * gz;
            if gz2 > r2 {
                continue;
            }
            for cy in range[1].0..=range[1].1 {
                let gy = axis_gap(p[1], o[1], cy, self.cell);
                let left = r2 - gz2 - gy * gy;
                if left < 0.0 {
                    continue;
                }
                // In this row of cells a point within the radius is within
                // √(r² − gy² − gz²) of p along x: only those cells (fewer candidates
                // away from the ball's equator: measured 20–30 % fewer kernel evaluations).
                let rx = left.sqrt();
                let lo = ((p[0] - rx - o[0]) * self.inv_cell).floor().max(0.0) as usize;
                let hi = (((p[0] + rx - o[0]) * self.inv_cell).floor() as usize).min(dx - 1);
                let (lo, hi) = (lo.max(range[0].0), hi.min(range[0].1));
                if lo > hi {
                    continue;
                }
                let row = (cz * dy + cy) * dx;
                let start = self.cell_start[row + lo];
                let end = self.cell_start[row + hi + 1];
                if end > start {
                    f(start, end);
                }
            }
        }
    }

    /// `Σ_j w(|x_j − p|²)·col_n[j]` over the grid points (columns in slot order) and the
    /// number of points with positive weight.
    #[inline(always)]
    pub fn kernel_sum<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        p: [f64; 3],
        cols: &[&[f64]; N],
    ) -> ([f64; N], u32) {
        let mut acc = [0.0; N];
        let mut count = 0u32;
        self.for_each_run(p, kernel.cutoff(), |a, b| {
            let (c, k) = run_sum(kernel, p, &self.xs, &self.ys, &self.zs, cols, a, b);
            for n in 0..N {
                acc[n] += c[n];
            }
            count += k;
        });
        (acc, count)
    }

    /// [`PointGrid::kernel_sum`] for every grid point as the centre, in parallel; results in
    /// slot order. Uses the widest vector loop the processor has ([`SimdLevel::detect`]).
    ///
    /// The AVX2 hat pass is blocked: the centres of one cell (up to [`BLOCK`] of them) take
    /// the union of their runs, cut into chunks of [`CHUNK`] slots that stay in L1 while
    /// every centre of the block sums over them, and each centre trims a long run to its
    /// own chord (the run is sorted by x). A point outside a centre's ball weighs exactly
    /// 0, so the sums are the same sums, in another order (`examples/hat_pass_bench.rs`
    /// compares it with the per-centre loop, [`PointGrid::kernel_sums_all_per_centre`],
    /// which `FAIR_HAT_PASS=per-centre` selects for a whole run).
    ///
    /// Measured alternatives, not kept: a pass over unordered pairs (w_sj = w_js, each
    /// pair once, scattering into per-thread buffers) was 1.4× slower with four columns; a
    /// Newton-refined `vrsqrtps` instead of `vsqrtpd` was 1.2–1.3× slower; two or more
    /// centres per register tile (each loaded candidate used twice) were 1.2–1.4× slower
    /// than one (the accumulators no longer fit the 16 registers).
    pub fn kernel_sums_all<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
    ) -> Vec<([f64; N], u32)> {
        self.kernel_sums_all_at(SimdLevel::detect(), kernel, cols)
    }

    /// [`PointGrid::kernel_sums_all`] by the per-centre AVX2 loop (each centre over its own
    /// runs, one after the other), the pass before the blocked one: for benchmarks and
    /// tests. The portable loop where the processor lacks AVX2 or the kernel is no hat.
    pub fn kernel_sums_all_per_centre<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
    ) -> Vec<([f64; N], u32)> {
        let mut out = Vec::new();
        self.sums_into(
            SimdLevel::detect(),
            HatPass::PerCentre,
            kernel,
            cols,
            &mut out,
        );
        out
    }

    /// [`PointGrid::kernel_sums_all`] with a chosen vector loop (falling back to a narrower
    /// one where the processor lacks it): for tests and benchmarks of the loops themselves.
    pub fn kernel_sums_all_at<K: RadialKernel, const N: usize>(
        &self,
        level: SimdLevel,
        kernel: &K,
        cols: &[&[f64]; N],
    ) -> Vec<([f64; N], u32)> {
        let mut out = Vec::new();
        self.kernel_sums_all_into_at(level, kernel, cols, &mut out);
        out
    }

    /// [`PointGrid::kernel_sums_all`] into a caller's buffer (resized to one entry per grid
    /// point, every entry overwritten): no allocation once it is large enough.
    pub fn kernel_sums_all_into<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
        out: &mut Vec<([f64; N], u32)>,
    ) {
        self.kernel_sums_all_into_at(SimdLevel::detect(), kernel, cols, out)
    }

    fn kernel_sums_all_into_at<K: RadialKernel, const N: usize>(
        &self,
        level: SimdLevel,
        kernel: &K,
        cols: &[&[f64]; N],
        out: &mut Vec<([f64; N], u32)>,
    ) {
        self.sums_into(level, HatPass::detect(), kernel, cols, out)
    }

    fn sums_into<K: RadialKernel, const N: usize>(
        &self,
        level: SimdLevel,
        pass: HatPass,
        kernel: &K,
        cols: &[&[f64]; N],
        out: &mut Vec<([f64; N], u32)>,
    ) {
        for c in cols {
            assert_eq!(c.len(), self.len(), "one value per grid point");
        }
        let level = level.min(SimdLevel::detect_hardware());
        out.clear();
        out.resize(self.len(), ([0.0; N], 0u32));
        const ROWS: usize = 256;
        let chunks = out.par_chunks_mut(ROWS).enumerate();
        match level {
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => match (pass, kernel.hat_inverse_radius()) {
                (HatPass::Blocked, Some(inv_r)) => chunks.for_each(|(c, chunk)| {
                    // SAFETY: the CPU supports AVX2 and FMA (`detect_hardware`).
                    unsafe { self.rows_blocked(kernel, inv_r, cols, ROWS * c, chunk) }
                }),
                _ => chunks.for_each(|(c, chunk)| {
                    // SAFETY: the CPU supports AVX2 and FMA (`detect_hardware`).
                    unsafe { self.rows_avx2(kernel, cols, ROWS * c, chunk) }
                }),
            },
            _ => chunks.for_each(|(c, chunk)| self.rows_portable(kernel, cols, ROWS * c, chunk)),
        }
    }

    #[inline(always)]
    fn rows_generic<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
        first: usize,
        out: &mut [([f64; N], u32)],
    ) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.kernel_sum(kernel, self.position(first + k), cols);
        }
    }

    fn rows_portable<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
        first: usize,
        out: &mut [([f64; N], u32)],
    ) {
        self.rows_generic(kernel, cols, first, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_avx2<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        cols: &[&[f64]; N],
        first: usize,
        out: &mut [([f64; N], u32)],
    ) {
        let Some(inv_r) = kernel.hat_inverse_radius() else {
            return self.rows_generic(kernel, cols, first, out);
        };
        let radius = kernel.cutoff();
        let (xs, ys, zs) = (&self.xs[..], &self.ys[..], &self.zs[..]);
        for (k, o) in out.iter_mut().enumerate() {
            let p = self.position(first + k);
            // SAFETY: AVX2 and FMA are enabled for this function.
            let mut acc = unsafe { avx2::HatSum::<N>::new(inv_r, p) };
            self.for_each_run(p, radius, |a, b| {
                // SAFETY: as above; a..b lies within every column (one value per slot).
                unsafe { acc.add_run(xs, ys, zs, cols, a, b) }
            });
            // SAFETY: as above.
            *o = unsafe { acc.finish() };
        }
    }

    /// The blocked hat pass over the centres `first..first + out.len()`: consecutive
    /// centres of one cell, up to [`BLOCK`] at a time, share their runs. Its buffers live
    /// on the stack (a flow's passes allocate nothing). A hat wider than the grid's radius
    /// can need more runs than they hold; it takes the per-centre loop.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_blocked<K: RadialKernel, const N: usize>(
        &self,
        kernel: &K,
        inv_r: f64,
        cols: &[&[f64]; N],
        first: usize,
        out: &mut [([f64; N], u32)],
    ) {
        let radius = kernel.cutoff();
        let reach = self.block_reach(radius);
        if (2 * reach + 1).pow(2) > MAX_RUNS {
            // SAFETY: AVX2 and FMA are enabled for this function.
            return unsafe { self.rows_avx2(kernel, cols, first, out) };
        }
        let mut runs = [BlockRun::default(); MAX_RUNS];
        // SAFETY: as above.
        let mut sums = [unsafe { avx2::HatSum::<N>::new(inv_r, [0.0; 3]) }; BLOCK];
        let end = first + out.len();
        let mut s = first;
        while s < end {
            // The cell holding slot s: the last cell starting at or before it.
            let cell = self.cell_start.partition_point(|&c| c <= s) - 1;
            let block_end = end.min(self.cell_start[cell + 1]).min(s + BLOCK);
            let coords = [
                cell % self.dims[0],
                (cell / self.dims[0]) % self.dims[1],
                cell / (self.dims[0] * self.dims[1]),
            ];
            let nruns = self.block_runs(coords, radius, reach, &mut runs);
            let sums = &mut sums[..block_end - s];
            for (k, sum) in sums.iter_mut().enumerate() {
                // SAFETY: as above.
                *sum = unsafe { avx2::HatSum::new(inv_r, self.position(s + k)) };
            }
            // SAFETY: as above.
            unsafe { self.block_sums(cols, s, radius, &runs[..nruns], sums) };
            for (o, sum) in out[s - first..block_end - first]
                .iter_mut()
                .zip(sums.iter())
            {
                // SAFETY: as above.
                *o = unsafe { sum.finish() };
            }
            s = block_end;
        }
    }

    /// How many cells a block's runs reach beyond its own cell along y and z.
    fn block_reach(&self, radius: f64) -> usize {
        (padded(radius) * self.inv_cell).floor() as usize + 1
    }

    /// The runs that may hold points within `radius` of some point of cell `c`: for each
    /// row of cells whose (y, z) rectangle comes closer than `radius` to the cell's, the
    /// cells along x within the remaining chord of the cell's x slab, as `(start, end, cy,
    /// cz)`. A superset of every centre's own runs ([`PointGrid::for_each_run`]).
    /// Returns how many runs it wrote to `runs`, at most `(2·reach + 1)²`.
    fn block_runs(&self, c: [usize; 3], radius: f64, reach: usize, runs: &mut [BlockRun]) -> usize {
        let mut count = 0;
        let r2 = padded(radius).powi(2);
        let cells = |a: usize| c[a].saturating_sub(reach)..=(c[a] + reach).min(self.dims[a] - 1);
        let gap = |a: usize, b: usize| (a.abs_diff(b).saturating_sub(1)) as f64 * self.cell;
        let [dx, dy, _] = self.dims;
        for cz in cells(2) {
            let gz = gap(cz, c[2]);
            for cy in cells(1) {
                let gy = gap(cy, c[1]);
                let left = r2 - gz * gz - gy * gy;
                if left < 0.0 {
                    continue;
                }
                let m = (left.sqrt() * self.inv_cell).floor() as usize + 1;
                let (lo, hi) = (c[0].saturating_sub(m), (c[0] + m).min(dx - 1));
                let row = (cz * dy + cy) * dx;
                let (start, end) = (self.cell_start[row + lo], self.cell_start[row + hi + 1]);
                if end > start {
                    runs[count] = BlockRun { start, end, cy, cz };
                    count += 1;
                }
            }
        }
        count
    }

    /// Add `runs` to the sums of the centres `first..first + sums.len()` (one cell's): each
    /// run chunk by chunk, every centre over its part of the chunk.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn block_sums<const N: usize>(
        &self,
        cols: &[&[f64]; N],
        first: usize,
        radius: f64,
        runs: &[BlockRun],
        sums: &mut [avx2::HatSum<N>],
    ) {
        let mut spans = [(0usize, 0usize); BLOCK];
        let spans = &mut spans[..sums.len()];
        let r2 = padded(radius).powi(2);
        let (xs, ys, zs) = (&self.xs[..], &self.ys[..], &self.zs[..]);
        for run in runs {
            // The centres are sorted by x, so each one's chord bounds start the search of
            // the next one's.
            let mut hint = (0, 0);
            for (k, span) in spans.iter_mut().enumerate() {
                *span = self.centre_span(first + k, run, r2, &mut hint);
            }
            let mut a = run.start;
            while a < run.end {
                let b = (a + CHUNK).min(run.end);
                for (sum, &(lo, hi)) in sums.iter_mut().zip(spans.iter()) {
                    let (lo, hi) = (lo.max(a), hi.min(b));
                    if lo < hi {
                        // SAFETY: AVX2 and FMA are enabled; lo..hi lies within every column.
                        unsafe { sum.add_run(xs, ys, zs, cols, lo, hi) };
                    }
                }
                a = b;
            }
        }
    }

    /// The part of `run` that centre `s` needs: the slots within its chord of the run's row,
    /// widened to whole groups of four counted from the run's start (the extra slots lie
    /// outside the ball and weigh 0), so that only the run's own end takes a masked load.
    /// Short runs are taken whole. Empty when the row is out of reach. `hint` holds the
    /// unwidened chord bounds (relative to the run's start) of the previous centre, where
    /// the searches start, and receives this centre's.
    #[inline]
    fn centre_span(
        &self,
        s: usize,
        run: &BlockRun,
        r2: f64,
        hint: &mut (usize, usize),
    ) -> (usize, usize) {
        let o = &self.origin;
        let gy = axis_gap(self.ys[s], o.y, run.cy, self.cell);
        let gz = axis_gap(self.zs[s], o.z, run.cz, self.cell);
        let left = r2 - gy * gy - gz * gz;
        if left < 0.0 {
            return (0, 0);
        }
        if run.end - run.start < TRIM_MIN {
            return (run.start, run.end);
        }
        let rx = left.sqrt();
        let xs = &self.xs[run.start..run.end];
        let (below, above) = (self.xs[s] - rx, self.xs[s] + rx);
        let lo = partition_point_from(xs, hint.0, |x| x < below);
        let hi = partition_point_from(xs, hint.1.max(lo), |x| x <= above);
        *hint = (lo, hi);
        let lo = run.start + lo / 4 * 4;
        let hi = (run.start + hi.div_ceil(4) * 4).min(run.end);
        (lo, hi)
    }

    /// The boundary rule's two per-slot flags for a kernel centred at each point: whether
    /// its support reaches an included boundary vertex (`reached_by` with the boundary
    /// vertices as centres), and whether the slot's own vertex is on the boundary.
    pub fn boundary_flags<K: RadialKernel>(
        &self,
        kernel: &K,
        positions: &[Vec3],
        boundary: &[bool],
        include: &[bool],
    ) -> (Vec<bool>, Vec<bool>) {
        let centres: Vec<[f64; 3]> = (0..positions.len())
            .filter(|&v| boundary[v] && include[v])
            .map(|v| [positions[v].x, positions[v].y, positions[v].z])
            .collect();
        let touches = self.reached_by(kernel, &centres);
        let is_boundary = self.order().iter().map(|&v| boundary[v]).collect();
        (touches, is_boundary)
    }

    /// For every slot: does a point of `centres` lie where `kernel` weighs it positively
    /// (for the hat: closer than r)? By symmetry of the radial kernels this is also "does
    /// the kernel centred at this slot's point reach one of the centres". Parallel over the
    /// centres; cost proportional to their number.
    pub fn reached_by<K: RadialKernel>(&self, kernel: &K, centres: &[[f64; 3]]) -> Vec<bool> {
        let mut hit = SlotFlags::default();
        self.reached_by_into(kernel, centres, &mut hit);
        hit.0.into_iter().map(AtomicBool::into_inner).collect()
    }

    /// [`PointGrid::reached_by`] into a reusable buffer (resized to one flag per slot, every
    /// flag reset first): no allocation once it is large enough.
    pub fn reached_by_into<K: RadialKernel>(
        &self,
        kernel: &K,
        centres: &[[f64; 3]],
        hit: &mut SlotFlags,
    ) {
        hit.reset(self.len());
        let hit = &hit.0;
        centres.par_iter().for_each(|&p| {
            self.for_each_run(p, kernel.cutoff(), |a, b| {
                for (s, h) in hit.iter().enumerate().take(b).skip(a) {
                    let (dx, dy, dz) = (self.xs[s] - p[0], self.ys[s] - p[1], self.zs[s] - p[2]);
                    if kernel.weight(dx * dx + dy * dy + dz * dz) > 0.0 {
                        h.store(true, Ordering::Relaxed);
                    }
                }
            });
        });
    }

    /// The points within `radius` of `p` (strictly closer), as `(slot, squared distance)`,
    /// appended to `out` in slot order.
    pub fn neighbours_within(&self, p: [f64; 3], radius: f64, out: &mut Vec<(usize, f64)>) {
        let r2 = radius * radius;
        self.for_each_run(p, radius, |a, b| {
            for s in a..b {
                let (dx, dy, dz) = (self.xs[s] - p[0], self.ys[s] - p[1], self.zs[s] - p[2]);
                let d2 = dx * dx + dy * dy + dz * dz;
                if d2 < r2 {
                    out.push((s, d2));
                }
            }
        });
    }
}

/// The bounding box of the included finite positions (`include[v]`, all when `None`)
/// and their number; a zero box when none is included. Errors on a non-finite position.
fn bounding_box(positions: &[Vec3], include: Option<&[bool]>) -> Result<(Vec3, Vec3, usize)> {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    let mut count = 0usize;
    for (v, p) in positions.iter().enumerate() {
        if !include.is_none_or(|inc| inc[v]) {
            continue;
        }
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(Error::BadInput(format!(
                "vertex {v} has a non-finite position"
            )));
        }
        lo = lo.inf(p);
        hi = hi.sup(p);
        count += 1;
    }
    if count == 0 {
        return Ok((Vec3::zeros(), Vec3::zeros(), 0));
    }
    Ok((lo, hi, count))
}

/// Cell width and grid dimensions for a box of `extent`: cells `radius /
/// CELLS_PER_RADIUS` wide, enlarged until there are at most `max_cells`.
fn cell_layout(extent: Vec3, radius: f64, max_cells: usize) -> (f64, [usize; 3]) {
    let mut cell = radius / CELLS_PER_RADIUS;
    let dims_for = |cell: f64| -> [usize; 3] {
        let d = |e: f64| ((e / cell).floor() as usize).saturating_add(1).max(1);
        [d(extent.x), d(extent.y), d(extent.z)]
    };
    let mut dims = dims_for(cell);
    loop {
        let total = (dims[0] as f64) * (dims[1] as f64) * (dims[2] as f64);
        if total <= max_cells as f64 {
            break;
        }
        cell *= (total / max_cells as f64).cbrt().max(1.01);
        dims = dims_for(cell);
    }
    (cell, dims)
}

/// Sort the slots of every cell by x (ties by vertex index). Cells along x are numbered in
/// the order of x and the cell of a point is monotone in its x, so every run of
/// consecutive cells along one row is then sorted by x, and a query can trim a run to the
/// slots within its chord ([`PointGrid::kernel_sums_all`]'s blocked pass).
fn sort_cells_by_x(cell_start: &[usize], order: &mut [usize], positions: &[Vec3]) {
    crate::util::par_segments(cell_start, 0, cell_start.len() - 1, order, &|_, cell| {
        cell.sort_unstable_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x).then(a.cmp(&b)))
    });
}

/// [`slice::partition_point`] of a sorted `xs` (`pred` true on a prefix) by a galloping
/// search from `hint`: steps of 1, 2, 4, … away from the hint until the partition point is
/// bracketed, then a binary search inside the bracket. The same index as
/// `xs.partition_point(pred)`, in O(log d) comparisons for a hint d slots away.
#[inline]
fn partition_point_from(xs: &[f64], hint: usize, pred: impl Fn(f64) -> bool) -> usize {
    let n = xs.len();
    let h = hint.min(n);
    let (lo, hi) = if h < n && pred(xs[h]) {
        // The point lies after h: gallop forward.
        let (mut lo, mut step) = (h + 1, 1);
        while lo + step <= n && pred(xs[lo + step - 1]) {
            lo += step;
            step *= 2;
        }
        (lo, (lo + step).min(n))
    } else {
        // At or before h: gallop backward.
        let (mut hi, mut step) = (h, 1);
        while hi >= step && !pred(xs[hi - step]) {
            hi -= step;
            step *= 2;
        }
        (hi.saturating_sub(step - 1), hi)
    };
    lo + xs[lo..hi].partition_point(|&x| pred(x))
}

/// `radius` with a little slack, so that rounding in the cell assignment never prunes a
/// point in range (every pruning test of the queries uses it).
#[inline(always)]
fn padded(radius: f64) -> f64 {
    radius * (1.0 + 1e-9)
}

/// Distance along one axis from coordinate `x` to cell `c`'s slab (0 inside it).
#[inline(always)]
fn axis_gap(x: f64, origin: f64, c: usize, cell: f64) -> f64 {
    let lo = origin + c as f64 * cell;
    let hi = lo + cell;
    (lo - x).max(x - hi).max(0.0)
}

/// Lanes of the unrolled kernel loop.
const LANES: usize = 8;

/// The kernel sum over slots `a..b`: branch-free, in blocks of [`LANES`] with separate
/// accumulators so the compiler can vectorise it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_sum<K: RadialKernel, const N: usize>(
    kernel: &K,
    p: [f64; 3],
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    cols: &[&[f64]; N],
    a: usize,
    b: usize,
) -> ([f64; N], u32) {
    let (xs, ys, zs) = (&xs[a..b], &ys[a..b], &zs[a..b]);
    let len = xs.len();
    let cs: [&[f64]; N] = std::array::from_fn(|n| &cols[n][a..b]);
    let mut acc = [[0.0f64; LANES]; N];
    let mut cnt = [0u32; LANES];
    let blocks = len / LANES;
    for blk in 0..blocks {
        let base = blk * LANES;
        let (bx, by, bz) = (
            &xs[base..base + LANES],
            &ys[base..base + LANES],
            &zs[base..base + LANES],
        );
        let mut w = [0.0f64; LANES];
        for l in 0..LANES {
            let (dx, dy, dz) = (bx[l] - p[0], by[l] - p[1], bz[l] - p[2]);
            w[l] = kernel.weight(dx * dx + dy * dy + dz * dz);
            cnt[l] += (w[l] > 0.0) as u32;
        }
        for n in 0..N {
            let c = &cs[n][base..base + LANES];
            for l in 0..LANES {
                acc[n][l] += w[l] * c[l];
            }
        }
    }
    let mut out = [0.0; N];
    let mut count = 0u32;
    for s in blocks * LANES..len {
        let (dx, dy, dz) = (xs[s] - p[0], ys[s] - p[1], zs[s] - p[2]);
        let w = kernel.weight(dx * dx + dy * dy + dz * dz);
        count += (w > 0.0) as u32;
        for n in 0..N {
            out[n] += w * cs[n][s];
        }
    }
    for n in 0..N {
        out[n] += acc[n].iter().sum::<f64>();
    }
    count += cnt.iter().sum::<u32>();
    (out, count)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// The hat kernel sum around one centre, accumulated over the runs of slots that
    /// [`super::PointGrid::for_each_run`] gives, four lanes at a time with FMA. The lanes
    /// are reduced once per centre, not once per run, and a run's last one to three slots
    /// are read with a masked load instead of a scalar loop: a centre visits tens of short
    /// runs, whose fixed costs were 40 % of the pass.
    #[derive(Clone, Copy)]
    pub struct HatSum<const N: usize> {
        p: [__m256d; 3],
        inv_r: __m256d,
        acc: [__m256d; N],
        count: __m256d,
    }

    impl<const N: usize> HatSum<N> {
        /// An empty sum for the hat of inverse radius `inv_r` centred at `p`.
        ///
        /// # Safety
        /// The CPU must support AVX2 and FMA.
        #[target_feature(enable = "avx2,fma")]
        pub unsafe fn new(inv_r: f64, p: [f64; 3]) -> Self {
            HatSum {
                p: p.map(|c| _mm256_set1_pd(c)),
                inv_r: _mm256_set1_pd(inv_r),
                acc: [_mm256_setzero_pd(); N],
                count: _mm256_setzero_pd(),
            }
        }

        /// Add slots `a..b`.
        ///
        /// # Safety
        /// The CPU must support AVX2 and FMA; `a ≤ b ≤` every slice's length.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub unsafe fn add_run(
            &mut self,
            xs: &[f64],
            ys: &[f64],
            zs: &[f64],
            cols: &[&[f64]; N],
            a: usize,
            b: usize,
        ) {
            debug_assert!(b <= xs.len() && b <= ys.len() && b <= zs.len() && a <= b);
            debug_assert!(cols.iter().all(|c| b <= c.len()));
            let mut s = a;
            while s + 4 <= b {
                let w = self.weights(
                    _mm256_loadu_pd(xs.as_ptr().add(s)),
                    _mm256_loadu_pd(ys.as_ptr().add(s)),
                    _mm256_loadu_pd(zs.as_ptr().add(s)),
                );
                self.count_positive(w);
                for (acc, col) in self.acc.iter_mut().zip(cols) {
                    *acc = _mm256_fmadd_pd(w, _mm256_loadu_pd(col.as_ptr().add(s)), *acc);
                }
                s += 4;
            }
            if s < b {
                // Lanes s..b are read; the others read as 0 and get weight 0.
                let left = (b - s) as i64;
                let mask =
                    _mm256_cmpgt_epi64(_mm256_set1_epi64x(left), _mm256_set_epi64x(3, 2, 1, 0));
                let load = |v: &[f64]| _mm256_maskload_pd(v.as_ptr().add(s), mask);
                let w = _mm256_and_pd(
                    self.weights(load(xs), load(ys), load(zs)),
                    _mm256_castsi256_pd(mask),
                );
                for (acc, col) in self.acc.iter_mut().zip(cols) {
                    *acc = _mm256_fmadd_pd(w, load(col), *acc);
                }
                self.count_positive(w);
            }
        }

        /// `max(0, 1 − |x − p|/r)` for four points.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        unsafe fn weights(&self, x: __m256d, y: __m256d, z: __m256d) -> __m256d {
            let dx = _mm256_sub_pd(x, self.p[0]);
            let dy = _mm256_sub_pd(y, self.p[1]);
            let dz = _mm256_sub_pd(z, self.p[2]);
            let d2 = _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz)));
            let one = _mm256_set1_pd(1.0);
            _mm256_max_pd(
                _mm256_fnmadd_pd(_mm256_sqrt_pd(d2), self.inv_r, one),
                _mm256_setzero_pd(),
            )
        }

        /// Count the lanes with positive weight.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        unsafe fn count_positive(&mut self, w: __m256d) {
            let positive = _mm256_cmp_pd::<_CMP_GT_OQ>(w, _mm256_setzero_pd());
            self.count = _mm256_add_pd(self.count, _mm256_and_pd(positive, _mm256_set1_pd(1.0)));
        }

        /// The sums and the number of slots with positive weight.
        ///
        /// # Safety
        /// The CPU must support AVX2 and FMA.
        #[target_feature(enable = "avx2,fma")]
        pub unsafe fn finish(&self) -> ([f64; N], u32) {
            let mut lanes = [0.0f64; 4];
            let mut out = [0.0; N];
            for (o, acc) in out.iter_mut().zip(self.acc) {
                _mm256_storeu_pd(lanes.as_mut_ptr(), acc);
                *o = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
            }
            _mm256_storeu_pd(lanes.as_mut_ptr(), self.count);
            (out, (lanes[0] + lanes[1] + lanes[2] + lanes[3]) as u32)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::partition_point_from;

    /// The galloping search finds `partition_point`'s index from every hint, on runs with
    /// ties, at both ends and for empty prefixes and suffixes.
    #[test]
    fn galloping_search_equals_partition_point() {
        let xs: Vec<f64> = (0..97).map(|i| ((i * 7) / 5) as f64 * 0.5).collect();
        for t in [-1.0, 0.0, 3.5, 17.25, 33.0, 67.0, 100.0] {
            for strict in [true, false] {
                let pred = |x: f64| if strict { x < t } else { x <= t };
                let want = xs.partition_point(|&x| pred(x));
                for hint in 0..=xs.len() + 3 {
                    assert_eq!(
                        partition_point_from(&xs, hint, pred),
                        want,
                        "t {t} hint {hint}"
                    );
                }
            }
        }
        assert_eq!(partition_point_from(&[], 5, |x| x < 1.0), 0);
    }
}
