//! Global assembly: element matrices ("local" assembly, the kernels in [`crate::element`])
//! scattered into the lower triangle of a symmetric sparse matrix ("global" assembly).
//!
//! The sparsity pattern is built once from the node graph of the mesh, at the level of
//! free DOFs (fixed DOFs eliminated), together with each element's positions in the value
//! array; every later assembly (stiffness, mass, a design change) only refills values.
//! K and M are assembled in one pass over the elements ([`Assembler::assemble_pair`]):
//! element matrices are computed in parallel (rayon) in chunks, and each chunk is scattered
//! in parallel by tasks that own disjoint ranges of the value arrays and walk the chunk in
//! element order, so every entry is summed in element order and the result does not depend
//! on the number of threads (it equals a serial scatter bit for bit).

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::{Dim, Matrix, RawStorage};
use rayon::prelude::*;

use crate::constraint::DOF_NAMES;
use crate::element::MassKind;
use crate::error::FemError;
use crate::model::{ShellElement, ShellModel};

/// The numbering of the model's DOFs.
///
/// *Full* DOFs are `6 · node + k` for every mesh node (k = ux..rz); only nodes of shell
/// elements are *active*; of their DOFs, the ones not fixed are *free* and numbered
/// `0..n_free` in node order.
#[derive(Debug, Clone)]
pub struct DofMap {
    /// For each full DOF, its free index or `u32::MAX` (inactive or fixed).
    pub free: Vec<u32>,
    /// For each free index, its full DOF.
    pub full: Vec<u32>,
    /// Whether each node is active (used by a shell element).
    pub active: Vec<bool>,
}

impl DofMap {
    /// Number the DOFs of `model` with the full DOFs in `fixed` (length `6 · nodes`) held:
    /// the nodes of shell elements are active, their DOFs not fixed are free, numbered in
    /// node order.
    ///
    /// # Errors
    /// [`FemError::Input`] if every DOF is fixed or there are 2³² or more.
    pub fn new(model: &ShellModel, fixed: &[bool]) -> Result<Self, FemError> {
        let nn = model.mesh.nodes.len();
        let mut active = vec![false; nn];
        for k in 0..model.elements.len() {
            for &n in model.element_nodes(k) {
                active[n as usize] = true;
            }
        }
        let mut free = vec![u32::MAX; 6 * nn];
        let mut full = Vec::new();
        for (n, _) in active.iter().enumerate().filter(|(_, a)| **a) {
            for k in 0..6 {
                let f = 6 * n + k;
                if !fixed.get(f).copied().unwrap_or(false) {
                    free[f] = u32::try_from(full.len())
                        .map_err(|_| FemError::Input("more than 4 billion DOFs".into()))?;
                    full.push(f as u32);
                }
            }
        }
        if full.is_empty() {
            return Err(FemError::Input(
                "every DOF of the model is fixed: nothing to solve".into(),
            ));
        }
        Ok(DofMap { free, full, active })
    }

    /// The quotient graph of the free DOFs' pattern, from the elements: a vertex per node with
    /// free DOFs (ascending), holding the free DOFs `start[v]..start[v + 1]`, adjacent to the
    /// nodes an element shares with it (`adj[ptr[v]..ptr[v + 1]]`, sorted). Every pair of DOFs
    /// of two such nodes is in the pattern, so this is the graph that
    /// [`eigen::metis::metis_nested_dissection`](crate::eigen::metis::metis_nested_dissection)
    /// finds in the pattern (its supervariables; they would merge two consecutive nodes only
    /// if both had the same neighbours and each other, which no mesh of the tests has), built
    /// without reading the pattern;
    /// [`eigen::metis::metis_nested_dissection_of_graph`](crate::eigen::metis::metis_nested_dissection_of_graph)
    /// orders it. Needs only the numbering, not the pattern, so the ordering can run while
    /// [`Assembler::with_dofs`] builds the pattern.
    pub fn node_graph(&self, model: &ShellModel) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        self.quotient_graph(&lower_node_graph(model))
    }

    /// [`Self::node_graph`] from the element node graph [`lower_node_graph`] made by the
    /// caller (`fem modal` hands the same lists to [`Assembler::with_dofs_and_graph`]).
    pub(crate) fn quotient_graph(
        &self,
        lower: &[Vec<u32>],
    ) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        let free_of = |n: usize| {
            (0..6)
                .filter(|&d| self.free.get(6 * n + d).is_some_and(|&f| f != u32::MAX))
                .count()
        };
        quotient_graph_by(lower, free_of)
    }

    /// Number of free DOFs.
    pub fn n_free(&self) -> usize {
        self.full.len()
    }

    /// Node index and DOF name of a free DOF, for messages.
    pub fn describe(&self, free: usize) -> (u32, &'static str) {
        let f = self.full[free] as usize;
        ((f / 6) as u32, DOF_NAMES[f % 6])
    }

    /// Scatter a free-DOF vector into a full one (zeros elsewhere).
    pub fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.free.len()];
        for (i, &f) in self.full.iter().enumerate() {
            out[f as usize] = x[i];
        }
        out
    }
}

