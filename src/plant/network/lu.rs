//! Linear solvers for the nodal equations `G v = i`, behind one trait so that the network never
//! names a back-end. Dense LU with partial pivoting: the smib and wind-farm networks have a few
//! dozen nodes, where dense beats sparse bookkeeping (benchmarked in benches/plant.rs).

/// A factorized conductance matrix.
pub trait LinearSolver: Sized + Send {
    /// Factorize the `n x n` row-major matrix; `Err(row)` names the row without a pivot.
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize>;
    /// Solve `G x = rhs` into `x` (both of length n). Allocates nothing.
    fn solve(&self, rhs: &[f64], x: &mut [f64]);
}

/// Dense LU factors `P G = L U`, row-major, unit lower triangle implicit.
#[derive(Debug, Clone)]
pub struct DenseLu {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
}

impl LinearSolver for DenseLu {
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize> {
        assert_eq!(matrix.len(), n * n, "DenseLu: matrix is not n x n");
        let mut lu = matrix.to_vec();
        let mut perm: Vec<usize> = (0..n).collect();
        let scale = matrix.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
        for k in 0..n {
            let (p, pivot) =
                (k..n).map(|r| (r, lu[r * n + k].abs())).fold((k, -1.0), |a, b| if b.1 > a.1 { b } else { a });
            if pivot <= 1e-14 * scale {
                return Err(perm[k]);
            }
            if p != k {
                for c in 0..n {
                    lu.swap(k * n + c, p * n + c);
                }
                perm.swap(k, p);
            }
            let d = lu[k * n + k];
            for r in k + 1..n {
                let f = lu[r * n + k] / d;
                lu[r * n + k] = f;
                if f != 0.0 {
                    for c in k + 1..n {
                        lu[r * n + c] -= f * lu[k * n + c];
                    }
                }
            }
        }
        Ok(Self { n, lu, perm })
    }

    fn solve(&self, rhs: &[f64], x: &mut [f64]) {
        let n = self.n;
        debug_assert!(rhs.len() == n && x.len() == n);
        // y = L^-1 P rhs, then x = U^-1 y, in x.
        for (xi, &p) in x.iter_mut().zip(&self.perm) {
            *xi = rhs[p];
        }
        for i in 0..n {
            let s: f64 = self.lu[i * n..i * n + i].iter().zip(&x[..i]).map(|(l, y)| l * y).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = self.lu[i * n + i + 1..(i + 1) * n].iter().zip(&x[i + 1..]).map(|(u, v)| u * v).sum();
            x[i] = (x[i] - s) / self.lu[i * n + i];
        }
    }
}

/// The explicit inverse `G^-1` (from the LU factors), for small networks: a solve is one
/// matrix-vector product without the permutation and the two triangular sweeps, which is faster
/// below a few dozen nodes (benches/plant.rs). Accuracy: the conductance matrices here are
/// diagonally dominant, so the inverse loses no more digits than the triangular solves.
#[derive(Debug, Clone)]
pub struct DenseInverse {
    n: usize,
    inv: Vec<f64>,
    /// The inverse again, by blocks of four rows (the last padded with zero rows), each block
    /// column by column: `blocks[(b n + j) 4 + k] = inv[(4 b + k) n + j]`, what the solve reads.
    blocks: Vec<f64>,
}

impl DenseInverse {
    /// The inverse, row-major.
    pub fn matrix(&self) -> &[f64] {
        &self.inv
    }
}

impl LinearSolver for DenseInverse {
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize> {
        let lu = DenseLu::factorize(n, matrix)?;
        let mut inv = vec![0.0; n * n];
        let (mut e, mut col) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            lu.solve(&e, &mut col);
            for i in 0..n {
                inv[i * n + j] = col[i];
            }
        }
        let mut blocks = vec![0.0; n.div_ceil(4) * 4 * n];
        for (i, row) in inv.chunks_exact(n).enumerate() {
            for (j, &a) in row.iter().enumerate() {
                blocks[((i / 4) * n + j) * 4 + i % 4] = a;
            }
        }
        Ok(Self { n, inv, blocks })
    }

    fn solve(&self, rhs: &[f64], x: &mut [f64]) {
        let n = self.n;
        debug_assert!(rhs.len() == n && x.len() == n);
        if n == 0 {
            return;
        }
        let rhs = &rhs[..n];
        // Four rows at a time, one column a step: each product is a vector of four rows by one
        // broadcast `rhs[j]`, four sums in flight. Each row still sums in column order from
        // -0.0, as `Iterator::sum` does (the same bits as a row-by-row dot product).
        for (b, xb) in x[..n].chunks_mut(4).enumerate() {
            let block = &self.blocks[4 * n * b..4 * n * (b + 1)];
            let mut acc = [-0.0f64; 4];
            for (col, &r) in block.chunks_exact(4).zip(rhs) {
                for k in 0..4 {
                    acc[k] += col[k] * r;
                }
            }
            for (xi, a) in xb.iter_mut().zip(acc) {
                *xi = a;
            }
        }
    }
}

