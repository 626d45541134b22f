//! Stress modes: the element surface stresses of each retained shape, so that the stress at
//! any time is the modal superposition `σ(t) = Σ_i q_i(t) σ_i` (linear elasticity: stress is
//! linear in the displacements, and `u(t) = Σ_i q_i(t) φ_i`).
//!
//! Per element and mode, six numbers at the element centroid in the element's local frame
//! (see [`crate::element::ShellStress`]): σx, σy, τxy at the top surface (z = +t/2), then at
//! the bottom surface. Von Mises is not linear, so it is computed after superposition.

use faer::MatRef;
use nalgebra::SVector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::element::ShellStress;
use crate::model::{ShellElement, ShellModel};

/// Components stored per element and mode.
pub const STRESS_COMPONENTS: usize = 6;

/// Stress modes, stored compactly in `f32` (Pa).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StressModes {
    /// Mesh tag of each shell element, in the order of the values.
    pub element_tags: Vec<u64>,
    /// Number of modes.
    pub n_modes: usize,
    /// `values[(mode · n_elements + element) · 6 + c]`, c = top σx, σy, τxy, bottom σx, σy, τxy.
    pub values: Vec<f32>,
}

impl StressModes {
    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.element_tags.len()
    }

    /// The six components of element `e` for modal coordinates `q` (superposition in f64).
    pub fn superpose(&self, e: usize, q: &[f64]) -> [f64; STRESS_COMPONENTS] {
        let ne = self.n_elements();
        let mut s = [0.0; STRESS_COMPONENTS];
        for (i, qi) in q.iter().enumerate().take(self.n_modes) {
            let base = (i * ne + e) * STRESS_COMPONENTS;
            for (c, sc) in s.iter_mut().enumerate() {
                *sc += qi * f64::from(self.values[base + c]);
            }
        }
        s
    }
}

/// The six stored components of a stress state.
pub fn components(s: &ShellStress) -> [f64; STRESS_COMPONENTS] {
    [
        s.top.sx,
        s.top.sy,
        s.top.txy,
        s.bottom.sx,
        s.bottom.sy,
        s.bottom.txy,
    ]
}

/// Centroid stress of shell element `k` of `model` for the full-DOF displacement `u`
/// (`6 · node + k`).
pub fn element_stress(model: &ShellModel, k: usize, u: &[f64]) -> ShellStress {
    let nodes = model.element_nodes(k);
    let gather = |i: usize| {
        let n = nodes[i / 6] as usize;
        u[6 * n + i % 6]
    };
    match &model.elements[k] {
        ShellElement::Quad(q) => {
            q.stress_at_centroid(&SVector::<f64, 24>::from_fn(|i, _| gather(i)))
        }
        ShellElement::Triangle(t) => {
            t.stress_at_centroid(&SVector::<f64, 18>::from_fn(|i, _| gather(i)))
        }
    }
}

/// The stored components as a linear map of each element's DOFs: `S_e` (6 × `nd`, column `d`
/// the components for the unit displacement of element DOF `d`), from the elements'
/// [`centroid_stress_operator`](crate::element::ShellQuad::centroid_stress_operator) (the
/// centroid stresses are linear in the displacements: one membrane condensation and one
/// transformation per element). Built once per model (it does not depend on the shapes, so a
/// reduction builds it while the eigen-solver runs) and applied to any number of shapes by
/// [`StressOperators::apply`].
#[derive(Debug, Clone)]
pub struct StressOperators {
    /// Per element: offset of its `nd · 6` values in `values`.
    offsets: Vec<usize>,
    /// `S_e` column by column (DOF `d`: the 6 components).
    values: Vec<f64>,
}

/// Elements per parallel task of [`StressOperators`].
const CHUNK: usize = 512;

impl StressOperators {
    /// Build `S_e` for every shell element of `model` (in parallel).
    pub fn new(model: &ShellModel) -> Self {
        let ne = model.elements.len();
        let mut offsets = Vec::with_capacity(ne + 1);
        offsets.push(0);
        for k in 0..ne {
            offsets.push(offsets[k] + 6 * model.element_nodes(k).len() * STRESS_COMPONENTS);
        }
        let mut values = vec![0.0f64; offsets[ne]];
        // chunks of whole elements
        let mut parts: Vec<(usize, &mut [f64])> = Vec::with_capacity(ne.div_ceil(CHUNK));
        let mut rest = values.as_mut_slice();
        for c in 0..ne.div_ceil(CHUNK) {
            let (k0, k1) = (c * CHUNK, ((c + 1) * CHUNK).min(ne));
            let (head, tail) = rest.split_at_mut(offsets[k1] - offsets[k0]);
            parts.push((k0, head));
            rest = tail;
        }
        parts.into_par_iter().for_each(|(k0, out)| {
            let mut pos = 0;
            let mut k = k0;
            while pos < out.len() {
                let len = match &model.elements[k] {
                    ShellElement::Quad(q) => {
                        let s = q.centroid_stress_operator();
                        out[pos..pos + s.len()].copy_from_slice(s.as_slice());
                        s.len()
                    }
                    ShellElement::Triangle(t) => {
                        let s = t.centroid_stress_operator();
                        out[pos..pos + s.len()].copy_from_slice(s.as_slice());
                        s.len()
                    }
                };
                pos += len;
                k += 1;
            }
        });
        StressOperators { offsets, values }
    }

