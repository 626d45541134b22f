//! Timing of the pattern, the assembly of K and M and the symmetric block product `M · U`
//! (6 columns) on a mesh (reference steel, 0.7 mm, free–free), each repeated `--reps` times
//! (default 3), printing every run and the median.
//!
//! `cargo run --release -p fem --example asm_bench -- MESH [--reps N] [--fix GROUP]`
use std::time::Instant;

use fem::assembly::{Assembler, Operator};
use fem::constraint::{Fix, fixed_dofs};
use fem::eigen::sym_lower_matmat;
use fem::element::{MassKind, Material, ShellSection};
use fem::faer::{Mat, Par};
use fem::io::msh::read_msh;
use fem::model::ShellModelBuilder;

mod old {
    //! The product before this change, for A/B timing in one process.
    use fem::faer::reborrow::ReborrowMut;
    use fem::faer::sparse::SparseColMatRef;
    use fem::faer::{MatMut, MatRef, Par};
    use rayon::prelude::*;
    const PAR_WORK_THRESHOLD: usize = 200_000;
    pub fn old_sym_lower_matmat(
        a_lower: SparseColMatRef<'_, usize, f64>,
        x: MatRef<'_, f64>,
        mut out: MatMut<'_, f64>,
        par: Par,
    ) {
        let n = a_lower.nrows();
        assert_eq!(a_lower.ncols(), n, "matrix must be square");
        assert_eq!(x.nrows(), n, "x has the wrong number of rows");
        assert_eq!(out.nrows(), n, "out has the wrong number of rows");
        assert_eq!(
            out.ncols(),
            x.ncols(),
            "out has the wrong number of columns"
        );
        let b = x.ncols();
        if b == 0 || n == 0 {
            return;
        }
        // Row-major copy of x: the b values of one row are contiguous, so one stored entry
        // updates a short contiguous run.
        let mut xt = vec![0.0f64; n * b];
        for c in 0..b {
            let col = x.col(c);
            for i in 0..n {
                xt[i * b + c] = col[i];
            }
        }
        let nnz = a_lower.compute_nnz();
        let threads = match par {
            Par::Seq => 1,
            Par::Rayon(t) => t.get(),
        };
        let yt = if threads > 1 && nnz * b >= PAR_WORK_THRESHOLD {
            let chunks = split_by_nnz(a_lower, threads);
            let parts: Vec<Vec<f64>> = chunks
                .par_iter()
                .map(|&(j0, j1)| {
                    let mut y = vec![0.0f64; n * b];
                    accumulate(a_lower, &xt, &mut y, b, j0, j1);
                    y
                })
                .collect();
            let mut it = parts.into_iter();
            let mut y = it.next().unwrap_or_else(|| vec![0.0; n * b]);
            for p in it {
                y.par_iter_mut()
                    .zip(p.par_iter())
                    .for_each(|(a, b)| *a += *b);
            }
            y
        } else {
            let mut y = vec![0.0f64; n * b];
            accumulate(a_lower, &xt, &mut y, b, 0, n);
            y
        };
        for c in 0..b {
            let mut col = out.rb_mut().col_mut(c);
            for i in 0..n {
                col[i] = yt[i * b + c];
            }
        }
    }

    /// Splits the columns into `parts` contiguous ranges with about equal stored entries.
    fn split_by_nnz(a: SparseColMatRef<'_, usize, f64>, parts: usize) -> Vec<(usize, usize)> {
        let n = a.ncols();
        let sym = a.symbolic();
        let total = a.compute_nnz().max(1);
        let mut out = Vec::with_capacity(parts);
        let mut start = 0usize;
        let mut acc = 0usize;
        let mut k = 1usize;
        for j in 0..n {
            acc += sym.col_range(j).len();
            if acc * parts >= total * k && out.len() + 1 < parts {
                out.push((start, j + 1));
                start = j + 1;
                k += 1;
            }
        }
        out.push((start, n));
        out
    }

