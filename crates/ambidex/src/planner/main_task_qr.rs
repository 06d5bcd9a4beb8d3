//! The main task of (26) factorized hand by hand, in the W-scaled coordinates of
//! [`RowSpace`](super::RowSpace) (ŷ = W^{1/2} q̃̇, Ĵ = J̃ W^{-1/2}).
//!
//! The rows of one extended finger in (25) touch only the joints that move its tip and its own
//! contact variables; fingers that share no joint (the two grippers of the case study) make
//! independent diagonal blocks of Ĵ, up to an ordering of rows and columns. Each block's
//! transpose is factorized by Householder reflections, `Ĵ_bᵀ = Q_b [R_b; 0]`, a row whose part
//! independent of the rows before it is below `tolerance` times its norm being dropped, as in
//! [`RowSpace`](super::RowSpace). That gives
//! - the main task's minimum-norm solution `ŷ = Ĵ⁺ b` of (26): `Q_b [R_b⁻ᵀ b_b; 0]` block by
//!   block, a dropped row ignored (the truncated pseudo-inverse);
//! - an orthonormal basis Z (n × p) of the null space of Ĵ: the trailing columns of each Q_b
//!   and the unit vectors of the columns no finger touches. The main task's null projector is
//!   `N(J̃) = W^{-1/2} Z Zᵀ W^{1/2}`, so the secondary tasks and the constraint gradient of
//!   (28)-(31), which act inside N(J̃), are composed in the p = n − rank(J̃) coordinates of Z
//!   (8 of the case study's 20). Z is formed block by block, and `Zᵀx` reads only the rows of
//!   Z where x is not zero (a secondary task's row has a few non-zero entries).

use nalgebra::{DMatrix, DVector};

use super::kernels::{axpy, dot};
use crate::grasp::Grasp;
use crate::model::Model;

/// One diagonal block of Ĵ: a set of fingers sharing joints, and its factorization.
#[derive(Debug, Clone)]
struct Block {
    /// Its rows of J̃, ascending (m_b).
    rows: Vec<usize>,
    /// Its columns of q̃ in the order the rows first touch them (n_b), so each Householder
    /// vector is zero past the columns of the rows it was made from.
    columns: Vec<usize>,
    /// The Householder vectors u_k, k < rank.
    reflectors: Reflectors,
    /// The block's rows of Ĵ as columns (n_b × m_b), each reflected by the Householder
    /// vectors made before it: its first entries are then its coordinates on the kept basis,
    /// `row_i = Σ_k R_ki q_k`, ending at the diagonal R_ii (q_k the k-th column of Q_b).
    a: Vec<f64>,
    /// Whether each row was kept (independent of the rows before it), and 1/R_ii if so.
    kept: Vec<bool>,
    inv_diagonal: Vec<f64>,
    /// Number of kept rows.
    rank: usize,
    /// The block's part of Z, `Q_b [0; I]`, as it is formed: column t at `[t n_b, (t + 1) n_b)`,
    /// t < n_b − rank (n_b × n_b).
    null_basis: Vec<f64>,
    /// The same by rows, for the products with Z: row i (the coefficients of column
    /// `columns[i]` of q̃) at `[i p_b, (i + 1) p_b)`, p_b = n_b − rank (n_b × n_b).
    null_rows: Vec<f64>,
    /// Scratch: one column of the block (n_b).
    work: Vec<f64>,
    /// Scratch of the singular-value estimate (m_b).
    iterate: Vec<f64>,
}

/// The factorization `Ĵᵀ = Q R` of the main task, block by block, with the basis Z of its null
/// space. Allocated once per grasp; nothing allocates after that.
#[derive(Debug, Clone)]
pub struct MainTaskQr {
    blocks: Vec<Block>,
    /// Columns of q̃ no row touches: free of the main task.
    free_columns: Vec<usize>,
    /// p, the number of columns of Z: each block's n_b − rank_b, then the free columns.
    nullity: usize,
    /// Relative tolerance for dropping a dependent row.
    tolerance: f64,
    /// Smallest ratio of a row's part independent of the rows before it to its norm (a
    /// conditioning indicator of the main task, 0 for a zero row).
    pub min_ratio: f64,
}

