//! The static response of the full shell model to loads at its interface points: the
//! reference a reduced body's stresses are checked against (a hot spot's stress from the
//! stress modes equals the full model's for the same interface loads, when the modal
//! coordinates are the quasi-static ones `q = K̂⁻¹ Φ_bᵀ F`, because the Craig–Bampton basis
//! contains every static constraint mode).

use faer::Mat;

use super::spider::InterfaceSystem;
use super::{InterfacePoint, ReduceError};
use crate::constraint::Fix;
use crate::eigen::{EigenError, EigenParams, FactorKind, ShiftedSymbolic};
use crate::element::MassKind;
use crate::model::ShellModel;

/// Displacements of every node DOF (`6 · node + k`, m and rad) of `model` held at `ground`
/// under `loads` (force and moment `[Fx, Fy, Fz, Mx, My, Mz]`, N and N·m, global axes)
/// at the interface points `interface` (node or rigid spider, as in the reduction).
///
/// # Errors
/// Interface resolution errors, [`ReduceError::SingularInterior`] if the model is not held
/// (an unsupported part), eigen/factorisation errors.
pub fn interface_static_response(
    model: &ShellModel,
    interface: &[InterfacePoint],
    ground: &[Fix],
    loads: &[[f64; 6]],
) -> Result<Vec<f64>, ReduceError> {
    if loads.len() != interface.len() {
        return Err(ReduceError::Options(format!(
            "{} loads for {} interface points",
            loads.len(),
            interface.len()
        )));
    }
    let sys = InterfaceSystem::new(model, interface, ground, MassKind::Consistent)?;
    let params = EigenParams::default();
    let sym = ShiftedSymbolic::new(sys.k.as_ref(), sys.m.as_ref(), &params.ordering)?;
    let f = sym
        .factor(
            sys.k.as_ref(),
            sys.m.as_ref(),
            0.0,
            FactorKind::Llt,
            params.pivot_tolerance,
            params.par,
        )
        .map_err(|e| match e {
            EigenError::SingularMatrix { dof, .. }
            | EigenError::NotPositiveDefinite { dof, .. } => {
                let (node, dof) = sys.describe(model, dof);
                ReduceError::SingularInterior { node, dof }
            }
            e => ReduceError::Eigen(e),
        })?;
    let mut rhs = Mat::<f64>::zeros(sys.n, 1);
    for (p, l) in loads.iter().enumerate() {
        for (c, v) in l.iter().enumerate() {
            rhs[(sys.boundary_start[p] + c, 0)] += v;
        }
    }
    f.solve_in_place(rhs.as_mut(), params.par);
    let x: Vec<f64> = (0..sys.n).map(|i| rhs[(i, 0)]).collect();
    Ok(sys.expand(&x))
}
