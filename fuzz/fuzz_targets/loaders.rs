//! Fuzzes every loader: the shots/history tables (as CSV and as Parquet, alone and
//! beside a valid shots table) and the two-column hydrocode reader. Any result is
//! fine; a panic, abort or hang is a bug.
//! Run: `cargo +nightly fuzz run loaders -- -max_total_time=600` (see README).
#![no_main]

use libfuzzer_sys::fuzz_target;
use penfit::data::{check, read_two_column, LoadOptions, TwoColumnOptions};

const SHOTS: &str = "shot_id,source,target,mass_g,diameter_mm,nose,friction,impact_velocity_m_s\ns1,sph,aluminium-1,3.6,6.4,flat,0,1000\n";

fuzz_target!(|data: &[u8]| {
    let dir = tempfile::tempdir().unwrap();
    let shots = dir.path().join("shots.csv");
    std::fs::write(&shots, SHOTS).unwrap();
    let options = LoadOptions::default();
    for name in ["x.csv", "x.parquet"] {
        let p = dir.path().join(name);
        std::fs::write(&p, data).unwrap();
        let _ = check(&[p.clone()], &options);
        let _ = check(&[shots.clone(), p.clone()], &options);
    }
    let p = dir.path().join("x.txt");
    std::fs::write(&p, data).unwrap();
    let units = TwoColumnOptions {
        time_unit: penfit::units::lookup("us").unwrap(),
        depth_unit: penfit::units::lookup("mm").unwrap(),
    };
    let _ = read_two_column(&p, &units);
});
