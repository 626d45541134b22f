//! Nested-dissection orderings (drumvib's own and METIS's): a permutation keeping node blocks, no
//! worse than the natural order on a structured grid, METIS's fill no worse than the own one's on
//! the 2k cabinet, and the same modes as supervariable AMD on the 2k cabinet.

use faer::sparse::{SparseColMat, Triplet};
use fem::eigen::metis::metis_nested_dissection;
use fem::eigen::nested::nested_dissection;
use fem::eigen::{EigenParams, Ordering, ShiftedSymbolic, solve_sparse};

use crate::ordering::{assert_permutation, cabinet};

type Sp = SparseColMat<usize, f64>;

/// `nx × ny` nodes with `d` DOFs each, 9-point (bilinear quad) coupling, diagonally dominant
/// lower triangle, and the identity as mass.
pub(crate) fn grid(nx: usize, ny: usize, d: usize) -> (Sp, Sp) {
    let id = |x: usize, y: usize| y * nx + x;
    let n = nx * ny * d;
    let mut t = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            let a = id(x, y);
            for (dx, dy) in [(0i64, 0i64), (1, 0), (0, 1), (1, 1), (-1, 1)] {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if xx < 0 || xx >= nx as i64 || yy >= ny as i64 {
                    continue;
                }
                let b = id(xx as usize, yy as usize);
                for p in 0..d {
                    for q in 0..d {
                        let (r, c) = (b * d + p, a * d + q);
                        if r > c {
                            t.push(Triplet::new(r, c, -0.01));
                        } else if r == c {
                            t.push(Triplet::new(r, c, 100.0));
                        }
                    }
                }
            }
        }
    }
    let k = Sp::try_new_from_triplets(n, n, &t).unwrap();
    let mt: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 1.0)).collect();
    (k, Sp::try_new_from_triplets(n, n, &mt).unwrap())
}

#[test]
fn nested_dissection_is_a_permutation_of_the_cabinet_dofs() {
    let sys = cabinet("cabinet_2k.msh");
    let n = sys.k().nrows();
    for fwd in [
        nested_dissection(sys.k().symbolic()).unwrap(),
        metis_nested_dissection(sys.k().symbolic()).unwrap(),
    ] {
        assert_permutation(&fwd, n);
        // 6 DOFs per node, kept together and in order
        for blk in fwd.chunks(6) {
            assert_eq!(blk[0] % 6, 0);
            assert!(blk.windows(2).all(|w| w[1] == w[0] + 1));
        }
    }
    for ordering in [Ordering::NestedDissection, Ordering::Metis] {
        let sym = ShiftedSymbolic::new(sys.k(), sys.m(), &ordering).unwrap();
        assert_permutation(sym.perm(), n);
    }
}

#[test]
fn metis_fill_no_worse_than_the_own_nested_dissection_on_the_cabinet() {
    // measured: on the 37k cabinet nnz(L) 53.0 M against 56.1 M; a few per cent of slack here
    // for the small mesh, where both are close
    let sys = cabinet("cabinet_2k.msh");
    let (k, m) = (sys.k(), sys.m());
    let own = ShiftedSymbolic::new(k, m, &Ordering::NestedDissection).unwrap();
    let metis = ShiftedSymbolic::new(k, m, &Ordering::Metis).unwrap();
    let amd = ShiftedSymbolic::new(k, m, &Ordering::SupervariableAmd).unwrap();
    assert!(
        (metis.nnz_l() as f64) <= 1.05 * own.nnz_l() as f64,
        "METIS nnz(L) {} against own {}",
        metis.nnz_l(),
        own.nnz_l()
    );
    assert!(metis.flops() <= 1.05 * own.flops());
    assert!(metis.flops() <= amd.flops(), "METIS flop above AMD's");
}

#[test]
fn metis_orders_are_the_same_when_computed_concurrently() {
    // METIS's random generator is global (GKlib): without the lock around the call, orders
    // computed at the same time on several threads differed from the sequential one
    let sys = cabinet("cabinet_2k.msh");
    let pattern = sys.k().symbolic();
    let reference = metis_nested_dissection(pattern).unwrap();
    let orders: Vec<Vec<usize>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    (0..3)
                        .map(|_| metis_nested_dissection(pattern).unwrap())
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(orders.len(), 12);
    for (i, o) in orders.iter().enumerate() {
        assert!(
            *o == reference,
            "order {i} computed concurrently differs from the sequential one"
        );
    }
}

