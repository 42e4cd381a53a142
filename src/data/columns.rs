//! The columns penfit's tables may have, with the quantity each carries.

use crate::units::{split_column, Quantity};

/// What a table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// One row per shot.
    Shots,
    /// Long format: one row per sample, with shot_id.
    History,
}

impl TableKind {
    /// Name as printed.
    pub fn label(self) -> &'static str {
        match self {
            TableKind::Shots => "shots table",
            TableKind::History => "history table",
        }
    }
}

/// One column that a table may have.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnSpec {
    /// Base name (without the unit).
    pub base: &'static str,
    /// The quantity, or None for text and dimensionless numbers.
    pub quantity: Option<Quantity>,
    /// Whether the value is text.
    pub text: bool,
    /// Whether the column must be present.
    pub required: bool,
}

const fn text(base: &'static str, required: bool) -> ColumnSpec {
    ColumnSpec {
        base,
        quantity: None,
        text: true,
        required,
    }
}
const fn number(base: &'static str, quantity: Option<Quantity>, required: bool) -> ColumnSpec {
    ColumnSpec {
        base,
        quantity,
        text: false,
        required,
    }
}

/// Columns of a shots table.
pub const SHOT_COLUMNS: &[ColumnSpec] = &[
    text("shot_id", true),
    text("source", true),
    text("target", false),
    number("density", Some(Quantity::Density), false),
    number("youngs_modulus", Some(Quantity::Pressure), false),
    number("poisson_ratio", None, false),
    number("yield_stress", Some(Quantity::Pressure), false),
    number("mass", Some(Quantity::Mass), true),
    number("diameter", Some(Quantity::Length), true),
    text("nose", true),
    number("friction", None, false),
    number("impact_velocity", Some(Quantity::Velocity), true),
    number("final_depth", Some(Quantity::Length), false),
    number("final_depth_sd", Some(Quantity::Length), false),
    number("final_depth_resolution", Some(Quantity::Length), false),
    number("stop_time", Some(Quantity::Time), false),
    number("stop_time_sd", Some(Quantity::Time), false),
    number("stop_time_resolution", Some(Quantity::Time), false),
    number("depth_noise", Some(Quantity::Length), false),
    text("note", false),
];

/// Columns of a history table.
pub const HISTORY_COLUMNS: &[ColumnSpec] = &[
    text("shot_id", true),
    number("t", Some(Quantity::Time), true),
    number("depth", Some(Quantity::Length), true),
    number("velocity", Some(Quantity::Velocity), false),
    number("deceleration", Some(Quantity::Acceleration), false),
];

impl TableKind {
    /// The columns this kind of table may have.
    pub fn columns(self) -> &'static [ColumnSpec] {
        match self {
            TableKind::Shots => SHOT_COLUMNS,
            TableKind::History => HISTORY_COLUMNS,
        }
    }

    /// Guesses the kind from the header: a `t_<unit>` column makes a history, an
    /// `impact_velocity_<unit>` column a shots table.
    pub fn from_header(header: &[String]) -> Option<TableKind> {
        let has = |base: &str| {
            header
                .iter()
                .any(|h| split_column(h).0.eq_ignore_ascii_case(base) || h == base)
        };
        if has("t") {
            Some(TableKind::History)
        } else if has("impact_velocity") {
            Some(TableKind::Shots)
        } else {
            None
        }
    }
}

/// A header cell matched to a column spec, with its unit's SI factor.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Matched {
    pub spec: ColumnSpec,
    pub factor: f64,
    pub index: usize,
}

/// Matches a header cell to a spec, or says what is wrong with it.
pub(crate) fn match_column(kind: TableKind, name: &str) -> Result<(ColumnSpec, f64), String> {
    let specs = kind.columns();
    let lower = name.trim().to_ascii_lowercase();
    // Text and dimensionless columns: exact name.
    if let Some(s) = specs.iter().find(|s| s.quantity.is_none() && s.base == lower) {
        return Ok((*s, 1.0));
    }
    let (base, unit) = split_column(&lower);
    if let Some(s) = specs.iter().find(|s| s.quantity.is_some() && s.base == base) {
        let q = s.quantity.unwrap_or(Quantity::Dimensionless);
        return match unit {
            Some(u) if u.quantity == q => Ok((*s, u.factor())),
            Some(u) => Err(format!(
                "'{}' is a unit of {}, but {} is a {q}; use {}_<unit> with one of: {}",
                u.suffix,
                u.quantity,
                s.base,
                s.base,
                q.accepted_suffixes().join(", ")
            )),
            None => Err(format!(
                "has no unit; expected {}_<unit> with one of: {}",
                s.base,
                q.accepted_suffixes().join(", ")
            )),
        };
    }
    // A known quantity column without a unit, or with a unit penfit does not know.
    for s in specs.iter().filter(|s| s.quantity.is_some()) {
        let q = s.quantity.unwrap_or(Quantity::Dimensionless);
        if lower == s.base {
            return Err(format!(
                "has no unit; expected {}_<unit> with one of: {}",
                s.base,
                q.accepted_suffixes().join(", ")
            ));
        }
        if let Some(rest) = lower.strip_prefix(&format!("{}_", s.base)) {
            if !specs
                .iter()
                .any(|o| o.base.starts_with(&format!("{}_", s.base)) && lower.starts_with(o.base))
            {
                return Err(format!(
                    "unknown unit '{rest}' for {}; expected one of: {}",
                    s.base,
                    q.accepted_suffixes().join(", ")
                ));
            }
        }
    }
    Err(format!(
        "unknown column for a {}; known columns: {}",
        kind.label(),
        specs
            .iter()
            .map(|s| if s.quantity.is_some() {
                format!("{}_<unit>", s.base)
            } else {
                s.base.to_string()
            })
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_match_with_units() {
        assert_eq!(match_column(TableKind::Shots, "mass_g").unwrap().1, 1e-3);
        assert_eq!(
            match_column(TableKind::Shots, "final_depth_sd_mm").unwrap().0.base,
            "final_depth_sd"
        );
        assert!(match_column(TableKind::Shots, "mass")
            .unwrap_err()
            .contains("has no unit"));
        assert!(match_column(TableKind::Shots, "mass_stone")
            .unwrap_err()
            .contains("unknown unit 'stone'"));
        assert!((match_column(TableKind::Shots, "mass_gr").unwrap().1 - 6.479_891e-5).abs() < 1e-19);
        assert!(match_column(TableKind::Shots, "mass_mm")
            .unwrap_err()
            .contains("is a unit of length"));
        assert!(match_column(TableKind::History, "colour")
            .unwrap_err()
            .contains("unknown column"));
        assert_eq!(match_column(TableKind::History, "t_us").unwrap().1, 1e-6);
    }
}
