//! Models fitted from data (docs/design.md, section 4): path-loss parameters per sensor and
//! region from received-power samples, learning curves from classification results,
//! line-of-sight regions derived from the obstacle map, and a generator of synthetic samples.
//!
//! The file formats and the commands that use these are documented in `docs/fitting.md`.

pub mod channel;
pub mod generate;
pub mod learning;
pub mod regions;
pub mod regions_svg;
pub mod samples;
pub mod scenario_copy;
pub(crate) mod table;

pub use table::TableError;
