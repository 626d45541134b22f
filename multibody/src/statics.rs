//! Static equilibrium under gravity: Newton's method on the residual at rest with a
//! finite-difference tangent and a backtracking line search.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::dynamics::{DrumMode, State};
use crate::element::ElementOutput;
use crate::error::{Error, Result};
use crate::model::{Config, ElementHandle, Model, quat_log};

/// Options of [`static_equilibrium`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumOptions {
    /// Drum treatment (default: averaged unbalance at zero spin).
    pub drum: DrumMode,
    /// Time at which the residual is evaluated (s), for [`DrumMode::Profile`].
    pub time: f64,
    /// Convergence: max |residual| ≤ `force_tol` × (total weight + 1 N) (default 1e-11).
    pub force_tol: f64,
    /// Maximum Newton iterations (default 50).
    pub max_iterations: usize,
    /// Finite-difference step of the tangent (m, rad) (default 1e-6).
    pub fd_step: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            drum: DrumMode::Averaged { speed: 0.0 },
            time: 0.0,
            force_tol: 1e-11,
            max_iterations: 50,
            fd_step: 1e-6,
        }
    }
}

/// A static equilibrium with its diagnostics.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    /// The equilibrium state (at rest).
    pub state: State,
    /// Newton iterations performed.
    pub iterations: usize,
    /// Final max |residual| (N, N·m).
    pub residual: f64,
    /// Displacement of each body's centre of mass from its initial position (m).
    pub sag: Vec<Vector3<f64>>,
    /// Rotation vector of each body from its initial orientation (rad, global axes).
    pub rotation: Vec<Vector3<f64>>,
    /// Element outputs at equilibrium (spring preloads), in element order.
    pub preloads: Vec<ElementOutput>,
}

pub(crate) fn tangent(
    model: &Model,
    cfg: &Config,
    t: f64,
    mode: DrumMode,
    eps: f64,
) -> DMatrix<f64> {
    let n = model.n_dofs();
    let zero = vec![0.0; n];
    let mut k = DMatrix::zeros(n, n);
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    let mut d = vec![0.0; n];
    let mut c = cfg.clone();
    for j in 0..n {
        d[j] = eps;
        cfg.retract_into(&d, &mut c);
        model.residual(&c, &zero, &zero, t, mode, &mut rp);
        d[j] = -eps;
        cfg.retract_into(&d, &mut c);
        model.residual(&c, &zero, &zero, t, mode, &mut rm);
        d[j] = 0.0;
        for i in 0..n {
            k[(i, j)] = (rp[i] - rm[i]) / (2.0 * eps);
        }
    }
    k
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, &b| a.max(b.abs()))
}

/// Static equilibrium of `model` starting from `start` (e.g. [`Model::initial_config`]).
///
/// # Errors
/// [`Error::Singular`] when the tangent stiffness is singular (an unrestrained body),
/// [`Error::EquilibriumNotConverged`] when Newton fails.
pub fn static_equilibrium(
    model: &Model,
    start: &Config,
    opts: &EquilibriumOptions,
) -> Result<Equilibrium> {
    let n = model.n_dofs();
    let zero = vec![0.0; n];
    let weight: f64 = model.bodies.iter().map(|b| b.mass).sum::<f64>() * model.gravity.norm()
        + model
            .drums
            .iter()
            .map(|d| d.mass + d.unbalances.iter().map(|u| u.mass).sum::<f64>())
            .sum::<f64>()
            * model.gravity.norm();
    let tol = opts.force_tol * (weight + 1.0);
    let mut cfg = start.clone();
    let mut r = vec![0.0; n];
    let mut trial = cfg.clone();
    let mut rt = vec![0.0; n];
    model.residual(&cfg, &zero, &zero, opts.time, opts.drum, &mut r);
    let mut rn = norm_inf(&r);
    let mut it = 0;
    while rn > tol {
        if it >= opts.max_iterations {
            return Err(Error::EquilibriumNotConverged {
                iterations: it,
                residual: rn,
            });
        }
        it += 1;
        let k = tangent(model, &cfg, opts.time, opts.drum, opts.fd_step);
        let lu = k.lu();
        let mut dx = DVector::from_column_slice(&r);
        if !lu.solve_mut(&mut dx) || dx.iter().any(|x| !x.is_finite()) {
            return Err(Error::Singular {
                context: "static tangent stiffness",
            });
        }
        dx.neg_mut();
        let mut alpha = 1.0;
        let mut step = vec![0.0; n];
        loop {
            for (s, d) in step.iter_mut().zip(dx.iter()) {
                *s = alpha * d;
            }
            cfg.retract_into(&step, &mut trial);
            model.residual(&trial, &zero, &zero, opts.time, opts.drum, &mut rt);
            let rtn = norm_inf(&rt);
            if rtn <= (1.0 - 1e-4 * alpha) * rn || alpha < 1e-6 {
                break;
            }
            alpha *= 0.5;
        }
        std::mem::swap(&mut cfg, &mut trial);
        std::mem::swap(&mut r, &mut rt);
        rn = norm_inf(&r);
    }
    tracing::debug!(
        iterations = it,
        residual = rn,
        "static equilibrium converged"
    );
    let init = model.initial_config();
    let sag = cfg.x.iter().zip(&init.x).map(|(a, b)| a - b).collect();
    let rotation = cfg
        .rot
        .iter()
        .zip(&init.rot)
        .map(|(a, b)| quat_log(&(a * b.inverse())))
        .collect();
    let preloads = (0..model.elements.len())
        .map(|e| model.element_output(&cfg, &zero, ElementHandle(e)))
        .collect();
    Ok(Equilibrium {
        state: State::at_rest(cfg, opts.time, n),
        iterations: it,
        residual: rn,
        sag,
        rotation,
        preloads,
    })
}
