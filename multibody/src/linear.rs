//! Linearisation about an equilibrium, complex system modes and the frequency response
//! to the rotating unbalance.
//!
//! `M δü + C δu + K δq = F(t)` with `δq` the tangent coordinates of [`Config::retract`]
//! and `δu` the velocities, obtained by central finite differences of
//! [`Model::residual`] with one Richardson extrapolation (error O(ε⁴)):
//! `M = ∂R/∂u̇`, `C = ∂R/∂u`, `K = ∂R/∂δq`. Which linearisation a result uses is the
//! [`DrumMode`] recorded in [`Linearization::drum`]: by default the unbalance is averaged
//! into `M` at zero spin ([`DrumMode::Averaged`]), as ADAMS/Vibration does.
//!
//! Complex modes come from the state-space matrix `A = [0 I; −M⁻¹K −M⁻¹C]`:
//! for `λ = σ + iω_d`, natural frequency `|λ|/2π`, damping ratio `−σ/|λ|`.

use nalgebra::{Complex, DMatrix, DVector, Vector3};

use crate::dynamics::{Channel, DrumMode};
use crate::error::{Error, Result};
use crate::model::{Config, Model};

/// Options of [`linearize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizeOptions {
    /// Drum treatment (default: averaged unbalance at zero spin).
    pub drum: DrumMode,
    /// Time of the residual (s), for [`DrumMode::Profile`].
    pub time: f64,
    /// Base finite-difference step (m, rad, m/s, rad/s) (default 1e-4).
    pub step: f64,
    /// Also compute the gyroscopic matrix per unit spin `G = ∂C/∂Ω` (default false).
    pub gyroscopic: bool,
}

impl Default for LinearizeOptions {
    fn default() -> Self {
        Self {
            drum: DrumMode::Averaged { speed: 0.0 },
            time: 0.0,
            step: 1e-4,
            gyroscopic: false,
        }
    }
}

/// Linear(ised) system `M δü + C δu + K δq = F`.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping matrix (with gyroscopic terms at the linearisation spin).
    pub c: DMatrix<f64>,
    /// Stiffness matrix (with geometric and gravity terms).
    pub k: DMatrix<f64>,
    /// Gyroscopic matrix per unit drum spin (N·m·s/rad per rad/s), when requested.
    pub g: Option<DMatrix<f64>>,
    /// The configuration linearised about.
    pub config: Config,
    /// The drum treatment used.
    pub drum: DrumMode,
    /// Time used (s).
    pub time: f64,
}

