//! The at-rest interface stress study of the README (SPH section): a flat
//! punch of 6.4 mm driven into aluminium-1 (Shaw 2012, Table 1) at constant
//! speed to a depth, then, if asked, slowed linearly to rest and held still
//! ([`penfit::sph::indentation::Drive`]). It prints the mean interface stress
//! F/(pi R^2) in eight depth windows of the constant-speed part, over its
//! last 40%, and over each quarter and the second half of the hold (each
//! with the parts the artificial viscosity and the artificial stress make
//! and the rest, the stress's own push), with
//! the target's mean kinetic energy and the plastic work, the viscosity's
//! work, what the hold's damping took, the artificial stress's work on the
//! motion (sampled) and the contact's corrections in each quarter. Shaw's Table 2 has
//! 1.45-1.48 GPa when the nose comes to rest; Bishop's A0 Y0 is 1.4535 GPa.
//!
//! ```text
//! cargo run --release --example indent -- SPACING_MM SPEED_M_S DEPTH_MM ALPHA BETA TARGET_RADIUS_MM [RAMP_US HOLD_US [DAMPING_PER_MS]] [rigid] [as=EPS] [cutoff=GPA] [gamma=G0] [dd=DELTA] [ring] [midpoint|verlet] [map=STEM]
//! cargo run --release --example indent -- 0.4 100 16 1 2 20
//! cargo run --release --example indent -- 0.4 50 24 1 2 20 40 200 100 rigid
//! cargo run --release --example indent -- 0.4 50 24 1 2 20 40 200 rigid as=0.15
//! cargo run --release --example indent -- 0.4 50 16 1 2 40 40 300 rigid
//! ```
//! The last is the at-rest check of docs/sph.md with the shots' settings:
//! with velocity Verlet, the default, it reads 1.511 GPa over the second half
//! of the hold (+4.0% against A0 Y0) in about 7 minutes alone on 2 cores;
//! `midpoint` reads 1.549 GPa (+6.6%). The 40 mm radius matters, since a
//! 20 mm one held 9% less (docs/sph.md). DAMPING_PER_MS damps the target's velocities during the
//! hold ([`penfit::sph::indentation::Drive::damping`], in 1/ms); `as=` sets
//! the artificial stress's coefficient (0.15, the shots', unless given) and
//! `cutoff=` the tension cutoff in GPa (`inf` for none), `gamma=` Gruneisen's
//! Gamma0 (2 unless given; 0 makes the pressure blind to the internal
//! energy), `dd=` density diffusion's delta (delta-SPH; 0, none, unless
//! given). `ring` takes the ring-symmetric axial form
//! ([`penfit::sph::solid::AxialForm::RingSymmetric`]) instead of the default
//! hoop-source one. The integrator is velocity Verlet, one rate evaluation per
//! step ([`penfit::sph::solid::Integrator::Verlet`], the shots' default), at
//! CFL 0.3 (`verlet` names it); `midpoint` takes the two-evaluation midpoint
//! rule instead. `map=STEM` writes the target's particles when the hold began and
//! at its end (STEM_held.csv, STEM_end.csv, the shots' snapshot columns,
//! particles in the same order).
//! The target is twice as thick as its radius, with absorbing side and bottom
//! (or, with `rigid`, a free side on a rigid support), and the shots' default
//! tension cutoff (1.5 GPa) unless `cutoff=` is given.

use penfit::nose::{Flat, Nose};
use penfit::sph::eos::Eos;
use penfit::sph::indentation::Drive;
use penfit::sph::penetration::{aluminium, Penetration, DEFAULT_ARTIFICIAL_STRESS, DEFAULT_TENSION_CUTOFF};
use penfit::sph::solid::{AxialForm, Integrator, Material};

