//! A rank-robust orthonormal basis of the row space of a stack of Jacobians, in the
//! W-scaled coordinates ŷ = W^{1/2} q̃̇ where the weighted pseudo-inverse of (26) becomes the
//! ordinary one: with Ĵ = J W^{-1/2}, `J† = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ = W^{-1/2} Ĵ⁺` and the null
//! projector `N(J) = I − J†J = W^{-1/2}(I − Ĵ⁺Ĵ)W^{1/2}`.
//!
//! Rows are added by modified Gram-Schmidt with one re-orthogonalization pass; a row whose
//! remainder is below `tolerance` times its own norm is dependent on the rows before it and is
//! dropped (a truncated pseudo-inverse). So the augmented Jacobians of (29) may have more rows
//! than q̃ has columns, or dependent rows, and N(J^A) stays a projector. Projectors are never
//! formed: `N y = y − Q (Qᵀ y)` costs two products with the n × r basis Q.
//!
//! A row may be added with a damping λ: its basis direction q then projects with the weight
//! s²/(s² + λ²), s the norm of its independent part, the damped least-squares projector
//! I − Jᵀ(JJᵀ + λ²)⁻¹J along that direction. A task whose Jacobian fades (ε_m at its minimum,
//! where J = m ∂m/∂ξ → 0) then releases its direction to the tasks below it continuously,
//! instead of blocking it forever with a vanishing row; for s ≫ λ the projection is exact.

use nalgebra::{DMatrix, DVector};

/// The basis Q (n × r, orthonormal columns) of the rows added so far, with the triangular
/// factor of the first block (the main task), so its minimum-norm solution is available.
#[derive(Debug, Clone)]
pub struct RowSpace {
    /// Orthonormal basis, column k valid for k < rank (n × capacity).
    q: DMatrix<f64>,
    /// R of the first block: row i of that block = Σ_k R[(k, i)] Q_k (capacity × capacity).
    r: DMatrix<f64>,
    /// Number of basis columns in use.
    rank: usize,
    /// Projection weight s²/(s² + λ²) of each basis column (capacity).
    alpha: DVector<f64>,
    /// Rows of the first block and whether each was kept.
    first_block: Vec<bool>,
    /// Relative tolerance for dropping a dependent row.
    tolerance: f64,
    /// Scratch for one row (n).
    scratch: DVector<f64>,
    /// Scratch: Gram-Schmidt coefficients of one row (capacity).
    coeffs: DVector<f64>,
    /// Scratch: the triangular solve of the first block (capacity).
    z: DVector<f64>,
    /// Smallest kept remainder norm over the rows' own norms, of the first block (a
    /// conditioning indicator of the main task).
    pub first_block_min_ratio: f64,
}

impl RowSpace {
    /// Space for up to `capacity` rows of length `n`.
    pub fn new(n: usize, capacity: usize, tolerance: f64) -> Self {
        let capacity = capacity.max(1);
        Self {
            q: DMatrix::zeros(n, capacity.min(n)),
            r: DMatrix::zeros(capacity, capacity),
            rank: 0,
            alpha: DVector::zeros(capacity),
            first_block: Vec::with_capacity(capacity),
            tolerance,
            scratch: DVector::zeros(n),
            coeffs: DVector::zeros(capacity),
            z: DVector::zeros(capacity),
            first_block_min_ratio: 1.0,
        }
    }

    /// Forgets every row.
    pub fn clear(&mut self) {
        self.rank = 0;
        self.first_block.clear();
        self.first_block_min_ratio = 1.0;
    }

