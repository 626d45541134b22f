//! A synthetic flexible body: the first modes of a cantilever beam (Euler–Bernoulli,
//! Hermite elements, computed here), coupled to a rigid body through a bushing.
use crate::common::*;
use multibody::*;
use nalgebra::{DMatrix, DVector, Vector3};
use std::f64::consts::PI;

/// Cantilever along +Y from the origin, bending in the Y–Z plane (w = uz, θ = rx),
/// `ne` elements, first `nm` modes, interface points at the tip and the middle.
pub fn beam(ne: usize, nm: usize, zeta: f64) -> ModalBody {
    let (len, ei, rho_a) = (1.2, 2.0e4, 8.0);
    let l = len / ne as f64;
    let n = 2 * ne; // base clamped
    let (mut k, mut m) = (DMatrix::<f64>::zeros(n, n), DMatrix::<f64>::zeros(n, n));
    let ke = DMatrix::from_row_slice(
        4,
        4,
        &[
            12.0,
            6.0 * l,
            -12.0,
            6.0 * l,
            6.0 * l,
            4.0 * l * l,
            -6.0 * l,
            2.0 * l * l,
            -12.0,
            -6.0 * l,
            12.0,
            -6.0 * l,
            6.0 * l,
            2.0 * l * l,
            -6.0 * l,
            4.0 * l * l,
        ],
    ) * (ei / l.powi(3));
    let me = DMatrix::from_row_slice(
        4,
        4,
        &[
            156.0,
            22.0 * l,
            54.0,
            -13.0 * l,
            22.0 * l,
            4.0 * l * l,
            13.0 * l,
            -3.0 * l * l,
            54.0,
            13.0 * l,
            156.0,
            -22.0 * l,
            -13.0 * l,
            -3.0 * l * l,
            -22.0 * l,
            4.0 * l * l,
        ],
    ) * (rho_a * l / 420.0);
    for e in 0..ne {
        let dofs: Vec<Option<usize>> = (0..4).map(|a| (2 * e + a).checked_sub(2)).collect();
        for a in 0..4 {
            for b in 0..4 {
                if let (Some(i), Some(j)) = (dofs[a], dofs[b]) {
                    k[(i, j)] += ke[(a, b)];
                    m[(i, j)] += me[(a, b)];
                }
            }
        }
    }
    let chol = m.clone().cholesky().unwrap();
    let linv = chol.l().try_inverse().unwrap();
    let a = &linv * &k * linv.transpose();
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let phi = DMatrix::from_fn(n, nm, |r, c| {
        (linv.transpose() * eig.eigenvectors.column(order[c]))[r]
    });
    let w: Vec<f64> = (0..nm).map(|c| eig.eigenvalues[order[c]].sqrt()).collect();
    let rows_at = |node: usize| {
        let mut r = DMatrix::zeros(6, nm);
        for c in 0..nm {
            r[(2, c)] = phi[(2 * (node - 1), c)];
            r[(3, c)] = phi[(2 * (node - 1) + 1, c)];
        }
        r
    };
    ModalBody {
        mass: DMatrix::identity(nm, nm),
        stiffness: DMatrix::from_diagonal(&DVector::from_iterator(nm, w.iter().map(|x| x * x))),
        damping: DMatrix::from_diagonal(&DVector::from_iterator(
            nm,
            w.iter().map(|x| 2.0 * zeta * x),
        )),
        positions: vec![
            Vector3::new(0.0, len, 0.0),
            Vector3::new(0.0, 0.5 * len * (ne / 2 * 2) as f64 / ne as f64, 0.0),
        ],
        rows: vec![rows_at(ne), rows_at(ne / 2)],
    }
}

