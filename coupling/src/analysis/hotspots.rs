//! Durability hot spots (ADAMS/Durability's job): the von Mises stress of every cabinet
//! element over the spin-up by modal superposition of the stress modes,
//! `σ_e(t) = Σ_j q_j(t) S_ej` (top and bottom surface; von Mises after superposition, it is
//! not linear), the top N elements separated by a radius, and the stress history at each.
//!
//! The superposition over every element and time is one dense product per block of times,
//! `Σ = S Q` (S: 6·elements × modes, Q: modes × times), on the output grid; each element's
//! peak is then refined on every integration step within ±3 output steps of its coarse peak.
//! With 5 integration steps per output step the coarse grid alone can miss up to
//! `1 − cos(π f Δt)` of a peak at the 20 Hz top speed (19 %), the refined one 0.8 %.
//!
//! The stresses are those of the interface loads (springs, dampers, bushings, static plus
//! dynamic) on the cabinet standing at its feet; the cabinet's own weight is not in the
//! multibody model and not in these stresses.

use faer::Mat;
use fem::mesh::Mesh;
use fem::reduce::{InterfaceLocation, ReducedBody};
use rayon::prelude::*;

use super::transient::ModalHistory;

/// Options of the hot-spot search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HotSpotOptions {
    /// How many hot spots (default 15).
    pub count: usize,
    /// Minimum distance between hot-spot centroids (m, default 50 mm).
    pub separation: f64,
}

impl Default for HotSpotOptions {
    fn default() -> Self {
        Self {
            count: 15,
            separation: 0.05,
        }
    }
}

/// One hot spot.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HotSpot {
    /// Rank (1 = highest peak).
    pub rank: usize,
    /// Mesh element tag.
    pub element: u64,
    /// Element centroid (m).
    pub position: [f64; 3],
    /// The surface group (panel) of the element.
    pub panel: String,
    /// Peak von Mises stress over the run (Pa).
    pub von_mises_pa: f64,
    /// `"top"` or `"bottom"` surface.
    pub surface: &'static str,
    /// Time of the peak (s).
    pub time_s: f64,
    /// Drum speed at the peak (rpm).
    pub speed_rpm: f64,
    /// The interface point whose spider (or node) the element touches, if any.
    pub at_interface: Option<String>,
}

/// Result of the search.
#[derive(Debug, Clone)]
pub struct HotSpots {
    /// Element tags, in stress-mode order.
    pub element_tags: Vec<u64>,
    /// Peak von Mises per element (Pa, max of both surfaces).
    pub peak_pa: Vec<f64>,
    /// Time of each element's peak (s).
    pub peak_time_s: Vec<f64>,
    /// The hot spots, highest first.
    pub spots: Vec<HotSpot>,
    /// Von Mises history of each hot spot at the output times (Pa), surface of its peak.
    pub histories: Vec<Vec<f64>>,
    /// Output times of the histories (s).
    pub times: Vec<f64>,
    /// Drum speed at the output times (rpm).
    pub speed_rpm: Vec<f64>,
}

#[inline]
fn vm(s: &[f64]) -> f64 {
    (s[0] * s[0] - s[0] * s[1] + s[1] * s[1] + 3.0 * s[2] * s[2])
        .max(0.0)
        .sqrt()
}

/// Top and bottom von Mises of element `e` for modal coordinates `q`.
fn element_vm(values: &[f32], ne: usize, e: usize, q: &[f64]) -> (f64, f64) {
    let mut s = [0.0; 6];
    for (j, qj) in q.iter().enumerate() {
        let b = (j * ne + e) * 6;
        for c in 0..6 {
            s[c] += qj * f64::from(values[b + c]);
        }
    }
    (vm(&s[..3]), vm(&s[3..]))
}

/// Element → surface-group name, and node indices of each interface point's patch.
fn panels(mesh: &Mesh) -> Vec<String> {
    let mut out = vec![String::new(); mesh.elements.len()];
    for g in mesh.groups.iter().filter(|g| g.dim == 2) {
        for &e in &g.elements {
            let slot = &mut out[e as usize];
            if slot.is_empty() {
                *slot = g.label();
            }
        }
    }
    out
}

