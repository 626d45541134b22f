//! # multibody — rigid bodies, a driven drum, force elements, generalised-α and FRF
//!
//! The ADAMS half of drumvib: a washing-machine tub hung on springs and dampers, a drum
//! spun along a speed profile inside it with unbalance masses, gravity along −Y, and
//! optionally flexible bodies (the cabinet) seen through their modal matrices.
//! Conventions (`shared/DESIGN.md`): SI units, X = drum axis, Y up, Z lateral; DOFs per
//! rigid body ux, uy, uz (global axes), rx, ry, rz (body axes).
//!
//! 1. Build a [`Model`]: [`RigidBodyBuilder`] → [`Model::insert_body`], [`Marker`]s,
//!    force elements ([`Spring`], [`Damper`], [`FrictionDamper`], [`Bushing`]), a
//!    [`Drum`] with [`Unbalance`]s and a [`SpeedProfile`], [`FlexibleBody`]s.
//! 2. [`static_equilibrium`] under gravity: sag and preloads.
//! 3. [`linearize`] about it: `M`, `C`, `K`; [`Linearization::modes`] (complex modes);
//!    [`FrfSolver`] for the response of any [`Channel`] to the rotating unbalance.
//! 4. [`simulate`] with implicit generalised-α for transients such as a spin-up.
//!
//! A tub of 30 kg on two inclined springs (7.5 N/mm) and two vertical dampers, its
//! equilibrium, then its modes:
//!
//! ```
//! use multibody::*;
//! use nalgebra::Vector3;
//!
//! let mut model = Model::new();
//! let tub = model.insert_body(
//!     RigidBodyBuilder::new(30.0).principal_inertia(Vector3::new(0.8, 0.9, 0.7)).build(),
//! )?;
//! for s in [-1.0, 1.0] {
//!     let top = model.insert_marker(Marker::ground(Vector3::new(0.0, 0.45, 0.3 * s)))?;
//!     let hook = model.insert_marker(Marker::body(tub, Vector3::new(0.0, 0.15, 0.2 * s)))?;
//!     model.insert_element(Spring::new(top, hook, 7500.0).free_length(0.3))?;
//!     let foot = model.insert_marker(Marker::ground(Vector3::new(0.1, -0.45, 0.2 * s)))?;
//!     let low = model.insert_marker(Marker::body(tub, Vector3::new(0.1, -0.15, 0.2 * s)))?;
//!     model.insert_element(Damper::new(foot, low, 150.0))?;
//!     // a soft bushing keeps the axial and yaw motion finite
//!     let f = model.insert_marker(Marker::ground(Vector3::new(-0.2, 0.0, 0.2 * s)))?;
//!     let b = model.insert_marker(Marker::body(tub, Vector3::new(-0.2, 0.0, 0.2 * s)))?;
//!     model.insert_element(Bushing::new(f, b).stiffness(diag6([2e3, 0.0, 0.0, 0.0, 0.0, 0.0])))?;
//! }
//! let eq = static_equilibrium(&model, &model.initial_config(), &EquilibriumOptions::default())?;
//! assert!(eq.sag[0].y < 0.0); // the tub hangs lower than built
//! let lin = linearize(&model, &eq.state.config, &LinearizeOptions::default());
//! let modes = lin.modes()?;
//! assert_eq!(modes.len(), 6);
//! assert!(modes.iter().all(|m| m.frequency_hz > 0.1 && m.frequency_hz < 20.0));
//! # Ok::<(), multibody::Error>(())
//! ```
#![deny(missing_docs)]

mod dynamics;
mod element;
mod error;
mod flex;
mod integrate;
mod linear;
mod model;
mod profile;
mod reference;
mod statics;

pub use dynamics::{Channel, Dof, DrumMode, Quantity, State};
pub use element::{
    Bushing, Damper, ElementOutput, ForceElement, FrictionDamper, LineLaw, Spring, SpringLength,
};
pub use error::{Error, Result};
pub use flex::{FlexibleBody, ModalBody};
pub use integrate::{
    GeneralizedAlpha, IntegrationStats, Simulation, StepControl, initial_acceleration, simulate,
};
pub use linear::{
    FrequencyResponse, FrfMethod, FrfOptions, FrfSolver, Linearization, LinearizeOptions, Mode,
    UnbalanceForcing, linearize, output_rows, unbalance_forcing,
};
pub use model::{
    BodyHandle, Config, Drum, DrumBuilder, DrumHandle, ElementHandle, FlexHandle, Marker,
    MarkerHandle, Model, Parent, RigidBody, RigidBodyBuilder, STANDARD_GRAVITY, Unbalance, diag6,
};
pub use profile::{Interpolation, RPM, SpeedProfile};
pub use reference::{
    PlanarModel, PlanarParams, planar_damper_elongations, planar_lagrange_model,
    unbalance_sdof_amplitude, unbalance_sdof_peak,
};
pub use statics::{Equilibrium, EquilibriumOptions, static_equilibrium};

pub use faer;
pub use nalgebra;
