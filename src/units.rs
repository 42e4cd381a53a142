//! Units at the edges: penfit computes in SI and converts only when it reads or
//! prints. A column or key says its unit in its name (`depth_mm`, `t_us`,
//! `impact_velocity_km_s`); a command-line value says it after the number
//! (`6.4mm`, `1.2km/s`).

use std::fmt;

use crate::error::{ParseError, ParseKind};

/// The physical dimension of a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// metre
    Length,
    /// second
    Time,
    /// metre per second
    Velocity,
    /// metre per second squared
    Acceleration,
    /// kilogram
    Mass,
    /// kilogram per cubic metre
    Density,
    /// pascal
    Pressure,
    /// radian
    Angle,
    /// no unit
    Dimensionless,
}

impl Quantity {
    /// The SI unit's symbol.
    pub fn si_symbol(self) -> &'static str {
        match self {
            Quantity::Length => "m",
            Quantity::Time => "s",
            Quantity::Velocity => "m/s",
            Quantity::Acceleration => "m/s^2",
            Quantity::Mass => "kg",
            Quantity::Density => "kg/m^3",
            Quantity::Pressure => "Pa",
            Quantity::Angle => "rad",
            Quantity::Dimensionless => "1",
        }
    }

    /// The units penfit accepts for this quantity, as column-name suffixes.
    pub fn accepted_suffixes(self) -> Vec<&'static str> {
        UNITS.iter().filter(|u| u.quantity == self).map(|u| u.suffix).collect()
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Quantity::Length => "length",
            Quantity::Time => "time",
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
            Quantity::Mass => "mass",
            Quantity::Density => "density",
            Quantity::Pressure => "pressure",
            Quantity::Angle => "angle",
            Quantity::Dimensionless => "dimensionless",
        };
        f.write_str(name)
    }
}

/// A unit: its quantity and the factor `mul / div` that takes a value in it to SI.
///
/// Sub-units divide by an exact integer (3.6 g is 3.6 / 1000 kg, correctly
/// rounded) instead of multiplying by an inexact 1e-3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// What it measures.
    pub quantity: Quantity,
    mul: f64,
    div: f64,
    /// How it is written in a column name (`km_s`).
    pub suffix: &'static str,
    /// How it is written after a number (`km/s`).
    pub symbol: &'static str,
}

impl Unit {
    /// Converts a value in this unit to SI.
    pub fn to_si(&self, value: f64) -> f64 {
        value * self.mul / self.div
    }
    /// Converts an SI value to this unit.
    pub fn from_si(&self, value: f64) -> f64 {
        value * self.div / self.mul
    }
    /// Whether it is SI or a decimal multiple of it (km/s, g, MPa), not a
    /// customary unit (ft/s, gr, ksi) or an angle in degrees.
    pub fn is_metric(&self) -> bool {
        let exponent = (self.mul / self.div).log10();
        (exponent - exponent.round()).abs() < 1e-9
    }

    /// The SI value of one of this unit.
    pub fn factor(&self) -> f64 {
        self.mul / self.div
    }
}

macro_rules! unit {
    ($q:ident, $mul:expr, $div:expr, $suffix:expr, $symbol:expr) => {
        Unit {
            quantity: Quantity::$q,
            mul: $mul,
            div: $div,
            suffix: $suffix,
            symbol: $symbol,
        }
    };
}