/// The pattern of the model's symmetric matrices and every element's value positions.
#[derive(Debug, Clone)]
pub struct Assembler {
    /// DOF numbering.
    pub dofs: DofMap,
    symbolic: SymbolicSparseColMat<usize>,
    /// Per element (shell elements, then point masses): offsets into `positions`.
    offsets: Vec<usize>,
    /// Positions in the value array of the element's lower-triangle entries, in the order
    /// `for j in 0..n { for i in j..n }` over the element's DOFs; `u32::MAX` where a DOF is
    /// fixed (and for entries whose global row is above the global column, mirrored).
    positions: Vec<u32>,
    /// Stored entries of the pattern (kept by [`Assembler::release_maps`]).
    nnz: usize,
    /// The pattern and the maps were freed by [`Assembler::release_maps`].
    released: bool,
}

/// What to assemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operator {
    /// The stiffness matrix K.
    Stiffness,
    /// The mass matrix M of the given kind.
    Mass(MassKind),
}

impl Assembler {
    /// Build the DOF numbering and the pattern for `model` with the full DOFs in `fixed`
    /// (length `6 · nodes`) held at zero.
    ///
    /// # Errors
    /// [`FemError::Input`] if every DOF is fixed or the model is too large for 32-bit
    /// indices.
    pub fn new(model: &ShellModel, fixed: &[bool]) -> Result<Self, FemError> {
        Self::with_dofs(model, DofMap::new(model, fixed)?)
    }

    /// As [`Self::new`] with the DOF numbering made by [`DofMap::new`].
    ///
    /// # Errors
    /// [`FemError::Input`] if the model is too large for 32-bit indices.
    pub fn with_dofs(model: &ShellModel, dofs: DofMap) -> Result<Self, FemError> {
        Self::with_dofs_and_graph(model, dofs, lower_node_graph(model))
    }

