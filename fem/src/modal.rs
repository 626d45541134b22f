//! Modal analysis of a shell model: assemble K and M once, solve `K φ = λ M φ` with the
//! sparse shift-invert block Lanczos solver (free–free models get a negative shift and
//! their rigid-body modes reported apart), check the Sturm count, and report frequencies,
//! residuals and effective masses, as ANSYS prints them after a Block Lanczos run.

use std::f64::consts::TAU;
use std::sync::Arc;
use std::time::{Duration, Instant};

use faer::Mat;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};

use crate::assembly::{Assembler, DofMap, lower_node_graph, singular_error};
use crate::constraint::{Fix, fixed_dofs};
use crate::eigen::metis::metis_nested_dissection_of_graph;
use crate::eigen::{
    DENSE_FALLBACK_DOFS, EigenError, EigenParams, EigenSolution, Ordering, ShiftedSymbolic,
    count_below, participation, rigid_body_influence, solve_sparse, solve_sparse_with_symbolic,
};
use crate::element::MassKind;
use crate::error::FemError;
use crate::model::ShellModel;

/// Frequency (Hz) whose negative square sets the shift of free–free analyses,
/// σ = −(2π f)², unless [`EigenParams::shift`] is given.
pub const FREE_FREE_SHIFT_HZ: f64 = 1.0;

/// Most elastic modes a [`ModalOptions::cutoff_hz`] may select: beyond, the Lanczos basis
/// (about 5 columns per mode, two copies of `n` values each) outgrows a laptop's memory on the
/// models drumvib is for, so the run stops with a message instead.
pub const MAX_CUTOFF_MODES: usize = 1000;

/// Options of a modal analysis.
#[derive(Debug, Clone)]
pub struct ModalOptions {
    /// Elastic modes wanted (default 6); ignored with [`Self::cutoff_hz`].
    pub n_modes: usize,
    /// All elastic modes below this frequency (Hz) instead of [`Self::n_modes`] (ANSYS'
    /// `MODOPT,LANB,,,FREQE`): the inertia of `K − σ_c M` at `σ_c = (2π f_c)²` counts them, and
    /// the same count is their Sturm check, so no factorisation follows the iteration.
    pub cutoff_hz: Option<f64>,
    /// Consistent (default) or lumped mass.
    pub mass: MassKind,
    /// Supports; none means free–free.
    pub fixes: Vec<Fix>,
    /// Eigen-solver parameters (its `n_modes` is overwritten by `n_modes`).
    pub eigen: EigenParams,
}

impl Default for ModalOptions {
    fn default() -> Self {
        ModalOptions {
            n_modes: 6,
            cutoff_hz: None,
            mass: MassKind::Consistent,
            fixes: Vec::new(),
            eigen: EigenParams::default(),
        }
    }
}

/// One mode of the result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Mode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Eigenvalue ω² (rad²/s²).
    pub eigenvalue: f64,
    /// ‖Kφ − λMφ‖ / ‖Kφ‖.
    pub relative_residual: f64,
    /// Effective mass in X, Y, Z as a fraction of the model's total mass.
    pub effective_mass_fraction: [f64; 3],
    /// Participation factors for X, Y, Z translations and rotations about the centre of
    /// mass (kg^½, kg^½·m).
    pub participation_factor: [f64; 6],
    /// Whether this is a rigid-body mode.
    pub rigid_body: bool,
}

/// Timing of the phases (wall clock).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct ModalTiming {
    /// Pattern and DOF numbering.
    pub pattern_s: f64,
    /// Element matrices and scatter of K and M.
    pub assembly_s: f64,
    /// Ordering and symbolic analysis of K − σM. With METIS (the default) the ordering runs
    /// beside the pattern and the analysis beside the assembly, so this may exceed
    /// [`Self::assembly_wall_s`].
    pub symbolic_s: f64,
    /// Wall time from the end of the pattern to the end of the assembly and the symbolic
    /// analysis, which run concurrently when the system came from [`assemble_system_analysed`]
    /// (otherwise the assembly alone).
    pub assembly_wall_s: f64,
    /// Numeric factorisations.
    pub factorization_s: f64,
    /// Lanczos iterations (solves, orthogonalisation, Ritz).
    pub lanczos_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// The result of a modal analysis.
