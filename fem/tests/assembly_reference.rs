//! The assembly as it was before the one-pass parallel scatter (pattern from a node graph,
//! per-entry binary searches for the positions, element matrices in parallel chunks,
//! serial scatter, K and M in two passes), kept as the reference the new assembler must
//! match bit for bit, and for A/B timing (`examples/asm_bench.rs` includes this file).

use fem::assembly::DofMap;
use fem::element::MassKind;
use fem::faer::sparse::{SparseColMat, SymbolicSparseColMat};
use fem::model::{ShellElement, ShellModel};
use rayon::prelude::*;

fn element_dofs(nodes: &[u32], dofs: &DofMap) -> Vec<u32> {
    nodes
        .iter()
        .flat_map(|&n| (0..6).map(move |k| dofs.free[6 * n as usize + k]))
        .collect()
}

/// The old pattern: symbolic structure, per-element offsets and positions.
pub struct OldPattern {
    /// The structure.
    pub symbolic: SymbolicSparseColMat<usize>,
    offsets: Vec<usize>,
    positions: Vec<u32>,
}

/// The old pattern construction over the DOF map `dofs`.
pub fn old_pattern(model: &ShellModel, dofs: &DofMap) -> OldPattern {
    let nn = model.mesh.nodes.len();
    let n = dofs.n_free();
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
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    let mut lists: Vec<Vec<u32>> = (0..model.elements.len())
        .map(|k| element_dofs(model.element_nodes(k), dofs))
        .collect();
    lists.extend(
        model
            .point_masses
            .iter()
            .map(|(node, _)| element_dofs(&[*node], dofs)),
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
    OldPattern {
        symbolic,
        offsets,
        positions,
    }
}

impl OldPattern {
    fn scatter<const D: usize>(
        &self,
        k: usize,
        m: &fem::nalgebra::SMatrix<f64, D, D>,
        values: &mut [f64],
    ) {
        let pos = &self.positions[self.offsets[k]..self.offsets[k + 1]];
        let mut t = 0;
        for j in 0..D {
            for i in j..D {
                let p = pos[t];
                if p != u32::MAX {
                    values[p as usize] += m[(i, j)];
                }
                t += 1;
            }
        }
    }

    /// The old assembly of K (`mass = None`) or M.
    pub fn assemble(&self, model: &ShellModel, mass: Option<MassKind>) -> SparseColMat<usize, f64> {
        enum Em {
            Quad(Box<fem::element::Matrix24>),
            Tri(Box<fem::element::Matrix18>),
        }
        let mut values = vec![0.0f64; self.symbolic.row_idx().len()];
        let ne = model.elements.len();
        const CHUNK: usize = 2048;
        for start in (0..ne).step_by(CHUNK) {
            let end = (start + CHUNK).min(ne);
            let mats: Vec<Em> = (start..end)
                .into_par_iter()
                .map(|k| match (&model.elements[k], mass) {
                    (ShellElement::Quad(q), None) => Em::Quad(Box::new(q.stiffness())),
                    (ShellElement::Quad(q), Some(kind)) => Em::Quad(Box::new(q.mass(kind))),
                    (ShellElement::Triangle(t), None) => Em::Tri(Box::new(t.stiffness())),
                    (ShellElement::Triangle(t), Some(kind)) => Em::Tri(Box::new(t.mass(kind))),
                })
                .collect();
            for (k, m) in (start..end).zip(&mats) {
                match m {
                    Em::Quad(m) => self.scatter(k, m, &mut values),
                    Em::Tri(m) => self.scatter(k, m, &mut values),
                }
            }
        }
        if mass.is_some() {
            for (p, (_, pm)) in model.point_masses.iter().enumerate() {
                self.scatter(ne + p, &pm.mass_matrix(), &mut values);
            }
        }
        SparseColMat::new(self.symbolic.clone(), values)
    }

    /// K and M as the old `assemble_system` made them (two passes side by side).
    pub fn assemble_pair(
        &self,
        model: &ShellModel,
        mass: MassKind,
    ) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        rayon::join(
            || self.assemble(model, None),
            || self.assemble(model, Some(mass)),
        )
    }
}
