//! Integration tests of the `fem` crate (one test binary).

mod assembly;
mod assembly_reference;
mod eigen;
mod element_beams;
mod element_common;
mod element_invariants;
mod element_patch;
mod element_point_mass;
mod element_properties;
mod element_shells;
mod modal;
mod msh;
mod nested;
mod ordering;
mod plate_benchmarks;
mod reduce;
mod reduce_projection;
mod split;
mod stress_operators;
