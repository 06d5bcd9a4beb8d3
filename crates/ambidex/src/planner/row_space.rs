//! A rank-robust orthogonal basis of the row space of a stack of Jacobians, in the
//! W-scaled coordinates ŷ = W^{1/2} q̃̇ where the weighted pseudo-inverse of (26) becomes the
//! ordinary one: with Ĵ = J W^{-1/2}, `J† = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ = W^{-1/2} Ĵ⁺` and the null
//! projector `N(J) = I − J†J = W^{-1/2}(I − Ĵ⁺Ĵ)W^{1/2}`.
//!
//! Rows are added by classical Gram-Schmidt with one re-orthogonalization pass (CGS2); a row
//! whose remainder is below `tolerance` times its own norm is dependent on the rows before it
//! and is dropped (a truncated pseudo-inverse). So the augmented Jacobians of (29) may have more rows
//! than q̃ has columns, or dependent rows, and N(J^A) stays a projector. Projectors are never
//! formed: `N y = y − U D⁻¹ (Uᵀ y)` costs two products with the n × r basis U. The basis
//! vectors are the rows' independent parts themselves, not normalized (D = UᵀU is diagonal,
//! kept as 1/‖u_k‖²): adding a row then costs no square root and no division that the next
//! row waits on.
//!
//! The planner keeps here the rows of its secondary tasks, given in the coordinates of the
//! null space of the main task ([`MainTaskQr`](super::MainTaskQr)), where they are a fraction
//! of their length in q̃; a row's dependence is still judged relative to its norm in q̃
//! ([`RowSpace::add_row`]).
//!
//! A row may be added with a damping λ: its basis direction u then projects with the weight
//! s²/(s² + λ²), s the norm of its independent part, the damped least-squares projector
//! I − Jᵀ(JJᵀ + λ²)⁻¹J along that direction. A task whose Jacobian fades (ε_m at its minimum,
//! where J = m ∂m/∂ξ → 0) then releases its direction to the tasks below it continuously,
//! instead of blocking it forever with a vanishing row; for s ≫ λ the projection is exact.

use nalgebra::{DMatrix, DVector};

use super::kernels::{axpy, dot};

/// The basis U (len × r, orthogonal columns) of the rows added so far, with the triangular
/// factor of the first block (a task's own Jacobian), so its minimum-norm solution is available.
#[derive(Debug, Clone)]
pub struct RowSpace {
    /// Orthogonal basis, column k (u_k, the part of the k-th kept row independent of the rows
    /// before it) valid for k < rank in its first `len` entries (n × capacity).
    basis: DMatrix<f64>,
    /// Length of the rows, at most n.
    len: usize,
    /// C of the first block: row i of that block = Σ_k C[(k, i)] u_k, unit upper triangular
    /// on the kept rows (capacity × capacity).
    r: DMatrix<f64>,
    /// Number of basis columns in use.
    rank: usize,
    /// 1/‖u_k‖² of each basis column (capacity).
    inv_norm_sq: DVector<f64>,
    /// Projection weight of each basis column over its squared norm, α_k/‖u_k‖², α_k the
    /// damped weight s²/(s² + λ²) (times the row's weight) of s = ‖u_k‖ (capacity).
    alpha: DVector<f64>,
    /// Rows of the first block and whether each was kept.
    first_block: Vec<bool>,
    /// Relative tolerance for dropping a dependent row.
    tolerance: f64,
    /// Scratch for one row (n).
    scratch: DVector<f64>,
    /// Scratch: Gram-Schmidt coefficients of one row, and of one pass (capacity).
    coeffs: DVector<f64>,
    dots: DVector<f64>,
    /// Scratch: the triangular solve of the first block (capacity).
    z: DVector<f64>,
    /// Smallest kept remainder norm over the rows' own norms, of the first block (a
    /// conditioning indicator).
    pub first_block_min_ratio: f64,
}

