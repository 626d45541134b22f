//! Fill-reducing orderings of the node graph: the linear-time supervariable detection and node
//! graph against brute-force definitions on seeded random patterns, the nested-dissection
//! order on the cabinets (a permutation keeping node blocks), its fill on a structured grid
//! against George's nested-dissection bound, natural order and AMD, and the modes of the 2k
//! cabinet against faer's AMD on the DOF graph.

use std::collections::BTreeSet;
use std::path::Path;

use faer::sparse::{Pair, SymbolicSparseColMat};
use fem::eigen::nested::nested_dissection;
use fem::eigen::ordering::{consecutive_supervariables, node_graph, union_pattern};
use fem::eigen::{EigenParams, Ordering, ShiftedSymbolic, solve_sparse};
use fem::element::{MassKind, Material, ShellSection};
use fem::io::msh::parse_msh;
use fem::model::ShellModelBuilder;

use crate::nested::grid;
use proptest::prelude::*;

/// A bundled cabinet mesh with the reference steel at 0.7 mm, free, assembled.
pub(crate) fn cabinet(name: &str) -> fem::modal::System {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../meshes/{name}"));
    let bytes = std::fs::read(&path).unwrap();
    let (mesh, _) = parse_msh(&bytes, name).unwrap();
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .unwrap();
    fem::modal::assemble_system(&model, &[], MassKind::Consistent).unwrap()
}

pub(crate) fn assert_permutation(fwd: &[usize], n: usize) {
    assert_eq!(fwd.len(), n);
    let mut seen = vec![false; n];
    for &f in fwd {
        assert!(f < n && !seen[f], "entry {f} repeated or out of range");
        seen[f] = true;
    }
}

/// Symmetric pattern of `nodes` nodes with `dofs[v]` DOFs each: dense blocks between the node
/// pairs in `edges` and on the diagonal, plus a few single DOF–DOF couplings `extra` that break
/// indistinguishability. Lower triangle.
fn block_pattern(
    dofs: &[usize],
    edges: &[(usize, usize)],
    extra: &[(usize, usize)],
) -> SymbolicSparseColMat<usize> {
    let mut first = vec![0usize];
    for &d in dofs {
        first.push(first.last().unwrap() + d);
    }
    let n = *first.last().unwrap();
    let mut pairs = Vec::new();
    let mut couple = |a: usize, b: usize| {
        for p in first[a]..first[a + 1] {
            for q in first[b]..first[b + 1] {
                pairs.push(Pair::new(p.max(q), p.min(q)));
            }
        }
    };
    for v in 0..dofs.len() {
        couple(v, v);
    }
    for &(a, b) in edges {
        couple(a, b);
    }
    for &(p, q) in extra {
        let (p, q) = (p % n, q % n);
        pairs.push(Pair::new(p.max(q), p.min(q)));
    }
    SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
        .unwrap()
        .0
}