#[test]
fn beam_modes_are_reproduced() {
    let fb = beam(20, 4, 0.01);
    // first cantilever frequency (β₁L = 1.8751)
    let w1 = 1.875104f64.powi(2) * (2.0e4 / 8.0f64).sqrt() / 1.2f64.powi(2);
    assert!(rel(fb.stiffness[(0, 0)].sqrt(), w1) < 1e-4);
    let mut model = Model::new();
    model.insert_flexible(&fb).unwrap();
    let lin = linearize(
        &model,
        &model.initial_config(),
        &LinearizeOptions::default(),
    );
    let modes = lin.modes().unwrap();
    for (md, k) in modes.iter().zip(0..4) {
        let w = fb.stiffness[(k, k)].sqrt();
        assert!(rel(md.frequency_hz, w / (2.0 * PI)) < 1e-10);
        assert!((md.damping_ratio - 0.01).abs() < 1e-10);
    }
}

#[test]
fn bushing_coupled_rigid_body_matches_assembled_reference() {
    let nm = 3;
    let fb = beam(16, nm, 0.0);
    let mut model = Model::new();
    model.gravity = Vector3::zeros();
    let (mb, jb) = (1.5, Vector3::new(0.02, 0.03, 0.04));
    let body = model
        .insert_body(
            RigidBodyBuilder::new(mb)
                .principal_inertia(jb)
                .position(fb.positions[0])
                .build(),
        )
        .unwrap();
    let fh = model.insert_flexible(&fb).unwrap();
    let tip = model.insert_marker(Marker::flexible(fh, 0)).unwrap();
    let bm = model
        .insert_marker(Marker::body(body, Vector3::zeros()))
        .unwrap();
    let kb = diag6([4e3, 5e3, 6e3, 30.0, 40.0, 50.0]);
    model
        .insert_element(Bushing::new(tip, bm).stiffness(kb))
        .unwrap();
    let lin = linearize(
        &model,
        &model.initial_config(),
        &LinearizeOptions::default(),
    );
    // reference: [M_b 0; 0 I], K = [K_b, −K_b Φ; −Φᵀ K_b, K_q + Φᵀ K_b Φ]
    let n = 6 + nm;
    let phi = &fb.rows[0];
    let kbd = DMatrix::from_fn(6, 6, |r, c| kb[(r, c)]);
    let mut k = DMatrix::zeros(n, n);
    k.view_mut((0, 0), (6, 6)).copy_from(&kbd);
    let kp = -(&kbd * phi);
    k.view_mut((0, 6), (6, nm)).copy_from(&kp);
    k.view_mut((6, 0), (nm, 6)).copy_from(&kp.transpose());
    let kq = &fb.stiffness + phi.transpose() * &kbd * phi;
    k.view_mut((6, 6), (nm, nm)).copy_from(&kq);
    let mut m = DMatrix::zeros(n, n);
    for (i, v) in [mb, mb, mb, jb.x, jb.y, jb.z].iter().enumerate() {
        m[(i, i)] = *v;
    }
    m.view_mut((6, 6), (nm, nm)).fill_with_identity();
    let dk = (&lin.k - &k).abs();
    assert!(dk.max() < 1e-9 * k.abs().max(), "{dk:.3e}");
    assert!((&lin.m - &m).abs().max() < 1e-12);
    // frequencies of the reference by a symmetric eigen-solve
    let minv_sqrt = DMatrix::from_fn(
        n,
        n,
        |r, c| if r == c { 1.0 / m[(r, r)].sqrt() } else { 0.0 },
    );
    let mut wref: Vec<f64> = (&minv_sqrt * &k * &minv_sqrt)
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|l| l.sqrt() / (2.0 * PI))
        .collect();
    wref.sort_by(f64::total_cmp);
    let modes = lin.modes().unwrap();
    assert_eq!(modes.len(), n);
    for (md, f) in modes.iter().zip(&wref) {
        assert!(
            rel(md.frequency_hz, *f) < 1e-8,
            "{} vs {f}",
            md.frequency_hz
        );
    }
}

