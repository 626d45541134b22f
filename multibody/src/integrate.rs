//! Implicit generalised-α time integration (Chung & Hulbert 1993, J. Appl. Mech. 60)
//! in the Lie-group form of Arnold & Brüls (2007, Multibody Syst. Dyn. 18) for the
//! rotations.
//!
//! Parameters from the spectral radius at infinite frequency `ρ∞ ∈ [0, 1]`:
//! `α_m = (2ρ∞ − 1)/(ρ∞ + 1)`, `α_f = ρ∞/(ρ∞ + 1)`, `γ = 1/2 + α_f − α_m`,
//! `β = (γ + 1/2)²/4`. With `u̇` the true accelerations and `a` the auxiliary ones:
//!
//! ```text
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) u̇_{n+1} + α_f u̇_n
//! u_{n+1} = u_n + h (1 − γ) a_n + h γ a_{n+1}
//! Δq      = h u_n + h² (1/2 − β) a_n + h² β a_{n+1},   q_{n+1} = q_n ∘ exp(Δq)
//! R(q_{n+1}, u_{n+1}, u̇_{n+1}, t_{n+1}) = 0
//! ```
//!
//! Newton iterations on `u̇_{n+1}` use the iteration matrix `∂R/∂u̇_{n+1}` (`M + γ' C +
//! β' K`) by forward differences, kept and reused while the iterations converge
//! (re-formed when they stall, the step size changes, after a rejected step, or when
//! steps keep needing more than two iterations). The predictor extrapolates the
//! accelerations linearly; iterations stop when the displacement correction, or the
//! error left after it estimated from the contraction rate, is below
//! [`GeneralizedAlpha::displacement_tol`].
//! The method is second-order accurate; `ρ∞ < 1` damps frequencies far above `1/h`.
//!
//! Error control estimates the local displacement error by
//! `h² |β − 1/6| ‖a_{n+1} − a_n‖∞` (Zienkiewicz & Xie 1991).
//!
//! Measured global error (`tests/integrator.rs`: torque-free asymmetric body, principal
//! inertia (1, 2, 3) kg·m², ω₀ = (0.05, 2, 0.05) rad/s near the intermediate axis, one
//! flip by t = 8 s, ρ∞ = 0.9; error = max of the velocity and rotation errors at t = 8 s
//! against a run with h = 0.02/64 s; drifts relative to the initial values):
//!
//! | h (s)  | global error | ratio | energy drift | ratio | ‖H‖ drift | ratio |
//! |--------|--------------|-------|--------------|-------|-----------|-------|
//! | 0.02   | 5.507e-4     | –     | 8.796e-8     | –     | 4.386e-8  | –     |
//! | 0.01   | 1.376e-4     | 4.00  | 2.132e-8     | 4.13  | 1.063e-8  | 4.13  |
//! | 0.005  | 3.430e-5     | 4.01  | 5.246e-9     | 4.06  | 2.615e-9  | 4.06  |
//! | 0.0025 | 8.474e-6     | 4.05  | 1.302e-9     | 4.03  | 6.492e-10 | 4.03  |
//!
//! Step size: generalised-α is unconditionally stable, so a fixed step is chosen from the
//! highest frequency to be *resolved* ([`StepControl::from_frequency`], e.g. the 20 Hz
//! band with 25 steps per period); modes far above it (a cabinet's 40–400 Hz) are then
//! damped by `ρ∞` rather than followed.
//!
//! Output channels are sampled at the user's grid by linear interpolation between the
//! two surrounding steps (error O(h²), like the method).

use nalgebra::{DMatrix, DVector};

use crate::dynamics::{Channel, DrumMode, State};
use crate::error::{Error, Result, invalid, positive};
use crate::model::{Config, Model};

/// Step-size control of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepControl {
    /// Fixed step (s).
    Fixed(f64),
    /// Error-controlled steps.
    Adaptive {
        /// First step (s).
        initial: f64,
        /// Smallest step (s).
        min: f64,
        /// Largest step (s).
        max: f64,
        /// Local displacement error tolerance (m, rad).
        tolerance: f64,
    },
}

impl StepControl {
    /// Fixed step resolving `f_max_hz` with `points_per_period` steps per period.
    pub fn from_frequency(f_max_hz: f64, points_per_period: f64) -> Self {
        StepControl::Fixed(1.0 / (f_max_hz * points_per_period))
    }
}

/// Generalised-α options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha {
    /// Spectral radius at infinite frequency (default 0.9).
    pub rho_inf: f64,
    /// Step control (default fixed 1 ms).
    pub step: StepControl,
    /// Newton convergence: displacement correction ≤ this (m, rad) (default 1e-10).
    pub displacement_tol: f64,
    /// Maximum Newton iterations per Jacobian (default 6).
    pub max_iterations: usize,
    /// Drum treatment (default [`DrumMode::Profile`]).
    pub drum: DrumMode,
}

