//! Helpers shared by the compiler's tests: hand-built IR models and MLD row inspection
//! ([`builder`]), and the models of `models/` compiled from text ([`source`]).
#![allow(dead_code, unused_imports)]

pub mod builder;
pub mod source;

pub use builder::*;
pub use source::*;
