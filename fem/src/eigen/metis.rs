//! METIS multilevel nested dissection of the node (supervariable) graph.
//!
//! `METIS_NodeND` (G. Karypis & V. Kumar, "A fast and high quality multilevel scheme for
//! partitioning irregular graphs", *SIAM J. Sci. Comput.* 20 (1998) 359–392): the graph is
//! coarsened by heavy-edge matching, a vertex separator of the coarsest graph is refined by
//! Fiduccia–Mattheyses passes while it is projected back, and the two sides are dissected
//! recursively; small parts are ordered by multiple minimum degree. It runs on the quotient graph
//! of consecutive indistinguishable DOFs (each shell node is one vertex, weighted by its DOF
//! count so separators are balanced in DOFs), and the node order is expanded to DOFs keeping each
//! node's DOFs together, as [`super::nested`] does. The C library is built from the source
//! vendored by the `metis-sys` crate (METIS 5.1, default options: fixed seed, so the order is
//! deterministic).

use faer::sparse::SymbolicSparseColMatRef;

use super::EigenError;
use super::ordering::supervariables_and_graph;

/// METIS nested dissection of the quotient graph of consecutive supervariables of a symmetric
/// pattern (given by its lower triangle), expanded to columns: returns `fwd` with new position
/// `i` holding original column `fwd[i]` (the convention of
/// [`Ordering::Custom`](super::Ordering::Custom)).
///
/// # Errors
/// [`EigenError::Factorization`] if the graph does not fit METIS's 32-bit indices or METIS
/// reports an error (out of memory).
pub fn metis_nested_dissection(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> Result<Vec<usize>, EigenError> {
    let (start, ptr, adj) = supervariables_and_graph(lower);
    metis_nested_dissection_of_graph(&start, &ptr, adj)
}

/// METIS nested dissection of a quotient graph given by the caller: vertex `s` stands for the
/// columns `start[s]..start[s + 1]` (its weight is their number) and its neighbours are
/// `adj[ptr[s]..ptr[s + 1]]` (symmetric, sorted, no self loops), as
/// [`super::ordering::node_graph`] builds it. Returns `fwd` as [`metis_nested_dissection`].
/// A finite-element model passes its node graph (the nodes with free DOFs, adjacent when an
/// element holds both), which gives the same order as the supervariables of its matrix pattern
/// without the pass over the pattern that finds them (0.09 s on the 37k cabinet).
///
/// # Errors
/// As [`metis_nested_dissection`].
pub fn metis_nested_dissection_of_graph(
    start: &[usize],
    ptr: &[usize],
    adj: Vec<usize>,
) -> Result<Vec<usize>, EigenError> {
    let n = start.last().copied().unwrap_or(0);
    let ns = start.len().saturating_sub(1);
    if ns == 0 {
        return Ok(Vec::new());
    }
    check_graph(start, ptr, &adj)?;
    let edges = adj.len() / 2;
    let too_big = || {
        EigenError::Factorization(format!(
            "the node graph ({ns} nodes, {edges} edges) is too large for METIS's 32-bit indices"
        ))
    };
    let to_idx = |v: usize| metis_sys::idx_t::try_from(v).map_err(|_| too_big());
    let mut xadj = ptr
        .iter()
        .map(|&v| to_idx(v))
        .collect::<Result<Vec<_>, _>>()?;
    let mut adjncy = adj
        .iter()
        .map(|&v| to_idx(v))
        .collect::<Result<Vec<_>, _>>()?;
    drop(adj);
    let mut vwgt = start
        .windows(2)
        .map(|w| to_idx(w[1] - w[0]))
        .collect::<Result<Vec<_>, _>>()?;
    let mut nvtxs = to_idx(ns)?;
    let mut perm = vec![0 as metis_sys::idx_t; ns];
    let mut iperm = vec![0 as metis_sys::idx_t; ns];
    let mut options = [0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    // SAFETY: `options` has METIS_NOPTIONS entries, as METIS_SetDefaultOptions writes.
    let status = unsafe { metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr()) };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(EigenError::Factorization(format!(
            "METIS_SetDefaultOptions returned {status}"
        )));
    }
    // METIS's random generator (GKlib's Mersenne twister, `static uint64_t mt[]` in `random.c`)
    // is global: two calls at once (tests in parallel, concurrent analyses) interleave its
    // state and give different orders (seen as a 1 % change in the flop count of the 10k
    // cabinet's factor). One call at a time keeps every order that of the fixed seed.
    static METIS_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = METIS_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: `xadj` has `nvtxs + 1` entries, `adjncy` has `xadj[nvtxs]`, all below `nvtxs`
    // (a symmetric graph without self loops, checked by `check_graph`); `vwgt`, `perm` and `iperm`
    // have `nvtxs` entries; METIS reads the inputs and writes only `perm` and `iperm`.
    let status = unsafe {
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            vwgt.as_mut_ptr(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(EigenError::Factorization(format!(
            "METIS_NodeND returned {status} (METIS_ERROR_MEMORY = -3)"
        )));
    }
    // `perm[i]` is the old node at new position `i` (METIS 5 manual, §5.6)
    let mut fwd = Vec::with_capacity(n);
    let mut seen = vec![false; ns];
    for &p in &perm {
        let s = usize::try_from(p).ok().filter(|&s| s < ns && !seen[s]);
        let Some(s) = s else {
            return Err(EigenError::Factorization(
                "METIS_NodeND returned an invalid permutation".into(),
            ));
        };
        seen[s] = true;
        fwd.extend(start[s]..start[s + 1]);
    }
    Ok(fwd)
}

/// The graph METIS is given must be what its manual asks for (§5.5): `ptr` non-decreasing from
/// 0 to `adj.len()` over `ns + 1` entries, every list sorted here, in range, without self loops
/// and symmetric; `start` strictly increasing from 0 (every vertex holds a column).
fn check_graph(start: &[usize], ptr: &[usize], adj: &[usize]) -> Result<(), EigenError> {
    let ns = start.len() - 1;
    let bad = |what: &str| {
        Err(EigenError::Factorization(format!(
            "the graph for METIS is malformed: {what}"
        )))
    };
    if start[0] != 0 || start.windows(2).any(|w| w[1] <= w[0]) {
        return bad("vertex column ranges not increasing from 0");
    }
    if ptr.len() != ns + 1 || ptr[0] != 0 || ptr[ns] != adj.len() {
        return bad("adjacency offsets do not match the vertices");
    }
    if ptr.windows(2).any(|w| w[1] < w[0]) {
        return bad("adjacency offsets decrease");
    }
    let list = |s: usize| &adj[ptr[s]..ptr[s + 1]];
    for s in 0..ns {
        let l = list(s);
        if l.windows(2).any(|w| w[1] <= w[0]) || l.iter().any(|&t| t >= ns || t == s) {
            return bad("an adjacency list is unsorted, out of range or has a self loop");
        }
        if l.iter().any(|&t| list(t).binary_search(&s).is_err()) {
            return bad("the adjacency is not symmetric");
        }
    }
    Ok(())
}
