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

/// [`consecutive_supervariables`] and [`node_graph`] of `lower`, with its rows sorted first if
/// they are not.
pub(crate) fn supervariables_and_graph(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let copy = sorted_rows(lower);
    let lower = copy.as_ref().map_or(lower, |c| c.as_ref());
    let (start, super_of) = consecutive_supervariables(lower);
    let (ptr, adj) = node_graph(lower, &start, &super_of);
    (start, ptr, adj)
}

/// Supervariables of a symmetric pattern given by its lower triangle: `(start, super_of)`, where
/// supervariable `s` holds columns `start[s]..start[s + 1]` and `super_of[j]` is the
/// supervariable of column `j`. Consecutive columns with equal closed neighbourhoods are merged.
///
/// The closed neighbourhood of column `j` is read as three sorted runs, without sorting: the
/// rows `i < j` whose lower column holds `j` (the transpose, filled column by column so each
/// list comes out sorted), `j` itself, and the rows `i > j` of column `j`. The row indices of
/// each column of `lower` must be sorted (as faer's constructors leave them).
pub fn consecutive_supervariables(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> (Vec<usize>, Vec<usize>) {
    let n = lower.ncols();
    let row_idx = lower.row_idx();
    // strictly lower rows of each column (the diagonal, if stored, is the first entry)
    let below = |j: usize| {
        let r = &row_idx[lower.col_range(j)];
        let k = r.partition_point(|&i| i <= j);
        &r[k..]
    };
    // transpose of the strictly lower part: up[j] = the columns i < j holding row j, sorted
    let mut up_ptr = vec![0usize; n + 1];
    for j in 0..n {
        for &i in below(j) {
            up_ptr[i + 1] += 1;
        }
    }
    for j in 0..n {
        up_ptr[j + 1] += up_ptr[j];
    }
    let mut fill = up_ptr[..n].to_vec();
    let mut up = vec![0usize; up_ptr[n]];
    for j in 0..n {
        for &i in below(j) {
            up[fill[i]] = j;
            fill[i] += 1;
        }
    }
    drop(fill);
    let closed = |j: usize| {
        up[up_ptr[j]..up_ptr[j + 1]]
            .iter()
            .copied()
            .chain(std::iter::once(j))
            .chain(below(j).iter().copied())
    };
    let mut start = Vec::with_capacity(n / 6 + 1);
    let mut super_of = vec![0usize; n];
    let mut s = 0usize;
    for j in 0..n {
        let same = j > 0
            && up_ptr[j + 1] - up_ptr[j] + below(j).len()
                == up_ptr[j] - up_ptr[j - 1] + below(j - 1).len()
            && closed(j - 1).eq(closed(j));
        if !same {
            start.push(j);
            s = start.len() - 1;
        }
        super_of[j] = s;
    }
    start.push(n);
    (start, super_of)
}

/// Quotient (node) graph of the supervariables `start`/`super_of` of a symmetric pattern given
/// by its lower triangle (with sorted row indices): CSR `(ptr, adj)`, symmetric, without self
/// loops, each list sorted. The first column of a supervariable holds all its neighbours below
/// it (its columns are indistinguishable), and the rows of one supervariable are consecutive,
/// so each edge is found once per endpoint pair without a sort or a dedup pass.
pub fn node_graph(
    lower: SymbolicSparseColMatRef<'_, usize>,
    start: &[usize],
    super_of: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let ns = start.len() - 1;
    let row_idx = lower.row_idx();
    // neighbours above each supervariable, each edge (s, t > s) once
    let for_edges = |s: usize, f: &mut dyn FnMut(usize)| {
        let mut last = s;
        for &i in &row_idx[lower.col_range(start[s])] {
            let t = super_of[i];
            if t > s && t != last {
                f(t);
                last = t;
            }
        }
    };
    let mut ptr = vec![0usize; ns + 1];
    for s in 0..ns {
        for_edges(s, &mut |t| {
            ptr[s + 1] += 1;
            ptr[t + 1] += 1;
        });
    }
    for s in 0..ns {
        ptr[s + 1] += ptr[s];
    }
    let mut fill = ptr[..ns].to_vec();
    let mut adj = vec![0usize; ptr[ns]];
    // every list gets its smaller neighbours (in increasing order) before its larger ones
    for s in 0..ns {
        for_edges(s, &mut |t| {
            adj[fill[t]] = s;
            fill[t] += 1;
            adj[fill[s]] = t;
            fill[s] += 1;
        });
    }
    (ptr, adj)
}

/// Union of two patterns of one shape (column by column; sorted, duplicate-free row indices in
/// the result). Sorted columns are merged in one pass; an unsorted column is sorted first.
pub fn union_pattern(
    a: SymbolicSparseColMatRef<'_, usize>,
    b: SymbolicSparseColMatRef<'_, usize>,
) -> SymbolicSparseColMat<usize> {
    let (nr, nc) = (a.nrows(), a.ncols());
    assert!(
        b.nrows() == nr && b.ncols() == nc,
        "union of patterns of different shapes"
    );
    let mut ptr = Vec::with_capacity(nc + 1);
    ptr.push(0usize);
    let mut idx = Vec::with_capacity(a.row_idx().len().max(b.row_idx().len()));
    let mut scratch = Vec::new();
    let is_sorted = |r: &[usize]| r.windows(2).all(|w| w[0] < w[1]);
    for j in 0..nc {
        let (ra, rb) = (&a.row_idx()[a.col_range(j)], &b.row_idx()[b.col_range(j)]);
        if is_sorted(ra) && is_sorted(rb) {
            let (mut p, mut q) = (0, 0);
            while p < ra.len() && q < rb.len() {
                let (x, y) = (ra[p], rb[q]);
                idx.push(x.min(y));
                p += usize::from(x <= y);
                q += usize::from(y <= x);
            }
            idx.extend_from_slice(&ra[p..]);
            idx.extend_from_slice(&rb[q..]);
        } else {
            scratch.clear();
            scratch.extend_from_slice(ra);
            scratch.extend_from_slice(rb);
            scratch.sort_unstable();
            scratch.dedup();
            idx.extend_from_slice(&scratch);
        }
        ptr.push(idx.len());
    }
    SymbolicSparseColMat::new_checked(nr, nc, ptr, None, idx)
}

/// `lower` itself if every column's row indices are strictly increasing, else a sorted copy.
fn sorted_rows(lower: SymbolicSparseColMatRef<'_, usize>) -> Option<SymbolicSparseColMat<usize>> {
    let sorted = (0..lower.ncols()).all(|j| {
        lower.row_idx()[lower.col_range(j)]
            .windows(2)
            .all(|w| w[0] < w[1])
    });
    (!sorted).then(|| union_pattern(lower, lower))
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
    let (start, gptr, gadj) = supervariables_and_graph(lower);
    let ns = start.len() - 1;
    // lower triangle with the diagonal
    let mut ptr = Vec::with_capacity(ns + 1);
    ptr.push(0usize);
    let mut idx = Vec::with_capacity(gadj.len() / 2 + ns);
    for c in 0..ns {
        idx.push(c);
        let nb = &gadj[gptr[c]..gptr[c + 1]];
        idx.extend_from_slice(&nb[nb.partition_point(|&r| r < c)..]);
        ptr.push(idx.len());
    }
    drop(gadj);
    let q = SymbolicSparseColMat::<usize>::new_checked(ns, ns, ptr, None, idx);
    let perm = amd_order(q.as_ref(), "the node graph")?;
    let mut fwd = Vec::with_capacity(n);
    for &s in &perm {
        fwd.extend(start[s]..start[s + 1]);
    }
    Ok(fwd)
}

/// faer's approximate minimum degree ordering of the symmetric pattern `q` (its lower
/// triangle with the diagonal): new position `i` holds old index `perm[i]`. `what` names the
/// graph in the error.
pub(crate) fn amd_order(
    q: SymbolicSparseColMatRef<'_, usize>,
    what: &str,
) -> Result<Vec<usize>, EigenError> {
    let n = q.ncols();
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(n, q.compute_nnz()))
        .map_err(|_| EigenError::Factorization("out of memory for the AMD ordering".into()))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        q,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| EigenError::Factorization(format!("AMD on {what}: {e:?}")))?;
    Ok(perm)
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
