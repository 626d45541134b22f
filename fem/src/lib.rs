//! placeholder
pub mod element;