/// Closed neighbourhoods of every column of a symmetric pattern (lower triangle), by sets.
fn closed_sets(s: &SymbolicSparseColMat<usize>) -> Vec<BTreeSet<usize>> {
    let n = s.ncols();
    let mut adj: Vec<BTreeSet<usize>> = (0..n).map(|j| BTreeSet::from([j])).collect();
    for j in 0..n {
        for &i in &s.row_idx()[s.col_range(j)] {
            adj[i].insert(j);
            adj[j].insert(i);
        }
    }
    adj
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

    /// Supervariables are the maximal runs of consecutive columns with equal closed
    /// neighbourhoods, and the node graph is the quotient graph (sorted, symmetric, loop-free).
    #[test]
    fn supervariables_and_node_graph_match_their_definitions(
        dofs in proptest::collection::vec(1usize..4, 2..25),
        raw_edges in proptest::collection::vec((0usize..100, 0usize..100), 0..60),
        extra in proptest::collection::vec((0usize..400, 0usize..400), 0..4),
    ) {
        let nodes = dofs.len();
        let edges: Vec<_> = raw_edges.iter().map(|&(a, b)| (a % nodes, b % nodes)).collect();
        let s = block_pattern(&dofs, &edges, &extra);
        let n = s.ncols();
        let closed = closed_sets(&s);
        let (start, super_of) = consecutive_supervariables(s.as_ref());
        prop_assert_eq!(start[0], 0);
        prop_assert_eq!(*start.last().unwrap(), n);
        for j in 0..n {
            prop_assert!(start[super_of[j]] <= j && j < start[super_of[j] + 1]);
            if j > 0 {
                let same = closed[j - 1] == closed[j];
                prop_assert_eq!(same, super_of[j] == super_of[j - 1], "columns {} and {}", j - 1, j);
            }
        }
        let (ptr, adj) = node_graph(s.as_ref(), &start, &super_of);
        let ns = start.len() - 1;
        prop_assert_eq!(ptr.len(), ns + 1);
        for a in 0..ns {
            let mut want = BTreeSet::new();
            for cj in &closed[start[a]..start[a + 1]] {
                for &i in cj {
                    if super_of[i] != a {
                        want.insert(super_of[i]);
                    }
                }
            }
            let got = &adj[ptr[a]..ptr[a + 1]];
            prop_assert!(got.windows(2).all(|w| w[0] < w[1]), "list of {} not sorted", a);
            prop_assert_eq!(got.iter().copied().collect::<BTreeSet<_>>(), want);
        }
    }

    /// The merged union equals faer's sorted union of all entries, also for unsorted input.
    #[test]
    fn union_pattern_is_the_sorted_union(
        a in proptest::collection::vec((0usize..30, 0usize..30), 0..120),
        b in proptest::collection::vec((0usize..30, 0usize..30), 0..120),
    ) {
        let n = 30;
        let lower = |v: &[(usize, usize)]| {
            v.iter().map(|&(i, j)| Pair::new(i.max(j), i.min(j))).collect::<Vec<_>>()
        };
        let (pa, pb) = (lower(&a), lower(&b));
        let sa = SymbolicSparseColMat::try_new_from_indices(n, n, &pa).unwrap().0;
        let sb = SymbolicSparseColMat::try_new_from_indices(n, n, &pb).unwrap().0;
        let all: Vec<_> = pa.iter().chain(&pb).copied().collect();
        let want = SymbolicSparseColMat::try_new_from_indices(n, n, &all).unwrap().0;
        let got = union_pattern(sa.as_ref(), sb.as_ref());
        prop_assert_eq!(got.col_ptr(), want.col_ptr());
        prop_assert_eq!(got.row_idx(), want.row_idx());
        // the same columns with their rows reversed (unsorted) give the same union
        let mut rev = sa.row_idx().to_vec();
        for j in 0..n {
            rev[sa.col_range(j)].reverse();
        }
        let ua = SymbolicSparseColMat::new_unsorted_checked(n, n, sa.col_ptr().to_vec(), None, rev);
        let got = union_pattern(ua.as_ref(), sb.as_ref());
        prop_assert_eq!(got.row_idx(), want.row_idx());
    }
}

/// On an `N × N` 9-point grid George's nested dissection gives nnz(L) = (31/4) N² log₂ N + O(N²)
/// and (829/84) N³ + O(N² log₂ N) multiplications (George & Liu, *Computer Solution of Large
/// Sparse Positive Definite Systems*, 1981, §8.1; `flops()` counts Σ c_j², about twice the
/// multiplications). Ours (level-structure
/// separators, not George's exact grid lines) is required below the nnz bound and within 1.5×
/// of the operation bound, below the natural (band) order in both (on this 150 × 150 grid the
/// band order has about 4× the non-zeros and 8× the flops), and no worse than faer's AMD by more
/// than 5 % in nnz(L) and no worse at all in flops.
#[test]
fn grid_fill_near_the_nested_dissection_bound() {
    let kk = 150;
    let (k, m) = grid(kk, kk, 1);
    let nd = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::NestedDissection).unwrap();
    let nat = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Identity).unwrap();
    let amd = ShiftedSymbolic::new(k.as_ref(), m.as_ref(), &Ordering::Amd).unwrap();
    assert_permutation(nd.perm(), k.nrows());
    let nn = kk as f64;
    let nnz_bound = 31.0 / 4.0 * nn * nn * nn.log2();
    let flop_bound = 2.0 * 829.0 / 84.0 * nn.powi(3); // Σ c_j² ≈ 2 × multiplications
    let (nnz, fl) = (nd.nnz_l() as f64, nd.flops());
    let msg = format!(
        "nnz {nnz} (bound {nnz_bound:.0}, natural {}, AMD {}), flops {fl:.3e} (bound {flop_bound:.3e}, natural {:.3e}, AMD {:.3e})",
        nat.nnz_l(),
        amd.nnz_l(),
        nat.flops(),
        amd.flops()
    );
    assert!(nnz <= nnz_bound, "{msg}");
    assert!(fl <= 1.5 * flop_bound, "{msg}");
    assert!(nd.nnz_l() < nat.nnz_l() && fl < nat.flops(), "{msg}");
    assert!(
        nnz <= 1.05 * amd.nnz_l() as f64 && fl <= amd.flops(),
        "{msg}"
    );
}

