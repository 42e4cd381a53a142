//! SPH throughput: particle-steps per second on all cores for the
//! plane-strain solid, one step = two rate evaluations (the midpoint rule,
//! `Settings`' default) or one (`Integrator::Verlet`, a penetration shot's
//! default) plus a neighbour search. Run: `cargo
//! bench --bench sph`; particle-steps/s = particles x steps / the time shown
//! (criterion prints it as elements/s).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use penfit::sph::eos::Eos;
use penfit::sph::solid::{Integrator, Material, Particles, Settings, Simulation};

fn benches(c: &mut Criterion) {
    // Aluminium-1 (Shaw 2012 Table 1) with Mie-Gruneisen (Meyers 1994) and a
    // strength, a 100 x 100 block with a velocity gradient so it yields.
    let material = Material {
        eos: Eos::MieGruneisen {
            rho0: 2710.0,
            c0: 5350.0,
            s: 1.34,
            gamma0: 2.0,
        },
        shear_modulus: 25.9e9,
        yield_stress: 0.4e9,
        tension_cutoff: f64::INFINITY,
    };
    let dx = 0.2e-3;
    let mut p = Particles::lattice(100, 100, dx, 0.0, 0.0, 2710.0);
    for i in 0..p.len() {
        p.vy[i] = -500.0 * (-(p.x[i] / 5e-3).powi(2)).exp() * (p.y[i] / 20e-3);
    }
    let n = p.len();
    let steps = 10;
    let mut g = c.benchmark_group("SPH plane strain, 10,000 particles");
    g.sample_size(10);
    g.throughput(Throughput::Elements((n * steps) as u64));
    for (name, integrator) in [
        ("10 steps, all cores", Integrator::Midpoint),
        ("10 Verlet steps, all cores", Integrator::Verlet),
    ] {
        let settings = Settings {
            integrator,
            ..Settings::default()
        };
        let mut sim = Simulation::new(p.clone(), dx, material, settings).unwrap();
        let dt = sim.stable_step();
        g.bench_function(name, |b| {
            b.iter(|| {
                for _ in 0..steps {
                    sim.step(dt);
                }
                black_box(sim.time)
            })
        });
    }
    g.finish();
}

criterion_group!(sph, benches);
criterion_main!(sph);
