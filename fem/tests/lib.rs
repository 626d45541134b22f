//! Integration tests of the `fem` crate (one test binary).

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
mod plate_benchmarks;
mod reduce;
mod split;