impl RowSpace {
    /// Space for up to `capacity` rows of length up to `n` (`n` until [`Self::clear`] says
    /// otherwise).
    pub fn new(n: usize, capacity: usize, tolerance: f64) -> Self {
        let capacity = capacity.max(1);
        Self {
            basis: DMatrix::zeros(n, capacity.min(n)),
            len: n,
            r: DMatrix::zeros(capacity, capacity),
            rank: 0,
            inv_norm_sq: DVector::zeros(capacity),
            alpha: DVector::zeros(capacity),
            first_block: Vec::with_capacity(capacity),
            tolerance,
            scratch: DVector::zeros(n),
            coeffs: DVector::zeros(capacity),
            dots: DVector::zeros(capacity),
            z: DVector::zeros(capacity),
            first_block_min_ratio: 1.0,
        }
    }

    /// Forgets every row; the rows added from now on have `len` entries (at most `n`).
    pub fn clear(&mut self, len: usize) {
        self.len = len.min(self.basis.nrows());
        self.rank = 0;
        self.first_block.clear();
        self.first_block_min_ratio = 1.0;
    }

    /// Number of independent rows kept.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Adds the rows of `rows` (already W-scaled; their first `len` entries) with damping
    /// `lambda` (0: exact) and a projection `weight` in [0, 1] (1: a full row; a task fading in
    /// or out by (38) enters with its gain ρ, so the projectors below it change continuously);
    /// returns how many rows were independent. `first` marks the block whose R factor is kept
    /// for [`Self::solve_first_block`].
    pub fn add_rows(
        &mut self,
        rows: &DMatrix<f64>,
        nrows: usize,
        first: bool,
        lambda: f64,
        weight: f64,
    ) -> usize {
        let mut kept = 0;
        for i in 0..nrows {
            for c in 0..self.len {
                self.scratch[c] = rows[(i, c)];
            }
            kept += usize::from(self.add_block_scratch(first, lambda, weight));
        }
        kept
    }

    /// [`Self::add_rows`] for rows held as the columns of `columns` (row i the first `len`
    /// entries of column i, contiguous).
    pub fn add_columns_as_rows(
        &mut self,
        columns: &DMatrix<f64>,
        nrows: usize,
        first: bool,
        lambda: f64,
        weight: f64,
    ) -> usize {
        let (stride, len) = (columns.nrows(), self.len);
        let mut kept = 0;
        for i in 0..nrows {
            self.scratch.as_mut_slice()[..len]
                .copy_from_slice(&columns.as_slice()[i * stride..i * stride + len]);
            kept += usize::from(self.add_block_scratch(first, lambda, weight));
        }
        kept
    }

    /// Adds the row in `scratch` as one of a block of [`Self::add_rows`], its dependence
    /// judged relative to its own norm, recording its R column if it belongs to the first
    /// block; returns whether it was independent.
    fn add_block_scratch(&mut self, first: bool, lambda: f64, weight: f64) -> bool {
        let row = &self.scratch.as_slice()[..self.len];
        let norm0 = dot(row, row).sqrt();
        let (keep, norm_sq) = self.add_scratch(norm0, lambda, weight);
        if first && self.first_block.len() < self.r.ncols() {
            let ratio = if norm0 > 0.0 {
                norm_sq.sqrt() / norm0
            } else {
                0.0
            };
            self.first_block_min_ratio = self.first_block_min_ratio.min(ratio);
            let row = self.first_block.len();
            let below = self.rank - usize::from(keep);
            for k in 0..below {
                self.r[(k, row)] = self.coeffs[k];
            }
            if keep {
                self.r[(below, row)] = 1.0;
            }
            self.first_block.push(keep);
        }
        keep
    }

    /// Adds one row (`len` entries) as [`Self::add_rows`] does, its dependence judged
    /// relative to `reference_norm` instead of its own norm (a row given in the coordinates
    /// of a subspace, whose norm in the full space is the reference). Returns whether it was
    /// independent.
    pub fn add_row(&mut self, row: &[f64], reference_norm: f64, lambda: f64, weight: f64) -> bool {
        let len = self.len;
        self.scratch.as_mut_slice()[..len].copy_from_slice(&row[..len]);
        self.add_scratch(reference_norm, lambda, weight).0
    }

