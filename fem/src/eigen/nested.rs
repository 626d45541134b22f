//! Nested-dissection fill-reducing ordering on the node (supervariable) graph.
//!
//! George's nested dissection (A. George, "Nested dissection of a regular finite element mesh",
//! *SIAM J. Numer. Anal.* 10 (1973) 345–363), in the multilevel-free form: a part of the graph is
//! split by a vertex separator `S` into `A` and `B` with no edge between them; `A` and `B` are
//! ordered recursively and `S` is numbered after both, so eliminating `A` creates no fill in
//! `B`. Parts at or below [`LEAF_NODES`] nodes are ordered by AMD (faer's, Amestoy, Davis & Duff
//! 1996), as METIS does on its leaves with minimum degree (Karypis & Kumar, "A fast and high
//! quality multilevel scheme for partitioning irregular graphs", *SIAM J. Sci. Comput.* 20 (1998)
//! 359–392); a leaf's nodes that touch an enclosing separator are tied to one ghost vertex in
//! that AMD so their degree is not underestimated. Separators are ordered by AMD on their own
//! subgraph.
//!
//! **Bisection**: the rooted level structure of a pseudo-peripheral node (George & Liu, 1981,
//! §4.3, the Gibbs–Poole–Stockmeyer search), from [`STARTS`] start nodes (the node of least
//! degree and nodes spread over the index range); the best cut over all of them is kept. Starts
//! whose first sweep reaches the same candidate share the rest of the search (it depends only on
//! that candidate and on whether its level structure is deeper than the start's), so a part
//! costs one BFS per start plus the searches of the distinct candidates. Between
//! two consecutive levels `L_m`, `L_{m+1}` the nodes of `L_m` with a neighbour in `L_{m+1}` (or
//! those of `L_{m+1}` with a neighbour in `L_m`) separate the levels below from those above;
//! among the cuts whose smaller side holds at least [`MIN_BALANCE`] of the part the one with the
//! least cost `|S|·n²/(4|A||B|)` (the separator size, penalised by imbalance) is taken, after
//! [`REFINE_PASSES`] passes of a greedy separator refinement (`refine`). The two halves are
//! ordered concurrently (`rayon::join`). A disconnected part is split into one component and the
//! rest, with an empty separator.
//!
//! No coordinates are used (the ordering sees only the pattern), so the coordinate bisection of
//! the brief was not tried.
//!
//! The graph is the quotient graph of consecutive indistinguishable DOFs
//! ([`consecutive_supervariables`](super::ordering::consecutive_supervariables)): each shell node (6 DOFs) is one vertex, and the node order
//! is expanded to DOFs keeping every node's DOFs together.

use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};
use rayon::prelude::*;

use super::EigenError;
use super::ordering::{amd_order, supervariables_and_graph};

/// Parts with at most this many nodes are ordered by AMD instead of being bisected.
pub const LEAF_NODES: usize = 8;
/// Smallest admissible fraction of a part on the smaller side of a separator.
pub const MIN_BALANCE: f64 = 0.2;
/// Number of start nodes of the pseudo-peripheral search tried per bisection.
pub const STARTS: usize = 12;
/// Most BFS sweeps of the pseudo-peripheral search after the first.
const PP_SWEEPS: usize = 8;
/// Passes of the greedy separator refinement.
pub const REFINE_PASSES: usize = 8;
/// Parts smaller than this are split without spawning rayon tasks.
const PAR_NODES: usize = 4000;

/// Undirected graph without self loops, adjacency in CSR form.
struct Graph {
    ptr: Vec<usize>,
    adj: Vec<usize>,
    /// Nodes with a neighbour outside this graph (in an enclosing separator).
    bnd: Vec<bool>,
}

impl Graph {
    fn n(&self) -> usize {
        self.ptr.len() - 1
    }
    fn nbrs(&self, v: usize) -> &[usize] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }
    /// Subgraph induced by `nodes` (local indices of `self`), renumbered `0..nodes.len()`.
    /// `map` is scratch of length `self.n()` filled with `usize::MAX` and restored on return.
    fn induced(&self, nodes: &[usize], map: &mut [usize]) -> Graph {
        for (k, &v) in nodes.iter().enumerate() {
            map[v] = k;
        }
        let mut ptr = Vec::with_capacity(nodes.len() + 1);
        ptr.push(0);
        let mut adj = Vec::new();
        let mut bnd = Vec::with_capacity(nodes.len());
        for &v in nodes {
            let before = adj.len();
            adj.extend(
                self.nbrs(v)
                    .iter()
                    .map(|&u| map[u])
                    .filter(|&u| u != usize::MAX),
            );
            bnd.push(self.bnd[v] || adj.len() - before < self.nbrs(v).len());
            ptr.push(adj.len());
        }
        for &v in nodes {
            map[v] = usize::MAX;
        }
        Graph { ptr, adj, bnd }
    }
}

