//! The provenance section: penfit's version, the Monte Carlo seed and
//! samples, every data file read with its SHA-256, and the runs' notes.

use crate::data::FileInfo;
use crate::report::{Section, Table};

/// The provenance of a report built from `files` with Monte Carlo `seed`
/// and `samples` per speed, followed by `notes`.
pub(crate) fn section(files: &[FileInfo], seed: u64, samples: usize, notes: Vec<String>) -> Section {
    let mut prov = Table {
        header: ["file", "SHA-256"].map(String::from).to_vec(),
        rows: vec![],
    };
    for f in files {
        prov.rows.push(vec![f.path.clone(), f.sha256.clone()]);
    }
    let mut text = vec![format!(
        "penfit {}; Monte Carlo seed {}; {} samples per speed.",
        env!("CARGO_PKG_VERSION"),
        seed,
        samples
    )];
    text.extend(notes);
    Section {
        heading: "Provenance and notes".into(),
        text,
        plots: vec![],
        tables: vec![prov],
    }
}