/// A modal channel reads the modal coordinate itself: free vibration of one mode from an
/// initial modal displacement follows `q₀ e^{−ζωt} (cos ω_d t + ζω/ω_d sin ω_d t)`.
#[test]
fn modal_channel_is_the_modal_coordinate() {
    let fb = beam(20, 2, 0.02);
    let mut model = Model::new();
    let h = model.insert_flexible(&fb).unwrap();
    let mut cfg = model.initial_config();
    cfg.q[0] = 1e-3;
    let st = State::at_rest(cfg, 0.0, model.n_dofs());
    let w = fb.stiffness[(0, 0)].sqrt();
    let period = 2.0 * PI / w;
    let grid: Vec<f64> = (0..=200).map(|i| i as f64 * period / 50.0).collect();
    let ch = [
        Channel::Modal { body: h, mode: 0 },
        Channel::Modal { body: h, mode: 1 },
        Channel::Modal { body: h, mode: 7 },
    ];
    let sim = simulate(
        &model,
        &st,
        &grid,
        &ch,
        &GeneralizedAlpha {
            step: StepControl::Fixed(period / 400.0),
            rho_inf: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    let z = 0.02;
    let wd = w * (1.0f64 - z * z).sqrt();
    for (t, v) in grid.iter().zip(&sim.values[0]) {
        let exact = 1e-3 * (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin());
        assert!((v - exact).abs() < 2e-6, "t {t}: {v} vs {exact}");
    }
    assert!(sim.values[1].iter().all(|v| v.abs() < 1e-12));
    assert!(
        sim.values[2].iter().all(|v| v.is_nan()),
        "a mode the body lacks reads NaN"
    );
}

/// The loads the force elements put on the interface points balance the modal stiffness at
/// a static equilibrium: `Σ_i Φ_iᵀ F_i = K_q q` (a mass hung from the beam by a spring and
/// a bushing, under gravity); and the loads carry the weight.
#[test]
fn interface_loads_balance_the_modal_equations_at_rest() {
    let nm = 4;
    let fb = beam(16, nm, 0.0);
    let mut model = Model::new();
    // the beam bends in the Y–Z plane: weight along −Z
    model.gravity = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY);
    let body = model
        .insert_body(
            RigidBodyBuilder::new(2.0)
                .principal_inertia(Vector3::new(0.02, 0.03, 0.04))
                .position(fb.positions[0] + Vector3::new(0.0, -0.2, 0.0))
                .build(),
        )
        .unwrap();
    let fh = model.insert_flexible(&fb).unwrap();
    let tip = model.insert_marker(Marker::flexible(fh, 0)).unwrap();
    let mid = model.insert_marker(Marker::flexible(fh, 1)).unwrap();
    let top = model
        .insert_marker(Marker::body(body, Vector3::new(0.0, 0.2, 0.0)))
        .unwrap();
    let side = model
        .insert_marker(Marker::body(body, Vector3::new(0.0, 0.0, 0.0)))
        .unwrap();
    model
        .insert_element(Spring::new(tip, top, 5e3).free_length(0.0))
        .unwrap();
    model
        .insert_element(Bushing::new(mid, side).stiffness(diag6([1e3, 2e3, 3e3, 5.0, 6.0, 7.0])))
        .unwrap();
    let eq = static_equilibrium(
        &model,
        &model.initial_config(),
        &EquilibriumOptions::default(),
    )
    .unwrap();
    let q = &eq.state.config.q;
    assert!(q.iter().any(|v| v.abs() > 1e-6), "the beam deflects");
    let loads = model.interface_loads(&eq.state.config, &vec![0.0; model.n_dofs()], fh);
    let mut genf = DVector::zeros(nm);
    for (i, l) in loads.iter().enumerate() {
        genf += fb.rows[i].transpose() * DVector::from_row_slice(l);
    }
    let kq = &fb.stiffness * DVector::from_row_slice(q);
    assert!((&genf - &kq).norm() < 1e-8 * kq.norm(), "{genf} vs {kq}");
    let fz: f64 = loads.iter().map(|l| l[2]).sum();
    assert!(
        (fz + 2.0 * STANDARD_GRAVITY).abs() < 1e-8,
        "weight carried: {fz}"
    );
}