#[derive(Debug, Clone)]
pub struct ModalResult {
    /// All modes found: rigid-body ones first, then elastic ones in ascending order.
    pub modes: Vec<Mode>,
    /// Number of rigid-body modes.
    pub n_rigid: usize,
    /// Mode shapes on the full DOFs (`6 · node + k`), one column per mode of `modes`,
    /// mass-normalised.
    pub shapes: Mat<f64>,
    /// Free DOFs of the solved system.
    pub n_free: usize,
    /// Stored entries of K (lower triangle).
    pub nnz_k: usize,
    /// The solver's statistics.
    pub solution_info: crate::eigen::EigenInfo,
    /// Total mass (kg).
    pub total_mass: f64,
    /// Timing.
    pub timing: ModalTiming,
}

/// The assembled system, for export or further analysis: K and M on one pattern (the
/// assembler's, copied once), read through [`System::k`] and [`System::m`].
#[derive(Debug, Clone)]
pub struct System {
    /// The pattern and DOF numbering.
    pub assembler: Assembler,
    /// The lower-triangle pattern K and M share (a copy of the assembler's: it stays when
    /// [`Assembler::release_maps`] frees that one).
    pattern: SymbolicSparseColMat<usize>,
    k_values: Vec<f64>,
    m_values: Vec<f64>,
    /// Time to build the pattern.
    pub pattern_time: Duration,
    /// Time to assemble K and M.
    pub assembly_time: Duration,
    /// The symbolic analysis of `K − σM`, when [`assemble_system_analysed`] computed it
    /// alongside the assembly.
    pub analysis: Option<Arc<ShiftedSymbolic>>,
    /// Wall time of the assembly and, when present, the analysis that ran beside it.
    pub assembly_wall: Duration,
}

impl System {
    /// Stiffness K (lower triangle).
    pub fn k(&self) -> SparseColMatRef<'_, usize, f64> {
        SparseColMatRef::new(self.pattern.as_ref(), &self.k_values)
    }

    /// Mass M (lower triangle), on the pattern of [`System::k`].
    pub fn m(&self) -> SparseColMatRef<'_, usize, f64> {
        SparseColMatRef::new(self.pattern.as_ref(), &self.m_values)
    }
}

/// Assemble K and M of `model` with the supports `fixes`.
///
/// # Errors
/// [`FemError::Group`] for a missing group and the errors of [`Assembler::new`].
pub fn assemble_system(
    model: &ShellModel,
    fixes: &[Fix],
    mass: MassKind,
) -> Result<System, FemError> {
    assemble(model, fixes, mass, None)
}

/// As [`assemble_system`], with the symbolic analysis of `K − σM` (fill-reducing `ordering`,
/// symbolic factorisation, the split) computed concurrently with the assembly: the analysis
/// reads only the pattern, and it is mostly sequential while the assembly keeps both cores
/// busy. Models too small for the sparse solver get no analysis.
///
/// # Errors
/// As [`assemble_system`], and the analysis' [`FemError::Eigen`].
pub fn assemble_system_analysed(
    model: &ShellModel,
    fixes: &[Fix],
    mass: MassKind,
    ordering: &Ordering,
) -> Result<System, FemError> {
    assemble(model, fixes, mass, Some(ordering))
}

/// As [`assemble_system_analysed`], and the assembler's pattern and scatter maps freed
/// ([`Assembler::release_maps`]; K and M keep their shared copy of the pattern) for a run that
/// assembles nothing more, such as `fem modal`: 93 MB less on the 37k cabinet.
///
/// # Errors
/// As [`assemble_system_analysed`].
pub fn assemble_system_analysed_once(
    model: &ShellModel,
    fixes: &[Fix],
    mass: MassKind,
    ordering: &Ordering,
) -> Result<System, FemError> {
    let mut sys = assemble(model, fixes, mass, Some(ordering))?;
    sys.assembler.release_maps();
    Ok(sys)
}

