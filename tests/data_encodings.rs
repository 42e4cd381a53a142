//! Files as other programs write them: a CSV with a byte-order mark, CRLF line
//! ends and blank lines at the end reads exactly as the plain file does, and a
//! Parquet column is taken for a number only when its type holds numbers.

mod common;

use common::{penfit, repo};
use penfit::data::{load, Dataset, LoadOptions};
use polars::prelude::*;

const SHOTS: &str = "tests/data/good/shots.csv";

fn load_ok(path: &std::path::Path) -> Dataset {
    let (data, problems) = load(&[path], &LoadOptions::default()).unwrap_or_else(|p| panic!("{p:?}"));
    assert!(problems.is_empty(), "{problems:?}");
    data
}

fn same_numbers(a: &Dataset, b: &Dataset) {
    assert_eq!(a.shots.len(), b.shots.len());
    for (x, y) in a.shots.iter().zip(&b.shots) {
        assert_eq!(x.id, y.id);
        assert_eq!(x.projectile.mass(), y.projectile.mass());
        assert_eq!(x.impact_velocity, y.impact_velocity);
        assert_eq!(
            x.final_depth.map(|d| d.value),
            y.final_depth.map(|d| d.value),
            "{}",
            x.id
        );
    }
}

#[test]
fn a_bom_crlf_and_trailing_blank_lines_read_as_the_plain_file() {
    let plain = std::fs::read_to_string(repo(SHOTS)).unwrap();
    let mut excel = b"\xEF\xBB\xBF".to_vec();
    excel.extend(plain.replace('\n', "\r\n").as_bytes());
    excel.extend(b"\r\n\r\n  \r\n");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("excel.csv");
    std::fs::write(&path, &excel).unwrap();
    let a = load_ok(&repo(SHOTS));
    let b = load_ok(&path);
    assert!(!a.shots.is_empty());
    same_numbers(&a, &b);
}

/// The good shots table as a DataFrame.
fn shots() -> DataFrame {
    CsvReadOptions::default()
        .with_has_header(true)
        .try_into_reader_with_file_path(Some(repo(SHOTS)))
        .unwrap()
        .finish()
        .unwrap()
}

/// The good shots table with `mass_g` replaced by `mass`.
fn shots_with_mass(mass: Column) -> DataFrame {
    let mut df = shots();
    df.with_column(mass).unwrap();
    df
}

fn write_parquet(dir: &std::path::Path, name: &str, mut df: DataFrame) -> std::path::PathBuf {
    let path = dir.join(name);
    let file = std::fs::File::create(&path).unwrap();
    ParquetWriter::new(file).finish(&mut df).unwrap();
    path
}

#[test]
fn a_boolean_parquet_column_is_not_read_as_a_mass() {
    let dir = tempfile::tempdir().unwrap();
    let rows = shots().height();
    let mass = Column::new("mass_g".into(), vec![true; rows]);
    let path = write_parquet(dir.path(), "bool.parquet", shots_with_mass(mass));
    let out = penfit()
        .current_dir(dir.path())
        .args(["data", "check"])
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    let line = format!(
        "error: {}, column 'mass_g': the column holds bool values; expected numbers (floating-point, integer or decimal)",
        path.display()
    );
    assert!(text.lines().any(|l| l == line), "expected\n{line}\ngot\n{text}");
}

#[test]
fn a_decimal_parquet_column_reads_as_its_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let rows = shots().height();
    let mass = Column::new("mass_g".into(), vec![3.6f64; rows])
        .cast(&DataType::Decimal(10, 3))
        .unwrap();
    let path = write_parquet(dir.path(), "decimal.parquet", shots_with_mass(mass));
    let data = load_ok(&path);
    assert_eq!(data.shots.len(), rows);
    for s in &data.shots {
        assert!((s.projectile.mass() - 3.6e-3).abs() < 1e-15, "{}", s.projectile.mass());
    }
}
