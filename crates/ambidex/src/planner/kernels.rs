//! The two vector kernels the planner's factorizations are made of, on slices. At the lengths
//! of a planner step (a few to a few tens of entries) one running sum would make a dot product
//! wait on each addition in turn; four partial sums in a fixed order keep it fast and
//! deterministic.

/// `a · b` over the length of `a` (`b` at least as long).
#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let b = &b[..a.len()];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0.0f64; 4];
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `y ← y + alpha x` over the length of `y` (`x` at least as long).
#[inline]
pub(super) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yc, xc) in y.iter_mut().zip(x) {
        *yc += alpha * xc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_and_axpy_match_the_definitions() {
        for len in 0..11 {
            let a: Vec<f64> = (0..len).map(|i| (i as f64).sin()).collect();
            let b: Vec<f64> = (0..len + 2).map(|i| (i as f64 * 0.7).cos()).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - plain).abs() < 1e-14);
            let mut y = b[..len].to_vec();
            axpy(2.0, &a, &mut y);
            for i in 0..len {
                assert_eq!(y[i], b[i] + 2.0 * a[i]);
            }
        }
    }
}