/// [`assemble_system`], and with an `ordering` the analysis beside the assembly.
fn assemble(
    model: &ShellModel,
    fixes: &[Fix],
    mass: MassKind,
    ordering: Option<&Ordering>,
) -> Result<System, FemError> {
    let t0 = Instant::now();
    let fixed = fixed_dofs(&model.mesh, fixes)?;
    let dofs = DofMap::new(model, &fixed)?;
    let ordering = ordering.filter(|_| dofs.n_free() >= crate::eigen::DENSE_FALLBACK_DOFS);
    // METIS orders the node graph (the pattern's supervariables, known from the elements) on
    // a thread of its own while the pattern is built, the assembly starts as soon as the
    // pattern is there, and the symbolic analysis once both are (on the 150k cabinet the
    // pattern takes 0.6 s and METIS 0.9 s)
    // the element node graph, built once for the ordering and the pattern
    let lower = lower_node_graph(model);
    let graph = matches!(ordering, Some(Ordering::Metis)).then(|| dofs.quotient_graph(&lower));
    std::thread::scope(|scope| {
        let metis = graph.map(|(start, ptr, adj)| {
            scope.spawn(move || {
                let t = Instant::now();
                let fwd = metis_nested_dissection_of_graph(&start, &ptr, adj);
                fwd.map(|f| (f, t.elapsed()))
            })
        });
        let assembler = Assembler::with_dofs_and_graph(model, dofs, lower)?;
        let pattern_time = t0.elapsed();
        let t1 = Instant::now();
        let ((pattern, (k_values, m_values), assembly_time), analysis) = rayon::join(
            || {
                let t = Instant::now();
                let (values, pattern) = rayon::join(
                    || assembler.assemble_pair_values(model, mass),
                    || assembler.pattern_copy(),
                );
                (pattern, values, t.elapsed())
            },
            || -> Option<Result<ShiftedSymbolic, EigenError>> {
                let p = assembler.pattern();
                match metis {
                    Some(h) => {
                        let order = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
                        Some(order.and_then(|(fwd, spent)| {
                            ShiftedSymbolic::from_patterns_with_nd_order(p, p, fwd, spent)
                        }))
                    }
                    None => ordering.map(|o| ShiftedSymbolic::from_patterns(p, p, o)),
                }
            },
        );
        let analysis = analysis.transpose()?.map(Arc::new);
        Ok(System {
            assembler,
            pattern,
            k_values,
            m_values,
            pattern_time,
            assembly_time,
            analysis,
            assembly_wall: t1.elapsed(),
        })
    })
}

/// Run a modal analysis.
///
/// # Errors
/// [`FemError::Singular`] naming the node and DOF of a mechanism, and the errors of the
/// eigen-solver ([`FemError::Eigen`]: no convergence, missed modes).
pub fn modal(model: &ShellModel, opts: &ModalOptions) -> Result<ModalResult, FemError> {
    let sys = assemble_system_analysed_once(model, &opts.fixes, opts.mass, &opts.eigen.ordering)?;
    modal_with_system(model, &sys, opts)
}

