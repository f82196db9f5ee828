//! One file per resource.

pub mod classes;
pub mod evaluate;
pub mod export;
pub mod fit;
pub mod jobs;
pub mod optimise;
pub mod photometry;
pub mod pictures;
pub mod surfaces;
pub mod system;
