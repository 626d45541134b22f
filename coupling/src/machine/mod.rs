//! `machine.toml`: the washing machine in one file (cabinet mesh or reduced body, tub, drum,
//! unbalance, springs, dampers, bushings, analyses), parsed with every unknown key refused
//! and every value converted to SI (`"7.5 N/mm"`, `"1200 rpm"`).
//!
//! Two layers: a raw serde layer (`deny_unknown_fields` structs, values that may carry a
//! unit kept as written) and a resolve layer that converts units, checks ranges and names,
//! fills defaults and produces the [`Machine`]. The document is also parsed with spans, so
//! [`Machine::spans`] knows the line and column of every key (`spring[0].stiffness`) and
//! errors found later (a mesh group that does not exist) can still point at their line
//! with [`Machine::locate`]. `examples/drum-washer/machine.toml` documents every field.
//!
//! ```
//! use coupling::machine::Machine;
//! use std::path::Path;
//! let text = r#"
//! [cabinet]
//! reduced_body = "cabinet.dvb"
//! [[cabinet.interface]]
//! name = "top"
//! [tub]
//! mass = "35 kg"
//! centre_of_mass = [0.0, 0.48, 0.0]
//! inertia = [1.1, 0.9, 0.9]
//! markers = { hook = [0.0, 0.7, 0.0] }
//! [drum]
//! centre = [0.0, 0.48, 0.0]
//! mass = "6 kg"
//! axial_inertia = 0.32
//! transverse_inertia = 0.2
//! speed_profile = [[0, 0], [10, "1200 rpm"]]
//! [[spring]]
//! from = "tub.hook"
//! to = "cabinet.top"
//! stiffness = "7.5 N/mm"
//! "#;
//! let m = Machine::from_toml(text, Path::new("dir/m.toml")).unwrap();
//! assert_eq!(m.springs[0].stiffness, 7500.0);
//! assert_eq!(m.name, "m");
//! assert_eq!(m.locate("spring[0].stiffness").unwrap().line, 20);
//! let bad = text.replace("stiffness = \"7.5 N/mm\"", "stifness = \"7.5 N/mm\"");
//! let e = Machine::from_toml(&bad, Path::new("m.toml")).unwrap_err().to_string();
//! assert!(e.starts_with("m.toml:20:1: spring[0].stifness: unknown key"), "{e}");
//! assert!(e.contains("Did you mean `stiffness`?"), "{e}");
//! ```

mod location;
mod parse;
mod raw;
mod report;
mod resolve;
mod spec;

pub use location::{Location, MachineError, Spans};
pub use spec::*;
