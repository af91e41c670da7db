//! Block sparse LU for the feeder-sized networks. The nodes are grouped into blocks of up to
//! three (consecutive, mutually coupled nodes: the phases of a bus, as the builders number
//! them), every block padded to 3x3, and the blocks eliminated children first from the centre
//! of the tree when they form one (a radial network: no fill, the shallowest elimination tree),
//! in minimum-degree order otherwise. Each
//! pivot block is inverted with partial pivoting inside it; there is no pivoting between blocks,
//! so a factorization is accepted only when the solve of a test system reproduces it.
//!
//! Why blocks: the scalar sparse solve of the IEEE 34-bus feeder spends most of its
//! instructions per row and per index (rows of 3-4 entries). On 3x3 blocks a third as many
//! rows and indices carry the same nonzeros, and each block product is three independent sums.
//! The grouping is only a matter of speed: any partition gives the exact block elimination.
//!
//! The solve keeps each factor block as three columns of four lanes (the fourth zero) and the
//! work vector as four lanes a block: a block product is three broadcast-multiply-adds of whole
//! columns, a third of the scalar instructions, with each row's sum in the scalar order
//! `(m0 x0 + m1 x1) + m2 x2`, so the vector loop gives the portable loop's bits. On a CPU with
//! AVX2 the same loops run as 4-lane vectors (run-time check, no FMA).
//!
//! The backward substitution `x_k = D_k^-1 (y_k - sum U_kc x_c)` is computed as
//! `D_k^-1 y_k - sum (D_k^-1 U_kc) x_c`, with `D_k^-1 U_kc` formed at factorization: the product
//! by `D_k^-1` leaves the chain of dependent block products that runs from the root of the
//! elimination tree to its leaves (16 blocks deep on the feeder with the DFIG).
//!
//! What bounds the solve now is the number of block products, not that chain: each product
//! is three broadcasts and three column loads, and the loads of Zen 1's 128-bit units are the
//! limit. An order by nested dissection (each part's centre after its parts) halved the depth,
//! 16 -> 9, but added 30 products of fill and was 13 % slower; indexing without bounds checks
//! changed nothing in time.

use super::lu::{DenseInverse, LinearSolver};
use crate::plant::lanes::{cols, mul, sub, Cols, Lanes};

/// Block size.
const B: usize = 3;
type Block = [f64; B * B];

/// The node of a padded lane.
const PADDING: u32 = u32::MAX;

/// Relative residual above which a factorization without pivoting is refused.
const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Block LU factors (see the module docs).
#[derive(Debug, Clone)]
pub struct BlockLu {
    n: usize,
    /// The nodes of each block position, lane by lane ([`PADDING`] for a padded lane).
    nodes: Vec<[u32; B]>,
    /// Strictly lower block L by block columns, (row, column, block), columns ascending and
    /// each column's rows ascending: the forward substitution is one pass over it, each entry
    /// subtracted from its row once its column is final, and each row's products subtracted in
    /// ascending column order, as a row-by-row solve does.
    l: Vec<(u32, u32, Cols)>,
    /// The strictly upper blocks `D_k^-1 U_kc` by block rows `k` (as L, by rows), and the inverse
    /// `D_k^-1` of every diagonal block.
    u: Vec<(u32, Cols)>,
    u_start: Vec<u32>,
    d_inv: Vec<Cols>,
    /// Work vector of the solve, in elimination order; padded lanes stay zero.
    work: std::cell::RefCell<Vec<Lanes>>,
    /// The CPU has AVX2 (x86-64): the solve's loops run four lanes wide.
    avx2: bool,
}

fn mat_mul(a: &Block, b: &Block) -> Block {
    let mut c = [0.0; B * B];
    for r in 0..B {
        for k in 0..B {
            for j in 0..B {
                c[r * B + j] += a[r * B + k] * b[k * B + j];
            }
        }
    }
    c
}

