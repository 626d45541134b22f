//! Frequency response to the rotating unbalance (ADAMS/Vibration's job, the reference
//! study's Figs. 5 and 6): the tub barycentre's Y and Z displacement and every spring and
//! damper force, over a log-spaced band, for the nominal design and each sweep case.
//!
//! The drum spins at the excitation frequency, so the forcing is the centrifugal force
//! `m e ω²` rotating in the drum plane with its moment, plus the weight moment `m g e`
//! (`multibody::unbalance_forcing`). With `spin_gyroscopics` the drum's gyroscopic matrix
//! `ω G` is added at each frequency (direct solves); otherwise the linearisation is at zero
//! spin (modal superposition).

use rayon::prelude::*;

use multibody::{DrumMode, FrfOptions, FrfSolver, LinearizeOptions, SpeedProfile, linearize};

use super::equilibrium;
use super::modes::{SystemMode, system_modes};
use crate::error::{Result, mb};
use crate::machine::{FrfAnalysis, Machine, SweepParameter};
use crate::system::{CabinetModel, Channels, Design, build};

/// Which case of a sweep a response belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// `None` for the nominal design.
    pub parameter: Option<SweepParameter>,
    /// The swept value (SI), `None` for the nominal design.
    pub value: Option<f64>,
}

impl Case {
    /// The nominal design.
    pub const NOMINAL: Case = Case {
        parameter: None,
        value: None,
    };

    /// The design overrides of this case.
    pub fn design(&self) -> Design {
        match (self.parameter, self.value) {
            (Some(SweepParameter::SpringStiffness), Some(v)) => Design {
                spring_stiffness: Some(v),
                ..Default::default()
            },
            (Some(SweepParameter::DamperDamping), Some(v)) => Design {
                damper_damping: Some(v),
                ..Default::default()
            },
            _ => Design::default(),
        }
    }

    /// `"nominal"`, `"spring.stiffness"` or `"damper.damping"`.
    pub fn parameter_name(&self) -> &'static str {
        match self.parameter {
            None => "nominal",
            Some(p) => parameter_name(p),
        }
    }

    /// A label for legends: `nominal`, `k = 7.5 N/mm`, `c = 0.15 N/(mm/s)`.
    pub fn label(&self) -> String {
        match (self.parameter, self.value) {
            (Some(SweepParameter::SpringStiffness), Some(v)) => format!("k = {} N/mm", g(v / 1e3)),
            (Some(SweepParameter::DamperDamping), Some(v)) => {
                format!("c = {} N/(mm/s)", g(v / 1e3))
            }
            _ => "nominal".into(),
        }
    }
}

/// `"spring.stiffness"` or `"damper.damping"`.
pub fn parameter_name(p: SweepParameter) -> &'static str {
    match p {
        SweepParameter::SpringStiffness => "spring.stiffness",
        SweepParameter::DamperDamping => "damper.damping",
    }
}

/// A number without trailing noise (`7.5`, `0.15`, `10`).
pub fn g(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The response of one case.
#[derive(Debug, Clone)]
pub struct CaseResponse {
    /// The case.
    pub case: Case,
    /// Amplitudes per channel per frequency (m, N).
    pub amplitude: Vec<Vec<f64>>,
    /// Phases per channel per frequency (rad, of `Re(Y e^{iωt})` relative to the
    /// unbalance at phase 0).
    pub phase: Vec<Vec<f64>>,
    /// System modes of this case (natural frequency, damping) up to the band's top × 1.5.
    pub modes: Vec<SystemMode>,
}

/// The peak of one channel in one case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Peak {
    /// Channel name.
    pub channel: String,
    /// `"nominal"`, `"spring.stiffness"`, `"damper.damping"`.
    pub parameter: String,
    /// Swept value (SI), `None` for the nominal design.
    pub value: Option<f64>,
    /// Frequency of the largest amplitude in the band (Hz; parabolic refinement in log f).
    pub peak_frequency_hz: f64,
    /// The largest amplitude (m or N).
    pub peak_amplitude: f64,
    /// Whether the maximum is at the band's edge (a response still rising, e.g. a damper
    /// force `c ω x`), so not a resonance.
    pub at_band_edge: bool,
    /// Natural frequency of the system mode nearest the peak (Hz): the resonance, which
    /// damping does not move (the amplitude peak of an unbalance response moves up with
    /// damping as `1/√(1 − 2ζ²)`).
    pub resonance_hz: Option<f64>,
}