fn main() -> Result<(), String> {
    const USAGE: &str =
        "usage: indent SPACING_MM SPEED_M_S DEPTH_MM ALPHA BETA TARGET_RADIUS_MM [RAMP_US HOLD_US [DAMPING_PER_MS]] [rigid] [as=EPS] [cutoff=GPA] [gamma=G0] [dd=DELTA] [ring] [midpoint|verlet] [map=STEM]";
    // A free side and a rigid support instead of the absorbing walls, which
    // carry a static load only by letting the target drift (README, SPH);
    // the artificial stress's coefficient (the shots' 0.15 unless given) and the tension
    // cutoff (1.5 GPa unless given; inf for none).
    let (mut rigid, mut eps, mut cutoff) = (false, DEFAULT_ARTIFICIAL_STRESS, DEFAULT_TENSION_CUTOFF);
    let mut map = None;
    let mut gamma = None;
    let mut diffusion = 0.0;
    let mut axial_form = AxialForm::HoopSource;
    let mut integrator = penfit::sph::penetration::DEFAULT_INTEGRATOR;
    let mut numbers = Vec::new();
    for x in std::env::args().skip(1) {
        let value = |v: &str| v.parse::<f64>().map_err(|e| format!("{x:?}: {e}; {USAGE}"));
        if x == "rigid" {
            rigid = true;
        } else if x == "ring" {
            axial_form = AxialForm::RingSymmetric;
        } else if x == "midpoint" {
            integrator = Integrator::Midpoint;
        } else if x == "verlet" {
            integrator = Integrator::Verlet;
        } else if let Some(v) = x.strip_prefix("as=") {
            eps = value(v)?;
        } else if let Some(v) = x.strip_prefix("dd=") {
            diffusion = value(v)?;
        } else if let Some(v) = x.strip_prefix("gamma=") {
            gamma = Some(value(v)?);
        } else if let Some(v) = x.strip_prefix("map=") {
            map = Some(v.to_string());
        } else if let Some(v) = x.strip_prefix("cutoff=") {
            cutoff = value(v)? * 1e9;
        } else {
            numbers.push(value(&x)?);
        }
    }
    let a = numbers;
    let (&[dx, speed, depth, alpha, beta, radius], (ramp, hold, damping)) = match a.len() {
        6 => (a.first_chunk::<6>().ok_or(USAGE)?, (0.0, 0.0, 0.0)),
        8 => (a.first_chunk::<6>().ok_or(USAGE)?, (a[6], a[7], 0.0)),
        9 => (a.first_chunk::<6>().ok_or(USAGE)?, (a[6], a[7], a[8])),
        _ => return Err(USAGE.into()),
    };
    let mut material = aluminium(0.4e9);
    if let (Some(g), Eos::MieGruneisen { gamma0, .. }) = (gamma, &mut material.eos) {
        *gamma0 = g;
    }
    let scene = Penetration {
        // The tension floor: the shots' default, as `sph run` uses, unless
        // `cutoff=` gives another.
        material: Material {
            tension_cutoff: cutoff,
            ..material
        },
        mass: 1.0,
        diameter: 6.4e-3,
        nose: Nose::Flat(Flat),
        speed,
        spacing: dx * 1e-3,
        target_radius: radius * 1e-3,
        target_depth: 2.0 * radius * 1e-3,
        max_time: 1.0,
        cfl: 0.3,
        viscosity: (alpha, beta),
        acceleration_correction: 0.0,
        artificial_stress: eps,
        density_diffusion: diffusion,
        axial_form,
        integrator,
        absorbing: !rigid,
    };
    let drive = Drive {
        depth: depth * 1e-3,
        ramp: ramp * 1e-6,
        hold: hold * 1e-6,
        damping: damping * 1e3,
    };
    let start = std::time::Instant::now();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let run = scene.indent_states(&drive, threads).map_err(|e| e.to_string())?;
    if let Some(stem) = &map {
        // The target's particles when the hold began and at its end, in the
        // shots' snapshot form, to map what moved and flowed while held.
        for (what, state) in [("held", run.held.as_ref()), ("end", Some(&run.end))] {
            if let Some(p) = state {
                let file = format!("{stem}_{what}.csv");
                std::fs::write(&file, penfit::sph::snapshot::csv(p, &scene.material))
                    .map_err(|e| format!("{file}: {e}"))?;
                println!("wrote {file}");
            }
        }
    }
    let series = run.samples;
    let t_drive = drive.depth / speed;
    type Sample = penfit::sph::indentation::IndentSample;
    // The mean interface stress of the samples kept (GPa), and its parts
    // that the artificial viscosity and the artificial stress make.
    let means = |keep: &dyn Fn(&Sample) -> bool| {
        let w: Vec<&Sample> = series.iter().filter(|x| keep(x)).collect();
        let of = |f: fn(&Sample) -> f64| w.iter().map(|x| f(x)).sum::<f64>() / w.len().max(1) as f64 / 1e9;
        (of(|x| x.stress), of(|x| x.viscous_stress), of(|x| x.artificial_stress))
    };
    let show = |(all, viscous, artificial): (f64, f64, f64)| {
        format!(
            "{all:.3} GPa (viscosity {viscous:.3}, artificial stress {artificial:.3}, the rest {:.3})",
            all - viscous - artificial
        )
    };
    let window = |lo: f64, hi: f64| means(&|x| x.time <= t_drive && x.depth > lo * 1e-3 && x.depth <= hi * 1e-3);
    for k in 0..8 {
        let (lo, hi) = (k as f64 * depth / 8.0, (k + 1) as f64 * depth / 8.0);
        println!("depth {lo:5.2}-{hi:5.2} mm: {}", show(window(lo, hi)));
    }
    println!("mean over the last 40%: {}", show(window(0.6 * depth, depth)));
    if hold > 0.0 {
        let rest = t_drive + drive.ramp;
        // The held stress is not steady (README, SPH): in quarters of the hold.
        let quarter = 0.25 * drive.hold;
        // The energies at the last sample at or before time t.
        let at = |t: f64| *series.iter().rev().find(|x| x.time <= t).unwrap_or(&series[0]);
        for q in 0..4 {
            let (lo, hi) = (rest + q as f64 * quarter, rest + (q + 1) as f64 * quarter);
            let (a, b) = (at(lo), at(hi));
            let kinetic = series.iter().filter(|x| x.time > lo && x.time <= hi).map(|x| x.kinetic);
            let (n, sum) = kinetic.fold((0usize, 0.0), |(n, s), k| (n + 1, s + k));
            // The artificial stress's work on the motion: its sampled power
            // times the time each sample stands for.
            let artificial: f64 = series
                .windows(2)
                .filter(|w| w[1].time > lo && w[1].time <= hi)
                .map(|w| w[1].artificial_power * (w[1].time - w[0].time))
                .sum();
            println!(
                "held at rest, {:5.1}-{:5.1} us into the hold: {}; target kinetic {:.3} J (mean), plastic work {:.3} J, viscous {:.3} J, damped {:.3} J, artificial stress on the motion {:.3} J, {} contact corrections in the quarter",
                (lo - rest) * 1e6,
                (hi - rest) * 1e6,
                show(means(&|x| x.time > lo && x.time <= hi)),
                sum / n.max(1) as f64,
                b.plastic - a.plastic,
                b.viscous - a.viscous,
                b.damped - a.damped,
                artificial,
                b.reflections - a.reflections,
            );
        }
        println!(
            "held at rest, second half of the hold: {}",
            show(means(&|x| x.time > rest + 0.5 * drive.hold))
        );
    }
    println!("({:.1} s)", start.elapsed().as_secs_f64());
    Ok(())
}
