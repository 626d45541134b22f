//! The `couple` binary: `couple run [MACHINE.toml]` runs the machine's analyses and writes
//! the reports; `couple check MACHINE.toml` validates a file without running it.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use coupling::machine::Machine;
use coupling::run::{Analysis, Progress, Quiet, RunOptions, RunReport};
use indicatif::{ProgressBar, ProgressStyle};

use crate::output::print_stdout;

/// The bundled example, run when no machine file is given.
pub const DEFAULT_MACHINE: &str = "examples/drum-washer/machine.toml";

/// drumvib coupled rigid-flexible analyses.
#[derive(Debug, Parser)]
#[command(
    name = "couple",
    version,
    about = "drumvib coupled analyses: the washing machine from one machine.toml"
)]
struct CoupleCli {
    #[command(subcommand)]
    command: CoupleCommand,
}

#[derive(Debug, Subcommand)]
enum CoupleCommand {
    /// Run the analyses of a machine file and write the reports.
    Run {
        /// The machine file (default: the bundled examples/drum-washer/machine.toml).
        machine: Option<PathBuf>,
        /// Output folder (replaced as a whole when the run succeeds).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Run only these analyses: modes, frf, transient, rigid, shapes, hot_spots,
        /// design_study, doe, optimisation (repeatable or comma-separated; a table of the file
        /// with `enabled = false` runs when named here).
        #[arg(long, value_delimiter = ',', num_args = 1..)]
        only: Vec<String>,
        /// Folder of cached cabinet reductions (default: $DRUMVIB_CACHE, else
        /// $XDG_CACHE_HOME/drumvib, else ~/.cache/drumvib).
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
        /// Always reduce the cabinet; neither read nor write the cache.
        #[arg(long)]
        no_cache: bool,
    },
    /// Validate a machine file without running it.
    Check {
        /// The machine file.
        machine: PathBuf,
    },
}

fn default_cache() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("DRUMVIB_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("drumvib"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("drumvib"))
}

