//! `penfit sph run`: a rigid flat-nosed projectile into an axisymmetric SPH
//! target, written as a shot in the loader's format.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args as ClapArgs, Subcommand};
use penfit::data::{write_dataset, Dataset, Format};
use penfit::sph::penetration::Penetration;
use penfit::units::{parse_quantity, Quantity};
use penfit::TargetLibrary;

#[derive(Subcommand)]
pub enum Command {
    /// Simulate one shot and write its history (t, depth, velocity, deceleration).
    Run(RunArgs),
}

#[derive(ClapArgs)]
#[command(
    after_help = "Example: penfit sph run --target aluminium-1 --mass 3.6g --diameter 6.4mm \
--speed 1km/s --resolution coarse --out data/sph --name al1-1000"
)]
pub struct RunArgs {
    /// Target preset (data/targets.csv) or one from --targets.
    #[arg(long)]
    target: String,
    /// Extra target presets file.
    #[arg(long)]
    targets: Option<PathBuf>,
    /// Projectile mass, e.g. 3.6g.
    #[arg(long)]
    mass: String,
    /// Projectile diameter, e.g. 6.4mm (flat nose).
    #[arg(long)]
    diameter: String,
    /// Impact speed, e.g. 1km/s.
    #[arg(long)]
    speed: String,
    /// `coarse` (0.8 mm spacing, for tests) or `paper` (0.25 mm: about 70,000
    /// target particles in the default 40 x 110 mm cylinder, like the paper's 71,000).
    #[arg(long, default_value = "coarse")]
    resolution: String,
    /// Particle spacing, e.g. 0.5mm (overrides --resolution).
    #[arg(long)]
    spacing: Option<String>,
    /// Target cylinder radius.
    #[arg(long, default_value = "40mm")]
    target_radius: String,
    /// Target cylinder thickness.
    #[arg(long, default_value = "110mm")]
    target_depth: String,
    /// Mie-Gruneisen bulk sound speed c0 (default: 6061 aluminium, Meyers 1994).
    #[arg(long, default_value = "5350m/s")]
    c0: String,
    /// Mie-Gruneisen Us-up slope s.
    #[arg(long, default_value_t = 1.34)]
    slope: f64,
    /// Mie-Gruneisen Gamma0.
    #[arg(long, default_value_t = 2.0)]
    gamma: f64,
    /// Output directory.
    #[arg(long, default_value = "data/sph")]
    out: PathBuf,
    /// File stem and shot id.
    #[arg(long)]
    name: String,
    /// Replace existing output files.
    #[arg(long)]
    force: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn quantity(flag: &str, text: &str, q: Quantity) -> Result<f64> {
    parse_quantity(text, q).map_err(|e| anyhow::anyhow!("--{flag}: {e}"))
}

pub fn run(command: Command) -> Result<()> {
    let Command::Run(a) = command;
    let mut targets = TargetLibrary::shipped();
    if let Some(p) = &a.targets {
        targets.extend(TargetLibrary::from_file(p)?);
    }
    let target = targets.get(&a.target)?.clone();
    let spacing = match (&a.spacing, a.resolution.as_str()) {
        (Some(s), _) => quantity("spacing", s, Quantity::Length)?,
        (None, "coarse") => 0.8e-3,
        (None, "paper") => 0.25e-3,
        (None, other) => bail!("--resolution {other}: expected coarse or paper (or give --spacing)"),
    };
    let scene = Penetration::flat(
        &target,
        (quantity("c0", &a.c0, Quantity::Velocity)?, a.slope, a.gamma),
        quantity("mass", &a.mass, Quantity::Mass)?,
        quantity("diameter", &a.diameter, Quantity::Length)?,
        quantity("speed", &a.speed, Quantity::Velocity)?,
        spacing,
        quantity("target-radius", &a.target_radius, Quantity::Length)?,
        quantity("target-depth", &a.target_depth, Quantity::Length)?,
    )?;
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // Refuse to overwrite before spending the run's time.
    for p in [
        a.out.join(format!("{}_shots.csv", a.name)),
        a.out.join(format!("{}_histories.csv", a.name)),
    ] {
        if p.exists() && !a.force {
            bail!("{} exists; pass --force to replace it", p.display());
        }
    }
    let bar = crate::progress::progress_bar("SPH", a.quiet);
    let start = std::time::Instant::now();
    let outcome = scene.run(threads, &bar)?;
    let wall = start.elapsed().as_secs_f64();
    let last = outcome.history.last().map_or(0.0, |s| s.depth);
    println!(
        "{}: {} particles, {} steps in {:.1} s ({:.2e} particle-steps/s); final depth {:.2} mm{}; energy balance {:+.2}%; {} contact corrections",
        a.name,
        outcome.particles,
        outcome.steps,
        wall,
        (outcome.particles * outcome.steps) as f64 / wall,
        last * 1e3,
        if outcome.stopped { "" } else { " (still moving at the time limit)" },
        outcome.energy_error() * 100.0,
        outcome.reflections
    );
    let e = &outcome.energies;
    println!(
        "energy (J): projectile {:.1} -> {:.1}; target kinetic {:.1}, internal {:.1}; dissipated into internal energy by the artificial viscosity {:.1} and by plastic work {:.1}",
        outcome.projectile_kinetic.0, outcome.projectile_kinetic.1, e.kinetic, e.internal, e.viscous, e.plastic
    );
    std::fs::create_dir_all(&a.out)?;
    let shot = scene.to_shot(&outcome, &target, &a.name, &format!("penfit sph run ({})", a.name))?;
    let data = Dataset {
        shots: vec![shot],
        files: vec![],
    };
    for p in write_dataset(&data, &a.out, &a.name, Format::Csv, a.force).map_err(anyhow::Error::msg)? {
        println!("wrote {}", p.display());
    }
    Ok(())
}
