//! Loading a 1,000,000-row history table, CSV and Parquet.
//! Run: `cargo bench --bench loader`. The files are generated into a temporary
//! folder first (about 40 MB of CSV).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use penfit::data::{load, write_dataset, Dataset, Format, LoadOptions, Shot, ShotHistory, Source};
use penfit::nose::{Flat, Nose};
use penfit::{Projectile, TargetLibrary};

fn big_dataset(rows: usize, shots: usize) -> Dataset {
    let target = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
    let per = rows / shots;
    let shots = (0..shots)
        .map(|k| Shot {
            id: format!("s{k:03}"),
            source: Source::Sph,
            target: target.clone(),
            projectile: Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap(),
            impact_velocity: 1000.0,
            history: Some(ShotHistory {
                time: (0..per).map(|i| i as f64 * 5e-11).collect(),
                depth: (0..per)
                    .map(|i| 1e-3 * (i as f64 * 5e-8).sqrt() + i as f64 * 5e-8)
                    .collect(),
                velocity: Some((0..per).map(|i| 1000.0 - i as f64 * 1e-3).collect()),
                deceleration: None,
            }),
            final_depth: None,
            stop_time: None,
            depth_noise: Some(1e-6),
            file: String::new(),
        })
        .collect();
    Dataset { shots, files: vec![] }
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let data = big_dataset(1_000_000, 100);
    let csv = write_dataset(&data, dir.path(), "big", Format::Csv, false).unwrap();
    let parquet = write_dataset(&data, dir.path(), "big", Format::Parquet, false).unwrap();
    let options = LoadOptions::default();
    let mut g = c.benchmark_group("load 1,000,000-row history (100 shots)");
    g.sample_size(10);
    g.bench_function("csv", |b| b.iter(|| black_box(load(&csv, &options).unwrap())));
    g.bench_function("parquet", |b| b.iter(|| black_box(load(&parquet, &options).unwrap())));
    g.finish();
}

criterion_group!(loader, benches);
criterion_main!(loader);
