//! The spin-up transient (the reference study's Fig. 8 and its objectives): implicit
//! generalised-α integration of the nonlinear rigid–flexible model from static equilibrium,
//! the drum following its speed profile, and OB1–OB4 from the time histories.

use multibody::{Equilibrium, GeneralizedAlpha, IntegrationStats, StepControl, simulate};

use super::equilibrium;
use crate::error::{Result, mb};
use crate::machine::{Machine, TransientAnalysis};
use crate::system::{CabinetModel, Design, MachineSystem, build};

/// The objectives of the reference study (its §4), each with when it occurs.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Objectives {
    /// OB1: max |Y displacement| of the tub barycentre from its static position (m).
    pub ob1_y_m: f64,
    /// OB2: max |Z displacement| (m).
    pub ob2_z_m: f64,
    /// OB3: max dynamic force (|F − F_static|) of the springs (top suspension points) (N).
    pub ob3_top_force_n: f64,
    /// OB4: max dynamic force of the dampers (bottom suspension points) (N).
    pub ob4_bottom_force_n: f64,
    /// Times of OB1–OB4 (s).
    pub time_s: [f64; 4],
    /// Drum speed at those times (rpm).
    pub speed_rpm: [f64; 4],
}

/// A computed transient.
#[derive(Debug, Clone)]
pub struct TransientResult {
    /// Output times (s).
    pub times: Vec<f64>,
    /// Drum speed at the output times (rpm).
    pub speed_rpm: Vec<f64>,
    /// Channel names and units (as [`MachineSystem::channels`]).
    pub channels: Vec<(String, &'static str)>,
    /// Index range of the spring channels.
    pub springs: std::ops::Range<usize>,
    /// Index range of the damper channels.
    pub dampers: std::ops::Range<usize>,
    /// Dynamic values per channel (value minus its static-equilibrium value).
    pub values: Vec<Vec<f64>>,
    /// Static-equilibrium value per channel (spring preloads, the sag).
    pub static_values: Vec<f64>,
    /// OB1–OB4.
    pub objectives: Objectives,
    /// Integrator counters.
    pub stats: IntegrationStats,
    /// Fixed time step used (s).
    pub step_s: f64,
    /// Modal coordinates of the flexible cabinet at every sample of the fine grid, when
    /// asked for (hot spots).
    pub modal: Option<ModalHistory>,
}

/// Modal-coordinate histories of the cabinet.
#[derive(Debug, Clone)]
pub struct ModalHistory {
    /// Sample times (s): every time step.
    pub times: Vec<f64>,
    /// Drum speed at those times (rpm).
    pub speed_rpm: Vec<f64>,
    /// `q[mode][sample]` (total: static plus dynamic).
    pub q: Vec<Vec<f64>>,
}

fn arg_abs_max(v: &[f64]) -> (usize, f64) {
    v.iter().enumerate().fold(
        (0, 0.0),
        |b, (i, &x)| if x.abs() > b.1 { (i, x.abs()) } else { b },
    )
}

/// Integrate `sys` from `eq` over `grid`, in `chunks` pieces, calling `progress(fraction)`
/// after each.
fn integrate(
    sys: &MachineSystem,
    eq: &Equilibrium,
    grid: &[f64],
    channels: &[multibody::Channel],
    opts: &GeneralizedAlpha,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<(Vec<Vec<f64>>, IntegrationStats)> {
    let chunks = 50.min(grid.len().saturating_sub(1)).max(1);
    let per = (grid.len() - 1).div_ceil(chunks);
    let mut values = vec![Vec::with_capacity(grid.len()); channels.len()];
    let mut state = eq.state.clone();
    let mut stats = IntegrationStats::default();
    let mut start = 0;
    while start + 1 < grid.len() {
        let end = (start + per).min(grid.len() - 1);
        let sim = simulate(&sys.model, &state, &grid[start..=end], channels, opts)
            .map_err(mb(format!("transient (from t = {:.3} s)", grid[start])))?;
        for (c, v) in sim.values.iter().enumerate() {
            let skip = usize::from(start > 0);
            values[c].extend_from_slice(&v[skip..]);
        }
        stats.steps += sim.stats.steps;
        stats.rejected_steps += sim.stats.rejected_steps;
        stats.newton_iterations += sim.stats.newton_iterations;
        stats.jacobian_updates += sim.stats.jacobian_updates;
        stats.residual_evaluations += sim.stats.residual_evaluations;
        state = sim.final_state;
        start = end;
        progress(start as f64 / (grid.len() - 1) as f64);
    }
    Ok((values, stats))
}

/// The sample grid `0, δ, 2δ, …` up to the duration (the profile's end by default), with
/// `δ = Δ/s` the output step `Δ` divided into `s = ⌈Δ/h⌉` parts no longer than the time
/// step `h`: objectives and hot spots see every step, the tables every `s`-th sample.
/// Returns the grid and `s`.
pub fn grid(t: &TransientAnalysis, profile_end: f64, h: f64) -> (Vec<f64>, usize) {
    let end = t.duration.unwrap_or(profile_end);
    let sub = ((t.output_step / h) - 1e-9).ceil().max(1.0) as usize;
    let n = (end / t.output_step).round().max(1.0) as usize * sub;
    let d = t.output_step / sub as f64;
    ((0..=n).map(|i| (i as f64 * d).min(end)).collect(), sub)
}

/// The step control: fixed at `h`, except with friction dampers, whose smoothed Coulomb
/// law switches within `velocity_scale` and can stall Newton at a fixed step; then the step
/// is error-controlled (never above `h`, halved on a failed Newton iteration, down to
/// `h/1024`).
pub fn integration_step(machine: &Machine, h: f64) -> StepControl {
    let friction = machine
        .dampers
        .iter()
        .any(|d| matches!(d.law, crate::machine::DamperLaw::Friction { .. }));
    if friction {
        StepControl::Adaptive {
            initial: h,
            min: h / 1024.0,
            max: h,
            tolerance: 1e-6,
        }
    } else {
        StepControl::Fixed(h)
    }
}

/// Run the transient of `machine` with the cabinet `cabinet` and the overrides `design`.
///
/// # Errors
/// Model, equilibrium and integration failures.
pub fn run(
    machine: &Machine,
    cabinet: CabinetModel<'_>,
    t: &TransientAnalysis,
    design: &Design,
    record_modal: bool,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<TransientResult> {
    let profile = crate::system::speed_profile(machine)?;
    let end = machine.drum.profile.last().map_or(0.0, |p| p.0);
    let sys = build(machine, cabinet, profile.clone(), design)?;
    let eq = equilibrium(&sys)?;
    // the step resolving `max_frequency` with `points_per_period` steps
    let h = 1.0 / (t.max_frequency_hz * t.points_per_period);
    let (fine, sub) = grid(t, end, h);
    let opts = GeneralizedAlpha {
        step: integration_step(machine, h),
        displacement_tol: 1e-9,
        ..Default::default()
    };
    let ch = sys.channels();
    let zero = vec![0.0; sys.model.n_dofs()];
    let static_values: Vec<f64> = ch
        .channels
        .iter()
        .map(|c| sys.model.channel_value(&eq.state.config, &zero, c))
        .collect();
    let mut all = ch.channels.clone();
    let n_modal = match (record_modal, sys.cabinet, cabinet) {
        (true, Some(fh), CabinetModel::Flexible(c)) => {
            let nm = c.body.n_modes();
            all.extend((0..nm).map(|mode| multibody::Channel::Modal { body: fh, mode }));
            nm
        }
        _ => 0,
    };
    let (mut values, stats) = integrate(&sys, &eq, &fine, &all, &opts, progress)?;
    let q = values.split_off(ch.channels.len());
    for (v, s) in values.iter_mut().zip(&static_values) {
        for x in v.iter_mut() {
            *x -= s;
        }
    }
    let fine_rpm: Vec<f64> = fine
        .iter()
        .map(|&t| profile.speed(t) / multibody::RPM)
        .collect();
    let mut o = Objectives::default();
    let (i1, v1) = arg_abs_max(&values[0]);
    let (i2, v2) = arg_abs_max(&values[1]);
    let group_max = |r: std::ops::Range<usize>| {
        r.map(|c| arg_abs_max(&values[c]))
            .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b })
    };
    let (i3, v3) = group_max(ch.springs.clone());
    let (i4, v4) = group_max(ch.dampers.clone());
    o.ob1_y_m = v1;
    o.ob2_z_m = v2;
    o.ob3_top_force_n = v3;
    o.ob4_bottom_force_n = v4;
    for (k, i) in [i1, i2, i3, i4].into_iter().enumerate() {
        o.time_s[k] = fine[i];
        o.speed_rpm[k] = fine_rpm[i];
    }
    let every = |v: &[f64]| v.iter().step_by(sub).copied().collect::<Vec<f64>>();
    let modal = (n_modal > 0).then(|| ModalHistory {
        times: fine.clone(),
        speed_rpm: fine_rpm.clone(),
        q,
    });
    Ok(TransientResult {
        channels: ch
            .names
            .iter()
            .cloned()
            .zip(ch.units.iter().copied())
            .collect(),
        springs: ch.springs.clone(),
        dampers: ch.dampers.clone(),
        times: every(&fine),
        speed_rpm: every(&fine_rpm),
        values: values.iter().map(|v| every(v)).collect(),
        static_values,
        objectives: o,
        stats,
        step_s: h,
        modal,
    })
}