    /// As [`Self::with_dofs`] with the element node graph [`lower_node_graph`] of `model`
    /// made by the caller, who needed it already (for the ordering).
    pub(crate) fn with_dofs_and_graph(
        model: &ShellModel,
        dofs: DofMap,
        adj: Vec<Vec<u32>>,
    ) -> Result<Self, FemError> {
        let nn = model.mesh.nodes.len();
        let n = dofs.n_free();
        // Free DOFs of each node before component d: rank[7 n + d], d = 0..=6.
        let mut rank = vec![0u32; 7 * nn];
        for node in 0..nn {
            for d in 0..6 {
                let f = u32::from(dofs.free[6 * node + d] != u32::MAX);
                rank[7 * node + d + 1] = rank[7 * node + d] + f;
            }
        }
        let nfree = |node: usize| rank[7 * node + 6] as usize;
        // `before[a][k]`: free rows of the neighbours adj[a][1..k] (the rows of column
        // block a that precede node adj[a][k]).
        let before: Vec<Vec<u32>> = adj
            .par_iter()
            .map(|a| {
                let mut acc = 0u32;
                let mut out = Vec::with_capacity(a.len());
                for (k, &b) in a.iter().enumerate() {
                    out.push(acc);
                    if k > 0 {
                        acc += rank[7 * b as usize + 6];
                    }
                }
                out
            })
            .collect();
        // Columns of free DOFs in order; rows ascending because free numbering follows
        // (node, component).
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx: Vec<usize> = Vec::new();
        col_ptr.push(0usize);
        for &fj in &dofs.full {
            let (a, c) = ((fj / 6) as usize, (fj % 6) as usize);
            for &b in &adj[a] {
                let d0 = if b as usize == a { c } else { 0 };
                for d in d0..6 {
                    let r = dofs.free[6 * b as usize + d];
                    if r != u32::MAX {
                        row_idx.push(r as usize);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        if row_idx.len() > u32::MAX as usize {
            return Err(FemError::Input(
                "the matrix has more than 4 billion entries".into(),
            ));
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);

        // Positions of every element's lower-triangle entries: the entry (row DOF (B, dr),
        // column DOF (A, dc)), A ≤ B, sits at col_ptr + (rows of A from dc to dr) if A = B,
        // else col_ptr + (rows of A from dc) + (rows of the neighbours of A before B)
        // + (rows of B before dr).
        let ne = model.elements.len();
        let node_lists: Vec<&[u32]> = (0..ne)
            .map(|k| model.element_nodes(k))
            .chain(
                model
                    .point_masses
                    .iter()
                    .map(|(node, _)| std::slice::from_ref(node)),
            )
            .collect();
        let mut offsets = Vec::with_capacity(node_lists.len() + 1);
        offsets.push(0usize);
        for l in &node_lists {
            let m = 6 * l.len();
            offsets.push(offsets.last().copied().unwrap_or(0) + m * (m + 1) / 2);
        }
        let mut positions = vec![0u32; offsets.last().copied().unwrap_or(0)];
        let col_ptr = symbolic.col_ptr();
        let slices = split_by_offsets(&mut positions, &offsets);
        slices
            .into_par_iter()
            .zip(node_lists.par_iter())
            .for_each(|(pos, en)| {
                let nen = en.len();
                // index of the larger node in the adjacency of the smaller, per node pair
                let mut kidx = [[0u32; 4]; 4];
                for p in 0..nen {
                    for q in 0..nen {
                        let (a, b) = (en[p].min(en[q]), en[p].max(en[q]));
                        let k = adj[a as usize]
                            .binary_search(&b)
                            .expect("the node graph holds every element pair");
                        kidx[p][q] = k as u32;
                    }
                }
                let m = 6 * nen;
                let mut t = 0;
                for j in 0..m {
                    for i in j..m {
                        let (p, q) = (j / 6, i / 6);
                        let rj = dofs.free[6 * en[p] as usize + j % 6];
                        let ri = dofs.free[6 * en[q] as usize + i % 6];
                        pos[t] = if ri == u32::MAX || rj == u32::MAX {
                            u32::MAX
                        } else {
                            // (column node, its component), (row node, its component)
                            let ((ca, dc), (rb, dr), col) = if ri >= rj {
                                ((en[p], j % 6), (en[q], i % 6), rj)
                            } else {
                                ((en[q], i % 6), (en[p], j % 6), ri)
                            };
                            let (ca, rb) = (ca as usize, rb as usize);
                            let base = col_ptr[col as usize] as u32;
                            let off = if ca == rb {
                                rank[7 * ca + dr] - rank[7 * ca + dc]
                            } else {
                                nfree(ca) as u32 - rank[7 * ca + dc]
                                    + before[ca][kidx[p][q] as usize]
                                    + rank[7 * rb + dr]
                            };
                            base + off
                        };
                        t += 1;
                    }
                }
            });
        Ok(Assembler {
            nnz: symbolic.row_idx().len(),
            released: false,
            dofs,
            symbolic,
            offsets,
            positions,
        })
    }

    /// Number of free DOFs (the matrix dimension).
    pub fn n(&self) -> usize {
        self.dofs.n_free()
    }

    /// The lower-triangle pattern shared by K and M (every [`Operator`] and mass kind).
    ///
    /// # Panics
    /// After [`Assembler::release_maps`].
    pub fn pattern(&self) -> faer::sparse::SymbolicSparseColMatRef<'_, usize> {
        self.check_maps();
        self.symbolic.as_ref()
    }

    /// A copy of [`Assembler::pattern`].
    pub fn pattern_copy(&self) -> SymbolicSparseColMat<usize> {
        self.check_maps();
        self.symbolic.clone()
    }

    /// Stored entries of the pattern (lower triangle).
    pub fn nnz(&self) -> usize {
        self.nnz
    }

    /// Frees the pattern and the element scatter maps once K and M are assembled and nothing
    /// more will be (the DOF numbering stays): 93 MB on the 37k cabinet, whose K and M keep a
    /// copy of the pattern (one shared copy in [`crate::modal::System`]), and hands the
    /// allocator's free pages back to the system (for the whole process, see
    /// `return_free_memory`). [`Assembler::assemble`], [`Assembler::assemble_pair`] and
    /// [`Assembler::pattern`] panic afterwards.
    pub fn release_maps(&mut self) {
        self.symbolic = SymbolicSparseColMat::new_checked(0, 0, vec![0], None, Vec::new());
        self.offsets = Vec::new();
        self.positions = Vec::new();
        self.released = true;
        return_free_memory();
    }

    fn check_maps(&self) {
        assert!(!self.released, "Assembler used after release_maps");
    }

    /// Assemble `op` for `model` (which must be the model the pattern was built for, or
    /// one with the same mesh and point-mass nodes) into the lower triangle.
    ///
    /// # Panics
    /// After [`Assembler::release_maps`].
    pub fn assemble(&self, model: &ShellModel, op: Operator) -> SparseColMat<usize, f64> {
        self.check_maps();
        let (k, m) = match op {
            Operator::Stiffness => self.fill(model, true, None),
            Operator::Mass(kind) => self.fill(model, false, Some(kind)),
        };
        let values = if matches!(op, Operator::Stiffness) {
            k
        } else {
            m
        };
        SparseColMat::new(self.symbolic.clone(), values)
    }

    /// Assemble the stiffness K and the mass M of kind `mass` in one pass over the elements
    /// (lower triangles). Bit-for-bit equal to [`Assembler::assemble`] of each.
    pub fn assemble_pair(
        &self,
        model: &ShellModel,
        mass: MassKind,
    ) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let (k, m) = self.assemble_pair_values(model, mass);
        let (sk, sm) = rayon::join(|| self.symbolic.clone(), || self.symbolic.clone());
        (SparseColMat::new(sk, k), SparseColMat::new(sm, m))
    }

    /// The values of K and M of kind `mass` on [`Assembler::pattern`], in one pass over the
    /// elements: [`Assembler::assemble_pair`] without its two copies of the pattern (for a
    /// caller that keeps one pattern for both, as [`crate::modal::System`] does).
    pub fn assemble_pair_values(&self, model: &ShellModel, mass: MassKind) -> (Vec<f64>, Vec<f64>) {
        self.check_maps();
        self.fill(model, true, Some(mass))
    }

    /// The value arrays of K (if `stiffness`) and M (if `mass`; empty vectors otherwise).
    ///
    /// Elements are taken in chunks; each chunk's element matrices (lower triangles) are
    /// computed in parallel into a buffer, then scattered in parallel with every task
    /// owning a contiguous range of the value arrays and walking the chunk in element
    /// order. Every value is therefore summed in element order, exactly as by a serial
    /// scatter, whatever the number of threads.
    fn fill(
        &self,
        model: &ShellModel,
        stiffness: bool,
        mass: Option<MassKind>,
    ) -> (Vec<f64>, Vec<f64>) {
        let nnz = self.nnz();
        let mut vk = if stiffness { zeroed(nnz) } else { Vec::new() };
        let mut vm = if mass.is_some() {
            zeroed(nnz)
        } else {
            Vec::new()
        };
        let ne = model.elements.len();
        const CHUNK: usize = 512;
        let tasks = rayon::current_num_threads().clamp(1, 256);
        let bounds: Vec<usize> = (0..=tasks).map(|t| nnz * t / tasks).collect();
        let mut bk: Vec<f64> = Vec::new();
        let mut bm: Vec<f64> = Vec::new();
        for start in (0..ne).step_by(CHUNK) {
            let end = (start + CHUNK).min(ne);
            let (o0, o1) = (self.offsets[start], self.offsets[end]);
            let local: Vec<usize> = self.offsets[start..=end].iter().map(|o| o - o0).collect();
            if stiffness {
                bk.resize(o1 - o0, 0.0);
            }
            if mass.is_some() {
                bm.resize(o1 - o0, 0.0);
            }
            let sk = split_by_offsets_or_empty(&mut bk, &local, stiffness);
            let sm = split_by_offsets_or_empty(&mut bm, &local, mass.is_some());
            sk.into_par_iter()
                .zip(sm.into_par_iter())
                .enumerate()
                .for_each(|(e, (ok, om))| {
                    let el = &model.elements[start + e];
                    if stiffness {
                        match el {
                            ShellElement::Quad(q) => lower_into(&q.stiffness(), ok),
                            ShellElement::Triangle(t) => lower_into(&t.stiffness(), ok),
                        }
                    }
                    if let Some(kind) = mass {
                        match el {
                            ShellElement::Quad(q) => lower_into(&q.mass(kind), om),
                            ShellElement::Triangle(t) => lower_into(&t.mass(kind), om),
                        }
                    }
                });
            let pos = &self.positions[o0..o1];
            let rk = split_by_offsets_or_empty(&mut vk, &bounds, stiffness);
            let rm = split_by_offsets_or_empty(&mut vm, &bounds, mass.is_some());
            let (bk, bm) = (&bk, &bm);
            rk.into_par_iter()
                .zip(rm.into_par_iter())
                .enumerate()
                .for_each(|(t, (yk, ym))| {
                    let (lo, hi) = (bounds[t] as u32, bounds[t + 1] as u32);
                    for (e, &p) in pos.iter().enumerate() {
                        if p >= lo && p < hi {
                            let r = (p - lo) as usize;
                            if stiffness {
                                yk[r] += bk[e];
                            }
                            if mass.is_some() {
                                ym[r] += bm[e];
                            }
                        }
                    }
                });
        }
        if mass.is_some() {
            for (p, (_, pm)) in model.point_masses.iter().enumerate() {
                self.scatter(ne + p, &pm.mass_matrix(), &mut vm);
            }
        }
        (vk, vm)
    }

    /// Add the lower triangle of element `k`'s matrix `m` into `values`.
    fn scatter<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &self,
        k: usize,
        m: &Matrix<f64, R, C, S>,
        values: &mut [f64],
    ) {
        let pos = &self.positions[self.offsets[k]..self.offsets[k + 1]];
        let n = m.nrows();
        let mut t = 0;
        for j in 0..n {
            for i in j..n {
                let p = pos[t];
                if p != u32::MAX {
                    values[p as usize] += m[(i, j)];
                }
                t += 1;
            }
        }
    }

    /// The node tag and DOF name of a free DOF, for messages.
    pub fn describe(&self, model: &ShellModel, free: usize) -> (u64, &'static str) {
        let (n, d) = self.dofs.describe(free);
        (model.mesh.node_tags[n as usize], d)
    }
}

/// `n` zeros, written (in parallel) rather than left to the allocator's untouched zero
/// pages: the scatter's first `+=` on such a page would map the shared zero page and its
/// first store fault again (two page faults per page instead of one).
fn zeroed(n: usize) -> Vec<f64> {
    let mut v = vec![0.0f64; n];
    v.par_chunks_mut(1 << 16).for_each(|c| c.fill(0.0));
    v
}

/// The lower triangle of `m`, column by column (`for j { for i in j.. }`), into `out`.
fn lower_into<const D: usize>(m: &nalgebra::SMatrix<f64, D, D>, out: &mut [f64]) {
    let mut t = 0;
    for j in 0..D {
        let col = m.column(j);
        let len = D - j;
        out[t..t + len].copy_from_slice(&col.as_slice()[j..]);
        t += len;
    }
}

/// `v` cut at `offsets` (ascending, starting at 0, ending at `v.len()`).
fn split_by_offsets<'a, T>(mut v: &'a mut [T], offsets: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(offsets.len().saturating_sub(1));
    for w in offsets.windows(2) {
        let (head, tail) = v.split_at_mut(w[1] - w[0]);
        out.push(head);
        v = tail;
    }
    out
}

