//! Integration tests of the `fem` crate (one test binary).

mod eigen;
