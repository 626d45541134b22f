//! Global assembly: element matrices ("local" assembly, the kernels in [`crate::element`])
//! scattered into the lower triangle of a symmetric sparse matrix ("global" assembly).
//!
//! The sparsity pattern is built once from the node graph of the mesh, at the level of
//! free DOFs (fixed DOFs eliminated), together with each element's positions in the value
//! array; every later assembly (stiffness, mass, a design change) only refills values.
//! Element matrices are computed in parallel (rayon) in chunks and scattered serially, so
//! the result does not depend on the number of threads.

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
}

/// What to assemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operator {
    /// The stiffness matrix K.
    Stiffness,
    /// The mass matrix M of the given kind.
    Mass(MassKind),
}

fn element_dofs(nodes: &[u32], dofs: &DofMap) -> Vec<u32> {
    nodes
        .iter()
        .flat_map(|&n| (0..6).map(move |k| dofs.free[6 * n as usize + k]))
        .collect()
}

impl Assembler {
    /// Build the DOF numbering and the pattern for `model` with the full DOFs in `fixed`
    /// (length `6 · nodes`) held at zero.
    ///
    /// # Errors
    /// [`FemError::Input`] if every DOF is fixed or the model is too large for 32-bit
    /// indices.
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
        let dofs = DofMap { free, full, active };
        let n = dofs.n_free();

        // Node graph (lower: neighbour ≥ node).
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); nn];
        for k in 0..model.elements.len() {
            let en = model.element_nodes(k);
            for &a in en {
                for &b in en {
                    if b >= a {
                        adj[a as usize].push(b);
                    }
                }
            }
        }
        for (n, a) in adj.iter_mut().enumerate() {
            a.push(n as u32);
            a.sort_unstable();
            a.dedup();
        }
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

        // Positions of every element's lower-triangle entries.
        let mut lists: Vec<Vec<u32>> = (0..model.elements.len())
            .map(|k| element_dofs(model.element_nodes(k), &dofs))
            .collect();
        lists.extend(
            model
                .point_masses
                .iter()
                .map(|(node, _)| element_dofs(&[*node], &dofs)),
        );
        let per: Vec<Vec<u32>> = lists
            .par_iter()
            .map(|ed| {
                let m = ed.len();
                let mut pos = Vec::with_capacity(m * (m + 1) / 2);
                for j in 0..m {
                    for i in j..m {
                        let (ri, rj) = (ed[i], ed[j]);
                        if ri == u32::MAX || rj == u32::MAX {
                            pos.push(u32::MAX);
                            continue;
                        }
                        let (r, c) = if ri >= rj { (ri, rj) } else { (rj, ri) };
                        let start = symbolic.col_ptr()[c as usize];
                        let rows = &symbolic.row_idx()[start..symbolic.col_ptr()[c as usize + 1]];
                        let k = rows
                            .binary_search(&(r as usize))
                            .expect("pattern holds every element entry");
                        pos.push((start + k) as u32);
                    }
                }
                pos
            })
            .collect();
        let mut offsets = Vec::with_capacity(per.len() + 1);
        offsets.push(0);
        let mut positions = Vec::with_capacity(per.iter().map(Vec::len).sum());
        for p in per {
            positions.extend_from_slice(&p);
            offsets.push(positions.len());
        }
        Ok(Assembler {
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

    /// Number of stored entries (lower triangle).
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Assemble `op` for `model` (which must be the model the pattern was built for, or
    /// one with the same mesh and point-mass nodes) into the lower triangle.
    pub fn assemble(&self, model: &ShellModel, op: Operator) -> SparseColMat<usize, f64> {
        let mut values = vec![0.0f64; self.nnz()];
        let ne = model.elements.len();
        const CHUNK: usize = 2048;
        for start in (0..ne).step_by(CHUNK) {
            let end = (start + CHUNK).min(ne);
            let mats: Vec<ElementMatrix> = (start..end)
                .into_par_iter()
                .map(|k| element_matrix(&model.elements[k], op))
                .collect();
            for (k, m) in (start..end).zip(&mats) {
                match m {
                    ElementMatrix::Quad(m) => self.scatter(k, m, &mut values),
                    ElementMatrix::Triangle(m) => self.scatter(k, m, &mut values),
                }
            }
        }
        if let Operator::Mass(_) = op {
            for (p, (_, pm)) in model.point_masses.iter().enumerate() {
                self.scatter(ne + p, &pm.mass_matrix(), &mut values);
            }
        }
        SparseColMat::new(self.symbolic.clone(), values)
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

/// An element matrix, kept at its fixed size (no heap allocation per element; the size
/// difference of the variants is the point, so they are not boxed).
#[allow(clippy::large_enum_variant)]
enum ElementMatrix {
    Quad(crate::element::Matrix24),
    Triangle(crate::element::Matrix18),
}

fn element_matrix(e: &ShellElement, op: Operator) -> ElementMatrix {
    match (e, op) {
        (ShellElement::Quad(q), Operator::Stiffness) => ElementMatrix::Quad(q.stiffness()),
        (ShellElement::Quad(q), Operator::Mass(kind)) => ElementMatrix::Quad(q.mass(kind)),
        (ShellElement::Triangle(t), Operator::Stiffness) => ElementMatrix::Triangle(t.stiffness()),
        (ShellElement::Triangle(t), Operator::Mass(kind)) => ElementMatrix::Triangle(t.mass(kind)),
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