/// [`split_by_offsets`], or as many empty slices when `used` is false.
fn split_by_offsets_or_empty<'a, T>(
    v: &'a mut [T],
    offsets: &[usize],
    used: bool,
) -> Vec<&'a mut [T]> {
    if used {
        split_by_offsets(v, offsets)
    } else {
        (1..offsets.len()).map(|_| Default::default()).collect()
    }
}

/// Turn the eigen-solver's singular (or indefinite) free DOF into an error naming the node
/// and DOF, with advice for a supported or a free–free model.
pub(crate) fn singular_error(
    model: &ShellModel,
    asm: &Assembler,
    dof: usize,
    free_free: bool,
) -> FemError {
    let (node, name) = asm.describe(model, dof);
    let hint = if free_free {
        "the model has a mechanism beyond the six rigid-body motions (a part not connected to the rest, \
         or a hinge); connect it or fix it"
            .to_string()
    } else {
        format!(
            "the model can move there without deforming (a rigid-body motion the supports do not stop, \
             or a part not connected to the rest); add a --fix on a group containing node {node}, \
             connect the part, or run free-free without --fix"
        )
    };
    FemError::Singular {
        node,
        dof: name,
        hint,
    }
}

/// Node graph of the model's elements (lower: neighbours ≥ node), each list sorted with the
/// node itself first.
pub(crate) fn lower_node_graph(model: &ShellModel) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); model.mesh.nodes.len()];
    for k in 0..model.elements.len() {
        let en = model.element_nodes(k);
        for &a in en {
            for &b in en {
                if b > a {
                    adj[a as usize].push(b);
                }
            }
        }
    }
    adj.par_iter_mut().enumerate().for_each(|(n, a)| {
        a.push(n as u32);
        a.sort_unstable();
        a.dedup();
    });
    adj
}

