//! External flexible bodies (e.g. a Craig–Bampton-reduced cabinet) seen through their
//! modal matrices and interface rows.
//!
//! The flexible body's frame is fixed to ground: its interface markers move by
//! `u = Φ q` about their undeformed positions, with `Φ` the 6 × n rows of the marker
//! (ux, uy, uz, rx, ry, rz in global axes). Its equations are
//! `M_q q̈ + C_q q̇ + K_q q = Σ Φᵀ [F; T]` over the forces and moments `F`, `T` that the
//! force elements apply at the interface markers.
//!
//! A **floating frame** (a flexible body that also moves as a whole, ADAMS-style) would
//! add the six rigid coordinates of the frame, the inertia invariants of the body
//! (mass, first and second moments and their modal derivatives) and the resulting
//! coupling terms between frame motion and modal coordinates (centrifugal stiffening,
//! Coriolis and modal-gyroscopic terms, Shabana's floating-frame formulation). It is not
//! needed for a cabinet standing on the floor and is not implemented.

use nalgebra::{DMatrix, Vector3};

/// A linear flexible body described by modal matrices and interface rows.
///
/// `coupling` implements it for the reduced cabinet; [`ModalBody`] is a plain-data
/// implementation. All matrices are in SI (kg, N/m, N·s/m per unit modal coordinate).
pub trait FlexibleBody: std::fmt::Debug + Send + Sync {
    /// Number of modal coordinates `n`.
    fn n_modes(&self) -> usize;
    /// Modal mass matrix (n × n, symmetric positive definite).
    fn modal_mass(&self) -> DMatrix<f64>;
    /// Modal stiffness matrix (n × n).
    fn modal_stiffness(&self) -> DMatrix<f64>;
    /// Modal damping matrix (n × n).
    fn modal_damping(&self) -> DMatrix<f64>;
    /// Number of interface points.
    fn n_interfaces(&self) -> usize;
    /// Undeformed position of interface point `i` in global axes (m).
    fn interface_position(&self, i: usize) -> Vector3<f64>;
    /// The 6 × n rows mapping modal coordinates to the motion of interface point `i`
    /// (ux, uy, uz in m, rx, ry, rz in rad, global axes).
    fn interface_modes(&self, i: usize) -> DMatrix<f64>;
}

/// Plain-data flexible body: modal matrices, interface positions and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalBody {
    /// Modal mass (n × n).
    pub mass: DMatrix<f64>,
    /// Modal stiffness (n × n).
    pub stiffness: DMatrix<f64>,
    /// Modal damping (n × n).
    pub damping: DMatrix<f64>,
    /// Undeformed interface positions (m, global axes).
    pub positions: Vec<Vector3<f64>>,
    /// Interface rows, 6 × n each.
    pub rows: Vec<DMatrix<f64>>,
}

impl FlexibleBody for ModalBody {
    fn n_modes(&self) -> usize {
        self.mass.nrows()
    }
    fn modal_mass(&self) -> DMatrix<f64> {
        self.mass.clone()
    }
    fn modal_stiffness(&self) -> DMatrix<f64> {
        self.stiffness.clone()
    }
    fn modal_damping(&self) -> DMatrix<f64> {
        self.damping.clone()
    }
    fn n_interfaces(&self) -> usize {
        self.positions.len()
    }
    fn interface_position(&self, i: usize) -> Vector3<f64> {
        self.positions[i]
    }
    fn interface_modes(&self, i: usize) -> DMatrix<f64> {
        self.rows[i].clone()
    }
}

/// A flexible body as stored in a model: its matrices copied once.
#[derive(Debug, Clone)]
pub(crate) struct FlexEntry {
    pub m: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub positions: Vec<Vector3<f64>>,
    pub rows: Vec<DMatrix<f64>>,
    /// First modal coordinate in the global DOF vector.
    pub offset: usize,
    /// Whether M, C and K are all diagonal (the usual modal case): O(n) evaluation.
    pub diagonal: bool,
}