impl MainTaskQr {
    /// The factorization for the main task of `grasp`: finger i's rows `dim·i..dim·(i+1)` of J̃
    /// touch the joints that move its tip and its free contact variables.
    pub fn new(model: &Model, grasp: &Grasp, tolerance: f64) -> Self {
        let d = grasp.motion_space.dim();
        let groups: Vec<(Vec<usize>, Vec<usize>)> = grasp
            .fingers
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let mut columns: Vec<usize> = model
                    .frame_support(f.tip_frame)
                    .iter()
                    .map(|j| j.0)
                    .collect();
                columns.extend(grasp.free_columns(i).map(|(_, c)| c));
                ((d * i..d * (i + 1)).collect(), columns)
            })
            .collect();
        Self::from_row_groups(grasp.n_tilde(), &groups, tolerance)
    }

    /// The factorization for a matrix with `n` columns whose rows come in groups, each
    /// `(rows, columns)`: those rows are zero outside those columns. Groups sharing a column
    /// are merged into one block.
    pub fn from_row_groups(n: usize, groups: &[(Vec<usize>, Vec<usize>)], tolerance: f64) -> Self {
        let mut members: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
        for (rows, columns) in groups {
            // Absorb every block that shares a column with this group, in their order.
            let mut merged = (Vec::new(), Vec::new());
            let mut b = 0;
            while b < members.len() {
                if members[b].1.iter().any(|c| columns.contains(c)) {
                    let (r, c) = members.remove(b);
                    merged.0.extend(r);
                    merged.1.extend(c);
                } else {
                    b += 1;
                }
            }
            merged.0.extend(rows);
            merged.1.extend(columns);
            members.push(merged);
        }
        let blocks: Vec<Block> = members
            .into_iter()
            .map(|(mut rows, mut columns)| {
                rows.sort_unstable();
                rows.dedup();
                let mut seen = vec![false; n];
                columns.retain(|&c| !std::mem::replace(&mut seen[c], true));
                let (m, nc) = (rows.len(), columns.len());
                // Room for min(n_b, m_b) basis vectors.
                let capacity = nc.min(m);
                Block {
                    reflectors: Reflectors {
                        data: vec![0.0; nc * capacity],
                        tau: vec![0.0; capacity],
                        ends: vec![0; capacity],
                        len: nc,
                    },
                    a: vec![0.0; nc * m],
                    kept: vec![false; m],
                    inv_diagonal: vec![0.0; m],
                    rank: 0,
                    null_basis: vec![0.0; nc * nc],
                    null_rows: vec![0.0; nc * nc],
                    work: vec![0.0; nc],
                    iterate: vec![0.0; m],
                    rows,
                    columns,
                }
            })
            .collect();
        let free_columns = (0..n)
            .filter(|c| !blocks.iter().any(|b| b.columns.contains(c)))
            .collect();
        Self {
            blocks,
            free_columns,
            nullity: n,
            tolerance,
            min_ratio: 1.0,
        }
    }

    /// Factorizes `Ĵᵀ`, Ĵ = J̃ diag(w_inv_sqrt) (J̃ zero outside the blocks' pattern).
    pub fn factorize(&mut self, j: &DMatrix<f64>, w_inv_sqrt: &DVector<f64>) {
        self.min_ratio = 1.0;
        for b in &mut self.blocks {
            self.min_ratio = self
                .min_ratio
                .min(b.factorize(j, w_inv_sqrt, self.tolerance));
            b.form_null_basis();
        }
        self.nullity =
            self.free_columns.len() + self.blocks.iter().map(Block::nullity).sum::<usize>();
    }

    /// Number of independent rows kept.
    pub fn rank(&self) -> usize {
        self.blocks.iter().map(|b| b.rank).sum()
    }

    /// p, the dimension of the null space (the number of columns of Z).
    pub fn nullity(&self) -> usize {
        self.nullity
    }

    /// The smallest singular value of the factorized Ĵ = J̃ W^{-1/2}: the smallest over the
    /// blocks, 0 if a row was dropped as dependent. Each block's is σ_min of its triangular
    /// factor, by inverse iteration on R Rᵀ (two triangular solves an iteration); the estimate
    /// approaches σ_min from above. Meant for reporting a step flagged singular; allocates
    /// nothing.
    pub fn smallest_singular_value(&mut self) -> f64 {
        self.blocks
            .iter_mut()
            .map(Block::smallest_singular_value)
            .fold(f64::INFINITY, f64::min)
    }

    /// The minimum-norm solution ŷ of `Ĵ ŷ = b` (b over the rows of J̃), into `out` (n); a
    /// dropped row is ignored, so it is met exactly when `b` is consistent (the truncated
    /// solution).
    pub fn solve(&mut self, b: &DVector<f64>, out: &mut DVector<f64>) {
        out.fill(0.0);
        for block in &mut self.blocks {
            block.solve(b.as_slice(), out.as_mut_slice());
        }
    }

    /// `out = Zᵀ x`: a vector of q̃'s W-scaled coordinates (n) in the coordinates of Z (the
    /// first p entries of `out`).
    pub fn reduce(&self, x: &[f64], out: &mut [f64]) {
        let mut t = 0;
        for b in &self.blocks {
            let p = b.nullity();
            let out = &mut out[t..t + p];
            out.fill(0.0);
            for (&c, z) in b.columns.iter().zip(b.null_rows.chunks_exact(p.max(1))) {
                if x[c] != 0.0 {
                    axpy(x[c], z, out);
                }
            }
            t += p;
        }
        for &c in &self.free_columns {
            out[t] = x[c];
            t += 1;
        }
    }

    /// `y ← y + Z v`, v in the coordinates of Z (its first p entries).
    pub fn expand_add(&self, v: &[f64], y: &mut [f64]) {
        let mut t = 0;
        for b in &self.blocks {
            let p = b.nullity();
            for (&c, z) in b.columns.iter().zip(b.null_rows.chunks_exact(p.max(1))) {
                y[c] += dot(&z[..p], &v[t..]);
            }
            t += p;
        }
        for &c in &self.free_columns {
            y[c] += v[t];
            t += 1;
        }
    }
}