/// Consecutive nodes, up to three, that are mutually coupled in `matrix`.
fn groups(n: usize, matrix: &[f64]) -> Vec<Vec<usize>> {
    let coupled = |i: usize, j: usize| matrix[i * n + j] != 0.0 || matrix[j * n + i] != 0.0;
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        match out.last_mut() {
            Some(g) if g.len() < B && g.iter().all(|&j| coupled(i, j)) => g.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

/// The vertices of an `n x n` symmetric pattern that `start` reaches, in breadth-first order,
/// and every vertex's parent (`start` its own; `usize::MAX` for a vertex not reached).
fn breadth_first(n: usize, adj: &[bool], start: usize) -> (Vec<usize>, Vec<usize>) {
    let (mut order, mut parent) = (vec![start], vec![usize::MAX; n]);
    parent[start] = start;
    let mut next = 0;
    while let Some(&v) = order.get(next) {
        next += 1;
        for w in 0..n {
            if adj[v * n + w] && parent[w] == usize::MAX {
                parent[w] = v;
                order.push(w);
            }
        }
    }
    (order, parent)
}

/// When the pattern is a tree (a radial network): every vertex after its children, rooted at
/// the tree's centre (the middle of a longest path). Each vertex is eliminated with its parent
/// as its only remaining neighbour, so there is no fill, and the elimination tree is the tree
/// itself hung from its centre: as shallow as it can be without fill (its radius). `None` when
/// the pattern is not a tree.
fn tree_order(n: usize, adj: &[bool]) -> Option<Vec<usize>> {
    let edges = adj.iter().filter(|&&a| a).count() / 2;
    if n == 0 || edges + 1 != n {
        return None;
    }
    let (from_any, _) = breadth_first(n, adj, 0);
    if from_any.len() != n {
        return None;
    }
    // The farthest vertex from any vertex ends a longest path; the farthest from it, the other.
    let end = from_any[n - 1];
    let (from_end, parent) = breadth_first(n, adj, end);
    let mut path = vec![from_end[n - 1]];
    while let Some(&v) = path.last().filter(|&&v| v != end) {
        path.push(parent[v]);
    }
    let (mut order, _) = breadth_first(n, adj, path[path.len() / 2]);
    // Breadth-first order reversed: every vertex after all deeper ones, its children among them.
    order.reverse();
    Some(order)
}

/// Greedy minimum degree on a symmetric `n x n` adjacency pattern.
fn minimum_degree(n: usize, mut adj: Vec<bool>) -> Vec<usize> {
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
                if a != b {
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

impl LinearSolver for BlockLu {
    fn factorize(n: usize, matrix: &[f64]) -> Result<Self, usize> {
        assert_eq!(matrix.len(), n * n, "BlockLu: matrix is not n x n");
        let groups = groups(n, matrix);
        let nb = groups.len();
        let mut block_of = vec![0; n];
        for (g, nodes) in groups.iter().enumerate() {
            nodes.iter().for_each(|&i| block_of[i] = g);
        }
        // One row-major pass finds the nonzeros; the pattern and the blocks are built from them.
        let nonzeros: Vec<(usize, usize, f64)> = (0..n)
            .flat_map(|i| matrix[i * n..(i + 1) * n].iter().enumerate().map(move |(j, &v)| (i, j, v)))
            .filter(|&(_, _, v)| v != 0.0)
            .collect();
        let mut adj = vec![false; nb * nb];
        for &(i, j, _) in &nonzeros {
            let (a, b) = (block_of[i], block_of[j]);
            if a != b {
                adj[a * nb + b] = true;
                adj[b * nb + a] = true;
            }
        }
        let order = tree_order(nb, &adj).unwrap_or_else(|| minimum_degree(nb, adj));
        let mut position = vec![0; nb];
        order.iter().enumerate().for_each(|(p, &g)| position[g] = p);
        let mut slot = vec![0usize; n];
        let mut nodes = vec![[PADDING; B]; nb];
        for (g, members) in groups.iter().enumerate() {
            for (lane, &i) in members.iter().enumerate() {
                slot[i] = position[g] * 4 + lane;
                nodes[position[g]][lane] = i as u32;
            }
        }
        // Dense block matrix in elimination order; padded lanes are identity on the diagonal.
        let mut a: Vec<Option<Block>> = vec![None; nb * nb];
        for p in 0..nb {
            let mut d = [0.0; B * B];
            (groups[order[p]].len()..B).for_each(|lane| d[lane * B + lane] = 1.0);
            a[p * nb + p] = Some(d);
        }
        for &(i, j, v) in &nonzeros {
            let (si, sj) = (slot[i], slot[j]);
            a[si / 4 * nb + sj / 4].get_or_insert([0.0; B * B])[si % 4 * B + sj % 4] = v;
        }
        // The inverses as columns (for the solve) and row-major (for `D_k^-1 U_kc`).
        let (mut d_inv, mut d_rows) = (Vec::with_capacity(nb), Vec::with_capacity(nb));
        for k in 0..nb {
            let d = a[k * nb + k].unwrap_or_default();
            let inv = DenseInverse::factorize(B, &d).map_err(|_| groups[order[k]][0])?;
            let mut d_k = [0.0; B * B];
            d_k.copy_from_slice(inv.matrix());
            for r in k + 1..nb {
                let Some(ark) = a[r * nb + k] else { continue };
                let lrk = mat_mul(&ark, &d_k);
                a[r * nb + k] = Some(lrk);
                for c in k + 1..nb {
                    if let Some(akc) = a[k * nb + c] {
                        let update = mat_mul(&lrk, &akc);
                        let arc = a[r * nb + c].get_or_insert([0.0; B * B]);
                        arc.iter_mut().zip(update).for_each(|(x, u)| *x -= u);
                    }
                }
            }
            d_inv.push(cols(&d_k));
            d_rows.push(d_k);
        }
        let mut l = vec![];
        for c in 0..nb {
            l.extend((c + 1..nb).filter_map(|r| a[r * nb + c].map(|b| (r as u32, c as u32, cols(&b)))));
        }
        let (mut u, mut u_start) = (vec![], vec![0]);
        for r in 0..nb {
            u.extend((r + 1..nb).filter_map(|c| a[r * nb + c].map(|b| (c as u32, cols(&mat_mul(&d_rows[r], &b))))));
            u_start.push(u.len() as u32);
        }
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        let work = std::cell::RefCell::new(vec![[0.0; 4]; nb]);
        let lu = Self { n, nodes, l, u, u_start, d_inv, work, avx2 };
        lu.check(matrix)?;
        Ok(lu)
    }

    fn solve(&self, rhs: &[f64], x: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU reported AVX2 (`factorize`).
            unsafe { self.solve_avx2(rhs, x) };
            return;
        }
        self.solve_lanes(rhs, x)
    }
}

impl BlockLu {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn solve_avx2(&self, rhs: &[f64], x: &mut [f64]) {
        self.solve_lanes(rhs, x)
    }

    /// Forward substitution with L, backward with U and the inverted diagonal blocks.
    #[inline(always)]
    fn solve_lanes(&self, rhs: &[f64], x: &mut [f64]) {
        let mut work = self.work.borrow_mut();
        // Local slices: the factors cannot alias the work vector, and their lengths and pointers
        // stay in registers.
        let (y, nodes, l, u, u_start) = (&mut work[..], &self.nodes[..], &self.l[..], &self.u[..], &self.u_start[..]);
        for (yk, nk) in y.iter_mut().zip(nodes) {
            for (v, &i) in yk.iter_mut().zip(nk) {
                *v = rhs.get(i as usize).copied().unwrap_or(0.0);
            }
        }
        for (r, c, m) in l {
            let p = mul(m, &y[*c as usize]);
            let r = *r as usize;
            y[r] = sub(y[r], p);
        }
        let rows = u_start.windows(2).zip(self.d_inv.iter().zip(nodes));
        for (k, (row, (d_inv, nk))) in rows.enumerate().rev() {
            let row = &u[row[0] as usize..row[1] as usize];
            y[k] = row.iter().fold(mul(d_inv, &y[k]), |acc, (c, w)| sub(acc, mul(w, &y[*c as usize])));
            for (&v, &i) in y[k].iter().zip(nk) {
                if let Some(xi) = x.get_mut(i as usize) {
                    *xi = v;
                }
            }
        }
    }

    /// Nonzero blocks of L and U (diagonal included).
    pub fn blocks(&self) -> usize {
        self.l.len() + self.u.len() + self.d_inv.len()
    }

    /// Refuse factors that do not reproduce the matrix (a pivot block that pivoting between
    /// blocks would have replaced): solve for a known solution and compare. `Err` names the
    /// node of the worst component.
    fn check(&self, matrix: &[f64]) -> Result<(), usize> {
        let n = self.n;
        let known: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 * 0.125).collect();
        let rhs: Vec<f64> = (0..n).map(|i| (0..n).map(|j| matrix[i * n + j] * known[j]).sum()).collect();
        let mut x = vec![0.0; n];
        self.solve(&rhs, &mut x);
        // A NaN error (a zero pivot's infinities) counts as the worst.
        let errors = x.iter().zip(&known).map(|(a, b)| (a - b).abs() / b);
        let (worst, error) =
            errors.enumerate().fold((0, 0.0), |w, (i, e)| if e > w.1 || e.is_nan() { (i, e) } else { w });
        if error <= RESIDUAL_TOLERANCE {
            Ok(())
        } else {
            Err(worst)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::network::DenseLu;

    /// A chain of 3-node "buses" (each coupled internally and to the next bus) with a one-node
    /// lateral, against dense LU with partial pivoting.
    /// The tree-like system of the tests: ten 3-node buses in a chain and a one-node lateral.
    fn tree_like() -> (usize, Vec<f64>) {
        let n = 31;
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            g[i * n + i] = 10.0 + i as f64 * 0.1;
            for j in (i / 3 * 3..i / 3 * 3 + 3).filter(|&j| j != i && i < 30) {
                g[i * n + j] = -1.0 - 0.01 * j as f64;
            }
            if i + 3 < 30 {
                g[i * n + i + 3] = -2.5;
                g[(i + 3) * n + i] = -2.4;
            }
        }
        // The lateral: node 30 hangs off node 13 only.
        g[13 * n + 30] = -3.0;
        g[30 * n + 13] = -3.0;
        (n, g)
    }

    /// The block LU factors of `g`, after checking that they solve `g x = b` as dense LU with
    /// partial pivoting does.
    fn agreeing_with_dense_lu(n: usize, g: &[f64], b: &[f64]) -> BlockLu {
        let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
        DenseLu::factorize(n, g).unwrap().solve(b, &mut x1);
        let s = BlockLu::factorize(n, g).unwrap();
        s.solve(b, &mut x2);
        for (a, c) in x1.iter().zip(&x2) {
            assert!((a - c).abs() < 1e-13, "{a} vs {c}");
        }
        s
    }

    #[test]
    fn agrees_with_dense_lu_on_a_tree_like_system() {
        let (n, g) = tree_like();
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let s = agreeing_with_dense_lu(n, &g, &b);
        assert_eq!(groups(n, &g).len(), 11, "ten buses and the lateral");
        assert!(s.blocks() < 11 * 11 / 2, "{}", s.blocks());
    }

    /// Depth of the elimination tree: the longest chain of dependent block rows in a solve.
    fn elimination_depth(s: &BlockLu) -> usize {
        let nb = s.d_inv.len();
        let mut depth = vec![0; nb];
        for k in 0..nb {
            // A row's first upper block is its parent in the elimination tree.
            if let Some(&(parent, _)) = s.u[s.u_start[k] as usize..s.u_start[k + 1] as usize].first() {
                depth[parent as usize] = depth[parent as usize].max(depth[k] + 1);
            }
        }
        depth.into_iter().max().unwrap_or(0)
    }

    /// A radial network is eliminated from the centre of its tree: no fill, and the elimination
    /// tree as deep as the tree's radius (ten buses in a row and a lateral: 5).
    #[test]
    fn a_tree_is_eliminated_from_its_centre() {
        let (n, g) = tree_like();
        let s = BlockLu::factorize(n, &g).unwrap();
        assert_eq!(s.u.len(), 10, "one parent block per bus but the root");
        assert_eq!(elimination_depth(&s), 5);
    }

    /// The same chain closed into a ring and cross-linked (a meshed network): elimination
    /// fills in, rows of L and U get several blocks, and the solve still agrees with dense LU.
    #[test]
    fn agrees_with_dense_lu_on_a_meshed_system() {
        let (n, mut g) = tree_like();
        for (i, j, y) in [(0, 27, -1.5), (1, 28, -1.5), (2, 29, -1.5), (4, 19, -0.7), (8, 22, -0.9)] {
            g[i * n + j] = y;
            g[j * n + i] = y * 1.1;
            g[i * n + i] -= 2.0 * y;
            g[j * n + j] -= 2.0 * y;
        }
        let b: Vec<f64> = (0..n).map(|i| (1.3 * i as f64).cos()).collect();
        let s = agreeing_with_dense_lu(n, &g, &b);
        let rows_with_several = |start: &[u32]| start.windows(2).filter(|w| w[1] - w[0] > 1).count();
        assert!(rows_with_several(&s.u_start) > 0, "no fill: the test does not exercise it");
        let (tree_n, tree) = tree_like();
        let fill = s.blocks() - BlockLu::factorize(tree_n, &tree).unwrap().blocks();
        assert!(fill > 10, "{fill} more blocks than the tree");
    }

    /// The AVX2 solve and the portable one give the same solution, bit for bit.
    #[test]
    fn vector_solve_is_bit_identical_to_the_portable_one() {
        let (n, g) = tree_like();
        let vector = BlockLu::factorize(n, &g).unwrap();
        let portable = BlockLu { avx2: false, ..vector.clone() };
        for k in 0..20 {
            let b: Vec<f64> = (0..n).map(|i| (0.7 * (i + k) as f64).sin() * 10f64.powi(k as i32 % 5)).collect();
            let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
            vector.solve(&b, &mut x1);
            portable.solve(&b, &mut x2);
            assert_eq!(
                x1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                x2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    /// A pivot block that only pivoting between blocks could handle is refused (the network
    /// then falls back to dense LU with partial pivoting).
    #[test]
    fn refuses_a_matrix_that_needs_pivoting_between_blocks() {
        // No two consecutive nodes are coupled: four one-node blocks, every diagonal zero.
        let swap = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        assert!(BlockLu::factorize(4, &swap).is_err());
        assert!(DenseLu::factorize(4, &swap).is_ok());
        // Inside a block, pivoting handles it.
        let m = [0.0, 1.0, 0.5, 1.0, 0.0, 0.5, 0.5, 0.5, 3.0];
        assert!(BlockLu::factorize(3, &m).is_ok());
    }
}