    /// y += (L + Lᵀ − diag) x restricted to stored columns `j0..j1`, row-major blocks of width `b`.
    fn accumulate(
        a: SparseColMatRef<'_, usize, f64>,
        xt: &[f64],
        y: &mut [f64],
        b: usize,
        j0: usize,
        j1: usize,
    ) {
        let sym = a.symbolic();
        let rows = sym.row_idx();
        let vals = a.val();
        let mut yj = vec![0.0f64; b];
        for j in j0..j1 {
            let xj = &xt[j * b..(j + 1) * b];
            yj.iter_mut().for_each(|v| *v = 0.0);
            for p in sym.col_range(j) {
                let i = rows[p];
                let v = vals[p];
                if i == j {
                    for c in 0..b {
                        yj[c] += v * xj[c];
                    }
                } else if i > j {
                    let xi = &xt[i * b..(i + 1) * b];
                    let yi = &mut y[i * b..(i + 1) * b];
                    for c in 0..b {
                        yi[c] += v * xj[c];
                        yj[c] += v * xi[c];
                    }
                }
            }
            let yjj = &mut y[j * b..(j + 1) * b];
            for c in 0..b {
                yjj[c] += yj[c];
            }
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[path = "../tests/assembly_reference.rs"]
mod reference;

/// CPU time of all threads of the process (s), from /proc/self/task/*/schedstat.
fn thread_cpu() -> f64 {
    let mut t = 0.0;
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for e in dir.flatten() {
            if let Ok(s) = std::fs::read_to_string(e.path().join("schedstat")) {
                t += s
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
                    .unwrap_or(0.0);
            }
        }
    }
    t * 1e-9
}

fn time<F: FnMut()>(label: &str, reps: usize, mut f: F) -> f64 {
    let mut ts = Vec::new();
    let mut cs = Vec::new();
    for _ in 0..reps {
        let c = thread_cpu();
        let t = Instant::now();
        f();
        ts.push(t.elapsed().as_secs_f64());
        cs.push(thread_cpu() - c);
    }
    let m = median(ts.clone());
    let mc = median(cs);
    println!("{label:<28} median {m:.4} s (cpu {mc:.4} s)  runs {ts:.4?}");
    m
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut reps = 3usize;
    let mut fixes = Vec::new();
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--reps" => {
                reps = args[i + 1].parse().expect("reps");
                i += 1;
            }
            "--fix" => {
                fixes.push(Fix::parse(&args[i + 1]).expect("fix"));
                i += 1;
            }
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    let (mesh, _) = read_msh(&args[0]).expect("mesh");
    let model =
        ShellModelBuilder::new(mesh, ShellSection::new(0.7e-3, Material::steel_reference()))
            .build()
            .expect("model");
    let fixed = fixed_dofs(&model.mesh, &fixes).expect("fixes");
    let mut asm = None;
    time("pattern", reps, || {
        asm = Some(Assembler::new(&model, &fixed).expect("pattern"))
    });
    let asm = asm.expect("ran");
    println!("n {} nnz {}", asm.n(), asm.nnz());
    {
        use fem::model::ShellElement;
        use rayon::prelude::*;
        let k_of = |e: &ShellElement| match e {
            ShellElement::Quad(q) => q.stiffness()[(0, 0)],
            ShellElement::Triangle(t) => t.stiffness()[(0, 0)],
        };
        let m_of = |e: &ShellElement| match e {
            ShellElement::Quad(q) => q.mass(MassKind::Consistent)[(0, 0)],
            ShellElement::Triangle(t) => t.mass(MassKind::Consistent)[(0, 0)],
        };
        time("kernels K, 1 thread", reps, || {
            std::hint::black_box(model.elements.iter().map(k_of).sum::<f64>());
        });
        time("kernels M, 1 thread", reps, || {
            std::hint::black_box(model.elements.iter().map(m_of).sum::<f64>());
        });
        time("kernels K+M, rayon", reps, || {
            std::hint::black_box(
                model
                    .elements
                    .par_iter()
                    .map(|e| k_of(e) + m_of(e))
                    .sum::<f64>(),
            );
        });
    }
    time("assemble K", reps, || {
        std::hint::black_box(asm.assemble(&model, Operator::Stiffness));
    });
    time("assemble M", reps, || {
        std::hint::black_box(asm.assemble(&model, Operator::Mass(MassKind::Consistent)));
    });
    let old = reference::old_pattern(&model, &asm.dofs);
    time("old pattern (after DofMap)", reps, || {
        std::hint::black_box(reference::old_pattern(&model, &asm.dofs));
    });
    time("old assemble K+M", reps, || {
        std::hint::black_box(old.assemble_pair(&model, MassKind::Consistent));
    });
    time("assemble_pair (K+M)", reps, || {
        std::hint::black_box(asm.assemble_pair(&model, MassKind::Consistent));
    });
    time("assemble_system (K+M)", reps, || {
        std::hint::black_box(
            fem::modal::assemble_system(&model, &fixes, MassKind::Consistent).expect("asm"),
        );
    });
    let m = asm.assemble(&model, Operator::Mass(MassKind::Consistent));
    let n = asm.n();
    {
        let sym = m.symbolic();
        let mut bw = 0usize;
        let mut sum = 0usize;
        for j in 0..n {
            let r = sym.row_idx()[sym.col_range(j)]
                .iter()
                .max()
                .copied()
                .unwrap_or(j);
            bw = bw.max(r - j);
            sum += r - j;
        }
        println!("bandwidth max {bw} mean {}", sum / n);
    }
    let u = Mat::from_fn(n, 6, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let mut w = Mat::<f64>::zeros(n, 6);
    for (label, par) in [
        ("M·U (6 cols) seq", Par::Seq),
        ("M·U (6 cols) rayon", Par::rayon(0)),
    ] {
        time(&format!("old {label}"), reps.max(5), || {
            for _ in 0..10 {
                old::old_sym_lower_matmat(m.as_ref(), u.as_ref(), w.as_mut(), par);
            }
        });
        time(&format!("new {label}"), reps.max(5), || {
            for _ in 0..10 {
                sym_lower_matmat(m.as_ref(), u.as_ref(), w.as_mut(), par);
            }
        });
    }
    println!("(M·U rows are 10 products each)");
}
