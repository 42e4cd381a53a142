//! A one-shot, two-column time history as hydrocodes export it: time and depth,
//! separated by commas, semicolons, tabs or spaces, with optional comment lines
//! (`#`, `%`, `//`, `$`) and an optional header line. Units come from the caller.

use std::path::Path;

use super::problem::Problem;
use super::shot::ShotHistory;
use crate::units::{Quantity, Unit};

/// Units of the two columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoColumnOptions {
    /// Unit of the first column (a time).
    pub time_unit: Unit,
    /// Unit of the second column (a length).
    pub depth_unit: Unit,
}

/// Reads a two-column export. Every problem is reported, with its line.
///
/// # Errors
/// All problems found (line numbers count every line of the file from 1).
pub fn read_two_column(path: &Path, options: &TwoColumnOptions) -> Result<ShotHistory, Vec<Problem>> {
    let file = path.display().to_string();
    let mut problems = Vec::new();
    if options.time_unit.quantity != Quantity::Time || options.depth_unit.quantity != Quantity::Length {
        return Err(vec![Problem::error(
            &file,
            None,
            None,
            "the first column's unit must be a time and the second's a length",
        )]);
    }
    let text = match std::fs::read(path) {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(e) => {
            return Err(vec![Problem::error(
                &file,
                None,
                None,
                format!("cannot read the file: {e}"),
            )])
        }
    };
    let mut h = ShotHistory::default();
    let mut header_seen = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let row = i + 1;
        if line.is_empty() || ["#", "%", "//", "$"].iter().any(|c| line.starts_with(c)) {
            continue;
        }
        let cells: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c == '\t' || c.is_whitespace())
            .filter(|c| !c.is_empty())
            .collect();
        let parsed: Vec<Option<f64>> = cells.iter().map(|c| c.parse::<f64>().ok()).collect();
        if !header_seen && h.is_empty() && parsed.iter().all(Option::is_none) {
            header_seen = true; // a header line of names
            continue;
        }
        if cells.len() != 2 {
            problems.push(Problem::error(
                &file,
                Some(row),
                None,
                format!("expected 2 columns (time, depth), found {}", cells.len()),
            ));
            continue;
        }
        let mut values = [0.0; 2];
        let mut ok = true;
        for (k, (cell, v)) in cells.iter().zip(&parsed).enumerate() {
            let column = if k == 0 { "time" } else { "depth" };
            match v {
                Some(x) if x.is_finite() => values[k] = *x,
                Some(x) => {
                    problems.push(Problem::error(
                        &file,
                        Some(row),
                        Some(column),
                        format!("{x} is not a finite number"),
                    ));
                    ok = false;
                }
                None => {
                    problems.push(Problem::error(
                        &file,
                        Some(row),
                        Some(column),
                        format!("'{cell}' is not a number"),
                    ));
                    ok = false;
                }
            }
        }
        if !ok {
            continue;
        }
        let (t, d) = (options.time_unit.to_si(values[0]), options.depth_unit.to_si(values[1]));
        if let Some(&prev) = h.time.last() {
            if t <= prev {
                problems.push(Problem::error(&file, Some(row), Some("time"), "time does not increase"));
            }
        }
        h.time.push(t);
        h.depth.push(d);
    }
    if h.is_empty() && problems.is_empty() {
        problems.push(Problem::error(
            &file,
            None,
            None,
            "no data rows; expected lines of 'time depth'",
        ));
    }
    if problems.is_empty() {
        Ok(h)
    } else {
        Err(problems)
    }
}
