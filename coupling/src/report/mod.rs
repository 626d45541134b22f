//! Reports of the analyses: the pieces that turn results into files a person reads.
//! Everything here is pure (it returns `String`s); writing files is the caller's job.

pub mod plot;
