//! Speed of the physics core. Run: `cargo bench --bench physics`.
//! The numbers go in docs/benchmarks.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use penfit::b0::LawLibrary;
use penfit::nose::{Flat, Nose};
use penfit::{A0Law, PreparedScene, Projectile, Scene, Solver, SolverChoice, TargetLibrary};

fn scene(law: &str) -> PreparedScene {
    let target = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
    let law = LawLibrary::shipped().resolve(law, Some("aluminium-1")).unwrap();
    let p = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap();
    PreparedScene::new(Scene::new(target, p, vec![], law, A0Law::Bishop)).unwrap()
}

fn benches(c: &mut Criterion) {
    let quartic = scene("quartic");
    let (motion, _, _) = quartic.motion(1500.0).unwrap();
    c.bench_function("closed-form Lf+tf, motion prepared", |b| {
        b.iter(|| black_box(black_box(&motion).solve(SolverChoice::Auto, 1e-10).unwrap()))
    });
    c.bench_function("closed-form Lf, law and nose prepared (quartic b0 at v0)", |b| {
        b.iter(|| black_box(quartic.depth(black_box(1500.0)).unwrap()))
    });
    // For scale: the closed form needs a logarithm, and here is what the C
    // library's alone costs in the same harness.
    c.bench_function("reference: one f64::ln (the C library's logarithm)", |b| {
        b.iter(|| black_box(black_box(3.25f64).ln()))
    });
    // The same call over a sweep of speeds, as `predict --speeds`, the report and
    // the Monte Carlo make it: criterion's time / 1024 is the cost of one Lf when
    // consecutive calls may overlap in the processor.
    let speeds: Vec<f64> = (0..1024).map(|i| 500.0 + 2000.0 * i as f64 / 1023.0).collect();
    let mut g = c.benchmark_group("closed-form Lf over 1024 speeds, law and nose prepared");
    g.throughput(Throughput::Elements(speeds.len() as u64));
    g.bench_function("quartic b0, one call each", |b| {
        b.iter(|| {
            for &v in black_box(&speeds) {
                black_box(quartic.depth(v).unwrap());
            }
        })
    });
    let mut out = vec![0.0; speeds.len()];
    g.bench_function("quartic b0, one sweep (PreparedScene::depths_into)", |b| {
        b.iter(|| quartic.depths_into(black_box(&speeds), black_box(&mut out)).unwrap())
    });
    g.finish();
    c.bench_function("closed-form predict (b0 law, warnings, Lf, tf)", |b| {
        b.iter(|| black_box(quartic.predict(black_box(1500.0)).unwrap()))
    });
    let md = scene("masri-durban");
    let (md_motion, _, _) = md.motion(1500.0).unwrap();
    c.bench_function("Masri-Durban quadrature Lf+tf to 1e-10", |b| {
        b.iter(|| black_box(black_box(&md_motion).solve(SolverChoice::Auto, 1e-10).unwrap()))
    });
    c.bench_function("Masri-Durban ODE Lf+tf to 1e-10", |b| {
        b.iter(|| {
            black_box(
                black_box(&md_motion)
                    .solve(SolverChoice::Force(Solver::Ode), 1e-10)
                    .unwrap(),
            )
        })
    });
    c.bench_function("1000-sample history, closed form", |b| {
        b.iter(|| black_box(motion.history(1000, None, SolverChoice::Auto, 1e-10).unwrap()))
    });
    c.bench_function("1000-sample history, Masri-Durban ODE 1e-10", |b| {
        b.iter(|| black_box(md_motion.history(1000, None, SolverChoice::Auto, 1e-10).unwrap()))
    });
}

criterion_group!(physics, benches);
criterion_main!(physics);