#[test]
fn cabinet_orders_are_permutations_keeping_node_blocks() {
    for name in ["cabinet_2k.msh", "cabinet_10k.msh"] {
        let sys = cabinet(name);
        let n = sys.k().nrows();
        let union = union_pattern(sys.k().symbolic(), sys.m().symbolic());
        let fwd = nested_dissection(union.as_ref()).unwrap();
        assert_permutation(&fwd, n);
        // 6 DOFs per node, kept together and in order
        for blk in fwd.chunks(6) {
            assert_eq!(blk[0] % 6, 0, "{name}");
            assert!(blk.windows(2).all(|w| w[1] == w[0] + 1), "{name}");
        }
        // the ordering inside the symbolic analysis is the same one
        for ordering in [Ordering::NestedDissection, Ordering::SupervariableAmd] {
            let sym = ShiftedSymbolic::new(sys.k(), sys.m(), &ordering).unwrap();
            assert_permutation(sym.perm(), n);
            if ordering == Ordering::NestedDissection {
                assert_eq!(sym.perm(), &fwd[..], "{name}");
            }
        }
    }
}

#[test]
fn cabinet_modes_equal_those_with_dof_amd() {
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
    let a = solve(Ordering::Amd);
    let b = solve(Ordering::NestedDissection);
    assert_eq!(a.n_rigid, 6);
    assert_eq!(a.n_rigid, b.n_rigid);
    assert_eq!(a.eigenvalues.len(), b.eigenvalues.len());
    let scale = a.eigenvalues[a.n_rigid];
    for (i, (x, y)) in a.eigenvalues.iter().zip(&b.eigenvalues).enumerate() {
        let tol = 1e-10 * x.abs().max(scale);
        assert!((x - y).abs() <= tol, "mode {i}: AMD {x} vs ND {y}");
    }
}

#[test]
fn ordering_names_parse_and_unknown_ones_are_refused() {
    for (name, want) in [
        ("metis", Ordering::Metis),
        ("nd", Ordering::NestedDissection),
        ("node", Ordering::SupervariableAmd),
        ("amd", Ordering::Amd),
        ("identity", Ordering::Identity),
    ] {
        assert_eq!(name.parse::<Ordering>(), Ok(want));
    }
    let err = "metsi".parse::<Ordering>().expect_err("unknown name");
    assert!(
        err.contains("metsi") && err.contains("expected metis"),
        "{err}"
    );
}

/// METIS on the model's node graph (`DofMap::node_graph`, no pass over the pattern)
/// gives the order METIS gives on the supervariables of the assembled pattern, to the last
/// index: the 2k and 10k cabinets free, with the feet clamped (nodes without free DOFs leave
/// the graph) and with only some DOFs of a group held (lighter vertices).
#[test]
fn metis_on_the_node_graph_equals_metis_on_the_pattern() {
    use fem::assembly::Assembler;
    use fem::constraint::{Fix, fixed_dofs};
    use fem::eigen::metis::{metis_nested_dissection, metis_nested_dissection_of_graph};
    for name in ["cabinet_2k.msh", "cabinet_10k.msh"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../meshes/{name}"));
        let (mesh, _) = parse_msh(&std::fs::read(&path).unwrap(), name).unwrap();
        let model =
            ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
                .build()
                .unwrap();
        for fixes in [vec![], vec!["feet"], vec!["feet", "front:uz,rx"]] {
            let fixes: Vec<Fix> = fixes.iter().map(|f| Fix::parse(f).unwrap()).collect();
            let fixed = fixed_dofs(&model.mesh, &fixes).unwrap();
            let asm = Assembler::new(&model, &fixed).unwrap();
            let (start, ptr, adj) = asm.dofs.node_graph(&model);
            assert_eq!(*start.last().unwrap(), asm.n(), "{name} {fixes:?}");
            let from_graph = metis_nested_dissection_of_graph(&start, &ptr, adj).unwrap();
            let from_pattern = metis_nested_dissection(asm.pattern()).unwrap();
            assert_eq!(from_graph, from_pattern, "{name} {fixes:?}");
        }
    }
    // a malformed graph is refused, not handed to METIS
    let bad = metis_nested_dissection_of_graph(&[0, 6, 12], &[0, 1, 1], vec![1]);
    assert!(bad.unwrap_err().to_string().contains("not symmetric"));
    let bad = metis_nested_dissection_of_graph(&[0, 6], &[0, 1], vec![1]);
    assert!(bad.unwrap_err().to_string().contains("out of range"));
}
