//! Fill-reducing ordering on the compressed (node) graph.
//!
//! A shell model has 6 DOFs per node, and the DOFs of one node couple to exactly the same DOFs:
//! their columns are *indistinguishable* (equal closed neighbourhoods `adj(j) ∪ {j}`; George &
//! Liu, *Computer Solution of Large Sparse Positive Definite Systems*, 1981, §5.3). Ordering the
//! quotient graph of such supervariables and expanding every supervariable to its DOFs in place
//! gives the same elimination as ordering the DOF graph with supervariable detection, on a graph
//! about 36× smaller in edges (6× in vertices), and the expanded order keeps each node's DOFs
//! together, so the supernodes of `L` are at least one node wide.
//!
//! Only *consecutive* indistinguishable columns are merged (the DOFs of a node are numbered
//! consecutively by the assembly); the compression is then one pass over the pattern. A model
//! without such structure compresses to itself and gets plain AMD.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};

use super::EigenError;

/// Supervariables of a symmetric pattern given by its lower triangle: `(start, super_of)`, where
/// supervariable `s` holds columns `start[s]..start[s + 1]` and `super_of[j]` is the
/// supervariable of column `j`. Consecutive columns with equal closed neighbourhoods are merged.
pub fn consecutive_supervariables(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> (Vec<usize>, Vec<usize>) {
    let adj = full_adjacency(lower);
    let n = lower.ncols();
    let mut start = Vec::with_capacity(n / 6 + 1);
    let mut super_of = vec![0usize; n];
    let mut s = 0usize;
    for (j, sj) in super_of.iter_mut().enumerate() {
        let same = j > 0 && adj.closed(j - 1) == adj.closed(j);
        if !same {
            start.push(j);
            s = start.len() - 1;
        }
        *sj = s;
    }
    start.push(n);
    (start, super_of)
}

/// Symmetric adjacency with the diagonal, each list sorted (closed neighbourhoods).
struct Adjacency {
    ptr: Vec<usize>,
    idx: Vec<usize>,
}

impl Adjacency {
    fn closed(&self, j: usize) -> &[usize] {
        &self.idx[self.ptr[j]..self.ptr[j + 1]]
    }
}

fn full_adjacency(lower: SymbolicSparseColMatRef<'_, usize>) -> Adjacency {
    let n = lower.ncols();
    let mut cnt = vec![1usize; n]; // the diagonal
    for j in 0..n {
        for &i in &lower.row_idx()[lower.col_range(j)] {
            if i != j {
                cnt[i] += 1;
                cnt[j] += 1;
            }
        }
    }
    let mut ptr = vec![0usize; n + 1];
    for j in 0..n {
        ptr[j + 1] = ptr[j] + cnt[j];
    }
    let mut fill = ptr[..n].to_vec();
    let mut idx = vec![0usize; ptr[n]];
    for j in 0..n {
        idx[fill[j]] = j;
        fill[j] += 1;
    }
    for j in 0..n {
        for &i in &lower.row_idx()[lower.col_range(j)] {
            if i != j {
                idx[fill[i]] = j;
                fill[i] += 1;
                idx[fill[j]] = i;
                fill[j] += 1;
            }
        }
    }
    for j in 0..n {
        idx[ptr[j]..ptr[j + 1]].sort_unstable();
    }
    Adjacency { ptr, idx }
}

/// AMD on the quotient graph of consecutive supervariables, expanded to columns: returns `fwd`
/// with new position `i` holding original column `fwd[i]` (the convention of
/// [`Ordering::Custom`](super::Ordering::Custom)).
///
/// # Errors
/// [`EigenError::Factorization`] if faer's AMD fails (out of memory).
pub fn supervariable_amd(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> Result<Vec<usize>, EigenError> {
    let n = lower.ncols();
    let (start, super_of) = consecutive_supervariables(lower);
    let ns = start.len() - 1;
    // quotient graph, lower triangle, from each supervariable's first column
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); ns];
    for j in 0..n {
        let sj = super_of[j];
        for &i in &lower.row_idx()[lower.col_range(j)] {
            let si = super_of[i];
            if si != sj {
                let (r, c) = if si > sj { (si, sj) } else { (sj, si) };
                cols[c].push(r);
            }
        }
    }
    let mut ptr = Vec::with_capacity(ns + 1);
    ptr.push(0usize);
    let mut idx = Vec::new();
    for (c, col) in cols.iter_mut().enumerate() {
        col.push(c);
        col.sort_unstable();
        col.dedup();
        idx.extend_from_slice(col);
        ptr.push(idx.len());
    }
    drop(cols);
    let nnz = idx.len();
    let q = SymbolicSparseColMat::<usize>::new_checked(ns, ns, ptr, None, idx);
    let mut perm = vec![0usize; ns];
    let mut perm_inv = vec![0usize; ns];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(ns, nnz))
        .map_err(|_| EigenError::Factorization("out of memory for the AMD ordering".into()))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        q.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| EigenError::Factorization(format!("AMD on the node graph: {e:?}")))?;
    let mut fwd = Vec::with_capacity(n);
    for &s in &perm {
        fwd.extend(start[s]..start[s + 1]);
    }
    Ok(fwd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Pair;

    /// Chain of `nodes` nodes with `d` DOFs each, dense blocks between neighbours.
    fn chain(nodes: usize, d: usize) -> SymbolicSparseColMat<usize> {
        let n = nodes * d;
        let mut pairs = Vec::new();
        for a in 0..nodes {
            for b in [a, a + 1] {
                if b >= nodes {
                    continue;
                }
                for p in 0..d {
                    for q in 0..d {
                        let (r, c) = (b * d + p, a * d + q);
                        if r >= c {
                            pairs.push(Pair::new(r, c));
                        }
                    }
                }
            }
        }
        SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .unwrap()
            .0
    }

    #[test]
    fn node_blocks_are_found_and_expanded_together() {
        let s = chain(7, 6);
        let (start, super_of) = consecutive_supervariables(s.as_ref());
        assert_eq!(start, (0..=7).map(|a| 6 * a).collect::<Vec<_>>());
        assert!((0..42).all(|j| super_of[j] == j / 6));
        let fwd = supervariable_amd(s.as_ref()).unwrap();
        let mut seen = [false; 42];
        for &f in &fwd {
            assert!(!seen[f]);
            seen[f] = true;
        }
        // every node's DOFs stay consecutive and in order
        for blk in fwd.chunks(6) {
            assert_eq!(blk[0] % 6, 0);
            assert!(blk.windows(2).all(|w| w[1] == w[0] + 1));
        }
    }

    #[test]
    fn distinguishable_columns_stay_apart() {
        // a path graph: no two consecutive columns share a closed neighbourhood
        let s = chain(9, 1);
        let (start, _) = consecutive_supervariables(s.as_ref());
        assert_eq!(start.len(), 10);
    }
}
