//! The section sidecar of a mesh: `cabinet.toml` beside `cabinet.msh` gives the material,
//! the panel thicknesses, the supports and the point masses, so `fem modal cabinet.msh`
//! runs bare. Values may carry units (`"0.7 mm"`, `"206 GPa"`); bare numbers are SI.
//!
//! ```toml
//! fix = ["feet"]        # optional: supports, as --fix (before any [table])
//!
//! [material]
//! youngs_modulus = "206 GPa"
//! poisson_ratio = 0.3
//! density = "7800 kg/m^3"
//!
//! [sections]            # thickness per physical group; `default` for the rest
//! default = "0.7 mm"
//! front = "0.8 mm"
//!
//! [[point_mass]]        # optional: Mass21 points, as --point-mass
//! group = "spring_top_left"
//! mass = "1e-6 kg"
//! inertia = "1e-6 kg m^2"
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Deserialize;

use coupling::units::Quantity;

/// A sidecar quantity in SI, the field named in the error.
pub trait Si {
    /// The value in SI for `kind`; errors say they are `in {what}`.
    fn si_in(&self, kind: coupling::units::Kind, what: &str) -> anyhow::Result<f64>;
}

impl Si for Quantity {
    fn si_in(&self, kind: coupling::units::Kind, what: &str) -> anyhow::Result<f64> {
        Quantity::si(self, kind).with_context(|| format!("in {what}"))
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub youngs_modulus: Option<Quantity>,
    pub poisson_ratio: Option<Quantity>,
    pub density: Option<Quantity>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassSpec {
    pub group: String,
    pub mass: Quantity,
    pub inertia: Option<Quantity>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    pub material: Option<Material>,
    #[serde(default)]
    pub sections: BTreeMap<String, Quantity>,
    #[serde(default)]
    pub fix: Vec<String>,
    #[serde(default)]
    pub point_mass: Vec<PointMassSpec>,
}

/// The sidecar path of a mesh: same folder, same stem, `.toml` (`cabinet_2k.msh.gz` →
/// `cabinet_2k.toml`).
pub fn path_for(mesh: &Path) -> PathBuf {
    let name = mesh.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let stem = name.strip_suffix(".gz").unwrap_or(name);
    let stem = stem.strip_suffix(".msh").unwrap_or(stem);
    mesh.with_file_name(format!("{stem}.toml"))
}

/// Read a sidecar; errors name the file, line and column.
pub fn read(path: &Path) -> anyhow::Result<Sidecar> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    match toml::from_str::<Sidecar>(&text) {
        Ok(s) => Ok(s),
        Err(e) => {
            let loc = e
                .span()
                .map(|sp| {
                    let before = &text[..sp.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let col = before
                        .rfind('\n')
                        .map_or(before.len(), |i| before.len() - i - 1)
                        + 1;
                    format!("line {line}, column {col}: ")
                })
                .unwrap_or_default();
            bail!("{}: {loc}{}", path.display(), e.message())
        }
    }
}
