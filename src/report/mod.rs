//! The report users read: b0 against v0 with bands, Lf against v0 with Monte
//! Carlo bands and the data on top, depth-time fits with residuals, the
//! constant and velocity-dependent models side by side on the shipped SPH and
//! experimental data, and each method's speed against its error. Written as a
//! self-contained HTML page (SVG inline, nothing from the network) and as
//! Markdown with the same content.

mod build;
pub mod config;
mod crater;
mod error;
mod figures;
mod sections;
pub mod svg;
mod user;
mod write;

pub use build::{build, ReportOptions};
pub use config::ReportConfig;
pub use crater::crater_chart;
pub use error::ReportError;
pub use user::build_for_data;
pub use write::{to_html, to_markdown};

/// A table of text cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column headings.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

/// One section of the report.
#[derive(Debug, Clone, Default)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Paragraphs.
    pub text: Vec<String>,
    /// Plots: (file stem, SVG).
    pub plots: Vec<(String, String)>,
    /// Tables.
    pub tables: Vec<Table>,
}

/// The whole report.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Title.
    pub title: String,
    /// Sections in order.
    pub sections: Vec<Section>,
}