/// Bit of [`bfs`]'s `cross`: the node has a neighbour one level further from the root.
const UP: u8 = 1;
/// Bit of [`bfs`]'s `cross`: the node has a neighbour one level nearer the root.
const DOWN: u8 = 2;

/// Breadth-first level of every node reached from `root` (`usize::MAX` if unreached), the
/// nodes in visiting order, and for each reached node whether it has a neighbour in the next
/// ([`UP`]) and in the previous ([`DOWN`]) level. When a node of level `l` is scanned every
/// node of level `l − 1` is labelled, and every neighbour of level `l + 1` is labelled by then
/// or by this scan, so the flags are exact after one pass.
fn bfs(g: &Graph, root: usize, level: &mut [usize], order: &mut Vec<usize>, cross: &mut [u8]) {
    level.fill(usize::MAX);
    order.clear();
    level[root] = 0;
    order.push(root);
    let mut head = 0;
    while head < order.len() {
        let v = order[head];
        head += 1;
        let l = level[v];
        let mut c = 0u8;
        for &u in g.nbrs(v) {
            let lu = level[u];
            if lu == usize::MAX {
                level[u] = l + 1;
                order.push(u);
            }
            // a labelled neighbour is at l − 1, l or l + 1; an unlabelled one becomes l + 1
            c |= (u8::from(lu > l) * UP) | (u8::from(lu < l) * DOWN);
        }
        cross[v] = c;
    }
}

/// Rooted level structure of one BFS: levels, visiting order and [`bfs`]'s neighbour flags.
struct Levels {
    level: Vec<usize>,
    order: Vec<usize>,
    cross: Vec<u8>,
}

impl Levels {
    fn new(n: usize) -> Self {
        Levels {
            level: vec![usize::MAX; n],
            order: Vec::with_capacity(n),
            cross: vec![0; n],
        }
    }
    fn bfs(&mut self, g: &Graph, root: usize) {
        bfs(g, root, &mut self.level, &mut self.order, &mut self.cross);
    }
    /// Eccentricity of the root (the last level).
    fn depth(&self) -> usize {
        self.order.last().map_or(0, |&v| self.level[v])
    }
}

/// Minimum-degree node of the last level of `lv` (of depth `ecc`).
fn last_level_min_degree(g: &Graph, lv: &Levels, ecc: usize) -> usize {
    lv.order
        .iter()
        .rev()
        .take_while(|&&v| lv.level[v] == ecc)
        .copied()
        .min_by_key(|&v| g.nbrs(v).len())
        .unwrap_or(lv.order[0])
}

/// Pseudo-peripheral node search (George & Liu, 1981, §4.3.2): repeat BFS from a
/// minimum-degree node of the last level while the eccentricity grows, at most [`PP_SWEEPS`]
/// sweeps after the BFS from the start. [`dissect`] runs the first sweep itself (from many
/// starts, sharing equal candidates); this continues from sweep 2, with `lv` holding the level
/// structure of the first candidate and `ecc` its depth; on return `lv` holds the level
/// structure of the last root.
fn continue_sweeps(g: &Graph, lv: &mut Levels, mut ecc: usize) {
    for _ in 1..PP_SWEEPS {
        let cand = last_level_min_degree(g, lv, ecc);
        lv.bfs(g, cand);
        let e = lv.depth();
        if e <= ecc {
            return;
        }
        ecc = e;
    }
}

/// Side of a node in a bisection.
const SIDE_A: u8 = 0;
const SIDE_B: u8 = 1;
const SIDE_S: u8 = 2;