/// Every unit penfit knows. Longer suffixes come first so that `km_s` is matched
/// before `s`.
pub const UNITS: &[Unit] = &[
    unit!(Acceleration, 1.0, 1.0, "m_s2", "m/s^2"),
    unit!(Acceleration, 1e3, 1.0, "km_s2", "km/s^2"),
    unit!(Acceleration, 1e6, 1.0, "mm_us2", "mm/us^2"),
    unit!(Density, 1.0, 1.0, "kg_m3", "kg/m^3"),
    unit!(Density, 1e3, 1.0, "g_cm3", "g/cm^3"),
    unit!(Velocity, 1.0, 1.0, "m_s", "m/s"),
    unit!(Velocity, 1e3, 1.0, "km_s", "km/s"),
    unit!(Velocity, 1e3, 1.0, "mm_us", "mm/us"),
    unit!(Pressure, 1e9, 1.0, "gpa", "GPa"),
    unit!(Pressure, 1e6, 1.0, "mpa", "MPa"),
    unit!(Pressure, 1.0, 1.0, "pa", "Pa"),
    unit!(Length, 1.0, 1e3, "mm", "mm"),
    unit!(Length, 1.0, 1e6, "um", "um"),
    unit!(Length, 1.0, 1e2, "cm", "cm"),
    unit!(Length, 1.0, 1.0, "m", "m"),
    unit!(Time, 1.0, 1e6, "us", "us"),
    unit!(Time, 1.0, 1e3, "ms", "ms"),
    unit!(Time, 1.0, 1e9, "ns", "ns"),
    unit!(Time, 1.0, 1.0, "s", "s"),
    unit!(Mass, 1.0, 1e3, "g", "g"),
    unit!(Mass, 1.0, 1e6, "mg", "mg"),
    unit!(Mass, 1.0, 1.0, "kg", "kg"),
    unit!(Mass, 1e3, 1.0, "t", "t"),
    // The units of range data in the US customary system, by their exact
    // definitions: 1 in = 25.4 mm, 1 ft = 12 in, 1 lb = 0.45359237 kg,
    // 1 gr = 1/7000 lb, 1 oz = 1/16 lb, 1 psi = 1 lbf/in^2 with g_n = 9.80665 m/s^2.
    unit!(Velocity, 0.3048, 1.0, "ft_s", "ft/s"),
    unit!(Length, 0.0254, 1.0, "in", "in"),
    unit!(Length, 0.3048, 1.0, "ft", "ft"),
    unit!(Mass, 0.45359237, 7000.0, "gr", "gr"),
    unit!(Mass, 0.45359237, 1.0, "lb", "lb"),
    unit!(Mass, 0.45359237, 16.0, "oz", "oz"),
    unit!(Pressure, 0.45359237 * 9.80665, 0.0254 * 0.0254, "psi", "psi"),
    unit!(Pressure, 0.45359237 * 9.80665 * 1e3, 0.0254 * 0.0254, "ksi", "ksi"),
    unit!(Density, 0.45359237, 0.0254 * 0.0254 * 0.0254, "lb_in3", "lb/in^3"),
    unit!(Angle, std::f64::consts::PI, 180.0, "deg", "deg"),
    unit!(Angle, 1.0, 1.0, "rad", "rad"),
];

/// Looks a unit up by its column-name suffix (`km_s`) or its symbol (`km/s`),
/// ignoring case.
pub fn lookup(name: &str) -> Option<Unit> {
    let n = name
        .trim()
        .to_ascii_lowercase()
        .replace("m3", "m^3")
        .replace("cm^3", "cm3");
    UNITS.iter().copied().find(|u| {
        u.suffix.eq_ignore_ascii_case(name.trim())
            || u.symbol.eq_ignore_ascii_case(name.trim())
            || u.symbol.to_ascii_lowercase() == n
            || u.symbol.replace("^", "").eq_ignore_ascii_case(name.trim())
    })
}

/// Splits a column name such as `impact_velocity_km_s` into its base
/// (`impact_velocity`) and unit (`km/s`). The longest matching unit suffix wins.
/// Returns `None` for the unit if no known suffix follows an underscore.
pub fn split_column(name: &str) -> (&str, Option<Unit>) {
    let lower = name.to_ascii_lowercase();
    let mut best: Option<(usize, Unit)> = None;
    for u in UNITS {
        let tail = format!("_{}", u.suffix);
        if lower.ends_with(&tail) && best.is_none_or(|(len, _)| tail.len() > len) {
            best = Some((tail.len(), *u));
        }
    }
    match best {
        Some((len, u)) => (&name[..name.len() - len], Some(u)),
        None => (name, None),
    }
}

