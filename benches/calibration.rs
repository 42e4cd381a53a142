//! Speed of the calibrated laws: one law fit with its model error on 20 shots,
//! and `penfit validate` on the shipped Forrestal experiments by nose.
//! Run: `cargo bench --bench calibration`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use penfit::data::{load, LoadOptions};
use penfit::fit::selection_study::synthetic_observation;
use penfit::fit::validate::{validate, GroupBy};
use penfit::fit::{
    fit_depth_law, observations, DepthLawOptions, DepthObservation, LawForm, SelectionRule, DEFAULT_FORMS,
};
use penfit::A0Law;

/// Twenty flat-nose shots into aluminium-1 on Shaw's linear law, with a 4%
/// scatter in depth from a fixed pattern.
fn twenty_shots() -> Vec<DepthObservation> {
    (0..20)
        .map(|i| {
            let v0 = 500.0 + 2000.0 * i as f64 / 19.0;
            let mut o = synthetic_observation(format!("s{i}"), v0, -0.1971 * v0 / 1e3 + 1.2854);
            o.depth *= (0.04 * ((i * 7919) % 13) as f64 / 6.0 - 0.04).exp();
            o.depth_sd = 0.005 * o.depth;
            o
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let shots = twenty_shots();
    let options = DepthLawOptions::default();
    c.bench_function("linear law with model error (REML, tau interval), 20 shots", |b| {
        b.iter(|| black_box(fit_depth_law(&shots, LawForm::Polynomial(1), &options).unwrap()))
    });
    let (d, _) = load(
        &[std::path::PathBuf::from("data/forrestal1988/shots.csv")],
        &LoadOptions::default(),
    )
    .unwrap();
    let all: Vec<_> = d.shots.iter().collect();
    let (obs, _) = observations(&all, &[], A0Law::Bishop);
    let mut g = c.benchmark_group("validate");
    g.sample_size(10);
    g.bench_function(
        "leave-one-nose-out, Forrestal 21 shots, six forms, leave-one-nose-out selection (the default)",
        |b| {
            b.iter(|| {
                black_box(
                    validate(
                        &obs,
                        GroupBy::Nose,
                        &DEFAULT_FORMS,
                        &options,
                        GroupBy::Nose.matching_rule(),
                    )
                    .unwrap(),
                )
            })
        },
    );
    g.bench_function(
        "leave-one-nose-out, Forrestal 21 shots, six forms, LOO selection",
        |b| b.iter(|| black_box(validate(&obs, GroupBy::Nose, &DEFAULT_FORMS, &options, SelectionRule::Loo).unwrap())),
    );
    g.finish();
}

criterion_group!(calibration, benches);
criterion_main!(calibration);