    /// Orthogonalizes the row in `scratch` against the basis and, if its remainder is above
    /// the tolerance times `reference_norm`, appends it; returns (kept, squared remainder
    /// norm), the Gram-Schmidt coefficients (on the u_k) left in `coeffs`.
    fn add_scratch(&mut self, reference_norm: f64, lambda: f64, weight: f64) -> (bool, f64) {
        let (n, len, rank) = (self.basis.nrows(), self.len, self.rank);
        // Classical Gram-Schmidt, repeated once when the first pass cancelled most of the
        // row (to half its norm; "twice is enough", Kahan-Parlett; CGS2): the second pass
        // restores orthogonality, and a pass's dot products do not wait on each other.
        let q = self.basis.as_slice();
        let inv_norm_sq = &self.inv_norm_sq.as_slice()[..rank];
        let dots = &mut self.dots.as_mut_slice()[..rank];
        let coeffs = &mut self.coeffs.as_mut_slice()[..rank];
        coeffs.fill(0.0);
        let x = &mut self.scratch.as_mut_slice()[..len];
        let mut before = dot(x, x);
        let mut norm_sq = before;
        for _ in 0..2 {
            for k in 0..rank {
                dots[k] = dot(&q[k * n..k * n + len], x) * inv_norm_sq[k];
            }
            for k in 0..rank {
                axpy(-dots[k], &q[k * n..k * n + len], x);
                coeffs[k] += dots[k];
            }
            norm_sq = dot(x, x);
            if norm_sq > 0.25 * before {
                break;
            }
            before = norm_sq;
        }
        let threshold = self.tolerance * reference_norm;
        let keep = reference_norm > 0.0
            && norm_sq > threshold * threshold
            && rank < self.basis.ncols().min(len);
        if keep {
            self.basis.as_mut_slice()[rank * n..rank * n + len].copy_from_slice(x);
            self.inv_norm_sq[rank] = 1.0 / norm_sq;
            self.alpha[rank] = weight / (norm_sq + lambda * lambda);
            self.rank += 1;
        }
        (keep, norm_sq)
    }

    /// `y ← y − U diag(α_k/‖u_k‖²) Uᵀ y` (`len` entries): the projection onto the null space
    /// of every row added (exact for undamped rows).
    pub fn project_out(&self, y: &mut [f64]) {
        let (n, len) = (self.basis.nrows(), self.len);
        let q = self.basis.as_slice();
        let y = &mut y[..len];
        for (k, alpha) in self.alpha.as_slice()[..self.rank].iter().enumerate() {
            let col = &q[k * n..k * n + len];
            let s = dot(col, y) * alpha;
            axpy(-s, col, y);
        }
    }

    /// The minimum-norm solution ŷ of `Ĵ ŷ = b` for the first block, `Ĵᵀ = U C`:
    /// `ŷ = U D⁻¹ C⁻ᵀ b` over the kept rows (D = UᵀU); a dropped (dependent) row is ignored,
    /// so it is met exactly when `b` is consistent and otherwise left over (the truncated
    /// solution). Writes into `out` (its first `len` entries).
    pub fn solve_first_block(&mut self, b: &DVector<f64>, out: &mut DVector<f64>) {
        // Forward substitution on the kept rows: Cᵀ z = b, C unit upper triangular in
        // (basis, row).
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
            z[k] = s;
            k += 1;
        }
        let (n, len) = (self.basis.nrows(), self.len);
        let out = &mut out.as_mut_slice()[..len];
        out.fill(0.0);
        for j in 0..k {
            axpy(
                z[j] * self.inv_norm_sq[j],
                &self.basis.as_slice()[j * n..j * n + len],
                out,
            );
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
        rs.project_out(v.as_mut_slice());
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
