//! Where a supernodal factorisation of `K` spends its work, and the floor set by the dense
//! kernels: the measurement behind the choice of the next factorisation (README, "fem modal
//! speed").
//!
//! `cargo run --release -p fem --example factor_profile -- MESH [--fix GROUP]... [--min-width W]`
//!
//! For `K` of MESH (0.7 mm reference steel, as `eigen_bench`) in METIS nested-dissection order,
//! faer's supernodal symbolic Cholesky (default relaxation) gives the supernodes. It prints
//!
//! - the supernodes by width (columns): their number and their shares of the factor's flops
//!   (`Σ_j c_j²` over the column counts, George & Liu 1981, §2.2) and of its stored values;
//! - the volume of the update matrices a multifrontal method would extend-add (`Σ_s p_s²/2`
//!   for a supernode with `p_s` pattern rows; Liu, *SIAM Review* 34 (1992) 82, §4);
//! - faer's numeric `LLᵀ` of the whole `K` on one core, timed;
//! - the **dense floor**: faer's dense kernels on every supernode of at least W columns
//!   (default 25), each on a dense front of its size, one core: the diagonal block's `LLᵀ`
//!   (`nc³/3` flops), the triangular solve of the panel below it (`p·nc²`), and the
//!   lower-triangular update `p²·nc`. No sparse factorisation that calls these kernels per
//!   supernode can be faster than this sum for those supernodes;
//! - a **right-looking** supernodal `LLᵀ` (a trial, not the solver's): per supernode the dense
//!   factorisation of its panel and one dense update `U = L₂₁L₂₁ᵀ`, scattered at once into the
//!   ancestors' panels (relative indices by a merge of the two patterns, runs of consecutive
//!   rows as slice subtractions), against faer's left-looking one (one product per descendant
//!   and ancestor pair) on the same matrix, faer's value layout, with the largest difference;
//! - the rates of faer's lower-triangular product `U = L₂₁L₂₁ᵀ` and of its plain GEMM on
//!   update shapes `p × p × nc` like those of the largest supernodes (best of five, one core).
use std::time::Instant;

use fem::constraint::Fix;
use fem::element::{MassKind, Material, ShellSection};
use fem::faer::dyn_stack::{MemBuffer, MemStack};
use fem::faer::linalg::matmul::triangular::BlockStructure;
use fem::faer::perm::PermRef;
use fem::faer::reborrow::{IntoConst, ReborrowMut};
use fem::faer::sparse::linalg::SupernodalThreshold;
use fem::faer::sparse::linalg::cholesky::supernodal::{
    SymbolicSupernodalCholesky, factorize_supernodal_numeric_llt,
    factorize_supernodal_numeric_llt_scratch,
};
use fem::faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use fem::faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use fem::faer::{Accum, Mat, MatMut, Par, Side};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: factor_profile MESH [--fix GROUP]... [--min-width W]");
        std::process::exit(2);
    };
    let mut fixes = Vec::new();
    let mut min_width = 25usize;
    let mut i = 1;
    while i < args.len() {
        match (args[i].as_str(), args.get(i + 1)) {
            ("--fix", Some(g)) => fixes.push(Fix::parse(g).expect("--fix GROUP[:DOFS]")),
            ("--min-width", Some(w)) => min_width = w.parse().expect("--min-width W"),
            (a, _) => panic!("unknown or incomplete option {a}"),
        }
        i += 2;
    }
    let (mesh, _) = read_msh(path).expect("mesh");
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .expect("model");
    let sys = fem::modal::assemble_system(&model, &fixes, MassKind::Consistent).expect("assembly");
    let k = sys.k();
    let fwd = fem::eigen::metis::metis_nested_dissection(k.symbolic()).expect("METIS");
    let n = fwd.len();
    let mut inv = vec![0usize; n];
    for (i, &f) in fwd.iter().enumerate() {
        inv[f] = i;
    }
    // B = P K Pᵀ (lower triangle) in the elimination order, analysed with the identity order,
    // as the split halves are (`eigen/split.rs`)
    let mut entries = Vec::with_capacity(k.compute_nnz());
    for j in 0..n {
        for (i, &v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            let (p, q) = (inv[i], inv[j]);
            entries.push(Triplet::new(p.max(q), p.min(q), v));
        }
    }
    let b = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &entries).expect("P K Pᵀ");
    drop(entries);
    let identity: Vec<usize> = (0..n).collect();
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    };
    let ord = SymmetricOrdering::Custom(PermRef::new_checked(&identity, &identity, n));
    let sym =
        factorize_symbolic_cholesky(b.symbolic(), Side::Lower, ord, params).expect("symbolic");
    let SymbolicCholeskyRaw::Supernodal(s) = sym.raw() else {
        panic!("faer chose a simplicial factor")
    };
    distribution(s);

    // both factorisations write into buffers whose pages are already mapped (the solver
    // recycles its factor's buffers; first touches cost 0.3 s on the 37k cabinet)
    let mut faer_values = vec![0.0f64; sym.len_val()];
    faer_values.fill(0.0);
    let mut mem = MemBuffer::new(factorize_supernodal_numeric_llt_scratch::<usize, f64>(
        s,
        Par::Seq,
        Default::default(),
    ));
    let t = Instant::now();
    factorize_supernodal_numeric_llt(
        &mut faer_values,
        b.as_ref(),
        Default::default(),
        s,
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .expect("K is positive definite (clamp a group with --fix)");
    let t_faer = t.elapsed().as_secs_f64();
    drop(mem);
    let total = flops(s, 0);
    println!(
        "faer supernodal (left-looking) LLᵀ, one core: {t_faer:.3} s, {:.1} GFLOP/s",
        total / t_faer * 1e-9
    );
    dense_floor(s, min_width);

    let mut values = vec![0.0f64; sym.len_val()];
    values.fill(0.0);
    let t = Instant::now();
    let split = right_looking(s, b.as_ref(), &mut values);
    let t_rl = t.elapsed().as_secs_f64();
    let (mut worst, mut largest) = (0.0f64, 0.0f64);
    let (begin, end) = (s.supernode_begin(), s.supernode_end());
    let (cpv, nps) = (s.col_ptr_for_val(), s.nnz_per_super());
    for sn in 0..s.n_supernodes() {
        let nc = end[sn] - begin[sn];
        let nr = nc + nps[sn];
        for jl in 0..nc {
            for r in jl..nr {
                let e = cpv[sn] + jl * nr + r;
                worst = worst.max((faer_values[e] - values[e]).abs());
                largest = largest.max(faer_values[e].abs());
            }
        }
    }
    println!(
        "right-looking LLᵀ (trial), one core: {t_rl:.3} s ({split}), {:.1} GFLOP/s; largest difference from faer's L {:.1e} of max |L| {largest:.2e}",
        total / t_rl * 1e-9,
        worst
    );
    update_kernels();
}