impl Block {
    /// Householder QR of this block of Ĵᵀ, row by row of Ĵ, each reflector applied to all the
    /// rows after it at once (they are independent of each other); returns the smallest
    /// independent-part ratio of its rows.
    fn factorize(&mut self, j: &DMatrix<f64>, w_inv_sqrt: &DVector<f64>, tolerance: f64) -> f64 {
        let (nc, m) = (self.columns.len(), j.nrows());
        let (j, w) = (j.as_slice(), w_inv_sqrt.as_slice());
        for (col, &row) in self.a.chunks_exact_mut(nc).zip(&self.rows) {
            for (x, &c) in col.iter_mut().zip(&self.columns) {
                *x = j[c * m + row] * w[c];
            }
        }
        self.rank = 0;
        let mut min_ratio = 1.0f64;
        for i in 0..self.rows.len() {
            // Row i reflected by H_0, …, H_{rank−1}: its first `rank` entries are its
            // coordinates on the kept basis, the rest its part independent of the rows before
            // it (reflections keep the norm).
            let (done, later) = self.a.split_at_mut((i + 1) * nc);
            let col = &mut done[i * nc..];
            let k = self.rank;
            let (norm0, rest) = (norm(col), norm(&col[k..]));
            min_ratio = min_ratio.min(if norm0 > 0.0 { rest / norm0 } else { 0.0 });
            self.kept[i] = norm0 > 0.0 && rest > tolerance * norm0;
            if self.kept[i] {
                // H_k maps the independent part x onto α e_k, u = x − α e_k; the sign of α
                // avoids cancellation, and ‖x − α e_k‖² = 2 ‖x‖ (‖x‖ + |x_k|).
                let x_k = col[k];
                let alpha = if x_k >= 0.0 { -rest } else { rest };
                let tau = 1.0 / (rest * (rest + x_k.abs()));
                self.reflectors.set(k, col, alpha, tau);
                col[k] = alpha;
                self.inv_diagonal[i] = 1.0 / alpha;
                self.reflectors.apply_to_each(k, later);
                self.rank += 1;
            }
        }
        min_ratio
    }