/// A terminal progress display: a spinner per stage, a bar for the transient.
struct Bar {
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress for Bar {
    fn begin(&self, stage: &str, determinate: bool) {
        let pb = if determinate {
            let pb = ProgressBar::new(1000);
            pb.set_style(
                ProgressStyle::with_template("{msg:<34} [{bar:30}] {percent:>3}% {elapsed}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            pb
        } else {
            let pb = ProgressBar::new_spinner();
            pb.set_style(
                ProgressStyle::with_template("{msg:<34} {spinner} {elapsed}")
                    .expect("valid template"),
            );
            pb.enable_steady_tick(Duration::from_millis(120));
            pb
        };
        pb.set_message(stage.to_string());
        *self.bar.lock().expect("progress lock") = Some(pb);
    }
    fn set(&self, fraction: f64) {
        if let Some(pb) = self.bar.lock().expect("progress lock").as_ref() {
            pb.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }
    fn end(&self, stage: &str, seconds: f64) {
        if let Some(pb) = self.bar.lock().expect("progress lock").take() {
            pb.finish_and_clear();
        }
        eprintln!("{stage:<34} {seconds:>7.2} s");
    }
}

fn load(path: &Path, enabling: &[&str]) -> anyhow::Result<Machine> {
    Ok(Machine::load_enabling(path, enabling)?)
}

fn mm(v: f64) -> String {
    format!("{:.3} mm", v * 1e3)
}

fn final_table(r: &RunReport) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let res = &r.results;
    if let Some(m) = &res.modes {
        let _ = writeln!(o, "system modes (first {}):", m.len().min(8));
        for (k, md) in m.iter().take(8).enumerate() {
            let _ = writeln!(
                o,
                "  {:>2}  {:8.3} Hz  damping {:5.1} %  {}",
                k + 1,
                md.frequency_hz,
                100.0 * md.damping_ratio,
                md.dominant
            );
        }
    }
    if let Some(t) = &res.transient {
        let ob = &t.objectives;
        let rigid = res
            .rigid
            .as_ref()
            .and_then(|(_, t)| t.as_ref())
            .map(|t| t.objectives);
        let _ = writeln!(o, "spin-up objectives (nominal design):");
        let _ = writeln!(
            o,
            "  {:<44} {:>12} {:>12} {:>9}   at",
            "objective", "flexible", "rigid", "diff"
        );
        let rows = [
            (
                coupling::run::OBJECTIVES[0].1,
                ob.ob1_y_m,
                rigid.map(|r| r.ob1_y_m),
                true,
            ),
            (
                coupling::run::OBJECTIVES[1].1,
                ob.ob2_z_m,
                rigid.map(|r| r.ob2_z_m),
                true,
            ),
            (
                coupling::run::OBJECTIVES[2].1,
                ob.ob3_top_force_n,
                rigid.map(|r| r.ob3_top_force_n),
                false,
            ),
            (
                coupling::run::OBJECTIVES[3].1,
                ob.ob4_bottom_force_n,
                rigid.map(|r| r.ob4_bottom_force_n),
                false,
            ),
        ];
        for (k, (name, v, rv, len)) in rows.into_iter().enumerate() {
            let f = |x: f64| if len { mm(x) } else { format!("{x:.2} N") };
            let (rs, ds) = match rv {
                Some(r) => (f(r), format!("{:+.1} %", 100.0 * (v - r) / r)),
                None => ("-".into(), "-".into()),
            };
            let _ = writeln!(
                o,
                "  {:<44} {:>12} {:>12} {:>9}   {:.2} s, {:.0} rpm",
                name,
                f(v),
                rs,
                ds,
                ob.time_s[k],
                ob.speed_rpm[k]
            );
        }
    }
    if let Some((hs, check)) = &res.hot_spots {
        let _ = writeln!(
            o,
            "hot spots (peak von Mises over the spin-up, first 5 of {}):",
            hs.spots.len()
        );
        for h in hs.spots.iter().take(5) {
            let _ = writeln!(
                o,
                "  {:>2}  element {:>6}  {:8.2} MPa  {:<12} {:<6} at {:7.2} s, {:4.0} rpm{}",
                h.rank,
                h.element,
                h.von_mises_pa * 1e-6,
                h.panel,
                h.surface,
                h.time_s,
                h.speed_rpm,
                h.at_interface
                    .as_ref()
                    .map(|i| format!("  (touches interface {i})"))
                    .unwrap_or_default()
            );
        }
        if let Some(c) = check {
            let _ = writeln!(
                o,
                "  check of #1 against the full shell model (static, same interface loads): {:.3} MPa \
                 vs stress modes {:.3} MPa (rel. {:.1e}); dynamic part {:+.2e}",
                c.full_fe_static_pa * 1e-6,
                c.modal_static_pa * 1e-6,
                c.static_relative_error,
                c.dynamic_over_static
            );
        }
    }
    if let Some(s) = &res.design_study {
        let _ = writeln!(
            o,
            "design study: {} evaluations, tables design_study_*.csv",
            s.evaluations.len()
        );
    }
    if let Some((d, surf)) = &res.doe {
        let r2: Vec<String> = surf
            .iter()
            .flatten()
            .map(|s| format!("{:.4}", s.r_squared))
            .collect();
        let _ = writeln!(
            o,
            "DOE: {} trials, response-surface R² (OB1-OB4) {}",
            d.trials.len(),
            r2.join(", ")
        );
    }
    if let Some(opt) = &res.optimum {
        let x: Vec<String> = res
            .design_variables
            .iter()
            .zip(&opt.x)
            .map(|(d, x)| format!("{} = {:.4e}", d.name, x))
            .collect();
        let _ = writeln!(
            o,
            "optimum after {} evaluations ({:?}): {}; OB1 {:.3} mm, OB2 {:.3} mm, OB3 {:.2} N, OB4 {:.2} N (merit {:.4}, start {:.4})",
            opt.evaluations.len(),
            opt.reason,
            x.join(", "),
            opt.objectives[0] * 1e3,
            opt.objectives[1] * 1e3,
            opt.objectives[2],
            opt.objectives[3],
            opt.merit,
            opt.start.merit
        );
    }
    let total = r
        .summary
        .get("timing_s")
        .and_then(|t| t.get("total"))
        .and_then(|v| v.as_f64())
        .unwrap_or(0.0);
    let _ = writeln!(
        o,
        "wrote {} files to {} in {:.1} s (summary.json lists them)",
        r.files.len(),
        r.out.display(),
        total
    );
    o
}

fn run(
    machine: Option<PathBuf>,
    out: PathBuf,
    only: Vec<String>,
    cache: Option<PathBuf>,
    no_cache: bool,
) -> anyhow::Result<()> {
    let path = machine.unwrap_or_else(|| PathBuf::from(DEFAULT_MACHINE));
    if !path.exists() {
        anyhow::bail!(
            "machine file {} not found{}",
            path.display(),
            if path == Path::new(DEFAULT_MACHINE) {
                " (with no file, `couple run` runs the bundled example from the repository's \
                 root folder; give a machine file otherwise)"
            } else {
                ""
            }
        );
    }
    // `--only design_study` runs the file's [analyses.design_study] even if it says
    // `enabled = false`
    let enabling: Vec<&str> = only.iter().map(|s| s.trim()).collect();
    let m = load(&path, &enabling)?;
    let only = if only.is_empty() {
        None
    } else {
        Some(
            only.iter()
                .map(|s| {
                    Analysis::parse(s.trim()).with_context(|| {
                        format!(
                            "--only {s}: unknown analysis; choose from {}",
                            Analysis::ALL.map(|a| a.name()).join(", ")
                        )
                    })
                })
                .collect::<anyhow::Result<Vec<_>>>()?,
        )
    };
    let opts = RunOptions {
        out,
        only,
        cache: if no_cache {
            None
        } else {
            cache.or_else(default_cache)
        },
    };
    let report = if std::io::stderr().is_terminal() {
        coupling::run::run(
            &m,
            &opts,
            &Bar {
                bar: Mutex::new(None),
            },
        )
    } else {
        coupling::run::run(&m, &opts, &Quiet)
    }?;
    print_stdout(&final_table(&report));
    Ok(())
}

fn check(path: &Path) -> anyhow::Result<()> {
    let m = load(path, &[])?;
    let mut report = m.check_report();
    if !report.ends_with('\n') {
        report.push('\n');
    }
    print_stdout(&format!("{}: ok\n{report}", path.display()));
    Ok(())
}

/// Entry point of the `couple` binary.
pub fn couple_main() -> ExitCode {
    let cli = CoupleCli::parse();
    let result = match cli.command {
        CoupleCommand::Run {
            machine,
            out,
            only,
            cache,
            no_cache,
        } => run(machine, out, only, cache, no_cache),
        CoupleCommand::Check { machine } => check(&machine),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => crate::report_error("couple", &e),
    }
}
