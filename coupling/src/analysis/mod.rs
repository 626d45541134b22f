//! The analyses of a machine: static equilibrium, coupled system modes ([`modes`]),
//! frequency response to the rotating unbalance with parameter sweeps ([`frf`]), the
//! spin-up transient and its objectives OB1–OB4 ([`transient`]), each with the cabinet
//! flexible or rigid.

pub mod frf;
pub mod hotspots;
pub mod modes;
pub mod studies;
pub mod transient;

use multibody::{DrumMode, Equilibrium, EquilibriumOptions, static_equilibrium};

use crate::error::{Result, mb};
use crate::system::MachineSystem;

/// Static equilibrium under gravity with the drum parked at angle 0 (the unbalance hanging
/// where the spin-up starts), from the assembled configuration.
///
/// # Errors
/// A singular tangent (an unrestrained tub) or a Newton failure.
pub fn equilibrium(sys: &MachineSystem) -> Result<Equilibrium> {
    static_equilibrium(
        &sys.model,
        &sys.model.initial_config(),
        &EquilibriumOptions {
            drum: DrumMode::Parked { angle: 0.0 },
            ..Default::default()
        },
    )
    .map_err(mb("static equilibrium"))
}
