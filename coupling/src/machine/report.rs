//! A short summary of a validated machine, for `couple check`.

use std::f64::consts::PI;
use std::fmt::Write;

use fem::reduce::{Damping, ModeSelection};

use super::spec::*;

impl Machine {
    /// Mass hanging on the suspension (kg): tub + drum + unbalance masses.
    pub fn suspended_mass(&self) -> f64 {
        self.tub.mass + self.drum.mass + self.drum.unbalance.iter().map(|u| u.mass).sum::<f64>()
    }

    /// Highest drum speed of the profile (rad/s).
    pub fn max_speed(&self) -> f64 {
        self.drum
            .profile
            .iter()
            .map(|&(_, w)| w)
            .fold(0.0, f64::max)
    }

    /// A few lines that say what the file describes (counts, masses, profile, analyses),
    /// with values in readable units; `couple check` prints it.
    pub fn check_report(&self) -> String {
        let mut s = String::new();
        let rpm = |w: f64| w * 30.0 / PI;
        let _ = writeln!(s, "machine '{}' ({})", self.name, self.path.display());
        let c = &self.cabinet;
        let rigid = if c.rigid { ", rigid" } else { "" };
        match &c.source {
            CabinetSource::Mesh(m) => {
                let modes = match m.modes {
                    ModeSelection::Count(n) => format!("{n} modes"),
                    ModeSelection::Cutoff(f) => format!("modes below {f} Hz"),
                };
                let damping = match &m.damping {
                    Damping::Adams => "ADAMS default damping".to_string(),
                    Damping::Ratio(z) => format!("{:.3} % damping", z * 100.0),
                    Damping::PerMode(v) => format!("damping for {} modes", v.len()),
                };
                let ground: Vec<&str> = m.ground.iter().map(|f| f.group.as_str()).collect();
                let _ = writeln!(
                    s,
                    "cabinet: mesh {} ({} sections, {modes}, {damping}, ground {}){rigid}",
                    m.mesh.display(),
                    m.sections.len() + 1,
                    ground.join(", ")
                );
            }
            CabinetSource::Reduced { path } => {
                let _ = writeln!(s, "cabinet: reduced body {}{rigid}", path.display());
            }
        }
        let names: Vec<&str> = c.interface.iter().map(|p| p.name.as_str()).collect();
        let _ = writeln!(
            s,
            "interface points: {} ({})",
            c.interface.len(),
            names.join(", ")
        );
        let m = self.suspended_mass();
        let unb: f64 = self.drum.unbalance.iter().map(|u| u.mass).sum();
        let _ = writeln!(
            s,
            "suspended mass: {m:.3} kg (tub {:.3} + drum {:.3} + unbalance {unb:.3}), weight {:.1} N",
            self.tub.mass,
            self.drum.mass,
            m * self.gravity
        );
        let me: f64 = self.drum.unbalance.iter().map(|u| u.mass * u.radius).sum();
        let _ = writeln!(
            s,
            "unbalance: {} mass(es), m e = {:.4} kg m",
            self.drum.unbalance.len(),
            me
        );
        let _ = writeln!(
            s,
            "force elements: {} spring(s), {} damper(s), {} bushing(s)",
            self.springs.len(),
            self.dampers.len(),
            self.bushings.len()
        );
        let p = &self.drum.profile;
        let (t0, t1) = (p[0].0, p[p.len() - 1].0);
        let _ = writeln!(
            s,
            "speed profile: {} points, {t0} s to {t1} s, max {:.0} rpm",
            p.len(),
            rpm(self.max_speed())
        );
        let a = &self.analyses;
        let mut on = Vec::new();
        if let Some(m) = &a.modes {
            on.push(format!("modes (to {} Hz)", m.max_frequency_hz));
        }
        if let Some(f) = &a.frf {
            on.push(format!(
                "frf ({}-{} Hz, {} points, {} sweep(s))",
                f.band_hz.0,
                f.band_hz.1,
                f.points,
                f.sweeps.len()
            ));
        }
        if let Some(t) = &a.transient {
            let d = t.duration.unwrap_or(t1);
            on.push(format!("transient ({d} s)"));
        }
        if a.rigid_comparison {
            on.push("rigid comparison".into());
        }
        if a.shapes_vtk {
            on.push("shapes".into());
        }
        if let Some(h) = &a.hot_spots {
            on.push(format!(
                "hot spots ({} at least {} mm apart{})",
                h.count,
                h.separation * 1e3,
                if h.verify { ", verified" } else { "" }
            ));
        }
        if let Some(d) = &a.design_study {
            on.push(format!("design study ({} levels)", d.levels));
        }
        if let Some(d) = &a.doe {
            on.push(match d.plan {
                DoePlan::FullFactorial { levels } => {
                    format!("doe (full factorial, {levels} levels)")
                }
                DoePlan::LatinHypercube { trials, seed } => {
                    format!("doe (Latin hypercube, {trials} trials, seed {seed})")
                }
                DoePlan::CentralComposite => "doe (central composite)".to_string(),
            });
        }
        if let Some(o) = &a.optimisation {
            let goal = match &o.goal {
                OptimisationGoal::WeightedSum { .. } => "weighted sum".to_string(),
                OptimisationGoal::Constrained { objective, .. } => {
                    format!("minimise OB{} under limits", objective + 1)
                }
            };
            on.push(format!(
                "optimisation ({goal}, at most {} evaluations)",
                o.max_evaluations
            ));
        }
        let _ = writeln!(s, "analyses: {}", on.join(", "));
        let dvs: Vec<String> = a
            .design_variables
            .iter()
            .map(|v| {
                let (what, unit, scale) = match v.parameter {
                    DesignParameter::SpringStiffness => ("spring stiffness", "N/mm", 1e-3),
                    DesignParameter::DamperDamping => ("damper damping", "N/(mm/s)", 1e-3),
                    DesignParameter::UnbalanceMass => ("unbalance mass", "kg", 1.0),
                    DesignParameter::TubMass => ("tub mass", "kg", 1.0),
                };
                // 9 decimals: 3750 N/m shows as 3.75 N/mm, not 3.7500000000000004
                let shown = |x: f64| (x * scale * 1e9).round() / 1e9;
                format!(
                    "{} {what} {}-{} {unit} (nominal {})",
                    v.name,
                    shown(v.lower),
                    shown(v.upper),
                    shown(v.nominal)
                )
            })
            .collect();
        let _ = write!(
            s,
            "design variables: {}",
            if dvs.is_empty() {
                "none".to_string()
            } else {
                dvs.join(", ")
            }
        );
        s
    }
}