/// faer's lower-triangular product and plain GEMM on update shapes `p × p × nc`.
fn update_kernels() {
    println!("update kernels, one core (GFLOP/s of the lower triangle's p²·nc flops):");
    for (p, nc) in [
        (300usize, 100usize),
        (600, 150),
        (1000, 300),
        (1500, 400),
        (2500, 700),
    ] {
        let l = Mat::<f64>::from_fn(p, nc, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.01);
        let mut u = Mat::<f64>::zeros(p, p);
        let mut best = |f: &mut dyn FnMut(MatMut<'_, f64>)| {
            (0..5)
                .map(|_| {
                    let t = Instant::now();
                    f(u.as_mut());
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let triangular = best(&mut |u| {
            fem::faer::linalg::matmul::triangular::matmul(
                u,
                BlockStructure::TriangularLower,
                Accum::Replace,
                l.as_ref(),
                BlockStructure::Rectangular,
                l.transpose(),
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            )
        });
        let full = best(&mut |u| {
            fem::faer::linalg::matmul::matmul(
                u,
                Accum::Replace,
                l.as_ref(),
                l.transpose(),
                1.0,
                Par::Seq,
            )
        });
        let useful = (p * p * nc) as f64 * 1e-9;
        println!(
            "  p {p:5}, nc {nc:4}: triangular {:.1}, plain GEMM {:.1} ({:.1} on the whole square)",
            useful / triangular,
            useful / full,
            2.0 * useful / full
        );
    }
}

/// Width, pattern length and flops `nc³/3 + p·nc² + p²·nc` of supernode `sn`.
fn supernode(s: &SymbolicSupernodalCholesky<usize>, sn: usize) -> (usize, usize, f64) {
    let nc = s.supernode_end()[sn] - s.supernode_begin()[sn];
    let p = s.nnz_per_super()[sn];
    let (c, q) = (nc as f64, p as f64);
    (nc, p, c * c * c / 3.0 + q * c * c + q * q * c)
}

/// Flops of the supernodes of at least `min_width` columns.
fn flops(s: &SymbolicSupernodalCholesky<usize>, min_width: usize) -> f64 {
    (0..s.n_supernodes())
        .map(|sn| supernode(s, sn))
        .filter(|&(nc, _, _)| nc >= min_width)
        .map(|(_, _, f)| f)
        .sum()
}

fn distribution(s: &SymbolicSupernodalCholesky<usize>) {
    let edges = [7usize, 13, 25, 49, 97, 193, 385, 769, usize::MAX];
    let mut count = [0usize; 9];
    let mut fl = [0.0f64; 9];
    let mut vals = [0.0f64; 9];
    let mut update = 0.0f64;
    for sn in 0..s.n_supernodes() {
        let (nc, p, f) = supernode(s, sn);
        let b = edges
            .iter()
            .position(|&e| nc < e)
            .unwrap_or(edges.len() - 1);
        count[b] += 1;
        fl[b] += f;
        vals[b] += (nc * (nc + p)) as f64;
        update += (p * p) as f64 / 2.0;
    }
    let (tf, tv): (f64, f64) = (fl.iter().sum(), vals.iter().sum());
    println!(
        "{} supernodes, {:.3e} flops, {:.0} MB of stored values; update matrices {:.3e} entries ({:.0} MB written and extend-added once each)",
        s.n_supernodes(),
        tf,
        tv * 8e-6,
        update,
        update * 8e-6
    );
    println!("  width        supernodes   flops   values");
    let mut lo = 1;
    for b in 0..edges.len() {
        let hi = if edges[b] == usize::MAX {
            "    …".to_string()
        } else {
            format!("{:5}", edges[b] - 1)
        };
        println!(
            "  {lo:4} – {hi}   {:8}   {:5.1} %  {:5.1} %",
            count[b],
            100.0 * fl[b] / tf,
            100.0 * vals[b] / tv
        );
        lo = edges[b];
    }
}

fn dense_floor(s: &SymbolicSupernodalCholesky<usize>, min_width: usize) {
    use fem::faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch;
    let (mut t_chol, mut t_trsm, mut t_upd) = (0.0, 0.0, 0.0);
    let mut nodes = 0;
    for sn in 0..s.n_supernodes() {
        let (nc, p, _) = supernode(s, sn);
        if nc < min_width {
            continue;
        }
        nodes += 1;
        let f = nc + p;
        // a diagonally dominant panel: the kernels' speed does not depend on the values
        let mut panel = Mat::<f64>::from_fn(f, nc, |i, j| {
            if i == j {
                2.0 * f as f64
            } else {
                ((i * 7 + j * 3) % 11) as f64 * 0.01
            }
        });
        let mut u = Mat::<f64>::zeros(p, p);
        let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(
            nc,
            Par::Seq,
            Default::default(),
        ));
        let [a, b, c] =
            partial_llt(panel.as_mut(), u.as_mut(), &mut mem).expect("diagonally dominant");
        t_chol += a;
        t_trsm += b;
        t_upd += c;
    }
    let fl = flops(s, min_width);
    let total = t_chol + t_trsm + t_upd;
    println!(
        "dense floor, {nodes} supernodes of ≥ {min_width} columns ({:.1} % of the flops), one core: {total:.3} s ({t_chol:.3} LLᵀ of the diagonal blocks, {t_trsm:.3} panel solves, {t_upd:.3} updates), {:.1} GFLOP/s",
        100.0 * fl / flops(s, 0),
        fl / total * 1e-9
    );
}

/// The dense step of one supernode: `LLᵀ` of the panel's top `nc × nc` block, the panel
/// below it solved to `L₂₁` in place, and the update `U = L₂₁L₂₁ᵀ` (lower triangle) written to
/// `u` (`p × p`, `p` the panel's rows below the block). Returns the three kernels' times (s),
/// or `None` at a non-positive pivot.
fn partial_llt(
    panel: MatMut<'_, f64>,
    u: MatMut<'_, f64>,
    mem: &mut MemBuffer,
) -> Option<[f64; 3]> {
    use fem::faer::linalg::cholesky::llt::factor::cholesky_in_place;
    let nc = panel.ncols();
    let (mut l11, mut l21) = panel.split_at_row_mut(nc);
    let t = Instant::now();
    cholesky_in_place(
        l11.rb_mut(),
        Default::default(),
        Par::Seq,
        MemStack::new(mem),
        Default::default(),
    )
    .ok()?;
    let t_chol = t.elapsed().as_secs_f64();
    if l21.nrows() == 0 {
        return Some([t_chol, 0.0, 0.0]);
    }
    let t = Instant::now();
    fem::faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l11.into_const(),
        l21.rb_mut().transpose_mut(),
        Par::Seq,
    );
    let t_trsm = t.elapsed().as_secs_f64();
    // the whole update at once (column blocks through faer's plain product below a
    // triangular diagonal block were slower here: 64, 128 and 256 columns tried)
    let t = Instant::now();
    fem::faer::linalg::matmul::triangular::matmul(
        u,
        BlockStructure::TriangularLower,
        Accum::Replace,
        l21.as_ref(),
        BlockStructure::Rectangular,
        l21.as_ref().transpose(),
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    Some([t_chol, t_trsm, t.elapsed().as_secs_f64()])
}

/// Right-looking supernodal `LLᵀ` of `a` (lower triangle, in the symbolic's order) into `values`
/// (faer's layout, zero on entry). Returns the time split.
fn right_looking(
    s: &SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'_, usize, f64>,
    values: &mut [f64],
) -> String {
    use fem::faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch;
    let n = s.nrows();
    let nsn = s.n_supernodes();
    let (begin, end) = (s.supernode_begin(), s.supernode_end());
    let (cpr, cpv, nps, rows) = (
        s.col_ptr_for_row_idx(),
        s.col_ptr_for_val(),
        s.nnz_per_super(),
        s.row_idx(),
    );
    let pattern = |sn: usize| &rows[cpr[sn]..][..nps[sn]];
    let mut col2sn = vec![0usize; n];
    for sn in 0..nsn {
        col2sn[begin[sn]..end[sn]].fill(sn);
    }
    let max_nc = (0..nsn).map(|sn| end[sn] - begin[sn]).max().unwrap_or(0);
    let max_p = (0..nsn).map(|sn| nps[sn]).max().unwrap_or(0);
    let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(
        max_nc,
        Par::Seq,
        Default::default(),
    ));
    let mut ubuf = vec![0.0f64; max_p * max_p];
    let mut rel = vec![0usize; max_p];
    let mut map = vec![0usize; n];
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let (mut t_dense, mut t_scatter, mut t_asm) = (0.0, 0.0, 0.0);
    for sn in 0..nsn {
        let t0 = Instant::now();
        let (b0, e0) = (begin[sn], end[sn]);
        let nc = e0 - b0;
        let pat = pattern(sn);
        let p = pat.len();
        let nr = nc + p;
        for r in 0..nc {
            map[b0 + r] = r;
        }
        for (i, &r) in pat.iter().enumerate() {
            map[r] = nc + i;
        }
        let blk = &mut values[cpv[sn]..][..nr * nc];
        for jl in 0..nc {
            let j = b0 + jl;
            let col = &mut blk[jl * nr..][..nr];
            for (i, &v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
                if i >= j {
                    col[map[i]] += v;
                }
            }
        }
        let t1 = Instant::now();
        t_asm += (t1 - t0).as_secs_f64();
        let panel = MatMut::from_column_major_slice_mut(blk, nr, nc);
        let u = MatMut::from_column_major_slice_mut(&mut ubuf[..p * p], p, p);
        partial_llt(panel, u, &mut mem).expect("K is positive definite");
        if p == 0 {
            t_dense += t1.elapsed().as_secs_f64();
            continue;
        }
        let t2 = Instant::now();
        t_dense += (t2 - t1).as_secs_f64();
        // scatter U into the ancestors, one target supernode at a time
        let mut q = 0;
        while q < p {
            let tgt = col2sn[pat[q]];
            let (tb, te) = (begin[tgt], end[tgt]);
            let tnc = te - tb;
            let tpat = pattern(tgt);
            let tnr = tnc + tpat.len();
            // relative rows of pat[q..] in the target panel (a merge with its pattern)
            let mut ip = 0;
            for t in q..p {
                let r = pat[t];
                rel[t] = if r < te {
                    r - tb
                } else {
                    while tpat[ip] < r {
                        ip += 1;
                    }
                    tnc + ip
                };
            }
            let mut qe = q;
            while qe < p && pat[qe] < te {
                qe += 1;
            }
            // runs of consecutive target rows: (first t, length)
            runs.clear();
            let mut t = q;
            while t < p {
                let mut l = 1;
                while t + l < p && rel[t + l] == rel[t] + l {
                    l += 1;
                }
                runs.push((t, l));
                t += l;
            }
            let mut ri = 0;
            for qq in q..qe {
                let jl = pat[qq] - tb;
                let dst = &mut values[cpv[tgt] + jl * tnr..][..tnr];
                let src = &ubuf[qq * p..(qq + 1) * p];
                while runs[ri].0 + runs[ri].1 <= qq {
                    ri += 1;
                }
                for (k, &(t0, l)) in runs[ri..].iter().enumerate() {
                    let (t0, l) = if k == 0 { (qq, t0 + l - qq) } else { (t0, l) };
                    let d = &mut dst[rel[t0]..rel[t0] + l];
                    for (x, y) in d.iter_mut().zip(&src[t0..t0 + l]) {
                        *x -= *y;
                    }
                }
            }
            q = qe;
        }
        t_scatter += t2.elapsed().as_secs_f64();
    }
    format!("assembly {t_asm:.3}, dense {t_dense:.3}, scatter {t_scatter:.3}")
}
