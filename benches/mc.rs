//! Monte Carlo throughput: closed-form samples per second on all cores.
//! Run: `cargo bench --bench mc`; samples/s = 1,048,576 / the time shown (the
//! band statistics included), and (sample, speed) pairs per second on a grid.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use penfit::b0::LawLibrary;
use penfit::mc::{propagate, Dist, LawDraw, McInputs, McOptions};
use penfit::nose::{Flat, Nose};
use penfit::A0Law;

fn benches(c: &mut Criterion) {
    let inputs = McInputs {
        speeds: vec![1500.0],
        v0_scatter: Dist::Normal { mean: 0.0, sd: 10.0 },
        mass: Dist::Normal { mean: 3.6e-3, sd: 2e-5 },
        diameter: Dist::Fixed(6.4e-3),
        density: Dist::Fixed(2710.0),
        youngs_modulus: Dist::Fixed(68.9e9),
        poisson_ratio: Dist::Fixed(0.33),
        yield_stress: Dist::LogNormal {
            median: 0.4e9,
            sigma: 0.05,
        },
        friction: Dist::Fixed(0.0),
        nose: Nose::Flat(Flat),
        a0: A0Law::Bishop,
        law: LawDraw::Fixed(LawLibrary::shipped().resolve("quartic-0.4gpa", None).unwrap()),
        model_error: penfit::mc::ModelErrorDraw::None,
    };
    let samples = 1 << 20;
    let options = McOptions::default().with_samples(samples).unwrap();
    let mut g = c.benchmark_group("Monte Carlo, closed form, 3 random inputs");
    g.sample_size(10);
    g.throughput(Throughput::Elements(samples as u64));
    g.bench_function("1,048,576 samples, all cores", |b| {
        b.iter(|| black_box(propagate(&inputs, &options, &|_, _| {}).unwrap()))
    });
    g.finish();
    // With E drawn too, A0 needs a logarithm per sample again (with E and nu
    // fixed and Y0 lognormal it is taken once, less the draw's sigma z).
    let drawn_e = McInputs {
        youngs_modulus: Dist::Normal { mean: 68.9e9, sd: 1e9 },
        ..inputs.clone()
    };
    let mut g = c.benchmark_group("Monte Carlo, closed form, 4 random inputs (E drawn too)");
    g.sample_size(10);
    g.throughput(Throughput::Elements(samples as u64));
    g.bench_function("1,048,576 samples, all cores", |b| {
        b.iter(|| black_box(propagate(&drawn_e, &options, &|_, _| {}).unwrap()))
    });
    g.finish();
    // A grid of 8 speeds shares each sample's draws (common random numbers):
    // throughput counts one (sample, speed) pair as one element.
    let grid = McInputs {
        speeds: (1..=8).map(|i| 312.5 * i as f64).collect(),
        ..inputs
    };
    let samples = 1 << 18;
    let options = McOptions::default().with_samples(samples).unwrap();
    let mut g = c.benchmark_group("Monte Carlo, closed form, 3 random inputs, 8 speeds");
    g.sample_size(10);
    g.throughput(Throughput::Elements((samples * 8) as u64));
    g.bench_function("262,144 samples x 8 speeds, all cores", |b| {
        b.iter(|| black_box(propagate(&grid, &options, &|_, _| {}).unwrap()))
    });
    g.finish();
}

criterion_group!(mc, benches);
criterion_main!(mc);
