//! Penetration data: shots from SPH runs, range experiments or the synthetic
//! generator, read from CSV or Parquet files whose column names carry their
//! units, checked thoroughly, and grouped by shot.
//!
//! - [`load`] / [`check`]: the one loader API that the fitting and reports use.
//! - [`read_two_column`]: a one-shot hydrocode export (t, depth) with units given
//!   by the caller.
//! - [`write_dataset`]: the same tables back out, CSV or Parquet.
//! - [`synth`]: synthetic histories from a known b0 law, seeded.

mod columns;
mod loader;
mod parquet_pages;
mod problem;
mod shot;
mod shots_table;
pub mod synth;
mod table;
mod two_column;
mod writer;

pub use columns::{ColumnSpec, TableKind, HISTORY_COLUMNS, SHOT_COLUMNS};
pub use loader::{check, load, CheckReport, LoadOptions};
pub use problem::{Problem, Severity};
pub use shot::{Dataset, FileInfo, Observation, Shot, ShotHistory, Source, Uncertainty};
pub use table::Format;
pub use two_column::{read_two_column, TwoColumnOptions};
pub use writer::write_dataset;
