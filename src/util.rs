//! Small shared helpers: a seeded random number generator, a reproducible parallel sum and a
//! parallel pass over the segments of a compressed layout.

/// SplitMix64: a tiny, seedable, reproducible generator for noise and jitter in scenes and
/// tests (not for cryptography).
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(f64::MIN_POSITIVE);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The upper median of `values` (the element of rank `len / 2` in the order of
/// [`f64::total_cmp`]), reordering them; `None` when empty.
pub fn upper_median(values: &mut [f64]) -> Option<f64> {
    let mid = values.len() / 2;
    (!values.is_empty()).then(|| *values.select_nth_unstable_by(mid, f64::total_cmp).1)
}

/// Terms per block of [`par_sum`].
const SUM_BLOCK: usize = 4096;

/// `Σ f(i)` over `i in 0..n`, in parallel but bitwise reproducible: blocks of a fixed size
/// are summed in order and the block sums added in order, so the result has the same bits
/// on any number of threads. (rayon's `sum` splits the range as work is stolen, so its
/// rounding, and with it a whole flow's trajectory, could differ from run to run.)
pub fn par_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    use rayon::prelude::*;
    let blocks: Vec<f64> = (0..n.div_ceil(SUM_BLOCK))
        .into_par_iter()
        .map(|b| (b * SUM_BLOCK..((b + 1) * SUM_BLOCK).min(n)).map(&f).sum())
        .collect();
    blocks.iter().sum()
}

/// Run `f(k, segment_k)` for the segments `lo..hi` of `values`, segment k being
/// `offsets[k]..offsets[k + 1]` (shifted by `offsets[lo]`, where `values` starts), in
/// parallel: the slice is split in halves at segment boundaries, without allocation (a
/// flow's per-step buffers must not be reallocated).
pub(crate) fn par_segments<T: Send, F>(
    offsets: &[usize],
    lo: usize,
    hi: usize,
    values: &mut [T],
    f: &F,
) where
    F: Fn(usize, &mut [T]) + Sync,
{
    const SEQUENTIAL_VALUES: usize = 4096;
    if values.len() <= SEQUENTIAL_VALUES || hi - lo < 2 {
        let base = offsets[lo];
        for k in lo..hi {
            f(k, &mut values[offsets[k] - base..offsets[k + 1] - base]);
        }
        return;
    }
    let mid = lo + (hi - lo) / 2;
    let (left, right) = values.split_at_mut(offsets[mid] - offsets[lo]);
    rayon::join(
        || par_segments(offsets, lo, mid, left, f),
        || par_segments(offsets, mid, hi, right, f),
    );
}

#[cfg(test)]
mod tests {
    use super::{par_sum, upper_median};

    #[test]
    fn par_sum_is_the_blockwise_sequential_sum() {
        let f = |i: usize| 1.0 / (1.0 + i as f64).powf(1.3);
        let n = 3 * super::SUM_BLOCK + 17;
        let blockwise: f64 = (0..n)
            .collect::<Vec<_>>()
            .chunks(super::SUM_BLOCK)
            .map(|c| c.iter().map(|&i| f(i)).sum::<f64>())
            .sum();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let s = pool.install(|| par_sum(n, f));
            assert_eq!(s.to_bits(), blockwise.to_bits(), "{threads} threads");
        }
        assert_eq!(par_sum(0, f), 0.0);
    }

    #[test]
    fn upper_median_is_the_element_of_rank_half_the_length() {
        assert_eq!(upper_median(&mut []), None);
        assert_eq!(upper_median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(upper_median(&mut [4.0, 1.0, 3.0, 2.0]), Some(3.0));
    }
}