/// All cases of the frequency response.
#[derive(Debug, Clone)]
pub struct FrfResult {
    /// Frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Channel names and units.
    pub channels: Vec<(String, &'static str)>,
    /// Index ranges of the spring and damper channels.
    pub springs: std::ops::Range<usize>,
    /// Damper channels.
    pub dampers: std::ops::Range<usize>,
    /// Nominal first, then the sweep cases in file order.
    pub cases: Vec<CaseResponse>,
}

impl FrfResult {
    /// The peaks of every channel in every case.
    pub fn peaks(&self) -> Vec<Peak> {
        let mut out = vec![];
        for c in &self.cases {
            for (k, (name, _)) in self.channels.iter().enumerate() {
                let (f, a, edge) = peak(&self.frequencies_hz, &c.amplitude[k]);
                let resonance_hz = (!edge)
                    .then(|| {
                        c.modes
                            .iter()
                            .filter(|m| m.damping_ratio < 1.0)
                            .min_by(|x, y| {
                                (x.frequency_hz / f)
                                    .ln()
                                    .abs()
                                    .total_cmp(&(y.frequency_hz / f).ln().abs())
                            })
                            .map(|m| m.frequency_hz)
                    })
                    .flatten();
                out.push(Peak {
                    channel: name.clone(),
                    parameter: c.case.parameter_name().into(),
                    value: c.case.value,
                    peak_frequency_hz: f,
                    peak_amplitude: a,
                    at_band_edge: edge,
                    resonance_hz,
                });
            }
        }
        out
    }

    /// The channel index of `name`.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|(n, _)| n == name)
    }
}

/// Log-spaced frequencies over `band` (Hz), `n ≥ 2` points, ends included.
pub fn log_frequencies(band: (f64, f64), n: usize) -> Vec<f64> {
    let (a, b) = (band.0.ln(), band.1.ln());
    (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Largest value of `y` over `f`: (frequency, amplitude, at an edge), with the frequency
/// refined by a parabola through the three points about the maximum in (ln f, y).
pub fn peak(f: &[f64], y: &[f64]) -> (f64, f64, bool) {
    let (i, _) =
        y.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
        );
    if i == 0 || i + 1 >= y.len() {
        return (f[i], y[i], true);
    }
    let (x0, x1, x2) = (f[i - 1].ln(), f[i].ln(), f[i + 1].ln());
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    // vertex of the parabola through three points
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    if a < 0.0 {
        let xv = (-b / (2.0 * a)).clamp(x0, x2);
        let c = y1 - a * x1 * x1 - b * x1;
        (xv.exp(), (a * xv * xv + b * xv + c).max(y1), false)
    } else {
        (f[i], y1, false)
    }
}

/// The cases of an analysis: nominal first, then every sweep value.
pub fn cases(a: &FrfAnalysis) -> Vec<Case> {
    let mut c = vec![Case::NOMINAL];
    for s in &a.sweeps {
        for &v in &s.values {
            c.push(Case {
                parameter: Some(s.parameter),
                value: Some(v),
            });
        }
    }
    c
}

/// The response of one case (its own equilibrium: the sag changes with the stiffness).
///
/// # Errors
/// Model, equilibrium, linearisation and solve failures.
pub fn case_response(
    machine: &Machine,
    cabinet: CabinetModel<'_>,
    a: &FrfAnalysis,
    case: Case,
    frequencies: &[f64],
) -> Result<(CaseResponse, Channels)> {
    // The profile does not enter the linearisation; any constant speed will do.
    let sys = build(
        machine,
        cabinet,
        SpeedProfile::constant_rpm(0.0),
        &case.design(),
    )?;
    let eq = equilibrium(&sys)?;
    let channels = sys.channels();
    let lin = linearize(
        &sys.model,
        &eq.state.config,
        &LinearizeOptions {
            drum: DrumMode::Averaged { speed: 0.0 },
            gyroscopic: a.spin_gyroscopics,
            ..Default::default()
        },
    );
    let solver = FrfSolver::new(
        &sys.model,
        &lin,
        &channels.channels,
        &FrfOptions {
            spin_gyroscopics: a.spin_gyroscopics,
            ..Default::default()
        },
    )
    .map_err(mb("frequency response"))?;
    let r = solver
        .solve(frequencies)
        .map_err(mb("frequency response"))?;
    let modes = system_modes(&sys, &eq, 1.5 * a.band_hz.1)?;
    Ok((
        CaseResponse {
            case,
            amplitude: (0..channels.channels.len())
                .map(|c| r.amplitude(c))
                .collect(),
            phase: r
                .values
                .iter()
                .map(|v| v.iter().map(|z| z.arg()).collect())
                .collect(),
            modes,
        },
        channels,
    ))
}

/// Every case of `a`, in parallel.
///
/// # Errors
/// The first failing case's error.
pub fn run(machine: &Machine, cabinet: CabinetModel<'_>, a: &FrfAnalysis) -> Result<FrfResult> {
    let f = log_frequencies(a.band_hz, a.points);
    let cs = cases(a);
    let results: Vec<(CaseResponse, Channels)> = cs
        .par_iter()
        .map(|&c| case_response(machine, cabinet, a, c, &f))
        .collect::<Result<_>>()?;
    let ch = results[0].1.clone();
    Ok(FrfResult {
        frequencies_hz: f,
        channels: ch
            .names
            .iter()
            .cloned()
            .zip(ch.units.iter().copied())
            .collect(),
        springs: ch.springs,
        dampers: ch.dampers,
        cases: results.into_iter().map(|(r, _)| r).collect(),
    })
}