/// The factors of one switch state: the explicit inverse for small networks, block sparse LU
/// for larger or sparse ones, dense LU with partial pivoting when a matrix needs pivoting
/// between blocks.
#[derive(Debug, Clone)]
pub enum Factors {
    /// `n <= INVERSE_MAX_NODES`, unless block LU is cheaper.
    Inverse(DenseInverse),
    /// Larger networks, and smaller ones sparse enough ([`BLOCK_PRODUCT_COST`]).
    Block(super::block::BlockLu),
    /// Larger networks whose matrix needs pivoting between blocks.
    Lu(DenseLu),
}

/// Largest network solved through the explicit inverse.
pub const INVERSE_MAX_NODES: usize = 48;

/// The cost of one block of a block LU solve in multiply-adds of the inverse's product (whose
/// cost is `n^2`): up to [`INVERSE_MAX_NODES`], block LU is used when its blocks cost less.
/// Measured on radial chains (the 2 GHz EPYC VM): 18 nodes solve in 0.10 us either way (16
/// blocks), 24 nodes in 0.17 us by the inverse and 0.13 us by 22 blocks, 48 nodes in 0.62 and
/// 0.27 us: the break-even is near 20 multiply-adds a block.
pub const BLOCK_PRODUCT_COST: usize = 20;

impl LinearSolver for Factors {
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize> {
        if n <= INVERSE_MAX_NODES {
            match super::block::BlockLu::factorize(n, matrix) {
                Ok(b) if b.blocks() * BLOCK_PRODUCT_COST < n * n => Ok(Self::Block(b)),
                _ => DenseInverse::factorize(n, matrix).map(Self::Inverse),
            }
        } else {
            super::block::BlockLu::factorize(n, matrix)
                .map(Self::Block)
                .or_else(|_| DenseLu::factorize(n, matrix).map(Self::Lu))
        }
    }

    fn solve(&self, rhs: &[f64], x: &mut [f64]) {
        match self {
            Self::Inverse(f) => f.solve(rhs, x),
            Self::Block(f) => f.solve(rhs, x),
            Self::Lu(f) => f.solve(rhs, x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system() {
        // [[0, 2, 1], [1, 1, 0], [3, 0, 1]] x = b with x = [1, 2, 3].
        let g = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let x = [1.0, 2.0, 3.0];
        let b: Vec<f64> = (0..3).map(|r| (0..3).map(|c| g[r * 3 + c] * x[c]).sum()).collect();
        let lu = DenseLu::factorize(3, &g).unwrap();
        let mut got = [0.0; 3];
        lu.solve(&b, &mut got);
        for (a, e) in got.iter().zip(x) {
            assert!((a - e).abs() < 1e-14, "{got:?}");
        }
    }

    #[test]
    fn inverse_and_lu_agree() {
        let g = [4.0, -1.0, 0.0, -1.0, 4.0, -1.0, 0.0, -1.0, 4.0];
        let b = [1.0, 2.0, 3.0];
        let (mut x1, mut x2) = ([0.0; 3], [0.0; 3]);
        DenseLu::factorize(3, &g).unwrap().solve(&b, &mut x1);
        DenseInverse::factorize(3, &g).unwrap().solve(&b, &mut x2);
        for (a, c) in x1.iter().zip(x2) {
            assert!((a - c).abs() < 1e-15);
        }
    }

    /// A small dense network solves through the inverse; a chain of 3-node buses of the same
    /// size through block LU from about 30 nodes (see [`BLOCK_PRODUCT_COST`]); both agree with
    /// dense LU.
    #[test]
    fn small_networks_take_the_cheaper_solver() {
        let chain = |n: usize| {
            let mut g = vec![0.0; n * n];
            for i in 0..n {
                g[i * n + i] = 10.0;
                for j in (i / 3 * 3..(i / 3 * 3 + 3).min(n)).filter(|&j| j != i) {
                    g[i * n + j] = -1.0;
                }
                if i + 3 < n {
                    (g[i * n + i + 3], g[(i + 3) * n + i]) = (-2.5, -2.5);
                }
            }
            g
        };
        let dense = |n: usize| (0..n * n).map(|k| if k % (n + 1) == 0 { 3.0 * n as f64 } else { -1.0 }).collect();
        for (n, g, block) in [(12, chain(12), false), (36, chain(36), true), (36, dense(36), false)] {
            let f = Factors::factorize(n, &g).unwrap();
            assert_eq!(matches!(f, Factors::Block(_)), block, "{n} nodes");
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
            f.solve(&b, &mut x1);
            DenseLu::factorize(n, &g).unwrap().solve(&b, &mut x2);
            for (a, c) in x1.iter().zip(&x2) {
                assert!((a - c).abs() < 1e-13, "{n} nodes: {a} vs {c}");
            }
        }
    }

    #[test]
    fn singular_matrix_names_the_row() {
        assert!(DenseLu::factorize(2, &[1.0, 1.0, 1.0, 1.0]).is_err());
    }
}