impl Default for GeneralizedAlpha {
    fn default() -> Self {
        Self {
            rho_inf: 0.9,
            step: StepControl::Fixed(1e-3),
            displacement_tol: 1e-10,
            max_iterations: 6,
            drum: DrumMode::Profile,
        }
    }
}

impl GeneralizedAlpha {
    /// (α_m, α_f, γ, β) of Chung & Hulbert for `rho_inf`.
    pub fn parameters(&self) -> (f64, f64, f64, f64) {
        let r = self.rho_inf;
        let am = (2.0 * r - 1.0) / (r + 1.0);
        let af = r / (r + 1.0);
        let g = 0.5 + af - am;
        (am, af, g, 0.25 * (g + 0.5) * (g + 0.5))
    }
}

/// Counters of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error control or Newton failure).
    pub rejected_steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Iteration-matrix evaluations and factorisations.
    pub jacobian_updates: usize,
    /// Residual evaluations (including those of the finite-difference Jacobians).
    pub residual_evaluations: usize,
}

/// Result of [`simulate`]: channels sampled on the user's grid.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Grid times (s).
    pub times: Vec<f64>,
    /// Per channel, one value per grid time (linear interpolation between steps).
    pub values: Vec<Vec<f64>>,
    /// State at the end.
    pub final_state: State,
    /// Counters.
    pub stats: IntegrationStats,
}

struct Stepper<'a> {
    model: &'a Model,
    opts: GeneralizedAlpha,
    n: usize,
    am: f64,
    af: f64,
    gamma: f64,
    beta: f64,
    lu: Option<(f64, nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>)>,
    stats: IntegrationStats,
    /// Accelerations and step of the previous accepted step (for the predictor).
    prev_acc: Option<(f64, Vec<f64>)>,
    /// Steps since the iteration matrix was formed, and whether the last step was slow.
    jac_age: usize,
    slow_last: bool,
    // scratch
    cfg1: Config,
    u1: Vec<f64>,
    a1: Vec<f64>,
    dq: Vec<f64>,
    r: Vec<f64>,
    rp: Vec<f64>,
    w: Vec<f64>,
    rhs: DVector<f64>,
}

impl<'a> Stepper<'a> {
    fn aux(&mut self, st: &State, a: &[f64], h: f64, w: &[f64]) {
        let (am, af, g, b) = (self.am, self.af, self.gamma, self.beta);
        for k in 0..self.n {
            self.a1[k] = ((1.0 - af) * w[k] + af * st.acceleration[k] - am * a[k]) / (1.0 - am);
            self.u1[k] = st.velocity[k] + h * (1.0 - g) * a[k] + h * g * self.a1[k];
            self.dq[k] = h * st.velocity[k] + h * h * (0.5 - b) * a[k] + h * h * b * self.a1[k];
        }
        st.config.retract_into(&self.dq, &mut self.cfg1);
    }

    fn eval(&mut self, st: &State, a: &[f64], h: f64, w: &[f64], out_p: bool) {
        self.aux(st, a, h, w);
        let out = if out_p { &mut self.rp } else { &mut self.r };
        self.model
            .residual(&self.cfg1, &self.u1, w, st.time + h, self.opts.drum, out);
        self.stats.residual_evaluations += 1;
    }

    fn jacobian(&mut self, st: &State, a: &[f64], h: f64) -> Result<()> {
        let n = self.n;
        let bp = (1.0 - self.af) / (1.0 - self.am);
        let qscale = h * h * self.beta * bp;
        let w0 = self.w.clone();
        self.eval(st, a, h, &w0, false);
        let mut s = DMatrix::zeros(n, n);
        let mut wp = w0.clone();
        for j in 0..n {
            let e = 1e-6 * w0[j].abs().max(1.0) + 1e-9 / qscale;
            wp[j] = w0[j] + e;
            self.eval(st, a, h, &wp, true);
            wp[j] = w0[j];
            for i in 0..n {
                s[(i, j)] = (self.rp[i] - self.r[i]) / e;
            }
        }
        self.stats.jacobian_updates += 1;
        self.jac_age = 0;
        let lu = s.lu();
        if !lu.is_invertible() {
            return Err(Error::Singular {
                context: "iteration matrix",
            });
        }
        self.lu = Some((h, lu));
        Ok(())
    }