    /// Number of independent rows kept.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Adds the rows of `rows` (already W-scaled) with damping `lambda` (0: exact) and a
    /// projection `weight` in [0, 1] (1: a full row; a task fading in or out by (38) enters
    /// with its gain ρ, so the projectors below it change continuously); returns how many rows
    /// were independent. `first` marks the main task's block, whose R factor is kept.
    pub fn add_rows(
        &mut self,
        rows: &DMatrix<f64>,
        nrows: usize,
        first: bool,
        lambda: f64,
        weight: f64,
    ) -> usize {
        let mut kept = 0;
        let n = self.scratch.len();
        for i in 0..nrows {
            for c in 0..n {
                self.scratch[c] = rows[(i, c)];
            }
            let norm0 = self.scratch.norm();
            // Modified Gram-Schmidt, repeated once when the first pass cancelled most of the
            // row ("twice is enough", Kahan-Parlett): the second pass restores orthogonality.
            self.coeffs.fill(0.0);
            let mut before = norm0;
            for _ in 0..2 {
                let q = self.q.as_slice();
                let x = self.scratch.as_mut_slice();
                for k in 0..self.rank {
                    let col = &q[k * n..(k + 1) * n];
                    let dot: f64 = col.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
                    for (xc, qc) in x.iter_mut().zip(col) {
                        *xc -= dot * qc;
                    }
                    self.coeffs[k] += dot;
                }
                let after = self.scratch.norm();
                if after > 0.5 * before {
                    break;
                }
                before = after;
            }
            let norm = self.scratch.norm();
            let keep = norm0 > 0.0 && norm > self.tolerance * norm0 && self.rank < self.q.ncols();
            if first && self.first_block.len() < self.r.ncols() {
                let ratio = if norm0 > 0.0 { norm / norm0 } else { 0.0 };
                self.first_block_min_ratio = self.first_block_min_ratio.min(ratio);
                let row = self.first_block.len();
                for k in 0..self.rank {
                    self.r[(k, row)] = self.coeffs[k];
                }
                if keep {
                    self.r[(self.rank, row)] = norm;
                }
                self.first_block.push(keep);
            }
            if keep {
                self.scratch /= norm;
                self.q.set_column(self.rank, &self.scratch);
                self.alpha[self.rank] = weight * norm * norm / (norm * norm + lambda * lambda);
                self.rank += 1;
                kept += 1;
            }
        }
        kept
    }

    /// `y ← y − Q diag(α) Qᵀ y`: the projection onto the null space of every row added
    /// (exact for undamped rows).
    pub fn project_out(&self, y: &mut DVector<f64>) {
        let n = y.len();
        let q = self.q.as_slice();
        let y = y.as_mut_slice();
        for k in 0..self.rank {
            let col = &q[k * n..(k + 1) * n];
            let dot: f64 = col.iter().zip(y.iter()).map(|(a, b)| a * b).sum();
            let s = dot * self.alpha[k];
            for (yc, qc) in y.iter_mut().zip(col) {
                *yc -= s * qc;
            }
        }
    }

    /// The minimum-norm solution ŷ of `Ĵ ŷ = b` for the first block (the main task), `Ĵᵀ = Q R`:
    /// `ŷ = Q R⁻ᵀ b` over the kept rows; a dropped (dependent) row is ignored, so it is met
    /// exactly when `b` is consistent and otherwise left over (the truncated solution).
    /// Writes into `out`.
    pub fn solve_first_block(&mut self, b: &DVector<f64>, out: &mut DVector<f64>) {
        // Forward substitution on the kept rows: Rᵀ z = b, R upper triangular in (basis, row).
        let z = &mut self.z;
        let mut k = 0;
        for (row, kept) in self.first_block.iter().enumerate() {
            if !kept {
                continue;
            }
            let mut s = b[row];
            for j in 0..k {
                s -= self.r[(j, row)] * z[j];
            }
            z[k] = s / self.r[(k, row)];
            k += 1;
        }
        out.fill(0.0);
        for j in 0..k {
            out.axpy(z[j], &self.q.column(j), 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn solves_and_projects_like_the_pseudo_inverse() {
        let j = DMatrix::from_fn(3, 6, |i, k| {
            ((i * 7 + k * 3) as f64).sin() + ((i * k) as f64).cos()
        });
        let mut rs = RowSpace::new(6, 8, 1e-10);
        rs.add_rows(&j, 3, true, 0.0, 1.0);
        let b = DVector::from_vec(vec![0.3, -1.0, 0.5]);
        let mut y = DVector::zeros(6);
        rs.solve_first_block(&b, &mut y);
        let pinv = j.clone().pseudo_inverse(1e-12).unwrap();
        assert_relative_eq!(y, &pinv * &b, epsilon = 1e-12);
        let mut v = DVector::from_fn(6, |i, _| (i as f64).cos());
        let expected = &v - &pinv * (&j * &v);
        rs.project_out(&mut v);
        assert_relative_eq!(v, expected, epsilon = 1e-12);
    }

    #[test]
    fn dependent_rows_are_dropped() {
        let mut j = DMatrix::from_fn(3, 5, |i, k| ((i + 2 * k) as f64).cos());
        let r0 = j.row(0).into_owned();
        let r1 = j.row(1).into_owned();
        j.set_row(2, &(r0 * 2.0 - r1));
        let mut rs = RowSpace::new(5, 8, 1e-10);
        assert_eq!(rs.add_rows(&j, 3, true, 0.0, 1.0), 2);
        // A consistent right-hand side is still solved exactly.
        let b = &j * DVector::from_fn(5, |i, _| i as f64);
        let mut y = DVector::zeros(5);
        rs.solve_first_block(&b, &mut y);
        assert_relative_eq!(&j * y, b, epsilon = 1e-10);
        assert!(rs.first_block_min_ratio < 1e-10);
    }
}