/// Find the hot spots of `body` over `history` (sampled every integration step;
/// `every`-th sample = output step).
///
/// # Panics
/// If the body has no stress modes or the history's mode count differs (callers check).
pub fn hot_spots(
    body: &ReducedBody,
    mesh: &Mesh,
    history: &ModalHistory,
    every: usize,
    opts: &HotSpotOptions,
) -> HotSpots {
    let sm = body
        .stress_modes
        .as_ref()
        .expect("hot spots need stress modes");
    let ne = sm.n_elements();
    let nm = sm.n_modes;
    assert_eq!(history.q.len(), nm, "modal history and stress modes agree");
    let nt = history.times.len();
    let coarse: Vec<usize> = (0..nt).step_by(every.max(1)).collect();
    // centroids and panels
    let tag_index = {
        let mut m = std::collections::HashMap::with_capacity(mesh.elements.len());
        for (i, e) in mesh.elements.iter().enumerate() {
            m.insert(e.tag, i);
        }
        m
    };
    let mesh_index: Vec<usize> = sm.element_tags.iter().map(|t| tag_index[t]).collect();
    let centroid: Vec<[f64; 3]> = mesh_index
        .iter()
        .map(|&i| {
            let c = mesh.element_centroid(&mesh.elements[i]);
            [c.x, c.y, c.z]
        })
        .collect();
    let dist = |a: &[f64; 3], b: &[f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let select = |peak: &[f64]| {
        let mut order: Vec<usize> = (0..ne).collect();
        order.sort_by(|&a, &b| peak[b].total_cmp(&peak[a]));
        let mut chosen: Vec<usize> = vec![];
        for e in order {
            if chosen.len() >= opts.count {
                break;
            }
            if chosen
                .iter()
                .all(|&c| dist(&centroid[c], &centroid[e]) >= opts.separation)
            {
                chosen.push(e);
            }
        }
        chosen
    };
    // Upper bound of each element's von Mises over the whole run:
    // vm ≤ √3 ‖s‖₂ ≤ √3 Σ_j max_t |q_j(t)| ‖S_ej‖₂ per surface. Elements are superposed
    // exactly in decreasing order of the bound, in batches, until the bound falls below the
    // N-th hot spot found so far: no element left can reach the top N.
    let qmax: Vec<f64> = history
        .q
        .iter()
        .map(|q| q.iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .collect();
    let bound: Vec<f64> = (0..ne)
        .into_par_iter()
        .map(|e| {
            let mut b = [0.0f64; 2];
            for (j, qm) in qmax.iter().enumerate() {
                let v = &sm.values[(j * ne + e) * 6..(j * ne + e) * 6 + 6];
                for (k, bk) in b.iter_mut().enumerate() {
                    let n2: f64 = v[3 * k..3 * k + 3]
                        .iter()
                        .map(|x| f64::from(*x).powi(2))
                        .sum();
                    *bk += qm * n2.sqrt();
                }
            }
            3f64.sqrt() * b[0].max(b[1])
        })
        .collect();
    let mut by_bound: Vec<usize> = (0..ne).collect();
    by_bound.sort_by(|&a, &b| bound[b].total_cmp(&bound[a]));
    let mut peak = vec![0.0f64; ne];
    let mut peak_i = vec![0usize; ne];
    let mut done = 0;
    const BATCH: usize = 1024;
    const BLOCK: usize = 128;
    while done < ne {
        let batch = &by_bound[done..(done + BATCH).min(ne)];
        // S rows of the batch, dense (6·batch × nm)
        let s = Mat::<f64>::from_fn(6 * batch.len(), nm, |r, j| {
            f64::from(sm.values[(j * ne + batch[r / 6]) * 6 + r % 6])
        });
        let mut bp = vec![(0.0f64, 0usize); batch.len()];
        for chunk in coarse.chunks(BLOCK) {
            let q = Mat::<f64>::from_fn(nm, chunk.len(), |j, k| history.q[j][chunk[k]]);
            let sig = &s * &q;
            bp.par_iter_mut().enumerate().for_each(|(i, (p, pi))| {
                for (k, &t) in chunk.iter().enumerate() {
                    let col = sig.col(k);
                    let a = [col[6 * i], col[6 * i + 1], col[6 * i + 2]];
                    let b = [col[6 * i + 3], col[6 * i + 4], col[6 * i + 5]];
                    let v = vm(&a).max(vm(&b));
                    if v > *p {
                        *p = v;
                        *pi = t;
                    }
                }
            });
        }
        for (&e, &(p, i)) in batch.iter().zip(&bp) {
            peak[e] = p;
            peak_i[e] = i;
        }
        done += batch.len();
        // the N-th hot spot so far (separation applied); no element left can beat it when
        // its bound, which holds at every instant, is below
        let sel = select(&peak);
        if sel.len() == opts.count.min(ne)
            && done < ne
            && bound[by_bound[done]] < peak[*sel.last().expect("non-empty")]
        {
            break;
        }
    }
    // refine every element that could enter the top N: coarse peak ≥ 0.8 × the N-th
    let first = select(&peak);
    let threshold = first.last().map_or(0.0, |&e| 0.8 * peak[e]);
    let window = 3 * every.max(1);
    let refined: Vec<(usize, f64, usize)> = (0..ne)
        .into_par_iter()
        .filter(|&e| peak[e] >= threshold)
        .map(|e| {
            let lo = peak_i[e].saturating_sub(window);
            let hi = (peak_i[e] + window).min(nt - 1);
            let mut best = (0.0, peak_i[e]);
            let mut q = vec![0.0; nm];
            for t in lo..=hi {
                for (j, qj) in q.iter_mut().enumerate() {
                    *qj = history.q[j][t];
                }
                let (a, b) = element_vm(&sm.values, ne, e, &q);
                if a.max(b) > best.0 {
                    best = (a.max(b), t);
                }
            }
            (e, best.0, best.1)
        })
        .collect();
    for &(e, v, t) in &refined {
        if v >= peak[e] {
            peak[e] = v;
            peak_i[e] = t;
        }
    }
    let chosen = select(&peak);
    let panel = panels(mesh);
    let near = interface_patches(body, mesh);
    let mut spots = vec![];
    let mut histories = vec![];
    for (r, &e) in chosen.iter().enumerate() {
        let mi = mesh_index[e];
        let nodes = &mesh.elements[mi].nodes;
        let at_interface = near
            .iter()
            .find(|(_, set)| nodes.iter().any(|n| set.contains(n)))
            .map(|(name, _)| name.clone());
        let mut q = vec![0.0; nm];
        for (j, qj) in q.iter_mut().enumerate() {
            *qj = history.q[j][peak_i[e]];
        }
        let (a, b) = element_vm(&sm.values, ne, e, &q);
        let top = a >= b;
        spots.push(HotSpot {
            rank: r + 1,
            element: sm.element_tags[e],
            position: centroid[e],
            panel: panel[mi].clone(),
            von_mises_pa: peak[e],
            surface: if top { "top" } else { "bottom" },
            time_s: history.times[peak_i[e]],
            speed_rpm: history.speed_rpm[peak_i[e]],
            at_interface,
        });
        histories.push(
            coarse
                .iter()
                .map(|&t| {
                    for (j, qj) in q.iter_mut().enumerate() {
                        *qj = history.q[j][t];
                    }
                    let (a, b) = element_vm(&sm.values, ne, e, &q);
                    if top { a } else { b }
                })
                .collect(),
        );
    }
    HotSpots {
        element_tags: sm.element_tags.clone(),
        peak_time_s: peak_i.iter().map(|&i| history.times[i]).collect(),
        peak_pa: peak,
        spots,
        histories,
        times: coarse.iter().map(|&t| history.times[t]).collect(),
        speed_rpm: coarse.iter().map(|&t| history.speed_rpm[t]).collect(),
    }
}

/// The mesh nodes of each interface point: its node, or every node within its spider
/// radius (the rule the reduction used).
pub fn interface_patches(
    body: &ReducedBody,
    mesh: &Mesh,
) -> Vec<(String, std::collections::HashSet<u32>)> {
    body.interface
        .iter()
        .map(|i| {
            let set = match &i.location {
                InterfaceLocation::Node { .. } => i
                    .node_tag
                    .and_then(|t| mesh.node_index(t))
                    .into_iter()
                    .collect(),
                InterfaceLocation::Spider { position, radius } => mesh
                    .nodes
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| {
                        let d = (p.x - position[0]).powi(2)
                            + (p.y - position[1]).powi(2)
                            + (p.z - position[2]).powi(2);
                        d.sqrt() <= *radius
                    })
                    .map(|(n, _)| n as u32)
                    .collect(),
            };
            (i.name.clone(), set)
        })
        .collect()
}

/// A hot spot checked against the full finite-element model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StressCheck {
    /// Element tag.
    pub element: u64,
    /// Instant of the check (s): the hot spot's peak.
    pub time_s: f64,
    /// Interface loads at that instant (N, N·m per interface point, machine order).
    pub interface_loads: Vec<[f64; 6]>,
    /// Von Mises of the full shell model solved statically for those loads (Pa).
    pub full_fe_static_pa: f64,
    /// Von Mises from the stress modes with the quasi-static modal coordinates
    /// `q = K̂⁻¹ Φ_bᵀ F` (Pa): equal to the full model up to the f32 storage of the modes.
    pub modal_static_pa: f64,
    /// `|modal static / full FE − 1|`.
    pub static_relative_error: f64,
    /// Von Mises from the transient's modal coordinates at that instant (Pa): static plus
    /// the dynamic response of the retained fixed-interface modes.
    pub modal_dynamic_pa: f64,
    /// `modal dynamic / full FE static − 1`: the dynamic part, what a quasi-static analysis
    /// misses; the truncated modes (above the last retained one) respond quasi-statically
    /// and are contained in the static part.
    pub dynamic_over_static: f64,
}