/// Parses "6.4mm", "1.2 km/s" or "3.6 g" as a value of `quantity`, in SI.
///
/// # Errors
/// [`ParseError`] naming the expected units when the number or the unit is
/// not understood, or the unit measures something else.
pub fn parse_quantity(text: &str, quantity: Quantity) -> Result<f64, ParseError> {
    let refuse = |message: String| ParseError::new(ParseKind::Quantity, message);
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(t.len());
    // An 'e' that starts a unit name would be swallowed; no unit here starts with e.
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| refuse(format!("'{text}' is not a number followed by a unit of {quantity}")))?;
    let unit = unit.trim();
    if unit.is_empty() {
        if quantity == Quantity::Dimensionless {
            return Ok(value);
        }
        return Err(refuse(format!(
            "'{text}' has no unit; a {quantity} needs one of: {}",
            symbols(quantity)
        )));
    }
    match lookup(unit) {
        Some(u) if u.quantity == quantity => Ok(u.to_si(value)),
        _ => Err(refuse(format!(
            "'{unit}' in '{text}' is not a unit of {quantity}; use one of: {}",
            symbols(quantity)
        ))),
    }
}

fn symbols(quantity: Quantity) -> String {
    UNITS
        .iter()
        .filter(|u| u.quantity == quantity)
        .map(|u| u.symbol)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A number as a person would write it in a message: `1e308`, not 309
/// digits, and `3.6` as it is.
pub fn compact(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_units_are_told_from_customary_ones() {
        for u in [
            "m/s", "km/s", "g", "kg", "mg", "mm", "um", "GPa", "MPa", "Pa", "g/cm^3", "kg/m^3", "us", "t",
        ] {
            assert!(lookup(u).unwrap().is_metric(), "{u}");
        }
        for u in ["ft/s", "gr", "lb", "oz", "in", "ft", "psi", "ksi", "lb/in^3", "deg"] {
            assert!(!lookup(u).unwrap().is_metric(), "{u}");
        }
    }

    #[test]
    fn column_names_carry_their_units() {
        let (base, unit) = split_column("impact_velocity_km_s");
        assert_eq!(base, "impact_velocity");
        assert_eq!(unit.unwrap().factor(), 1e3);
        let (base, unit) = split_column("t_us");
        assert_eq!((base, unit.unwrap().quantity), ("t", Quantity::Time));
        let (base, unit) = split_column("density_kg_m3");
        assert_eq!((base, unit.unwrap().quantity), ("density", Quantity::Density));
        let (base, unit) = split_column("deceleration_m_s2");
        assert_eq!((base, unit.unwrap().quantity), ("deceleration", Quantity::Acceleration));
        assert_eq!(split_column("poisson_ratio").1, None);
    }

    #[test]
    fn quantities_parse_with_units() {
        assert_eq!(parse_quantity("6.4mm", Quantity::Length).unwrap(), 6.4e-3);
        assert_eq!(parse_quantity("1.2 km/s", Quantity::Velocity).unwrap(), 1200.0);
        assert_eq!(parse_quantity("3.6g", Quantity::Mass).unwrap(), 3.6e-3);
        assert_eq!(parse_quantity("0.4GPa", Quantity::Pressure).unwrap(), 0.4e9);
        assert_eq!(parse_quantity("2710kg/m3", Quantity::Density).unwrap(), 2710.0);
        assert!(parse_quantity("6.4", Quantity::Length)
            .unwrap_err()
            .message
            .contains("mm"));
        assert!(parse_quantity("6.4 kg", Quantity::Length)
            .unwrap_err()
            .message
            .contains("not a unit of length"));
    }
}