    /// Writes this block's part of the minimum-norm solution into `out`: `Rᵀ z = b` over the
    /// kept rows by forward substitution, then `Q_b [z; 0]`.
    fn solve(&mut self, b: &[f64], out: &mut [f64]) {
        let mut k = 0;
        for (&row, _) in self.rows.iter().zip(&self.kept).filter(|(_, kept)| **kept) {
            self.work[k] = b[row];
            k += 1;
        }
        self.work[k..].fill(0.0);
        // Moved out for the substitution, which reads the rest of the block (no allocation).
        let mut work = std::mem::take(&mut self.work);
        self.solve_lower(&mut work[..k]);
        self.work = work;
        self.apply_q();
        for (&c, x) in self.columns.iter().zip(&self.work) {
            out[c] = *x;
        }
    }

    /// n_b − rank, the block's share of the columns of Z.
    fn nullity(&self) -> usize {
        self.columns.len() - self.rank
    }

    /// σ_min of this block of Ĵ, 0 with a dropped row. The kept rows are `L Q_bᵀ` with L
    /// lower triangular (row k of L: the k-th kept row's coordinates on the basis, ending at
    /// its diagonal), so σ(Ĵ_b) = σ(L). Inverse iteration x ← (L Lᵀ)⁻¹ x, normalized, from the
    /// unit-norm vector of equal entries: after it, ‖(L Lᵀ)⁻¹ x‖ → 1/σ_min².
    fn smallest_singular_value(&mut self) -> f64 {
        const ITERATIONS: usize = 30;
        let r = self.rank;
        if r < self.rows.len() {
            return 0.0;
        }
        if r == 0 {
            return f64::INFINITY;
        }
        // Moved out for the solves, which read the rest of the block (no allocation).
        let mut iterate = std::mem::take(&mut self.iterate);
        let x = &mut iterate[..r];
        x.fill(1.0 / (r as f64).sqrt());
        let mut sigma = f64::INFINITY;
        for _ in 0..ITERATIONS {
            self.solve_lower(x);
            self.solve_lower_transposed(x);
            let growth = norm(x);
            if !(growth.is_finite() && growth > 0.0) {
                sigma = 0.0;
                break;
            }
            x.iter_mut().for_each(|e| *e /= growth);
            let next = 1.0 / growth.sqrt();
            let converged = (sigma - next).abs() <= 1e-12 * next;
            sigma = next;
            if converged {
                break;
            }
        }
        self.iterate = iterate;
        sigma
    }

    /// The kept rows, in order: (k, i) with i the row's index in the block and k its rank
    /// among the kept ones (row k of L is then column i of `a`, entries ..=k).
    fn kept_rows(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.kept
            .iter()
            .enumerate()
            .filter(|(_, kept)| **kept)
            .map(|(i, _)| i)
            .enumerate()
    }

    /// `x ← L⁻¹ x` by forward substitution (x: one entry per kept row).
    fn solve_lower(&self, x: &mut [f64]) {
        let nc = self.columns.len();
        for (k, i) in self.kept_rows() {
            let (done, rest) = x.split_at_mut(k);
            rest[0] = (rest[0] - dot(&self.a[i * nc..i * nc + k], done)) * self.inv_diagonal[i];
        }
    }