/// Vertex bisection of a connected graph from its level structure: `side[v]` ∈ {A, B, S}, or
/// `None` if no admissible cut exists (fewer than two levels).
fn level_bisection(g: &Graph, lv: &Levels) -> Option<(f64, Vec<u8>)> {
    let (level, order, cross) = (&lv.level, &lv.order, &lv.cross);
    let n = g.n();
    let depth = level[*order.last()?] + 1;
    if depth < 2 {
        return None;
    }
    // size[m] = |L_m|; low[m]: nodes of L_m with a neighbour in L_{m+1}; high[m]: nodes of
    // L_{m+1} with one in L_m
    let mut size = vec![0usize; depth];
    let mut low = vec![0usize; depth];
    let mut high = vec![0usize; depth];
    for v in 0..n {
        let l = level[v];
        size[l] += 1;
        if cross[v] & UP != 0 {
            low[l] += 1;
        }
        if cross[v] & DOWN != 0 {
            high[l - 1] += 1;
        }
    }
    let nf = n as f64;
    let mut best: Option<(f64, usize, bool)> = None;
    let mut below = 0usize; // nodes in L_0..L_{m-1}
    for m in 0..depth - 1 {
        for upper in [false, true] {
            let (s, a) = if upper {
                (high[m], below + size[m])
            } else {
                (low[m], below + size[m] - low[m])
            };
            let b = n - a - s;
            let (af, bf) = (a as f64, b as f64);
            if af.min(bf) < MIN_BALANCE * nf || a == 0 || b == 0 {
                continue;
            }
            let cost = s as f64 * nf * nf / (4.0 * af * bf);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, m, upper));
            }
        }
        below += size[m];
    }
    let (_, m, upper) = best?;
    let side: Vec<u8> = (0..n)
        .map(|v| {
            let l = level[v];
            if l < m {
                SIDE_A
            } else if l > m + 1 {
                SIDE_B
            } else if !upper {
                // cut inside L_m: its nodes touching L_{m+1} separate
                if l == m + 1 {
                    SIDE_B
                } else if cross[v] & UP != 0 {
                    SIDE_S
                } else {
                    SIDE_A
                }
            } else if l == m {
                SIDE_A
            } else if cross[v] & DOWN != 0 {
                SIDE_S
            } else {
                SIDE_B
            }
        })
        .collect();
    let mut side = side;
    refine(g, &mut side);
    let mut cnt = [0usize; 3];
    for &sd in &side {
        cnt[sd as usize] += 1;
    }
    let (af, bf) = (cnt[0] as f64, cnt[1] as f64);
    if cnt[0] == 0 || cnt[1] == 0 {
        return None;
    }
    Some((cnt[2] as f64 * nf * nf / (4.0 * af * bf), side))
}