/// [`modal`] on a system already assembled by [`assemble_system`] with the same supports
/// and mass kind as `opts` (so an export of K and M and the analysis share one assembly).
///
/// # Errors
/// As [`modal`].
pub fn modal_with_system(
    model: &ShellModel,
    sys: &System,
    opts: &ModalOptions,
) -> Result<ModalResult, FemError> {
    let t0 = Instant::now();
    let free_free = opts.fixes.is_empty();
    let mut params = opts.eigen.clone();
    params.n_modes = opts.n_modes;
    if params.shift.is_none() {
        // A supported structure has a positive definite K: shift at zero, where the low
        // modes are best separated (θ = 1/λ). A free one needs σ < 0 to keep K − σM
        // definite; −(2π · 1 Hz)² separates the rigid-body modes (θ = 1/|σ|) from elastic
        // ones of a few hertz and up without drowning them (the solver's own default,
        // scaled by tr(K)/tr(M), is dominated by the stiff drilling and membrane DOFs of a
        // shell and lies far below the band of interest).
        params.shift = Some(if free_free {
            -FREE_FREE_SHIFT_HZ.powi(2) * TAU * TAU
        } else {
            0.0
        });
        params.require_definite = true;
    }
    // Rigid-body motions about the centre of mass (the effective masses' reference too).
    let com = model.centre_of_mass();
    let dm = &sys.assembler.dofs;
    let coords: Vec<[f64; 3]> = model.mesh.nodes.iter().map(|p| [p.x, p.y, p.z]).collect();
    let r_full = rigid_body_influence(&coords, [com.x, com.y, com.z]);
    let r = Mat::from_fn(dm.n_free(), 6, |i, j| r_full[(dm.full[i] as usize, j)]);
    let singular = |e: EigenError| match e {
        EigenError::SingularMatrix { dof, .. } | EigenError::NotPositiveDefinite { dof, .. } => {
            singular_error(model, &sys.assembler, dof, free_free)
        }
        e => e.into(),
    };
    // one symbolic analysis for the cutoff's count and the iteration: the system's, or made
    // here once a cutoff needs it (models too small for it go to the dense solver)
    let own;
    let analysis = match &sys.analysis {
        Some(a) => Some(a.as_ref()),
        None if opts.cutoff_hz.is_some() && sys.assembler.n() >= DENSE_FALLBACK_DOFS => {
            own = ShiftedSymbolic::new(sys.k(), sys.m(), &params.ordering)?;
            Some(&own)
        }
        None => None,
    };
    // With a cutoff: count the modes below it (rigid-body ones included) by the inertia at
    // σ_c; the count is then the Sturm check of the modes found (`count_below`).
    let cutoff = match opts.cutoff_hz {
        Some(fc) => Some(cutoff_count(sys, analysis, fc, free_free, &params).map_err(
            |e| match e {
                // K − σ_c M has a zero pivot at a positive shift: an eigenvalue at the cutoff (a
                // mechanism's is at zero and fails the iteration's factorisation at σ = 0 instead)
                EigenError::SingularMatrix { .. } | EigenError::NotPositiveDefinite { .. } => {
                    FemError::Input(format!(
                        "K − σM is singular at the cutoff {fc} Hz: a natural frequency lies there \
                     (to rounding); move the cutoff by a fraction of a hertz"
                    ))
                }
                e => e.into(),
            },
        )?),
        None => None,
    };
    if let Some(c) = &cutoff {
        if c.elastic > MAX_CUTOFF_MODES {
            return Err(FemError::Input(format!(
                "{} elastic modes lie below {} Hz, more than one run computes \
                 ({MAX_CUTOFF_MODES}): lower the cutoff, or ask for a number of modes instead",
                c.elastic, c.frequency_hz
            )));
        }
        // at least one, so the iteration runs (its modes above the cutoff are dropped below)
        params.n_modes = c.elastic.max(1);
        params.count_below = Some((c.shift, c.count));
    }
    if free_free && params.deflate.is_none() {
        // A free structure's six rigid-body motions are null vectors of K (the elements
        // are exact for rigid motion: see the rigid-body tests): the iteration runs
        // M-orthogonal to them and reports them as the rigid-body modes (it finds them
        // itself if they are not null vectors to the solver's tolerance). Before, the
        // iteration found them and they held six columns of a wider basis: on the 37k
        // cabinet 90 solves with 84 + 6 columns, now 83 with 72 + 6 (`5·nev + b`, as
        // `fem reduce`'s) and no thick restart, 88 and one restart with the default 60 + 6
        // (`fem modal`, one run each).
        params.deflate = Some(r.clone());
        let nev = params.n_modes + 7;
        params.max_basis = params.max_basis.or(Some(5 * nev + params.block_size));
    }
    let solved = match analysis {
        Some(sym) => solve_sparse_with_symbolic(sym, sys.k(), sys.m(), &params),
        None => solve_sparse(sys.k(), sys.m(), &params),
    };
    let mut sol: EigenSolution = solved.map_err(singular)?;
    if let Some(c) = &cutoff {
        sol.info.factorizations += 1;
        sol.info.factorization_time += c.time;
        keep_below(&mut sol, c.shift);
        // the count at the cutoff is the Sturm check of the modes kept (the iteration's own
        // check, when it factored again, covered a wider set)
        if sol.eigenvalues.len() != c.count {
            return Err(EigenError::MissedModes {
                expected: c.count,
                found: sol.eigenvalues.len(),
                shift: c.shift,
            }
            .into());
        }
        sol.info.sturm_count = c.count;
        sol.info.sturm_shift = c.shift;
    }
    if !free_free && sol.n_rigid > 0 {
        let (node, dof) = dominant_dof(&sol.vectors, 0, &sys.assembler, model);
        return Err(FemError::Singular {
            node,
            dof,
            hint: format!(
                "the supported model still has {} rigid-body mode(s) (largest motion at this DOF); \
                 the supports do not hold the structure: add a --fix that stops this motion",
                sol.n_rigid
            ),
        });
    }

    // Effective masses about the centre of mass.
    let part = participation(sys.m(), sol.vectors.as_ref(), r.as_ref(), params.par)?;
    let total_mass = model.total_mass();
    let modes = (0..sol.eigenvalues.len())
        .map(|i| Mode {
            frequency_hz: sol.frequencies_hz[i],
            eigenvalue: sol.eigenvalues[i],
            relative_residual: sol.relative_residuals[i],
            effective_mass_fraction: [0, 1, 2].map(|d| part.effective_mass[(i, d)] / total_mass),
            participation_factor: [0, 1, 2, 3, 4, 5].map(|d| part.factors[(i, d)]),
            rigid_body: i < sol.n_rigid,
        })
        .collect();
    let shapes = Mat::from_fn(6 * model.mesh.nodes.len(), sol.vectors.ncols(), |f, j| {
        let i = dm.free[f];
        if i == u32::MAX {
            0.0
        } else {
            sol.vectors[(i as usize, j)]
        }
    });
    let info = sol.info.clone();
    let timing = ModalTiming {
        pattern_s: sys.pattern_time.as_secs_f64(),
        assembly_s: sys.assembly_time.as_secs_f64(),
        symbolic_s: info.symbolic_time.as_secs_f64(),
        factorization_s: info.factorization_time.as_secs_f64(),
        lanczos_s: info.iteration_time.as_secs_f64(),
        assembly_wall_s: sys.assembly_wall.as_secs_f64(),
        total_s: (sys.pattern_time + sys.assembly_wall + t0.elapsed()).as_secs_f64(),
    };
    Ok(ModalResult {
        modes,
        n_rigid: sol.n_rigid,
        shapes,
        n_free: sys.assembler.n(),
        nnz_k: sys.assembler.nnz(),
        solution_info: info,
        total_mass,
        timing,
    })
}