    /// One step of size h from st (acceleration-like a). Returns Ok(true) on convergence.
    fn newton(&mut self, st: &State, a: &[f64], h: f64) -> Result<bool> {
        let bp = (1.0 - self.af) / (1.0 - self.am);
        let qscale = h * h * self.beta * bp;
        // predictor: linear extrapolation of the accelerations at constant step
        match &self.prev_acc {
            Some((hp, ap)) if *hp == h => {
                for ((w, a), p) in self.w.iter_mut().zip(&st.acceleration).zip(ap) {
                    *w = 2.0 * a - p;
                }
            }
            _ => self.w.copy_from_slice(&st.acceleration),
        }
        let mut fresh = false;
        let refresh = self.slow_last && self.jac_age >= 200;
        if refresh || self.lu.as_ref().is_none_or(|(hh, _)| *hh != h) {
            self.jacobian(st, a, h)?;
            fresh = true;
        }
        let mut it = 0;
        let mut prev = f64::INFINITY;
        loop {
            let w = std::mem::take(&mut self.w);
            self.eval(st, a, h, &w, false);
            self.w = w;
            self.rhs.as_mut_slice().copy_from_slice(&self.r);
            let (_, lu) = self.lu.as_ref().unwrap();
            lu.solve_mut(&mut self.rhs);
            let mut dn = 0.0f64;
            for k in 0..self.n {
                self.w[k] -= self.rhs[k];
                let x = self.rhs[k].abs();
                dn = if x.is_nan() { f64::NAN } else { dn.max(x) };
            }
            it += 1;
            self.stats.newton_iterations += 1;
            let dq = dn * qscale;
            if !dq.is_finite() {
                return Ok(false);
            }
            // converged when the correction, or the error left after it as estimated from
            // the contraction rate θ (θ/(1 − θ)·‖Δ‖, Hairer & Wanner II, IV.8), is below tol
            let theta = dq / prev;
            let left = if it > 1 && theta < 1.0 {
                theta / (1.0 - theta) * dq
            } else {
                dq
            };
            if dq <= self.opts.displacement_tol || left <= self.opts.displacement_tol {
                self.slow_last = it > 2;
                let w = std::mem::take(&mut self.w);
                self.aux(st, a, h, &w);
                self.w = w;
                return Ok(true);
            }
            let slow = it >= self.opts.max_iterations || (it > 1 && dq > 0.5 * prev);
            if slow {
                if fresh {
                    return Ok(false);
                }
                self.jacobian(st, a, h)?;
                fresh = true;
                it = 0;
                prev = f64::INFINITY;
                continue;
            }
            prev = dq;
        }
    }
}

/// Consistent initial accelerations: solves `R(q₀, u₀, u̇, t₀) = 0` for `u̇`.
///
/// # Errors
/// [`Error::Singular`] when the mass matrix is singular.
pub fn initial_acceleration(model: &Model, st: &State, drum: DrumMode) -> Result<Vec<f64>> {
    let n = model.n_dofs();
    let zero = vec![0.0; n];
    let mut r0 = vec![0.0; n];
    model.residual(&st.config, &st.velocity, &zero, st.time, drum, &mut r0);
    let mut m = DMatrix::zeros(n, n);
    let mut e = zero.clone();
    let mut r = vec![0.0; n];
    for j in 0..n {
        e[j] = 1.0;
        model.residual(&st.config, &st.velocity, &e, st.time, drum, &mut r);
        e[j] = 0.0;
        for i in 0..n {
            m[(i, j)] = r[i] - r0[i];
        }
    }
    let mut x = DVector::from_vec(r0);
    if !m.lu().solve_mut(&mut x) {
        return Err(Error::Singular {
            context: "mass matrix",
        });
    }
    Ok(x.iter().map(|v| -v).collect())
}