/// Greedy refinement of a vertex separator (the positive- and zero-gain moves of the
/// Fiduccia–Mattheyses vertex-separator refinement used by METIS, Karypis & Kumar 1998, §4, without
/// hill climbing): a separator node with no neighbour on one side joins that side's opposite...
/// precisely, a node of `S` whose neighbours avoid `B` joins `B`'s complement `A` (and vice versa),
/// shrinking `S`; a node with exactly one neighbour on the larger side moves to the smaller side
/// and pulls that neighbour into `S` (same `|S|`, better balance), which can open further
/// shrinking moves.
fn refine(g: &Graph, side: &mut [u8]) {
    let n = side.len();
    let mut cnt = [0usize; 3];
    for &sd in side.iter() {
        cnt[sd as usize] += 1;
    }
    for _ in 0..REFINE_PASSES {
        let mut changed = false;
        for v in 0..n {
            if side[v] != SIDE_S {
                continue;
            }
            let (mut na, mut nb, mut ua, mut ub) = (0usize, 0usize, usize::MAX, usize::MAX);
            for &u in g.nbrs(v) {
                if side[u] == SIDE_A {
                    na += 1;
                    ua = u;
                } else if side[u] == SIDE_B {
                    nb += 1;
                    ub = u;
                }
            }
            if na == 0 {
                side[v] = SIDE_B;
                cnt[2] -= 1;
                cnt[1] += 1;
                changed = true;
            } else if nb == 0 {
                side[v] = SIDE_A;
                cnt[2] -= 1;
                cnt[0] += 1;
                changed = true;
            } else if nb == 1 && cnt[0] + 1 < cnt[1] {
                // v to A, its one B neighbour into S
                side[v] = SIDE_A;
                side[ub] = SIDE_S;
                cnt[0] += 1;
                cnt[1] -= 1;
                changed = true;
            } else if na == 1 && cnt[1] + 1 < cnt[0] {
                side[v] = SIDE_B;
                side[ua] = SIDE_S;
                cnt[1] += 1;
                cnt[0] -= 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// AMD order of a (small) graph in local indices.
fn leaf_amd(g: &Graph) -> Result<Vec<usize>, EigenError> {
    let n0 = g.n();
    if n0 <= 2 {
        return Ok((0..n0).collect());
    }
    // a ghost vertex adjacent to every node touching an enclosing separator stands for the
    // separator, so AMD sees those nodes' true degree and tends to eliminate them late
    let ghost = g.bnd.iter().any(|&b| b);
    let n = n0 + usize::from(ghost);
    let mut ptr = Vec::with_capacity(n + 1);
    ptr.push(0);
    let mut idx = Vec::with_capacity(g.adj.len() / 2 + 2 * n);
    for v in 0..n0 {
        idx.push(v);
        let s = idx.len();
        idx.extend(g.nbrs(v).iter().copied().filter(|&u| u > v));
        idx[s..].sort_unstable();
        if ghost && g.bnd[v] {
            idx.push(n0);
        }
        ptr.push(idx.len());
    }
    if ghost {
        idx.push(n0);
        ptr.push(idx.len());
    }
    let q = SymbolicSparseColMat::<usize>::new_checked(n, n, ptr, None, idx);
    let mut perm = amd_order(q.as_ref(), "a dissection leaf")?;
    if ghost {
        perm.retain(|&v| v != n0);
    }
    Ok(perm)
}

/// Nested-dissection order of `g` in its local indices.
fn dissect(g: &Graph) -> Result<Vec<usize>, EigenError> {
    let n = g.n();
    if n <= LEAF_NODES {
        return leaf_amd(g);
    }
    // the first start is a minimum-degree node, the others are spread over the index range
    let starts: Vec<usize> = std::iter::once((0..n).min_by_key(|&v| g.nbrs(v).len()).unwrap_or(0))
        .chain((1..STARTS).map(|k| k * (n - 1) / (STARTS - 1).max(1)))
        .collect();
    let mut lv = Levels::new(n);
    lv.bfs(g, starts[0]);
    let side = if lv.order.len() < n {
        // disconnected: the component found and the rest, with an empty separator
        let mut side = vec![SIDE_B; n];
        for &v in &lv.order {
            side[v] = SIDE_A;
        }
        side
    } else {
        // First sweep from every start: its candidate (a minimum-degree node of the last level)
        // and the start's eccentricity. The rest of a start's search and its cut depend only on
        // the candidate `c` and on whether the BFS from `c` is deeper than the start's, so each
        // distinct candidate is searched once and shared by the starts that found it.
        let ecc0 = lv.depth();
        let sweep1 = |s: &usize| {
            let mut lv = Levels::new(n);
            lv.bfs(g, *s);
            let e = lv.depth();
            (last_level_min_degree(g, &lv, e), e)
        };
        let mut first = vec![(last_level_min_degree(g, &lv, ecc0), ecc0)];
        if n >= PAR_NODES {
            first.par_extend(starts[1..].par_iter().map(sweep1));
        } else {
            first.extend(starts[1..].iter().map(sweep1));
        }
        let mut cands: Vec<usize> = Vec::with_capacity(STARTS);
        for &(c, _) in &first {
            if !cands.contains(&c) {
                cands.push(c);
            }
        }
        type Cut = Option<(f64, Vec<u8>)>;
        // per candidate: its depth, the cut of its own level structure (for starts at least as
        // deep, whose search ends there) and the cut after the further sweeps (for the others)
        let search = |c: &usize| -> (usize, Option<Cut>, Option<Cut>) {
            let mut lv = Levels::new(n);
            lv.bfs(g, *c);
            let e1 = lv.depth();
            let mine = first.iter().filter(|&&(ck, _)| ck == *c);
            let need_here = mine.clone().any(|&(_, ek)| e1 <= ek);
            let need_on = mine.clone().any(|&(_, ek)| e1 > ek);
            let here = need_here.then(|| level_bisection(g, &lv));
            let on = need_on.then(|| {
                continue_sweeps(g, &mut lv, e1);
                level_bisection(g, &lv)
            });
            (e1, here, on)
        };
        let mut found: Vec<_> = if n >= PAR_NODES {
            cands.par_iter().map(search).collect()
        } else {
            cands.iter().map(search).collect()
        };
        // the first of equally good cuts in start order, as a sequential search would keep
        let mut best: Option<(f64, usize, bool)> = None;
        for &(c, ek) in &first {
            let i = cands.iter().position(|&x| x == c).unwrap_or(0);
            let (e1, here, on) = &found[i];
            let here_is_it = *e1 <= ek;
            let cut = if here_is_it { here } else { on };
            if let Some(Some((cost, _))) = cut
                && best.is_none_or(|(b, _, _)| *cost < b)
            {
                best = Some((*cost, i, here_is_it));
            }
        }
        match best {
            Some((_, i, here_is_it)) => {
                let f = &mut found[i];
                let cut = if here_is_it { f.1.take() } else { f.2.take() };
                match cut {
                    Some(Some((_, s))) => s,
                    _ => return leaf_amd(g),
                }
            }
            None => return leaf_amd(g),
        }
    };
    let mut parts: [Vec<usize>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (v, &s) in side.iter().enumerate() {
        parts[s as usize].push(v);
    }
    if parts[0].is_empty() || parts[1].is_empty() {
        return leaf_amd(g);
    }
    let mut map = lv.level; // reuse as scratch, all usize::MAX below
    map.fill(usize::MAX);
    let ga = g.induced(&parts[0], &mut map);
    let gb = g.induced(&parts[1], &mut map);
    let (ra, rb) = if n >= PAR_NODES {
        rayon::join(|| dissect(&ga), || dissect(&gb))
    } else {
        (dissect(&ga), dissect(&gb))
    };
    let (oa, ob) = (ra?, rb?);
    let mut out = Vec::with_capacity(n);
    out.extend(oa.iter().map(|&k| parts[0][k]));
    out.extend(ob.iter().map(|&k| parts[1][k]));
    if parts[2].len() > 1 {
        // order the separator by AMD on its own subgraph (it becomes one dense block anyway)
        let gs = g.induced(&parts[2], &mut map);
        out.extend(leaf_amd(&gs)?.iter().map(|&k| parts[2][k]));
    } else {
        out.extend_from_slice(&parts[2]);
    }
    Ok(out)
}

/// Nested dissection of the quotient graph of consecutive supervariables of a symmetric pattern
/// (given by its lower triangle), expanded to columns: returns `fwd` with new position `i`
/// holding original column `fwd[i]` (the convention of
/// [`Ordering::Custom`](super::Ordering::Custom)).
///
/// # Errors
/// [`EigenError::Factorization`] if faer's AMD fails on a leaf (out of memory).
pub fn nested_dissection(
    lower: SymbolicSparseColMatRef<'_, usize>,
) -> Result<Vec<usize>, EigenError> {
    let n = lower.ncols();
    let (start, ptr, adj) = supervariables_and_graph(lower);
    let ns = start.len() - 1;
    let g = Graph {
        ptr,
        adj,
        bnd: vec![false; ns],
    };
    let node_order = dissect(&g)?;
    let mut fwd = Vec::with_capacity(n);
    for &s in &node_order {
        fwd.extend(start[s]..start[s + 1]);
    }
    Ok(fwd)
}

#[cfg(test)]
mod tests {
    use super::super::ordering::consecutive_supervariables;
    use super::*;
    use faer::sparse::Pair;

    /// `nx × ny` grid of nodes with `d` DOFs each, 9-point (quad element) coupling.
    fn grid(nx: usize, ny: usize, d: usize) -> SymbolicSparseColMat<usize> {
        let id = |x: usize, y: usize| y * nx + x;
        let mut pairs = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                let a = id(x, y);
                for (dx, dy) in [(0i64, 0i64), (1, 0), (0, 1), (1, 1), (-1, 1)] {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx < 0 || xx >= nx as i64 || yy >= ny as i64 {
                        continue;
                    }
                    let b = id(xx as usize, yy as usize);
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
        }
        let n = nx * ny * d;
        SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .unwrap()
            .0
    }

    #[test]
    fn is_a_permutation_keeping_node_blocks() {
        let s = grid(40, 30, 6);
        let fwd = nested_dissection(s.as_ref()).unwrap();
        let n = 40 * 30 * 6;
        assert_eq!(fwd.len(), n);
        let mut seen = vec![false; n];
        for &f in &fwd {
            assert!(!seen[f]);
            seen[f] = true;
        }
        for blk in fwd.chunks(6) {
            assert_eq!(blk[0] % 6, 0);
            assert!(blk.windows(2).all(|w| w[1] == w[0] + 1));
        }
    }

    #[test]
    fn separator_splits_a_grid() {
        let s = grid(50, 50, 1);
        let (start, _) = consecutive_supervariables(s.as_ref());
        assert_eq!(start.len(), 2501);
        let fwd = nested_dissection(s.as_ref()).unwrap();
        assert_eq!(fwd.len(), 2500);
    }
}
