//! `machine.toml`: the washing machine in one file (cabinet mesh or reduced body, tub, drum,
//! unbalance, springs, dampers, bushings, analyses), parsed with every unknown key refused
//! and every value converted to SI (`"7.5 N/mm"`, `"1200 rpm"`).

mod location;
mod spec;

pub use location::{Location, MachineError, Spans};
pub use spec::*;