/// A complex mode of the linear system.
#[derive(Debug, Clone)]
pub struct Mode {
    /// Eigenvalue `λ` of the state-space matrix (1/s).
    pub eigenvalue: Complex<f64>,
    /// Undamped natural frequency `|λ|/2π` (Hz).
    pub frequency_hz: f64,
    /// Damped frequency `Im λ / 2π` (Hz).
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re λ / |λ|`.
    pub damping_ratio: f64,
    /// Displacement part of the eigenvector, scaled to unit largest component.
    pub shape: DVector<Complex<f64>>,
}

/// Central difference of `f` along `dir` with one Richardson extrapolation.
fn richardson(n: usize, eps: f64, mut f: impl FnMut(f64, &mut [f64])) -> Vec<f64> {
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut d1 = vec![0.0; n];
    f(eps, &mut a);
    f(-eps, &mut b);
    for i in 0..n {
        d1[i] = (a[i] - b[i]) / (2.0 * eps);
    }
    f(eps / 2.0, &mut a);
    f(-eps / 2.0, &mut b);
    (0..n)
        .map(|i| (4.0 * (a[i] - b[i]) / eps - d1[i]) / 3.0)
        .collect()
}

/// Linearises `model` about the configuration `cfg` at rest.
pub fn linearize(model: &Model, cfg: &Config, opts: &LinearizeOptions) -> Linearization {
    let (m, c, k) = mck(model, cfg, opts.drum, opts.time, opts.step);
    let g = if opts.gyroscopic {
        let (_, c0, _) = mck(
            model,
            cfg,
            DrumMode::Averaged { speed: 0.0 },
            opts.time,
            opts.step,
        );
        let (_, c1, _) = mck(
            model,
            cfg,
            DrumMode::Averaged { speed: 1.0 },
            opts.time,
            opts.step,
        );
        Some(c1 - c0)
    } else {
        None
    };
    Linearization {
        m,
        c,
        k,
        g,
        config: cfg.clone(),
        drum: opts.drum,
        time: opts.time,
    }
}

fn mck(
    model: &Model,
    cfg: &Config,
    mode: DrumMode,
    t: f64,
    eps: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = model.n_dofs();
    let zero = vec![0.0; n];
    let (mut m, mut c, mut k) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
    );
    let mut v = vec![0.0; n];
    let mut d = vec![0.0; n];
    let mut cc = cfg.clone();
    for j in 0..n {
        // M: the residual is affine in u̇, so a unit central difference is exact.
        let col = richardson(n, 1.0, |e, out| {
            v[j] = e;
            model.residual(cfg, &zero, &v, t, mode, out);
            v[j] = 0.0;
        });
        m.set_column(j, &DVector::from_vec(col));
        let col = richardson(n, eps, |e, out| {
            v[j] = e;
            model.residual(cfg, &v, &zero, t, mode, out);
            v[j] = 0.0;
        });
        c.set_column(j, &DVector::from_vec(col));
        let col = richardson(n, eps, |e, out| {
            d[j] = e;
            cfg.retract_into(&d, &mut cc);
            d[j] = 0.0;
            model.residual(&cc, &zero, &zero, t, mode, out);
        });
        k.set_column(j, &DVector::from_vec(col));
    }
    (m, c, k)
}

impl Linearization {
    /// Number of DOFs.
    pub fn n(&self) -> usize {
        self.m.nrows()
    }

    /// State-space matrix `A = [0 I; −M⁻¹K −M⁻¹C]` (with `C + Ω G` for spin `Ω`, rad/s,
    /// when `spin` is given and `G` was computed).
    ///
    /// # Errors
    /// [`Error::Singular`] when `M` is singular.
    pub fn state_matrix(&self, spin: Option<f64>) -> Result<DMatrix<f64>> {
        let n = self.n();
        let lu = self.m.clone().lu();
        let mut c = self.c.clone();
        if let (Some(w), Some(g)) = (spin, &self.g) {
            c += g * w;
        }
        let mik = lu.solve(&self.k).ok_or(Error::Singular {
            context: "mass matrix",
        })?;
        let mic = lu.solve(&c).ok_or(Error::Singular {
            context: "mass matrix",
        })?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        a.view_mut((n, 0), (n, n)).copy_from(&(-mik));
        a.view_mut((n, n), (n, n)).copy_from(&(-mic));
        Ok(a)
    }

    /// Complex modes, sorted by natural frequency; one of each conjugate pair (Im λ ≥ 0),
    /// real eigenvalues (overdamped or rigid-body) included with zero damped frequency.
    ///
    /// # Errors
    /// [`Error::Singular`] for a singular `M`, [`Error::Eigen`] if the eigen solver fails.
    pub fn modes(&self) -> Result<Vec<Mode>> {
        let n = self.n();
        let (vals, vecs) = eigen(&self.state_matrix(None)?)?;
        let mut modes = vec![];
        for (k, l) in vals.iter().enumerate() {
            if l.im < -1e-12 * l.norm().max(1e-300) {
                continue;
            }
            let mut shape = DVector::from_fn(n, |i, _| vecs[(i, k)]);
            let big = shape.iter().fold(Complex::new(0.0, 0.0), |a, &b| {
                if b.norm() > a.norm() { b } else { a }
            });
            if big.norm() > 0.0 {
                shape /= big;
            }
            let r = l.norm();
            modes.push(Mode {
                eigenvalue: *l,
                frequency_hz: r / (2.0 * std::f64::consts::PI),
                damped_frequency_hz: l.im.max(0.0) / (2.0 * std::f64::consts::PI),
                damping_ratio: if r > 0.0 { -l.re / r } else { 0.0 },
                shape,
            });
        }
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        Ok(modes)
    }

    /// Highest natural frequency (Hz), e.g. to choose a fixed time step.
    ///
    /// # Errors
    /// As [`Linearization::modes`].
    pub fn highest_frequency_hz(&self) -> Result<f64> {
        Ok(self.modes()?.last().map_or(0.0, |m| m.frequency_hz))
    }
}

/// Eigenvalues and right eigenvectors (columns).
pub(crate) type EigenPairs = (Vec<Complex<f64>>, DMatrix<Complex<f64>>);

/// Eigenvalues and right eigenvectors of a real square matrix (faer `Mat::eigen`).
pub(crate) fn eigen(a: &DMatrix<f64>) -> Result<EigenPairs> {
    let n = a.nrows();
    let fa = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let ev = fa.eigen().map_err(|_| Error::Eigen)?;
    let s = ev.S();
    let u = ev.U();
    let vals = (0..n).map(|i| s.column_vector()[i]).collect();
    let vecs = DMatrix::from_fn(n, n, |i, j| u[(i, j)]);
    Ok((vals, vecs))
}

/// Generalised forcing of the rotating unbalance at spin `ω`:
/// `F(ω) = ω² F_c + F_w` (complex amplitudes, `f(t) = Re(F e^{iωt})`).
///
/// For an unbalance `m` at radius `e`, phase `ψ`, on a drum with transverse axes
/// `u₁, u₂` in the carrier frame: `ρ = e (u₁ − i u₂) e^{iψ}` is the complex radius.
/// Centrifugal force `m ω² R ρ` (global axes) with body moment `d × m ω² ρ` about the
/// carrier's centre of mass (`d` = centre of the unbalance plane); weight moment
/// `ρ × m Rᵀ g`, which for a horizontal drum axis is `m g e` about the axis (DESIGN.md
/// "multibody").
#[derive(Debug, Clone)]
pub struct UnbalanceForcing {
    /// Centrifugal part per unit ω² (N·s², N·m·s²).
    pub centrifugal: DVector<Complex<f64>>,
    /// Weight-moment part (N·m), independent of ω.
    pub weight: DVector<Complex<f64>>,
}

/// The unbalance forcing of all drums of `model` in configuration `cfg`.
pub fn unbalance_forcing(model: &Model, cfg: &Config) -> UnbalanceForcing {
    let n = model.n_dofs();
    let mut fc = DVector::from_element(n, Complex::new(0.0, 0.0));
    let mut fw = fc.clone();
    let i = Complex::new(0.0, 1.0);
    for drum in &model.drums {
        let b = drum.carrier.0;
        let rr = cfg.rot[b].to_rotation_matrix().into_inner();
        let nax = drum.axis.into_inner();
        let (u1, u2) = drum.transverse_axes();
        let gb = rr.transpose() * model.gravity;
        for ub in &drum.unbalances {
            let ph = Complex::from_polar(ub.radius, ub.phase);
            let rho: [Complex<f64>; 3] = std::array::from_fn(|k| (u1[k] - i * u2[k]) * ph);
            let d: Vector3<f64> = drum.center + nax * ub.axial;
            let fb: [Complex<f64>; 3] = std::array::from_fn(|k| rho[k] * ub.mass);
            let fwld: [Complex<f64>; 3] =
                std::array::from_fn(|r| (0..3).map(|c| fb[c] * rr[(r, c)]).sum::<Complex<f64>>());
            let mom = cross_rc(&d, &fb);
            let mg = gb * ub.mass;
            let wm = cross_cr(&rho, &mg);
            for k in 0..3 {
                fc[6 * b + k] += fwld[k];
                fc[6 * b + 3 + k] += mom[k];
                fw[6 * b + 3 + k] += wm[k];
            }
        }
    }
    UnbalanceForcing {
        centrifugal: fc,
        weight: fw,
    }
}

fn cross_rc(a: &Vector3<f64>, b: &[Complex<f64>; 3]) -> [Complex<f64>; 3] {
    [
        b[2] * a[1] - b[1] * a[2],
        b[0] * a[2] - b[2] * a[0],
        b[1] * a[0] - b[0] * a[1],
    ]
}
fn cross_cr(a: &[Complex<f64>; 3], b: &Vector3<f64>) -> [Complex<f64>; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// How [`FrfSolver`] solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrfMethod {
    /// Modal superposition over all complex modes of the state-space matrix when its
    /// eigenvectors are well conditioned, otherwise direct solves.
    #[default]
    Auto,
    /// One dense complex solve of `(K − ω²M + iωC) x = F` per frequency.
    Direct,
}

/// Output rows of channels: `y = C_q δq + C_u δu`, by central differences with one
/// Richardson extrapolation about the linearisation configuration at rest.
pub fn output_rows(
    model: &Model,
    lin: &Linearization,
    channels: &[Channel],
    step: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = model.n_dofs();
    let nc = channels.len();
    let (mut cq, mut cu) = (DMatrix::zeros(nc, n), DMatrix::zeros(nc, n));
    let zero = vec![0.0; n];
    let mut d = vec![0.0; n];
    let mut cc = lin.config.clone();
    for j in 0..n {
        let col = richardson(nc, step, |e, out| {
            d[j] = e;
            lin.config.retract_into(&d, &mut cc);
            d[j] = 0.0;
            for (o, ch) in out.iter_mut().zip(channels) {
                *o = model.channel_value(&cc, &zero, ch);
            }
        });
        cq.set_column(j, &DVector::from_vec(col));
        let col = richardson(nc, step, |e, out| {
            d[j] = e;
            for (o, ch) in out.iter_mut().zip(channels) {
                *o = model.channel_value(&lin.config, &d, ch);
            }
            d[j] = 0.0;
        });
        cu.set_column(j, &DVector::from_vec(col));
    }
    (cq, cu)
}

/// Frequency responses of channels (complex amplitudes, `y(t) = Re(Y e^{iωt})`).
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    /// Frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Per channel, per frequency.
    pub values: Vec<Vec<Complex<f64>>>,
    /// Whether modal superposition was used.
    pub modal: bool,
}

impl FrequencyResponse {
    /// Amplitudes `|Y|` of channel `c`.
    pub fn amplitude(&self, c: usize) -> Vec<f64> {
        self.values[c].iter().map(|v| v.norm()).collect()
    }
}

/// Options of [`FrfSolver`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrfOptions {
    /// Solution method.
    pub method: FrfMethod,
    /// Add the gyroscopic matrix `ω G` at each excitation frequency (the drum spins at the
    /// excitation frequency); needs [`LinearizeOptions::gyroscopic`] and forces direct
    /// solves.
    pub spin_gyroscopics: bool,
}

/// Frequency-response solver to the rotating unbalance: structure precomputed once.
#[derive(Debug, Clone)]
pub struct FrfSolver {
    lin: Linearization,
    forcing: UnbalanceForcing,
    cq: DMatrix<f64>,
    cu: DMatrix<f64>,
    modal: Option<ModalData>,
    spin: bool,
}

#[derive(Debug, Clone)]
struct ModalData {
    lambda: Vec<Complex<f64>>,
    /// Per channel per mode: (c·v_k)(w_k·b_c) and (c·v_k)(w_k·b_w).
    pc: DMatrix<Complex<f64>>,
    pw: DMatrix<Complex<f64>>,
}

impl FrfSolver {
    /// Prepares the response of `channels` of `model` linearised as `lin`.
    ///
    /// # Errors
    /// [`Error::Singular`] for a singular mass matrix, [`Error::Eigen`] on eigen failure.
    pub fn new(
        model: &Model,
        lin: &Linearization,
        channels: &[Channel],
        opts: &FrfOptions,
    ) -> Result<Self> {
        let forcing = unbalance_forcing(model, &lin.config);
        let (cq, cu) = output_rows(model, lin, channels, 1e-4);
        let spin = opts.spin_gyroscopics && lin.g.is_some();
        let modal = if opts.method == FrfMethod::Auto && !spin {
            modal_data(lin, &forcing, &cq, &cu)?
        } else {
            None
        };
        Ok(Self {
            lin: lin.clone(),
            forcing,
            cq,
            cu,
            modal,
            spin,
        })
    }

    /// Whether modal superposition is used.
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// Responses at the frequencies `f_hz` (Hz), the drum spinning at `ω = 2π f`.
    ///
    /// # Errors
    /// [`Error::Singular`] when the dynamic stiffness is singular at a frequency.
    pub fn solve(&self, f_hz: &[f64]) -> Result<FrequencyResponse> {
        let nc = self.cq.nrows();
        let mut values = vec![Vec::with_capacity(f_hz.len()); nc];
        let i = Complex::new(0.0, 1.0);
        if let Some(md) = &self.modal {
            for &f in f_hz {
                let w = 2.0 * std::f64::consts::PI * f;
                let s = i * w;
                for (c, vals) in values.iter_mut().enumerate() {
                    let mut y = Complex::new(0.0, 0.0);
                    for (k, l) in md.lambda.iter().enumerate() {
                        y += (md.pc[(c, k)] * (w * w) + md.pw[(c, k)]) / (s - l);
                    }
                    vals.push(y);
                }
            }
        } else {
            let n = self.lin.n();
            let (m, c, k) = (&self.lin.m, &self.lin.c, &self.lin.k);
            for &f in f_hz {
                let w = 2.0 * std::f64::consts::PI * f;
                let mut gy = 0.0;
                if self.spin {
                    gy = w;
                }
                let dynk = DMatrix::from_fn(n, n, |r, q| {
                    let mut cc = c[(r, q)];
                    if let Some(g) = &self.lin.g {
                        cc += gy * g[(r, q)];
                    }
                    Complex::new(k[(r, q)] - w * w * m[(r, q)], w * cc)
                });
                let rhs =
                    &self.forcing.centrifugal * Complex::new(w * w, 0.0) + &self.forcing.weight;
                let x = dynk.lu().solve(&rhs).ok_or(Error::Singular {
                    context: "dynamic stiffness",
                })?;
                for (ch, vals) in values.iter_mut().enumerate() {
                    let mut y = Complex::new(0.0, 0.0);
                    for j in 0..n {
                        y += x[j] * Complex::new(self.cq[(ch, j)], w * self.cu[(ch, j)]);
                    }
                    vals.push(y);
                }
            }
        }
        Ok(FrequencyResponse {
            frequencies_hz: f_hz.to_vec(),
            values,
            modal: self.modal.is_some(),
        })
    }
}

fn modal_data(
    lin: &Linearization,
    forcing: &UnbalanceForcing,
    cq: &DMatrix<f64>,
    cu: &DMatrix<f64>,
) -> Result<Option<ModalData>> {
    let n = lin.n();
    let a = lin.state_matrix(None)?;
    let (lambda, v) = eigen(&a)?;
    let Some(w) = v.clone().lu().try_inverse() else {
        return Ok(None);
    };
    // Check the decomposition: ‖V Λ W − A‖ small, else fall back to direct solves.
    let mut vl = v.clone();
    for (k, l) in lambda.iter().enumerate() {
        let mut col = vl.column_mut(k);
        col *= *l;
    }
    let rec = &vl * &w;
    let err = (0..2 * n)
        .flat_map(|i| (0..2 * n).map(move |j| (i, j)))
        .map(|(i, j)| (rec[(i, j)] - Complex::new(a[(i, j)], 0.0)).norm())
        .fold(0.0f64, f64::max);
    let an = a.iter().fold(0.0f64, |x, y| x.max(y.abs()));
    if err.is_nan() || err > 1e-9 * an {
        return Ok(None);
    }
    let lu = lin.m.clone().lu();
    let to_b = |f: &DVector<Complex<f64>>| -> Result<DVector<Complex<f64>>> {
        let re = lu.solve(&f.map(|z| z.re)).ok_or(Error::Singular {
            context: "mass matrix",
        })?;
        let im = lu.solve(&f.map(|z| z.im)).ok_or(Error::Singular {
            context: "mass matrix",
        })?;
        let mut b = DVector::from_element(2 * n, Complex::new(0.0, 0.0));
        for k in 0..n {
            b[n + k] = Complex::new(re[k], im[k]);
        }
        Ok(b)
    };
    let (bc, bw) = (to_b(&forcing.centrifugal)?, to_b(&forcing.weight)?);
    let (wbc, wbw) = (&w * &bc, &w * &bw);
    let nc = cq.nrows();
    let mut pc = DMatrix::from_element(nc, 2 * n, Complex::new(0.0, 0.0));
    let mut pw = pc.clone();
    for c in 0..nc {
        for k in 0..2 * n {
            let mut cv = Complex::new(0.0, 0.0);
            for j in 0..n {
                cv += v[(j, k)] * cq[(c, j)] + v[(n + j, k)] * cu[(c, j)];
            }
            pc[(c, k)] = cv * wbc[k];
            pw[(c, k)] = cv * wbw[k];
        }
    }
    Ok(Some(ModalData { lambda, pc, pw }))
}
