//! Coordinates as text: the shortest decimal that reads back to the same `f64`, byte for
//! byte as Rust's `{:?}` writes it, about three times faster.
//!
//! `{:?}` (Grisu with a Dragon fallback) is most of the time of writing a large OBJ, PLY or
//! OFF: at 655k vertices about 0.2 s of CPU for the two million coordinates. `zmij`
//! (Schubfach) finds the same digits faster, and for values in `[1e-4, 1e15)` it lays them
//! out as `{:?}` does (decimal notation, `1.0` for integers). The two differ only where
//! the shortest digits are not unique: when `x` lies exactly halfway between two shortest
//! decimals, `{:?}` rounds the last digit up and Schubfach to even. [`push_f64`] takes
//! `zmij` only where such a tie cannot occur and `{:?}` elsewhere, so the text never
//! changes with the formatter.
//!
//! Why the guard is exact: `x = M·2^(−q)` with `M` odd has exactly `q` digits after the
//! decimal point (`2^(−q) = 5^q / 10^q`), the last of them a 5. A tie between two
//! `L`-digit decimals needs `x` to have exactly `L + 1` significant digits, and a shortest
//! decimal of an `f64` has `L ≤ 17` digits. For `|x| ≥ 1e-4` at most three zeros follow
//! the point before the first significant digit, so `x` has at least `q − 3` significant
//! digits: with `q ≥ 26` there are at least 23 and no tie exists. Computed coordinates
//! (a fairing's, a fill's) have `q ≥ 26` unless they exceed about 10⁸; values with few
//! fractional bits (quantised inputs such as `k/2¹⁷`) take `{:?}`.

use std::io::Write;

/// Smallest magnitude given to `zmij` (below it `{:?}` switches to exponent notation).
const LOWEST: f64 = 1e-4;
/// Magnitude from which `{:?}` is used (it switches to exponent notation at 1e16; the
/// guard below rejects everything from 2²⁷ on anyway).
const HIGHEST: f64 = 1e15;
/// Fractional bits from which no tie between shortest decimals is possible (module docs).
const MIN_FRACTION_BITS: i64 = 26;

/// Whether `zmij` writes `x` exactly as `{:?}` does (module docs).
#[inline]
fn shortest_is_unique(x: f64) -> bool {
    let a = x.abs();
    if !(LOWEST..HIGHEST).contains(&a) {
        return false;
    }
    let bits = a.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    // Normal (a ≥ 1e-4): significand 1.m, x = S·2^(biased − 1075).
    let significand = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    let fraction_bits = 1075 - biased - i64::from(significand.trailing_zeros());
    fraction_bits >= MIN_FRACTION_BITS
}

/// Append the text `{:?}` gives `x` to `out`.
#[inline]
pub fn push_f64(out: &mut Vec<u8>, x: f64) {
    if shortest_is_unique(x) {
        let mut buffer = zmij::Buffer::new();
        out.extend_from_slice(buffer.format_finite(x).as_bytes());
    } else {
        // Writing into a Vec<u8> cannot fail.
        let _ = write!(out, "{x:?}");
    }
}

/// Append `a b c` (three coordinates separated by single spaces) to `out`.
#[inline]
pub fn push_triple(out: &mut Vec<u8>, [a, b, c]: [f64; 3]) {
    push_f64(out, a);
    out.push(b' ');
    push_f64(out, b);
    out.push(b' ');
    push_f64(out, c);
}

/// Write `prefix` and `a b c` to `w` (no line end), formatted as [`push_triple`] in `line`,
/// a buffer the caller keeps across lines (so a writer's loop allocates once).
pub fn write_triple(
    w: &mut dyn Write,
    line: &mut Vec<u8>,
    prefix: &str,
    xyz: [f64; 3],
) -> std::io::Result<()> {
    line.clear();
    line.extend_from_slice(prefix.as_bytes());
    push_triple(line, xyz);
    w.write_all(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn debug_text(x: f64) -> String {
        format!("{x:?}")
    }

    fn ours(x: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, x);
        String::from_utf8(out).unwrap()
    }

    /// A xorshift stream, so the test needs no random-number crate.
    fn stream(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    #[test]
    fn equals_debug_on_random_bits_magnitudes_and_short_decimals() {
        let mut next = stream(0x9E37_79B9_7F4A_7C15);
        let mut fast = 0usize;
        for i in 0..400_000 {
            let r = next();
            let x = match i % 4 {
                0 => f64::from_bits(r),
                1 => (r as f64 / u64::MAX as f64) * 2.0 - 1.0,
                2 => ((r >> 11) as f64) * 2f64.powi(-53) * 10f64.powi((r & 63) as i32 - 30),
                _ => ((r % 2_000_001) as f64 - 1e6) / 1000.0,
            };
            if !x.is_finite() {
                continue;
            }
            fast += usize::from(shortest_is_unique(x));
            assert_eq!(ours(x), debug_text(x), "bits {:#x}", x.to_bits());
        }
        // The fast path is the common one (otherwise the module is pointless).
        assert!(fast > 150_000, "fast path taken {fast} times");
    }

    /// Values with few fractional bits, where the shortest decimal can be a tie: the guard
    /// must send them to `{:?}` (`zmij` writes 1.0000076293945312 for 1 + 2⁻¹⁷, `{:?}`
    /// …313).
    #[test]
    fn equals_debug_on_ties_and_dyadic_values() {
        let tie = 1.0 + 2f64.powi(-17);
        assert_eq!(ours(tie), "1.0000076293945313");
        let mut next = stream(12345);
        for bits in 0..60 {
            for _ in 0..2_000 {
                let k = (next() >> 11) as f64;
                for x in [k * 2f64.powi(-bits), -k * 2f64.powi(-bits)] {
                    assert_eq!(ours(x), debug_text(x), "{x:e}");
                }
            }
        }
    }

    #[test]
    fn equals_debug_at_the_range_ends_and_special_values() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.5,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            123456789.0,
            1e16,
        ];
        for edge in [LOWEST, HIGHEST, 2f64.powi(26), 2f64.powi(27), 1e-5, 1e-3] {
            let mut x = edge;
            let mut y = edge;
            for _ in 0..1_000 {
                values.push(x);
                values.push(-y);
                x = f64::from_bits(x.to_bits() + 1);
                y = f64::from_bits(y.to_bits() - 1);
            }
        }
        for x in values {
            assert_eq!(ours(x), debug_text(x), "bits {:#x}", x.to_bits());
        }
    }

    #[test]
    fn a_triple_is_three_coordinates_and_two_spaces() {
        let mut out = Vec::new();
        push_triple(&mut out, [0.25, -1.5e-7, 3.0]);
        assert_eq!(out, b"0.25 -1.5e-7 3.0");
    }
}
