//! Speed of the fits. Run: `cargo bench --bench fit`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use penfit::b0::LawLibrary;
use penfit::data::synth::{generate, SynthSpec};
use penfit::fit::{fit_law, fit_shot, B0Point, LawForm, ShotFitOptions};
use penfit::nose::{Flat, Nose};
use penfit::{Projectile, TargetLibrary};

fn benches(c: &mut Criterion) {
    let t = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
    let law = LawLibrary::shipped().resolve("quartic", Some("aluminium-1")).unwrap();
    let spec = SynthSpec {
        targets: vec![(t, law)],
        projectile: Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap(),
        speeds: vec![1500.0],
        depth_noise: 0.05e-3,
        time_resolution: 0.1e-6,
        samples: 1000,
        seed: 1,
    };
    let (data, _) = generate(&spec).unwrap();
    let shot = &data.shots[0];
    let quick = ShotFitOptions {
        profile: false,
        ..Default::default()
    };
    c.bench_function("fit b0 (Brent) to a 1000-sample history", |b| {
        b.iter(|| black_box(fit_shot(black_box(shot), &quick).unwrap()))
    });
    let both = ShotFitOptions {
        fit_a0: true,
        profile: false,
        ..Default::default()
    };
    c.bench_function("fit b0 and A0 (Gauss-Newton) to a 1000-sample history", |b| {
        b.iter(|| black_box(fit_shot(black_box(shot), &both).unwrap()))
    });
    let points: Vec<B0Point> = (0..9)
        .map(|i| {
            let v = 500.0 + 250.0 * i as f64;
            let u = v / 1e3;
            let b0 = 0.0019 * u.powi(4) - 0.0373 * u.powi(3) + 0.2860 * u * u - 1.0059 * u
                + 1.8603
                + 0.003 * ((i * 7) % 5) as f64;
            B0Point {
                shot_id: format!("s{i}"),
                v0: v,
                b0,
                se: Some(0.01),
            }
        })
        .collect();
    c.bench_function("fit a quartic law to 9 shots", |b| {
        b.iter(|| black_box(fit_law(black_box(&points), LawForm::Polynomial(4), 0.95).unwrap()))
    });
}

criterion_group!(fit, benches);
criterion_main!(fit);