    /// `x ← L⁻ᵀ x`, by columns of Lᵀ (the rows of L, contiguous).
    fn solve_lower_transposed(&self, x: &mut [f64]) {
        let nc = self.columns.len();
        let mut k = self.rank;
        for i in (0..self.kept.len()).rev().filter(|&i| self.kept[i]) {
            k -= 1;
            x[k] *= self.inv_diagonal[i];
            let (before, rest) = x.split_at_mut(k);
            axpy(-rest[0], &self.a[i * nc..i * nc + k], before);
        }
    }

    /// `Q_b [0; I] = H_0 ⋯ H_{rank−1} [0; I]`, one reflector at a time for all the columns
    /// (independent of each other), then copied by rows.
    fn form_null_basis(&mut self) {
        let (nc, rank) = (self.columns.len(), self.rank);
        let p = nc - rank;
        let columns = &mut self.null_basis[..nc * p];
        for (t, col) in columns.chunks_exact_mut(nc).enumerate() {
            col.fill(0.0);
            col[rank + t] = 1.0;
        }
        for k in (0..rank).rev() {
            self.reflectors.apply_to_each(k, columns);
        }
        for (t, col) in columns.chunks_exact(nc).enumerate() {
            for (i, z) in col.iter().enumerate() {
                self.null_rows[i * p + t] = *z;
            }
        }
    }

    /// `work ← Q_b work = H_0 ⋯ H_{rank−1} work`.
    fn apply_q(&mut self) {
        for k in (0..self.rank).rev() {
            self.reflectors.apply_to_each(k, &mut self.work);
        }
    }
}

/// Householder vectors u_k of `H_k = I − τ_k u_k u_kᵀ`, τ_k = 2/‖u_k‖² (LAPACK's form: u_k is
/// not normalized, so making it costs no square root and no scaling pass), each kept over the
/// entries `k..end_k` outside which it is zero.
#[derive(Debug, Clone)]
struct Reflectors {
    /// u_k at `[k len, (k + 1) len)`, entries k..end_k valid.
    data: Vec<f64>,
    /// τ_k.
    tau: Vec<f64>,
    /// end_k.
    ends: Vec<usize>,
    /// The vectors' length n_b.
    len: usize,
}

impl Reflectors {
    /// u_k = x − α e_k from the entries k.. of x, ending after its last non-zero, with
    /// τ_k = 2/‖u_k‖².
    fn set(&mut self, k: usize, x: &[f64], alpha: f64, tau: f64) {
        let end = k
            + 1
            + x[k + 1..]
                .iter()
                .rposition(|e| *e != 0.0)
                .map_or(0, |e| e + 1);
        let u = &mut self.data[k * self.len + k..k * self.len + end];
        u.copy_from_slice(&x[k..end]);
        u[0] -= alpha;
        self.tau[k] = tau;
        self.ends[k] = end;
    }

    /// `x ← H_k x` for each of the vectors (of length n_b) laid end to end in `xs`.
    fn apply_to_each(&self, k: usize, xs: &mut [f64]) {
        let (end, tau) = (self.ends[k], self.tau[k]);
        let u = &self.data[k * self.len + k..k * self.len + end];
        for x in xs.chunks_exact_mut(self.len) {
            let x = &mut x[k..end];
            let s = tau * dot(u, x);
            axpy(-s, u, x);
        }
    }
}

