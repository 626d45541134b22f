//! The raw layer: `machine.toml` as written, before units and names are checked. Every
//! table refuses unknown keys (`deny_unknown_fields`); values that may carry a unit are
//! [`Quantity`]; the resolve layer turns this into the spec types.

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};

pub(crate) use crate::units::Quantity;

/// One quantity or a list of them (`inertia = "1e-6 kg m^2"` or `[Ixx, Iyy, Izz]`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum OneOrList {
    /// One value.
    One(Quantity),
    /// A list.
    List(Vec<Quantity>),
}

impl<'de> Deserialize<'de> for OneOrList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrList;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number, a string with a unit, or a list of them")
            }
            fn visit_f64<E>(self, v: f64) -> Result<OneOrList, E> {
                Ok(OneOrList::One(Quantity::Number(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<OneOrList, E> {
                Ok(OneOrList::One(Quantity::Number(v as f64)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<OneOrList, E> {
                Ok(OneOrList::One(Quantity::Number(v as f64)))
            }
            fn visit_str<E>(self, v: &str) -> Result<OneOrList, E> {
                Ok(OneOrList::One(Quantity::Text(v.to_string())))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<OneOrList, A::Error> {
                let mut out = Vec::new();
                while let Some(q) = s.next_element::<Quantity>()? {
                    out.push(q);
                }
                Ok(OneOrList::List(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// A force element's end as written: `"tub.NAME"`, `"cabinet.NAME"`, `"ground"`, or
/// `[x, y, z]` (a ground point).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawEndpoint {
    /// A name.
    Name(String),
    /// A ground point.
    Point(Vec<Quantity>),
}

impl<'de> Deserialize<'de> for RawEndpoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawEndpoint;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "\"tub.MARKER\", \"cabinet.INTERFACE\", \"ground\" or a ground point [x, y, z]",
                )
            }
            fn visit_str<E>(self, v: &str) -> Result<RawEndpoint, E> {
                Ok(RawEndpoint::Name(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<RawEndpoint, A::Error> {
                let mut out = Vec::new();
                while let Some(q) = s.next_element::<Quantity>()? {
                    out.push(q);
                }
                Ok(RawEndpoint::Point(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// `cabinet.damping`: `"adams"`, one ratio (`0.01`, `"1 %"`) or one per mode.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawDamping {
    /// A word (`"adams"`) or a ratio with a unit (`"1 %"`).
    Text(String),
    /// A bare ratio.
    Number(f64),
    /// One ratio per retained mode.
    PerMode(Vec<Quantity>),
}

impl<'de> Deserialize<'de> for RawDamping {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDamping;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "\"adams\", one damping ratio (0.01 or \"1 %\") or a list with one ratio per mode",
                )
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawDamping, E> {
                Ok(RawDamping::Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawDamping, E> {
                Ok(RawDamping::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawDamping, E> {
                Ok(RawDamping::Number(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<RawDamping, E> {
                Ok(RawDamping::Text(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<RawDamping, A::Error> {
                let mut out = Vec::new();
                while let Some(q) = s.next_element::<Quantity>()? {
                    out.push(q);
                }
                Ok(RawDamping::PerMode(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// `drum.speed_profile`: `[[t, speed], ...]` or `{ time = [...], speed = [...] }`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawProfile {
    /// `(time, speed)` pairs (each inner list should have two entries).
    Pairs(Vec<Vec<Quantity>>),
    /// Two columns.
    Columns {
        /// Times.
        time: Vec<Quantity>,
        /// Speeds.
        speed: Vec<Quantity>,
    },
}

impl<'de> Deserialize<'de> for RawProfile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawProfile;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a list of [time, speed] pairs such as [[0, 0], [3, \"50 rpm\"]], or { time = [...], speed = [...] }",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<RawProfile, A::Error> {
                let mut out = Vec::new();
                while let Some(p) = s.next_element::<Vec<Quantity>>()? {
                    out.push(p);
                }
                Ok(RawProfile::Pairs(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<RawProfile, A::Error> {
                const FIELDS: &[&str] = &["time", "speed"];
                let (mut time, mut speed) = (None, None);
                while let Some(k) = m.next_key::<String>()? {
                    match k.as_str() {
                        "time" => time = Some(m.next_value()?),
                        "speed" => speed = Some(m.next_value()?),
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    }
                }
                Ok(RawProfile::Columns {
                    time: time.ok_or_else(|| de::Error::missing_field("time"))?,
                    speed: speed.ok_or_else(|| de::Error::missing_field("speed"))?,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMachine {
    pub name: Option<String>,
    pub gravity: Option<Quantity>,
    pub cabinet: RawCabinet,
    pub tub: RawTub,
    pub drum: RawDrum,
    #[serde(default)]
    pub spring: Vec<RawSpring>,
    #[serde(default)]
    pub damper: Vec<RawDamper>,
    #[serde(default)]
    pub bushing: Vec<RawBushing>,
    pub analyses: Option<RawAnalyses>,
}

/// `[cabinet.material]`, as in a mesh sidecar.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub youngs_modulus: Option<Quantity>,
    pub poisson_ratio: Option<Quantity>,
    pub density: Option<Quantity>,
}

/// `[[cabinet.point_mass]]`, as in a mesh sidecar.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPointMass {
    pub group: String,
    pub mass: Quantity,
    pub inertia: Option<OneOrList>,
}

/// `[[cabinet.interface]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInterface {
    pub name: String,
    pub group: Option<String>,
    pub position: Option<Vec<Quantity>>,
    pub radius: Option<Quantity>,
    pub mass: Option<Quantity>,
    pub inertia: Option<OneOrList>,
}

/// `[cabinet]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCabinet {
    pub mesh: Option<String>,
    pub reduced_body: Option<String>,
    pub material: Option<RawMaterial>,
    pub sections: Option<BTreeMap<String, Quantity>>,
    pub point_mass: Option<Vec<RawPointMass>>,
    pub ground: Option<Vec<String>>,
    pub modes: Option<usize>,
    pub cutoff: Option<Quantity>,
    pub damping: Option<RawDamping>,
    pub lumped_mass: Option<bool>,
    pub stress_modes: Option<bool>,
    #[serde(default)]
    pub rigid: bool,
    #[serde(default)]
    pub interface: Vec<RawInterface>,
}

/// `[tub]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTub {
    pub mass: Quantity,
    pub centre_of_mass: Vec<Quantity>,
    pub inertia: Vec<Quantity>,
    #[serde(default)]
    pub markers: BTreeMap<String, Vec<Quantity>>,
}

/// `[[drum.unbalance]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUnbalance {
    pub mass: Quantity,
    pub radius: Quantity,
    pub axial: Option<Quantity>,
    pub phase: Option<Quantity>,
}

/// `[drum]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDrum {
    pub centre: Vec<Quantity>,
    pub axis: Option<Vec<Quantity>>,
    pub mass: Quantity,
    pub axial_inertia: Quantity,
    pub transverse_inertia: Quantity,
    pub speed_profile: RawProfile,
    pub interpolation: Option<String>,
    pub unbalance: Option<Vec<RawUnbalance>>,
}

/// `[[spring]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSpring {
    pub name: Option<String>,
    pub from: RawEndpoint,
    pub to: RawEndpoint,
    pub at: Option<Vec<Quantity>>,
    pub stiffness: Quantity,
    pub free_length: Option<Quantity>,
    pub preload: Option<Quantity>,
}

/// `[[damper]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDamper {
    pub name: Option<String>,
    pub from: RawEndpoint,
    pub to: RawEndpoint,
    pub at: Option<Vec<Quantity>>,
    #[serde(rename = "type")]
    pub kind: Option<String>,
    pub damping: Option<Quantity>,
    pub friction: Option<Quantity>,
    pub velocity_scale: Option<Quantity>,
}

/// `[[bushing]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBushing {
    pub name: Option<String>,
    pub from: RawEndpoint,
    pub to: RawEndpoint,
    pub at: Option<Vec<Quantity>>,
    pub stiffness: Vec<Quantity>,
    pub damping: Option<Vec<Quantity>>,
}

/// `[analyses]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAnalyses {
    pub modes: Option<RawModes>,
    pub frf: Option<RawFrf>,
    pub transient: Option<RawTransient>,
    pub rigid_comparison: Option<bool>,
    pub shapes: Option<bool>,
    pub hot_spots: Option<RawHotSpots>,
    pub design_variable: Option<Vec<RawDesignVariable>>,
    pub design_study: Option<RawDesignStudy>,
    pub doe: Option<RawDoe>,
    pub optimisation: Option<RawOptimisation>,
}

/// `[analyses.hot_spots]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHotSpots {
    pub enabled: Option<bool>,
    pub count: Option<usize>,
    pub separation: Option<Quantity>,
    pub verify: Option<bool>,
}

/// `[[analyses.design_variable]]`: `lower` and `upper` are quantities of the parameter's
/// kind or percentages of nominal (`"50 %"`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDesignVariable {
    pub name: Option<String>,
    pub parameter: String,
    pub lower: Option<Quantity>,
    pub upper: Option<Quantity>,
}

/// `[analyses.design_study]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDesignStudy {
    pub enabled: Option<bool>,
    pub levels: Option<usize>,
    pub half_step_check: Option<bool>,
}

/// `[analyses.doe]`: one flat table; keys of another design are refused in the resolve
/// layer.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDoe {
    pub enabled: Option<bool>,
    pub design: Option<String>,
    pub levels: Option<usize>,
    pub trials: Option<usize>,
    pub seed: Option<u64>,
}

/// `analyses.optimisation.limits = { ob1 = "8 mm", ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLimits {
    pub ob1: Option<Quantity>,
    pub ob2: Option<Quantity>,
    pub ob3: Option<Quantity>,
    pub ob4: Option<Quantity>,
}

/// `[analyses.optimisation]`: one flat table; keys of another goal are refused in the
/// resolve layer.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOptimisation {
    pub enabled: Option<bool>,
    pub goal: Option<String>,
    pub weights: Option<Vec<Quantity>>,
    pub objective: Option<String>,
    pub limits: Option<RawLimits>,
    pub max_evaluations: Option<usize>,
}

/// `[analyses.modes]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModes {
    pub enabled: Option<bool>,
    pub max_frequency: Option<Quantity>,
}

/// `[[analyses.frf.sweep]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSweep {
    pub parameter: String,
    pub values: Vec<Quantity>,
}

/// `[analyses.frf]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFrf {
    pub enabled: Option<bool>,
    pub band: Option<Vec<Quantity>>,
    pub points: Option<usize>,
    pub spin_gyroscopics: Option<bool>,
    pub sweep: Option<Vec<RawSweep>>,
}

/// `[analyses.transient]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTransient {
    pub enabled: Option<bool>,
    pub duration: Option<Quantity>,
    pub output_step: Option<Quantity>,
    pub points_per_period: Option<Quantity>,
    pub max_frequency: Option<Quantity>,
}