    /// `S_e` of element `k` (6 × `nd`, column-major: DOF `d`'s six components at
    /// `6 d .. 6 d + 6`).
    pub fn element(&self, k: usize) -> &[f64] {
        &self.values[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Stress modes of the full-DOF shapes `shapes` (`6 · nodes × modes`):
    /// `σ_e,i = S_e u_e,i` for every element and shape.
    ///
    /// Element-parallel: each task takes a run of elements, gathers their DOFs of all shapes
    /// once into a scratch block (no allocation per element) and writes the disjoint runs of
    /// every mode's values; each value is one sum in DOF order, so the result does not
    /// depend on the threads.
    pub fn apply(&self, model: &ShellModel, shapes: MatRef<'_, f64>) -> StressModes {
        let ne = model.elements.len();
        let nm = shapes.ncols();
        let owned;
        let shapes = if shapes.row_stride() == 1 {
            shapes
        } else {
            owned = shapes.to_owned();
            owned.as_ref()
        };
        let mut values = vec![0.0f32; nm * ne * STRESS_COMPONENTS];
        let n_chunks = ne.div_ceil(CHUNK);
        // tasks[c][i]: the values of mode i for the elements of chunk c
        let mut tasks: Vec<Vec<&mut [f32]>> =
            (0..n_chunks).map(|_| Vec::with_capacity(nm)).collect();
        if ne > 0 {
            for mode in values.chunks_mut(ne * STRESS_COMPONENTS) {
                for (c, part) in mode.chunks_mut(CHUNK * STRESS_COMPONENTS).enumerate() {
                    tasks[c].push(part);
                }
            }
        }
        let cols: Vec<&[f64]> = (0..nm)
            .map(|i| {
                shapes
                    .col(i)
                    .try_as_col_major()
                    .expect("shape columns are contiguous")
                    .as_slice()
            })
            .collect();
        tasks.into_par_iter().enumerate().for_each(|(c, mut outs)| {
            let mut u = vec![0.0f64; 24 * nm];
            for k in c * CHUNK..((c + 1) * CHUNK).min(ne) {
                let nodes = model.element_nodes(k);
                let nd = 6 * nodes.len();
                // gather: u[i · nd + d] = DOF d of shape i
                for (i, col) in cols.iter().enumerate() {
                    let ui = &mut u[i * nd..(i + 1) * nd];
                    for (a, &n) in nodes.iter().enumerate() {
                        ui[6 * a..6 * a + 6]
                            .copy_from_slice(&col[6 * n as usize..6 * n as usize + 6]);
                    }
                }
                let op = self.element(k);
                let o = (k - c * CHUNK) * STRESS_COMPONENTS;
                for (i, out) in outs.iter_mut().enumerate() {
                    let mut acc = [0.0f64; STRESS_COMPONENTS];
                    for (sd, &ud) in op
                        .chunks_exact(STRESS_COMPONENTS)
                        .zip(&u[i * nd..(i + 1) * nd])
                    {
                        for (a, s) in acc.iter_mut().zip(sd) {
                            *a += s * ud;
                        }
                    }
                    for (o, a) in out[o..o + STRESS_COMPONENTS].iter_mut().zip(acc) {
                        *o = a as f32;
                    }
                }
            }
        });
        StressModes {
            element_tags: element_tags(model),
            n_modes: nm,
            values,
        }
    }
}

fn element_tags(model: &ShellModel) -> Vec<u64> {
    model
        .mesh_element
        .iter()
        .map(|&i| model.mesh.elements[i as usize].tag)
        .collect()
}

/// Stress modes of the full-DOF shapes `shapes` (`6 · nodes × modes`): each element's
/// linear map `S_e` ([`StressOperators`]) built once and applied to every mode; the same
/// stresses as [`element_stress`] per mode to round-off.
pub fn stress_modes(model: &ShellModel, shapes: MatRef<'_, f64>) -> StressModes {
    StressOperators::new(model).apply(model, shapes)
}
