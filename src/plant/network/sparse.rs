//! Sparse LU for the larger networks (a feeder has a hundred nodes and more, each joined to a
//! handful of others). Factorizations are rare (one per switch state or tap position) and the
//! solve runs every step, so the factorization may be simple and the solve must be lean:
//! 1. a minimum-degree ordering of the structurally symmetric pattern (nodal matrices are);
//! 2. LU without pivoting in that order, computed densely once - entries outside the fill
//!    pattern stay exactly zero - with a pivot check: a pivot that would need partial pivoting
//!    makes the caller fall back to the dense LU ([`super::DenseLu`]);
//! 3. L and U kept as compressed rows of their nonzeros: a solve is two sparse triangular
//!    sweeps, about `2 nnz(L + U)` flops instead of `2 n^2`.

use super::lu::LinearSolver;

/// Sparse LU factors in a fill-reducing order.
#[derive(Debug, Clone)]
pub struct SparseLu {
    n: usize,
    /// `order[k]`: the original index of the k-th eliminated node.
    order: Vec<usize>,
    /// Strictly lower L by rows, (column, value) in column order; row `r` ends at `l_end[r]`.
    l: Vec<(u32, f64)>,
    l_end: Vec<u32>,
    /// Strictly upper U by rows, as L, and the inverse of its diagonal.
    u: Vec<(u32, f64)>,
    u_end: Vec<u32>,
    u_diag_inv: Vec<f64>,
    /// Work vector of the solve, in elimination order.
    work: std::cell::RefCell<Vec<f64>>,
}

/// Greedy minimum degree on the symmetric pattern of `matrix`.
fn minimum_degree(n: usize, matrix: &[f64]) -> Vec<usize> {
    let mut adj = vec![false; n * n];
    for i in 0..n {
        for j in 0..n {
            if i != j && (matrix[i * n + j] != 0.0 || matrix[j * n + i] != 0.0) {
                adj[i * n + j] = true;
            }
        }
    }
    let mut degree: Vec<usize> = (0..n).map(|i| adj[i * n..(i + 1) * n].iter().filter(|x| **x).count()).collect();
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        let v = (0..n).filter(|&i| !done[i]).min_by_key(|&i| (degree[i], i)).unwrap_or(0);
        done[v] = true;
        order.push(v);
        let nbrs: Vec<usize> = (0..n).filter(|&j| !done[j] && adj[v * n + j]).collect();
        for &a in &nbrs {
            adj[a * n + v] = false;
            for &b in &nbrs {
                if a != b && !adj[a * n + b] {
                    adj[a * n + b] = true;
                }
            }
        }
        for &a in &nbrs {
            degree[a] = (0..n).filter(|&j| !done[j] && adj[a * n + j]).count();
        }
    }
    order
}

impl LinearSolver for SparseLu {
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize> {
        assert_eq!(matrix.len(), n * n, "SparseLu: matrix is not n x n");
        let order = minimum_degree(n, matrix);
        let mut a: Vec<f64> = vec![0.0; n * n];
        for (r, &i) in order.iter().enumerate() {
            for (c, &j) in order.iter().enumerate() {
                a[r * n + c] = matrix[i * n + j];
            }
        }
        for k in 0..n {
            let row_scale = a[k * n..(k + 1) * n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let col_scale = (k..n).fold(0.0f64, |m, r| m.max(a[r * n + k].abs()));
            let d = a[k * n + k];
            // No pivoting: refuse a pivot that partial pivoting would have replaced by far.
            if d.abs() <= 1e-12 * row_scale.max(f64::MIN_POSITIVE) || d.abs() < 1e-3 * col_scale {
                return Err(order[k]);
            }
            for r in k + 1..n {
                let f = a[r * n + k];
                if f != 0.0 {
                    let f = f / d;
                    a[r * n + k] = f;
                    for c in k + 1..n {
                        let u = a[k * n + c];
                        if u != 0.0 {
                            a[r * n + c] -= f * u;
                        }
                    }
                }
            }
        }
        let (mut l, mut l_end, mut u, mut u_end, mut u_diag_inv) = (vec![], vec![], vec![], vec![], vec![]);
        let nonzero = |row: &[f64], cols: std::ops::Range<usize>| {
            cols.filter(|&c| row[c] != 0.0).map(|c| (c as u32, row[c])).collect::<Vec<_>>()
        };
        for r in 0..n {
            let row = &a[r * n..(r + 1) * n];
            l.extend(nonzero(row, 0..r));
            l_end.push(l.len() as u32);
            u_diag_inv.push(1.0 / row[r]);
            u.extend(nonzero(row, r + 1..n));
            u_end.push(u.len() as u32);
        }
        Ok(Self { n, order, l, l_end, u, u_end, u_diag_inv, work: std::cell::RefCell::new(vec![0.0; n]) })
    }

    fn solve(&self, rhs: &[f64], x: &mut [f64]) {
        let mut y = self.work.borrow_mut();
        for (yk, &i) in y.iter_mut().zip(&self.order) {
            *yk = rhs[i];
        }
        let mut start = 0;
        for (r, &end) in self.l_end.iter().enumerate() {
            let mut acc = y[r];
            for &(c, v) in &self.l[start..end as usize] {
                acc -= v * y[c as usize];
            }
            y[r] = acc;
            start = end as usize;
        }
        let mut end = self.u.len();
        for r in (0..self.n).rev() {
            let start = if r == 0 { 0 } else { self.u_end[r - 1] as usize };
            let mut acc = y[r];
            for &(c, v) in &self.u[start..end] {
                acc -= v * y[c as usize];
            }
            y[r] = acc * self.u_diag_inv[r];
            end = start;
        }
        for (yk, &i) in y.iter().zip(&self.order) {
            x[i] = *yk;
        }
    }
}

impl SparseLu {
    /// Nonzeros of L and U (diagonal included).
    pub fn nonzeros(&self) -> usize {
        self.l.len() + self.u.len() + self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::network::DenseLu;

    #[test]
    fn agrees_with_dense_lu_on_a_tree_like_system() {
        // A chain of 3-node "buses", each coupled internally and to the next bus.
        let n = 30;
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            g[i * n + i] = 10.0 + i as f64 * 0.1;
            if i % 3 != 2 {
                g[i * n + i + 1] = -1.0;
                g[(i + 1) * n + i] = -1.0;
            }
            if i + 3 < n {
                g[i * n + i + 3] = -2.5;
                g[(i + 3) * n + i] = -2.4;
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
        DenseLu::factorize(n, &g).unwrap().solve(&b, &mut x1);
        let s = SparseLu::factorize(n, &g).unwrap();
        s.solve(&b, &mut x2);
        for (a, c) in x1.iter().zip(&x2) {
            assert!((a - c).abs() < 1e-13, "{a} vs {c}");
        }
        assert!(s.nonzeros() < n * n / 3, "{}", s.nonzeros());
    }

    #[test]
    fn refuses_a_matrix_that_needs_pivoting() {
        assert!(SparseLu::factorize(2, &[0.0, 1.0, 1.0, 0.0]).is_err());
    }
}