/// The Euclidean norm of `x`.
fn norm(x: &[f64]) -> f64 {
    dot(x, x).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Two blocks (rows 0-1 on columns 0, 1, 4; rows 2-4 on columns 2, 3, 5, row 4 dependent)
    /// and a free column 6.
    fn sparse() -> (DMatrix<f64>, MainTaskQr) {
        let mut j = DMatrix::zeros(5, 7);
        for (r, c, x) in [
            (0, 0, 1.0),
            (0, 1, 0.5),
            (0, 4, -0.3),
            (1, 0, 0.2),
            (1, 4, 0.9),
            (2, 2, 0.7),
            (2, 5, 0.1),
            (3, 3, -0.4),
            (3, 5, 0.8),
        ] {
            j[(r, c)] = x;
        }
        let r4 = j.row(2) * 2.0 - j.row(3);
        j.set_row(4, &r4);
        let groups = vec![
            (vec![0, 1], vec![0, 1, 4]),
            (vec![2], vec![2, 5]),
            (vec![3, 4], vec![3, 5, 2]),
        ];
        (j, MainTaskQr::from_row_groups(7, &groups, 1e-10))
    }

    #[test]
    fn solves_like_the_pseudo_inverse_and_spans_the_null_space() {
        let (j, mut qr) = sparse();
        let w = DVector::from_fn(7, |i, _| 1.0 / (1.0 + i as f64).sqrt());
        qr.factorize(&j, &w);
        assert_eq!(qr.blocks.len(), 2);
        assert_eq!(qr.rank(), 4);
        assert_eq!(qr.nullity(), 3);
        assert!(qr.min_ratio < 1e-10);
        let jh = DMatrix::from_fn(5, 7, |r, c| j[(r, c)] * w[c]);
        // A consistent right-hand side is met, with the minimum norm (no part in null(Ĵ)).
        let b = &jh * DVector::from_fn(7, |i, _| (i as f64).cos());
        let mut y = DVector::zeros(7);
        qr.solve(&b, &mut y);
        assert_relative_eq!(&jh * &y, b, epsilon = 1e-12);
        let mut zy = vec![0.0; 7];
        qr.reduce(y.as_slice(), &mut zy);
        assert!(zy[..3].iter().all(|x| x.abs() < 1e-12), "{zy:?}");
        // Z is orthonormal, Ĵ Z = 0, and Z Zᵀ is the null projector I − Ĵ⁺Ĵ.
        let mut z = DMatrix::zeros(7, 3);
        for t in 0..3 {
            let mut e = [0.0; 3];
            e[t] = 1.0;
            let mut col = vec![0.0; 7];
            qr.expand_add(&e, &mut col);
            z.set_column(t, &DVector::from_vec(col));
        }
        assert_relative_eq!(z.transpose() * &z, DMatrix::identity(3, 3), epsilon = 1e-12);
        assert!((&jh * &z).norm() < 1e-12);
        let x = DVector::from_fn(7, |i, _| (1.0 + i as f64).ln());
        let mut reduced = vec![0.0; 7];
        qr.reduce(x.as_slice(), &mut reduced);
        let mut px = DVector::zeros(7);
        qr.expand_add(&reduced, px.as_mut_slice());
        let jh4 = jh.rows(0, 4).into_owned();
        let pinv = jh4
            .clone()
            .pseudo_inverse(1e-14)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_relative_eq!(px, &x - &pinv * (&jh4 * &x), epsilon = 1e-12);
        // Row 4 was dropped as dependent: Ĵ is rank-deficient.
        assert_eq!(qr.smallest_singular_value(), 0.0);
    }

    /// σ_min against nalgebra's SVD, on a well-conditioned Ĵ and on ones whose last row comes
    /// within ε of the others' span (kept: ε is above the tolerance).
    #[test]
    fn smallest_singular_value_matches_the_svd() {
        let (mut j, _) = sparse();
        let groups = vec![(vec![0, 1], vec![0, 1, 4]), (vec![2, 3, 4], vec![2, 3, 5])];
        let w = DVector::from_fn(7, |i, _| 1.0 / (1.0 + i as f64).sqrt());
        for eps in [1.0, 1e-2, 1e-4, 1e-7] {
            let r4 = j.row(2) * 2.0 - j.row(3);
            j.set_row(4, &r4);
            j[(4, 2)] += eps;
            j[(4, 3)] -= 0.5 * eps;
            let mut qr = MainTaskQr::from_row_groups(7, &groups, 1e-10);
            qr.factorize(&j, &w);
            assert_eq!(qr.rank(), 5);
            let jh = DMatrix::from_fn(5, 7, |r, c| j[(r, c)] * w[c]);
            let expected = jh.singular_values().min();
            let sigma = qr.smallest_singular_value();
            assert_relative_eq!(sigma, expected, max_relative = 1e-9);
        }
    }
}
