//! Coupled system modes: complex eigenvalues of the linearised rigid–flexible system about
//! its static equilibrium (drum not spinning, unbalance averaged round its circle), each with
//! its natural frequency, damping ratio and dominant motion.

use multibody::{DrumMode, Equilibrium, LinearizeOptions, linearize};

use crate::error::{Result, mb};
use crate::system::MachineSystem;

/// A mode of the coupled system.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SystemMode {
    /// Undamped natural frequency `|λ|/2π` (Hz).
    pub frequency_hz: f64,
    /// Damped frequency `Im λ/2π` (Hz).
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re λ/|λ|`.
    pub damping_ratio: f64,
    /// The DOF with the largest share of the mode's kinetic energy
    /// (`tub ux` … `tub rz`, or `cabinet mode k`).
    pub dominant: String,
    /// Share of the kinetic energy in the tub's six DOFs (0–1).
    pub tub_share: f64,
}

const TUB_DOFS: [&str; 6] = [
    "tub X (axial)",
    "tub Y (vertical)",
    "tub Z (lateral)",
    "tub rx (roll about the drum axis)",
    "tub ry (yaw about Y)",
    "tub rz (pitch about Z)",
];

/// Modes of `sys` about `eq` up to `max_frequency_hz`, ascending.
///
/// The energy share of DOF `i` is `M_ii |φ_i|²` normalised over the DOFs (the diagonal of
/// the linearised mass matrix; exact for the modal cabinet coordinates, a good measure for
/// the tub whose inertia is nearly diagonal in its axes).
///
/// # Errors
/// An eigen-decomposition failure of the state matrix.
pub fn system_modes(
    sys: &MachineSystem,
    eq: &Equilibrium,
    max_frequency_hz: f64,
) -> Result<Vec<SystemMode>> {
    let lin = linearize(
        &sys.model,
        &eq.state.config,
        &LinearizeOptions {
            drum: DrumMode::Averaged { speed: 0.0 },
            ..Default::default()
        },
    );
    let modes = lin.modes().map_err(mb("system modes"))?;
    let mut out: Vec<SystemMode> = modes
        .iter()
        .filter(|m| m.frequency_hz <= max_frequency_hz)
        .map(|m| {
            let e: Vec<f64> = (0..m.shape.len())
                .map(|i| lin.m[(i, i)].abs() * m.shape[i].norm_sqr())
                .collect();
            let total: f64 = e.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            let (imax, _) = e
                .iter()
                .enumerate()
                .fold((0, -1.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
            let dominant = if imax < 6 {
                TUB_DOFS[imax].to_string()
            } else {
                format!("cabinet mode {}", imax - 6 + 1)
            };
            SystemMode {
                frequency_hz: m.frequency_hz,
                damped_frequency_hz: m.damped_frequency_hz,
                damping_ratio: m.damping_ratio,
                dominant,
                tub_share: e[..6.min(e.len())].iter().sum::<f64>() / total,
            }
        })
        .collect();
    out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(out)
}
