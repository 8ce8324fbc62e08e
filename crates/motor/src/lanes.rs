//! Sums and dot products over the substep grid in interleaved lanes: a fixed order
//! (deterministic whatever the machine) that the compiler can vectorize, unlike a single
//! running sum whose every add waits for the previous one.

use resodrive_core::Real;

/// Lanes of the interleaved sums: four AVX2 (or eight SSE2) accumulators, enough to hide
/// the 4-cycle latency of an add.
const LANES: usize = 16;

/// `Σ a_j` in [`LANES`] interleaved partial sums, combined pairwise.
#[inline(always)]
pub(crate) fn sum(a: &[Real]) -> Real {
    let mut acc = [0.0; LANES];
    let chunks = a.chunks_exact(LANES);
    let tail: Real = chunks.remainder().iter().sum();
    for c in chunks {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    combine(acc) + tail
}

/// The lanes added pairwise, in a fixed tree.
#[inline(always)]
fn combine(acc: [Real; LANES]) -> Real {
    let mut width = LANES;
    let mut acc = acc;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            acc[l] += acc[l + width];
        }
    }
    acc[0]
}

/// `Σ a_j b_j` in [`LANES`] interleaved partial sums, combined pairwise (`a`, `b` of one length).
#[inline(always)]
pub(crate) fn dot(a: &[Real], b: &[Real]) -> Real {
    debug_assert_eq!(a.len(), b.len());
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: Real = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    combine(acc) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_and_dots_agree_with_plain_loops() {
        for n in [0, 1, 3, 4, 5, 17, 256] {
            let a: Vec<Real> = (0..n).map(|j| (j as Real * 0.7).sin()).collect();
            let b: Vec<Real> = (0..n).map(|j| 1.0 + j as Real * 0.01).collect();
            let plain_sum: Real = a.iter().sum();
            let plain_dot: Real = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((sum(&a) - plain_sum).abs() <= 1e-13, "n {n}");
            assert!((dot(&a, &b) - plain_dot).abs() <= 1e-13, "n {n}");
        }
        assert_eq!(sum(&[1.0, 2.0, 3.0, 4.0, 5.0]), 15.0);
        let ones = vec![1.0; 1000];
        assert_eq!(sum(&ones), 1000.0);
        assert_eq!(dot(&ones, &ones), 1000.0);
    }
}
