//! Every unit in penfit's table against an independent value of its SI
//! factor (SI prefixes; NIST SP 811 appendix B for the US customary units),
//! and the ballistician's units as a user writes them.

use penfit::units::{lookup, parse_quantity, split_column, Quantity, UNITS};

/// (suffix, quantity, SI value of one unit), written out independently of
/// src/units.rs.
const EXPECTED: &[(&str, Quantity, f64)] = &[
    ("m_s2", Quantity::Acceleration, 1.0),
    ("km_s2", Quantity::Acceleration, 1000.0),
    ("mm_us2", Quantity::Acceleration, 1.0e6),
    ("kg_m3", Quantity::Density, 1.0),
    ("g_cm3", Quantity::Density, 1000.0),
    ("lb_in3", Quantity::Density, 27_679.904_710_203_12),
    ("m_s", Quantity::Velocity, 1.0),
    ("km_s", Quantity::Velocity, 1000.0),
    ("mm_us", Quantity::Velocity, 1000.0),
    ("ft_s", Quantity::Velocity, 0.3048),
    ("gpa", Quantity::Pressure, 1.0e9),
    ("mpa", Quantity::Pressure, 1.0e6),
    ("pa", Quantity::Pressure, 1.0),
    ("psi", Quantity::Pressure, 6_894.757_293_168_361),
    ("ksi", Quantity::Pressure, 6_894_757.293_168_361),
    ("mm", Quantity::Length, 0.001),
    ("um", Quantity::Length, 1.0e-6),
    ("cm", Quantity::Length, 0.01),
    ("m", Quantity::Length, 1.0),
    ("in", Quantity::Length, 0.0254),
    ("ft", Quantity::Length, 0.3048),
    ("us", Quantity::Time, 1.0e-6),
    ("ms", Quantity::Time, 0.001),
    ("ns", Quantity::Time, 1.0e-9),
    ("s", Quantity::Time, 1.0),
    ("g", Quantity::Mass, 0.001),
    ("mg", Quantity::Mass, 1.0e-6),
    ("kg", Quantity::Mass, 1.0),
    ("t", Quantity::Mass, 1000.0),
    ("gr", Quantity::Mass, 6.479_891e-5),
    ("lb", Quantity::Mass, 0.453_592_37),
    ("oz", Quantity::Mass, 0.028_349_523_125),
    ("deg", Quantity::Angle, 0.017_453_292_519_943_295),
    ("rad", Quantity::Angle, 1.0),
];

#[test]
fn every_unit_has_its_independent_si_factor() {
    assert_eq!(
        UNITS.len(),
        EXPECTED.len(),
        "a unit is in the table but not checked here"
    );
    for &(suffix, quantity, si) in EXPECTED {
        let u = lookup(suffix).unwrap_or_else(|| panic!("{suffix} is not a unit"));
        assert_eq!(u.suffix, suffix);
        assert_eq!(u.quantity, quantity, "{suffix}");
        assert!(
            (u.factor() - si).abs() <= 1e-15 * si,
            "{suffix}: {} against {si}",
            u.factor()
        );
        // Round trip through the unit.
        assert!((u.from_si(u.to_si(3.7)) - 3.7).abs() < 1e-14, "{suffix}");
        // As a column suffix and by its symbol.
        let column = format!("x_{suffix}");
        let (base, found) = split_column(&column);
        assert_eq!((base, found.map(|f| f.suffix)), ("x", Some(suffix)));
        assert_eq!(lookup(u.symbol).map(|f| f.suffix), Some(suffix), "{}", u.symbol);
    }
}

#[test]
fn range_data_in_grains_inches_feet_per_second_and_pounds_read() {
    // A 55 gr bullet at 3240 ft/s, 0.224 in across; a 1 lb fragment.
    assert!((parse_quantity("55gr", Quantity::Mass).unwrap() - 3.563_940_05e-3).abs() < 1e-12);
    assert!((parse_quantity("3240 ft/s", Quantity::Velocity).unwrap() - 987.552).abs() < 1e-9);
    assert!((parse_quantity("0.224in", Quantity::Length).unwrap() - 5.6896e-3).abs() < 1e-15);
    assert_eq!(parse_quantity("1lb", Quantity::Mass).unwrap(), 0.453_592_37);
    // A 2 oz steel sphere: 56.699 g (NIST SP 811: 1 oz = 28.349 523 125 g).
    assert!((parse_quantity("2oz", Quantity::Mass).unwrap() - 0.056_699_046_25).abs() < 1e-15);
    assert!((parse_quantity("60ksi", Quantity::Pressure).unwrap() - 413.685_437_59e6).abs() < 1.0);
    let (base, unit) = split_column("impact_velocity_ft_s");
    assert_eq!((base, unit.map(|u| u.factor())), ("impact_velocity", Some(0.3048)));
}