/// Check hot spot `spot`: re-run the spin-up to its peak instant, take the interface
/// loads, solve the full shell model statically for them and compare its von Mises at the
/// element with the stress modes' (quasi-static and dynamic modal coordinates).
///
/// # Errors
/// Model, integration and finite-element failures.
pub fn verify(
    machine: &crate::machine::Machine,
    cab: &crate::cabinet::CabinetBody,
    mesh_cabinet: &crate::machine::MeshCabinet,
    mesh_bytes: &[u8],
    spot: &HotSpot,
    t: &crate::machine::TransientAnalysis,
) -> crate::error::Result<StressCheck> {
    use crate::error::mb;
    use crate::system::{CabinetModel, Design, build, speed_profile};
    let sys = build(
        machine,
        CabinetModel::Flexible(cab),
        speed_profile(machine)?,
        &Design::default(),
    )?;
    let fh = sys.cabinet.expect("a flexible cabinet");
    let eq = super::equilibrium(&sys)?;
    let opts = multibody::GeneralizedAlpha {
        step: super::transient::integration_step(
            machine,
            1.0 / (t.max_frequency_hz * t.points_per_period),
        ),
        displacement_tol: 1e-9,
        ..Default::default()
    };
    let st = if spot.time_s > 0.0 {
        multibody::simulate(&sys.model, &eq.state, &[spot.time_s], &[], &opts)
            .map_err(mb("hot-spot check transient"))?
            .final_state
    } else {
        eq.state.clone()
    };
    let loads = sys.model.interface_loads(&st.config, &st.velocity, fh);
    let (model, interface) = crate::cabinet::shell_model(machine, mesh_cabinet, mesh_bytes)?;
    let u =
        fem::reduce::interface_static_response(&model, &interface, &mesh_cabinet.ground, &loads)?;
    let sm = cab.body.stress_modes.as_ref().expect("stress modes");
    let e = sm
        .element_tags
        .iter()
        .position(|&t| t == spot.element)
        .expect("a hot spot is an element of the body");
    let full = fem::reduce::stress_modes::element_stress(&model, e, &u);
    let top = spot.surface == "top";
    let full_vm = if top {
        full.top.von_mises
    } else {
        full.bottom.von_mises
    };
    let nm = cab.body.n_modes();
    let mut qs = vec![0.0; nm];
    for (p, l) in loads.iter().enumerate() {
        let bp = cab.interface_index[p];
        for (c, v) in l.iter().enumerate() {
            for (j, r) in cab.body.interface_row(bp, c).iter().enumerate() {
                qs[j] += r * v;
            }
        }
    }
    for (j, q) in qs.iter_mut().enumerate() {
        // K̂ = diag(ω²) for the unit-modal-mass shapes (as the multibody model uses it)
        *q /= cab.body.modes[j].eigenvalue;
    }
    let pick = |(a, b): (f64, f64)| if top { a } else { b };
    let ne = sm.n_elements();
    let modal_static = pick(element_vm(&sm.values, ne, e, &qs));
    let modal_dynamic = pick(element_vm(&sm.values, ne, e, &st.config.q[..nm]));
    Ok(StressCheck {
        element: spot.element,
        time_s: spot.time_s,
        interface_loads: loads,
        full_fe_static_pa: full_vm,
        modal_static_pa: modal_static,
        static_relative_error: (modal_static / full_vm - 1.0).abs(),
        modal_dynamic_pa: modal_dynamic,
        dynamic_over_static: modal_dynamic / full_vm - 1.0,
    })
}
