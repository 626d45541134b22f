//! Integration tests of the multibody crate (one test binary).

mod block;
mod common;
mod drum;
mod elements;
mod flexible;
mod integrator;
mod machine;
mod profile;
mod reference;
mod sdof;
mod statics;