/// Integrates `model` from `initial` (its accelerations are recomputed consistently) up
/// to the last time of `grid`, sampling `channels` at the grid times (s, increasing, not
/// before `initial.time`).
///
/// # Errors
/// [`Error::InvalidParameter`] for a bad grid or options, [`Error::NewtonFailed`] for a
/// fixed step that does not converge, [`Error::StepTooSmall`] when error control fails.
pub fn simulate(
    model: &Model,
    initial: &State,
    grid: &[f64],
    channels: &[Channel],
    opts: &GeneralizedAlpha,
) -> Result<Simulation> {
    if grid.windows(2).any(|w| w[1] < w[0]) || grid.first().is_some_and(|&t| t < initial.time) {
        return Err(invalid(
            "grid",
            "times must increase and not precede the initial time",
        ));
    }
    if !(0.0..=1.0).contains(&opts.rho_inf) {
        return Err(invalid("rho_inf", "must lie in [0, 1]"));
    }
    let n = model.n_dofs();
    let (am, af, gamma, beta) = opts.parameters();
    let mut st = initial.clone();
    st.acceleration = initial_acceleration(model, &st, opts.drum)?;
    let mut a = st.acceleration.clone();
    let mut sp = Stepper {
        model,
        opts: *opts,
        n,
        am,
        af,
        gamma,
        beta,
        lu: None,
        stats: IntegrationStats::default(),
        prev_acc: None,
        jac_age: 0,
        slow_last: false,
        cfg1: st.config.clone(),
        u1: vec![0.0; n],
        a1: vec![0.0; n],
        dq: vec![0.0; n],
        r: vec![0.0; n],
        rp: vec![0.0; n],
        w: vec![0.0; n],
        rhs: DVector::zeros(n),
    };
    let nc = channels.len();
    let mut values = vec![Vec::with_capacity(grid.len()); nc];
    let sample = |cfg: &Config, u: &[f64], buf: &mut Vec<f64>| {
        buf.clear();
        buf.extend(channels.iter().map(|c| model.channel_value(cfg, u, c)));
    };
    let (mut yprev, mut ynew) = (Vec::with_capacity(nc), Vec::with_capacity(nc));
    sample(&st.config, &st.velocity, &mut yprev);
    let mut gi = 0;
    while gi < grid.len() && grid[gi] <= st.time {
        for c in 0..nc {
            values[c].push(yprev[c]);
        }
        gi += 1;
    }
    let t_end = grid.last().copied().unwrap_or(st.time);
    let mut h = match opts.step {
        StepControl::Fixed(h) => h,
        StepControl::Adaptive { initial, .. } => initial,
    };
    if !positive(h) {
        return Err(invalid("step", "must be positive"));
    }
    while st.time < t_end - 1e-12 * t_end.abs().max(1.0) {
        let hs = h.min(t_end - st.time);
        let ok = sp.newton(&st, &a, hs)?;
        let mut accept = ok;
        let mut hnext = h;
        if let StepControl::Adaptive {
            min,
            max,
            tolerance,
            ..
        } = opts.step
        {
            if ok {
                let est = (0..n)
                    .map(|k| (sp.a1[k] - a[k]).abs())
                    .fold(0.0f64, f64::max)
                    * hs
                    * hs
                    * (beta - 1.0 / 6.0).abs();
                let fac = if est > 0.0 {
                    (0.9 * (tolerance / est).powf(1.0 / 3.0)).clamp(0.2, 2.0)
                } else {
                    2.0
                };
                accept = est <= tolerance;
                hnext = (hs * fac).clamp(min, max);
                if !accept && hs <= min {
                    return Err(Error::StepTooSmall { time: st.time, min });
                }
            } else {
                if hs <= min {
                    return Err(Error::StepTooSmall { time: st.time, min });
                }
                hnext = (hs * 0.25).max(min);
            }
        } else if !ok {
            return Err(Error::NewtonFailed {
                time: st.time,
                step: hs,
            });
        }
        if !accept {
            sp.stats.rejected_steps += 1;
            sp.lu = None;
            sp.prev_acc = None;
            h = hnext;
            continue;
        }
        let t0 = st.time;
        st.time += hs;
        std::mem::swap(&mut st.config, &mut sp.cfg1);
        st.velocity.copy_from_slice(&sp.u1);
        match &mut sp.prev_acc {
            Some((hp, ap)) => {
                *hp = hs;
                ap.copy_from_slice(&st.acceleration);
            }
            None => sp.prev_acc = Some((hs, st.acceleration.clone())),
        }
        st.acceleration.copy_from_slice(&sp.w);
        sp.jac_age += 1;
        a.copy_from_slice(&sp.a1);
        sp.stats.steps += 1;
        sample(&st.config, &st.velocity, &mut ynew);
        while gi < grid.len() && grid[gi] <= st.time + 1e-12 * st.time.abs().max(1.0) {
            let s = ((grid[gi] - t0) / hs).clamp(0.0, 1.0);
            for c in 0..nc {
                values[c].push(yprev[c] + s * (ynew[c] - yprev[c]));
            }
            gi += 1;
        }
        std::mem::swap(&mut yprev, &mut ynew);
        if matches!(opts.step, StepControl::Adaptive { .. }) {
            h = hnext;
        }
    }
    while gi < grid.len() {
        for c in 0..nc {
            values[c].push(yprev[c]);
        }
        gi += 1;
    }
    tracing::debug!(
        steps = sp.stats.steps,
        rejected = sp.stats.rejected_steps,
        newton = sp.stats.newton_iterations,
        jacobians = sp.stats.jacobian_updates,
        "generalised-alpha run finished"
    );
    Ok(Simulation {
        times: grid.to_vec(),
        values,
        final_state: st,
        stats: sp.stats,
    })
}
