//! One file per resource.

pub mod system;
