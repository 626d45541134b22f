//! The design studies of the reference study's second half (ADAMS/Insight's job) on the
//! machine: each evaluation is one spin-up transient of the rigid–flexible model with the
//! design variables applied ([`objectives`]), returning OB1–OB4. The kernels (levels,
//! differences, plans, surfaces, Nelder–Mead, Pareto) are in [`crate::study`].

use crate::analysis::transient;
use crate::error::Error;
use crate::machine::{
    DesignParameter, DesignVariableSpec, DoePlan, Machine, OptimisationGoal, TransientAnalysis,
};
use crate::study::{
    self, DesignStudy, DesignStudyOptions, DesignVariable, DoeDesign, DoeResult, Evaluation, Goal,
    NelderMeadOptions, OptimumReport, QuadraticSurface, StudyError,
};
use crate::system::{CabinetModel, Design};

/// The study kernels' variables for the machine's design variables.
pub fn variables(specs: &[DesignVariableSpec]) -> Vec<DesignVariable> {
    specs
        .iter()
        .map(|s| {
            DesignVariable::new(
                format!("{} {}", s.name, parameter_label(s.parameter)),
                s.nominal,
                s.lower,
                s.upper,
            )
        })
        .collect()
}

/// `"spring stiffness"` etc.
pub fn parameter_label(p: DesignParameter) -> &'static str {
    match p {
        DesignParameter::SpringStiffness => "spring stiffness",
        DesignParameter::DamperDamping => "damper damping",
        DesignParameter::UnbalanceMass => "unbalance mass",
        DesignParameter::TubMass => "tub mass",
    }
}

/// Unit and display scale of a parameter: (unit, factor from SI).
pub fn parameter_unit(p: DesignParameter) -> (&'static str, f64) {
    match p {
        DesignParameter::SpringStiffness => ("N/mm", 1e-3),
        DesignParameter::DamperDamping => ("N/(mm/s)", 1e-3),
        DesignParameter::UnbalanceMass | DesignParameter::TubMass => ("kg", 1.0),
    }
}

/// OB1–OB4 of the spin-up with the design variables at `x` (SI, in `specs` order).
///
/// # Errors
/// Model, equilibrium or integration failures.
pub fn objectives(
    machine: &Machine,
    cabinet: CabinetModel<'_>,
    transient_opts: &TransientAnalysis,
    specs: &[DesignVariableSpec],
    x: &[f64],
) -> Result<[f64; 4], Error> {
    let mut d = Design::default();
    for (s, &v) in specs.iter().zip(x) {
        d = d.with(s.parameter, v);
    }
    let t = transient::run(machine, cabinet, transient_opts, &d, false, &|_| {})?;
    let o = t.objectives;
    Ok([
        o.ob1_y_m,
        o.ob2_z_m,
        o.ob3_top_force_n,
        o.ob4_bottom_force_n,
    ])
}

/// Errors of a study on the machine (boxed: the machine error is large).
pub type StudyResult<T> = Result<T, Box<StudyError<Error>>>;

/// The model of a study: design-variable values → OB1–OB4.
pub type Objectives<'a> = dyn Fn(&[f64]) -> Result<[f64; 4], Error> + Sync + 'a;

/// The one-at-a-time design study (Tables 3 and 4, Eq. 33).
///
/// # Errors
/// See [`crate::study::design_study`].
pub fn design_study(
    f: &Objectives<'_>,
    vars: &[DesignVariable],
    levels: usize,
    half_step_check: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> StudyResult<DesignStudy> {
    study::design_study(
        vars,
        &f,
        &DesignStudyOptions {
            levels,
            half_step_check,
        },
        progress,
    )
    .map_err(Box::new)
}

/// The DOE plan of the machine file for the study kernels.
pub fn doe_design(plan: DoePlan) -> DoeDesign {
    match plan {
        DoePlan::FullFactorial { levels } => DoeDesign::FullFactorial { levels },
        DoePlan::LatinHypercube { trials, seed } => DoeDesign::LatinHypercube {
            trials,
            seed,
            candidates: 20,
        },
        DoePlan::CentralComposite => DoeDesign::CentralComposite {
            kind: study::CcdKind::FaceCentred,
        },
    }
}

/// A DOE and its quadratic response surfaces (one per objective; `None` when the plan has
/// too few trials for a full quadratic).
///
/// # Errors
/// See [`crate::study::run_doe`].
pub fn doe(
    f: &Objectives<'_>,
    vars: &[DesignVariable],
    plan: DoePlan,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> StudyResult<(DoeResult, Option<Vec<QuadraticSurface>>)> {
    let r = study::run_doe(vars, &doe_design(plan), &f, progress).map_err(Box::new)?;
    let s = r.fit_surfaces(vars).ok();
    Ok((r, s))
}

/// The goal of the machine file, normalised by the nominal objectives.
pub fn goal(g: &OptimisationGoal, nominal: &[f64]) -> Goal {
    match g {
        OptimisationGoal::WeightedSum { weights } => Goal::weighted_sum(weights.to_vec(), nominal),
        OptimisationGoal::Constrained { objective, limits } => {
            Goal::constrained(*objective, limits.to_vec(), nominal)
        }
    }
}

/// Optimisation on the true model from `start` (the best DOE trial, or the nominal design).
///
/// # Errors
/// See [`crate::study::optimize`].
pub fn optimise(
    f: &Objectives<'_>,
    vars: &[DesignVariable],
    goal: &Goal,
    start: &[f64],
    max_evaluations: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> StudyResult<OptimumReport> {
    study::optimize(
        vars,
        &f,
        goal,
        start,
        &NelderMeadOptions {
            max_evaluations,
            ..Default::default()
        },
        progress,
    )
    .map_err(Box::new)
}

/// The non-dominated designs among `evaluations` (all objectives minimised).
pub fn pareto(evaluations: &[Evaluation]) -> Vec<Evaluation> {
    study::pareto_set(evaluations)
}