/// The quotient graph of [`DofMap::quotient_graph`] for any numbering that gives node `n`
/// `count(n)` consecutive unknowns, the nodes' in ascending order (the nodes with none are
/// left out): `(start, ptr, adj)` from the element node graph `lower`.
pub(crate) fn quotient_graph_by(
    lower: &[Vec<u32>],
    count: impl Fn(usize) -> usize,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let nn = lower.len();
    let mut vertex = vec![usize::MAX; nn];
    let mut start = vec![0usize];
    for (n, v) in vertex.iter_mut().enumerate() {
        let c = count(n);
        if c > 0 {
            *v = start.len() - 1;
            start.push(start[start.len() - 1] + c);
        }
    }
    let nv = start.len() - 1;
    // edges (s, t > s) from the lower lists, each once (the node itself is skipped)
    let edges = |f: &mut dyn FnMut(usize, usize)| {
        for (a, l) in lower.iter().enumerate() {
            let s = vertex[a];
            if s == usize::MAX {
                continue;
            }
            for &b in &l[1..] {
                let t = vertex[b as usize];
                if t != usize::MAX {
                    f(s, t);
                }
            }
        }
    };
    let mut ptr = vec![0usize; nv + 1];
    edges(&mut |s, t| {
        ptr[s + 1] += 1;
        ptr[t + 1] += 1;
    });
    for v in 0..nv {
        ptr[v + 1] += ptr[v];
    }
    let mut fill = ptr[..nv].to_vec();
    let mut adj = vec![0usize; ptr[nv]];
    // each list receives its smaller neighbours (ascending) before its larger ones
    edges(&mut |s, t| {
        adj[fill[t]] = s;
        fill[t] += 1;
        adj[fill[s]] = t;
        fill[s] += 1;
    });
    (start, ptr, adj)
}

/// Hands the allocator's free pages back to the operating system (glibc's `malloc_trim`; a
/// no-op elsewhere). Blocks freed below glibc's mmap threshold (which rises to 32 MB as large
/// blocks are freed) stay resident in its arenas until reused: after the assembler's maps are
/// released, 90 MB on the 37k cabinet, of which the factorisation and the Lanczos basis,
/// allocated afresh, reuse only part (`fem modal`'s peak 44 MB lower with the trim).
fn return_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `malloc_trim` takes no pointers; it only releases free memory of the arenas.
    unsafe {
        libc::malloc_trim(0);
    }
}