/// The modes below a cutoff frequency, counted by the inertia at its shift.
struct CutoffCount {
    frequency_hz: f64,
    /// σ_c = (2π f_c)² (rad²/s²).
    shift: f64,
    /// Eigenvalues below σ_c, rigid-body ones included.
    count: usize,
    /// Of them elastic: all but the six rigid-body modes of a free model.
    elastic: usize,
    /// The factorisation's wall time.
    time: Duration,
}

/// Factors `K − σ_c M` at the cutoff `fc` (Hz) and counts its negative pivots, on `analysis`
/// (or one made for this count: a model small enough for the dense solver).
fn cutoff_count(
    sys: &System,
    analysis: Option<&ShiftedSymbolic>,
    fc: f64,
    free_free: bool,
    params: &EigenParams,
) -> Result<CutoffCount, EigenError> {
    if !(fc.is_finite() && fc > 0.0) {
        return Err(EigenError::InvalidParameter {
            name: "cutoff",
            reason: format!("the cutoff frequency {fc} Hz must be positive"),
        });
    }
    let shift = (TAU * fc).powi(2);
    let own;
    let sym = match analysis {
        Some(a) => a,
        None => {
            own = ShiftedSymbolic::new(sys.k(), sys.m(), &params.ordering)?;
            &own
        }
    };
    let t = Instant::now();
    let count = count_below(sym, sys.k(), sys.m(), shift, params)?;
    Ok(CutoffCount {
        frequency_hz: fc,
        shift,
        count,
        elastic: count.saturating_sub(if free_free { 6 } else { 0 }),
        time: t.elapsed(),
    })
}

/// Drops the elastic modes at or above `shift` (the iteration found at least one, and may
/// report a cluster reaching past the cutoff).
fn keep_below(sol: &mut EigenSolution, shift: f64) {
    let n = sol.eigenvalues.len();
    let keep: Vec<usize> = (0..n)
        .filter(|&i| i < sol.n_rigid || sol.eigenvalues[i] < shift)
        .collect();
    if keep.len() == n {
        return;
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    sol.eigenvalues = pick(&sol.eigenvalues);
    sol.frequencies_hz = pick(&sol.frequencies_hz);
    sol.relative_residuals = pick(&sol.relative_residuals);
    if sol.info.residual_floors.len() == n {
        sol.info.residual_floors = pick(&sol.info.residual_floors);
    }
    sol.vectors = Mat::from_fn(sol.vectors.nrows(), keep.len(), |r, j| {
        sol.vectors[(r, keep[j])]
    });
}

fn dominant_dof(
    v: &Mat<f64>,
    col: usize,
    asm: &Assembler,
    model: &ShellModel,
) -> (u64, &'static str) {
    let mut best = (0usize, 0.0f64);
    for i in 0..v.nrows() {
        let a = v[(i, col)].abs();
        if a > best.1 {
            best = (i, a);
        }
    }
    asm.describe(model, best.0)
}
