//! Fuzzes the parsers behind the command-line flags: quantities with units,
//! distributions, speed lists and ranges, law forms, noses, A0 laws and
//! shards. Any result is fine; a panic, abort or hang is a bug.
//! Run: `cargo +nightly fuzz run flags -- -max_total_time=600`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use penfit::fit::LawForm;
use penfit::mc::Dist;
use penfit::nose::Nose;
use penfit::scene_spec::parse_speeds;
use penfit::units::{parse_quantity, Quantity};
use penfit::A0Law;

const QUANTITIES: [Quantity; 7] = [
    Quantity::Length,
    Quantity::Mass,
    Quantity::Velocity,
    Quantity::Time,
    Quantity::Pressure,
    Quantity::Density,
    Quantity::Dimensionless,
];

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for q in QUANTITIES {
        let _ = parse_quantity(text, q);
        if let Ok(d) = Dist::parse(text, q) {
            let _ = d.mean();
            let _ = d.validate();
        }
    }
    let _ = parse_speeds(text);
    let _ = LawForm::parse(text);
    let _ = Nose::parse(text, 6.4e-3);
    let _ = A0Law::parse(text);
    let _ = penfit::sph::sweep::parse_shard(text);
    for form in text.split(',') {
        let _ = LawForm::parse(form);
    }
});