#[test]
fn metis_orders_empty_tiny_and_disconnected_patterns() {
    let empty =
        faer::sparse::SymbolicSparseColMat::<usize>::new_checked(0, 0, vec![0], None, vec![]);
    assert!(metis_nested_dissection(empty.as_ref()).unwrap().is_empty());
    // graphs of one, two and three nodes (one and several DOFs each)
    for (nx, ny, d) in [(1, 1, 1), (1, 1, 6), (2, 1, 1), (2, 1, 6), (3, 1, 2)] {
        let (k, _) = grid(nx, ny, d);
        let fwd = metis_nested_dissection(k.symbolic()).unwrap();
        assert_permutation(&fwd, nx * ny * d);
    }
    // two disconnected 6×6 grids of 2-DOF nodes: still a permutation keeping node pairs
    let (k, _) = grid(6, 6, 2);
    let n = k.nrows();
    let mut t = Vec::new();
    for j in 0..n {
        for p in k.col_range(j) {
            let i = k.row_idx()[p];
            t.push(Triplet::new(i, j, k.val()[p]));
            t.push(Triplet::new(i + n, j + n, k.val()[p]));
        }
    }
    let two = Sp::try_new_from_triplets(2 * n, 2 * n, &t).unwrap();
    let fwd = metis_nested_dissection(two.symbolic()).unwrap();
    assert_permutation(&fwd, 2 * n);
    for blk in fwd.chunks(2) {
        assert_eq!(blk[0] % 2, 0);
        assert_eq!(blk[1], blk[0] + 1);
    }
}

#[test]
fn grid_fill_no_worse_than_natural_order() {
    for ((nx, ny, d), ordering) in [(40, 40, 1), (30, 20, 6), (12, 12, 6)]
        .into_iter()
        .flat_map(|g| [(g, Ordering::NestedDissection), (g, Ordering::Metis)])
    {
        let (k, m) = grid(nx, ny, d);
        let nat = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Identity).unwrap();
        let nd = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &ordering).unwrap();
        assert_permutation(nd.perm(), k.nrows());
        assert!(
            nd.nnz_l() <= nat.nnz_l(),
            "{nx}×{ny}×{d} {ordering:?}: nnz(L) nested {} > natural {}",
            nd.nnz_l(),
            nat.nnz_l()
        );
        assert!(nd.flops() <= nat.flops());
        // the nested order factorises the (positive definite) matrix
        let f = nd
            .factor(
                k.as_ref(),
                m.as_ref(),
                0.0,
                fem::eigen::FactorKind::Llt,
                1e-13,
                faer::Par::Seq,
            )
            .unwrap();
        assert_eq!(f.inertia().negative, 0);
    }
}

#[test]
fn cabinet_modes_equal_those_with_supervariable_amd() {
    let sys = cabinet("cabinet_2k.msh");
    let w = 2.0 * std::f64::consts::PI * fem::modal::FREE_FREE_SHIFT_HZ;
    let solve = |ordering: Ordering| {
        let p = EigenParams {
            n_modes: 8,
            shift: Some(-w * w),
            ordering,
            ..Default::default()
        };
        solve_sparse(sys.k(), sys.m(), &p).unwrap()
    };
    let a = solve(Ordering::SupervariableAmd);
    for b in [solve(Ordering::NestedDissection), solve(Ordering::Metis)] {
        same_modes(&a, &b);
    }
}

fn same_modes(a: &fem::eigen::EigenSolution, b: &fem::eigen::EigenSolution) {
    assert_eq!(a.n_rigid, 6);
    assert_eq!(a.n_rigid, b.n_rigid);
    assert_eq!(a.eigenvalues.len(), b.eigenvalues.len());
    // rigid-body eigenvalues are ~0: compare on the scale of the first elastic one
    let scale = a.eigenvalues[a.n_rigid];
    for (i, (x, y)) in a.eigenvalues.iter().zip(&b.eigenvalues).enumerate() {
        let tol = 1e-10 * x.abs().max(scale);
        assert!((x - y).abs() <= tol, "mode {i}: AMD {x} vs ND {y}");
    }
}
