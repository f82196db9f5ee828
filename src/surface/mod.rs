//! Road surfaces: CIE r-tables (2-D and with α planes), readers/writers, descriptors, built-ins.
//! Engine module: no HTTP, no JSON.
pub mod rtable;

pub use rtable::{
    AlphaPlane, Condition, RInterpolation, RTable, RTableError, Surface, UndefinedCells,
};
