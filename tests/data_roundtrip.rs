//! Write, read and compare (CSV and Parquet); the loaders never panic on random
//! bytes or on random mutations of valid files.

mod common;

use common::repo;
use penfit::data::{load, write_dataset, Format, LoadOptions};
use proptest::prelude::*;

fn synthetic() -> penfit::data::Dataset {
    let files = [
        repo("data/synthetic/synthetic_shots.csv"),
        repo("data/synthetic/synthetic_histories.csv"),
    ];
    load(&files, &LoadOptions::default()).unwrap().0
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        ((a - b) / b.abs().max(1e-300)).abs()
    }
}

#[test]
fn round_trip_csv_and_parquet() {
    let mut data = synthetic();
    // Velocity and deceleration as an SPH run records them, so both columns
    // are written and read back.
    for shot in &mut data.shots {
        let h = shot.history.as_mut().unwrap();
        let t_end = *h.time.last().unwrap();
        h.velocity = Some(h.time.iter().map(|t| 1000.0 * (1.0 - t / t_end) + 1.0).collect());
        h.deceleration = Some(h.time.iter().map(|t| 2.5e7 + 1e12 * t).collect());
    }
    for format in [Format::Csv, Format::Parquet] {
        let dir = tempfile::tempdir().unwrap();
        let written = write_dataset(&data, dir.path(), "rt", format, false).unwrap();
        let (back, problems) = load(&written, &LoadOptions::default()).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(back.shots.len(), data.shots.len());
        for (a, b) in data.shots.iter().zip(&back.shots) {
            assert_eq!(a.id, b.id);
            assert_eq!(a.source, b.source);
            assert_eq!(a.target.name(), b.target.name());
            assert!(rel(a.projectile.mass(), b.projectile.mass()) < 1e-12);
            assert!(rel(a.impact_velocity, b.impact_velocity) < 1e-12);
            let (ha, hb) = (a.history.as_ref().unwrap(), b.history.as_ref().unwrap());
            assert_eq!(ha.len(), hb.len());
            let (va, vb) = (
                ha.velocity.as_ref().unwrap(),
                hb.velocity.as_ref().expect("velocity read back"),
            );
            let (da, db) = (
                ha.deceleration.as_ref().unwrap(),
                hb.deceleration.as_ref().expect("deceleration read back"),
            );
            for i in 0..ha.len() {
                assert!(
                    rel(ha.time[i], hb.time[i]) < 1e-11 && rel(ha.depth[i], hb.depth[i]) < 1e-11,
                    "{format:?} {i}"
                );
                assert!(rel(va[i], vb[i]) < 1e-11 && rel(da[i], db[i]) < 1e-11, "{format:?} {i}");
            }
            assert!(rel(a.final_depth.unwrap().value, b.final_depth.unwrap().value) < 1e-11);
            assert_eq!(a.stop_time.unwrap().uncertainty, b.stop_time.unwrap().uncertainty);
        }
        // A second write refuses to overwrite, naming the first file it would replace.
        let e = write_dataset(&data, dir.path(), "rt", format, false).unwrap_err();
        assert_eq!(e.existing(), Some(written[0].as_path()), "{e}");
    }
}

fn try_load(name: &str, bytes: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    let shots = repo("tests/data/good/shots.csv");
    // Alone and beside a valid shots table: any result is fine, a panic is not.
    let _ = penfit::data::check(std::slice::from_ref(&p), &LoadOptions::default());
    let _ = penfit::data::check(&[shots, p.clone()], &LoadOptions::default());
    let opts = penfit::data::TwoColumnOptions {
        time_unit: penfit::units::lookup("us").unwrap(),
        depth_unit: penfit::units::lookup("mm").unwrap(),
    };
    let _ = penfit::data::read_two_column(&p, &opts);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), parquet in any::<bool>()) {
        try_load(if parquet { "x.parquet" } else { "x.csv" }, &bytes);
    }

    #[test]
    fn mutated_valid_files_never_panic(
        which in 0usize..3,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let (name, path) = [
            ("s.csv", "tests/data/good/shots.csv"),
            ("h.csv", "tests/data/bad/slope_mismatch.csv"),
            ("s.parquet", "data/synthetic/synthetic_shots.parquet"),
        ][which];
        let mut bytes = std::fs::read(repo(path)).unwrap();
        for (i, b) in edits {
            let k = i.index(bytes.len());
            bytes[k] = b;
        }
        let keep = cut.index(bytes.len() + 1);
        bytes.truncate(keep.max(bytes.len() / 2));
        try_load(name, &bytes);
    }
}
