//! `penfit sph run`: a rigid flat-nosed projectile into an axisymmetric SPH
//! target, written as a shot in the loader's format.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args as ClapArgs, Subcommand, ValueEnum};
use penfit::data::{load, write_dataset, Dataset, Format, LoadOptions};
use penfit::io::atomic_write;
use penfit::nose::Nose;
use penfit::scene_spec::parse_speeds;
use penfit::sph::penetration::Penetration;
use penfit::sph::shock_library::ShockLibrary;
use penfit::sph::solid::{AxialForm, Integrator};
use penfit::sph::{snapshot, sweep};
use penfit::units::{parse_quantity, Quantity};
use penfit::TargetLibrary;

#[derive(Subcommand)]
pub enum Command {
    /// Simulate one shot and write its history (t, depth, velocity, deceleration).
    Run(RunArgs),
    /// Simulate every (target, speed) pair of a sweep, or one shard of it
    /// (--shard K/N, or the Slurm array's task id), one shot file per pair.
    Sweep(SweepArgs),
    /// Merge the shot files of a sweep's directory into one data set.
    Merge(MergeArgs),
    /// The discretisation error of a number simulated at three spacings:
    /// observed order, extrapolation and grid convergence index.
    Gci(crate::gci::GciArgs),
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
    /// Impact speed, e.g. 1km/s.
    #[arg(long)]
    speed: String,
    /// File stem and shot id.
    #[arg(long)]
    name: String,
    #[command(flatten)]
    scene: SceneArgs,
}

#[derive(ClapArgs)]
#[command(
    after_help = "A Slurm job array runs one shard per task, e.g. with #SBATCH --array=1-8:\n  \
penfit sph sweep --targets aluminium-1,aluminium-2 --speeds 0.5:2.5:0.5km/s --mass 3.6g --diameter 6.4mm \
--resolution paper --out sweep --skip-done\n(--skip-done: a resubmitted task skips the shots it finished)\nthen, once all tasks are done: penfit sph merge sweep --name sweep"
)]
pub struct SweepArgs {
    /// Target presets, comma-separated.
    #[arg(long, value_delimiter = ',')]
    targets: Vec<String>,
    /// Impact speeds: 1km/s, 0.5,1,1.5km/s or 0.5:2.5:0.5km/s.
    #[arg(long)]
    speeds: String,
    /// This job's shard K of N (1-based); default: the Slurm array task, else all.
    #[arg(long)]
    shard: Option<String>,
    /// Skip a job whose four output files (shots, histories, snapshot, crater)
    /// are all there, so a resubmitted Slurm task resumes where it stopped. A
    /// job with only some of them is run, and refused unless --force.
    #[arg(long)]
    skip_done: bool,
    #[command(flatten)]
    scene: SceneArgs,
}

#[derive(ClapArgs)]
pub struct MergeArgs {
    /// The sweep's output directory.
    dir: PathBuf,
    /// Stem of the merged files (written into the same directory).
    #[arg(long)]
    name: String,
    /// Replace existing merged files.
    #[arg(long)]
    force: bool,
}

/// `--axial-form`'s values ([`AxialForm`]'s, kept out of the library's types).
#[derive(Clone, Copy, ValueEnum)]
enum AxialArg {
    HoopSource,
    RingSymmetric,
}

/// `--integrator`'s values ([`Integrator`]'s).
#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    Midpoint,
    Verlet,
}

/// What every SPH scene needs besides its target and speed.
#[derive(ClapArgs)]
pub struct SceneArgs {
    /// Extra target presets file.
    #[arg(long)]
    targets_file: Option<PathBuf>,
    /// Projectile mass, e.g. 3.6g.
    #[arg(long)]
    mass: String,
    /// Projectile diameter, e.g. 6.4mm.
    #[arg(long)]
    diameter: String,
    /// Nose: flat, hemisphere, cone:<half-angle>deg, ogive:<CRH> or
    /// ogive-radius:<s>mm. Curved noses need a fine spacing (docs/sph.md).
    #[arg(long, default_value = "flat")]
    nose: String,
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
    /// Mie-Gruneisen bulk sound speed c0, e.g. 5350m/s (default: the target's
    /// row in data/sph_eos.csv).
    #[arg(long)]
    c0: Option<String>,
    /// Mie-Gruneisen Us-up slope s (default: data/sph_eos.csv).
    #[arg(long)]
    slope: Option<f64>,
    /// Mie-Gruneisen Gamma0 (default: data/sph_eos.csv).
    #[arg(long)]
    gamma: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "data/sph")]
    out: PathBuf,
    /// Replace existing output files.
    #[arg(long)]
    force: bool,
    /// Courant number of the time step, in (0, 1] (the library's
    /// `penetration::DEFAULT_CFL`).
    #[arg(long, default_value_t = penfit::sph::penetration::DEFAULT_CFL)]
    cfl: f64,
    /// Artificial viscosity's linear coefficient alpha (Monaghan).
    #[arg(long, default_value_t = penfit::sph::solid::Settings::default().alpha)]
    alpha: f64,
    /// Artificial viscosity's quadratic coefficient beta (Monaghan).
    #[arg(long, default_value_t = penfit::sph::solid::Settings::default().beta)]
    beta: f64,
    /// Shaw and Reid's (2009) acceleration correction of the viscosity, a
    /// fraction in [0, 1]: the share of the viscous acceleration's smooth part
    /// it removes (0: none; 1: all of it).
    #[arg(long, default_value_t = 0.0)]
    acceleration_correction: f64,
    /// The artificial stress's coefficient (Gray, Monaghan and Swift 2001), the
    /// control of the tensile instability; 0 for none (default: 0.15, the
    /// library's `penetration::DEFAULT_ARTIFICIAL_STRESS`, half Gray et al.'s
    /// 0.3: a held punch creeps less).
    #[arg(long, default_value_t = penfit::sph::penetration::DEFAULT_ARTIFICIAL_STRESS)]
    artificial_stress: f64,
    /// Density diffusion's delta (delta-SPH, Molteni and Colagrossi 2009), in
    /// [0, 1]: smooths the density toward the neighbours' (0: none; 0.1 is
    /// usual). Experimental: not validated on the shots (docs/sph.md).
    #[arg(long, default_value_t = 0.0)]
    density_diffusion: f64,
    /// The axisymmetric momentum equation's axial row: `hoop-source`
    /// (Petschek and Libersky's planar pair forces plus sigma_rz/(rho r), the
    /// validated default) or `ring-symmetric` (pair forces weighted by the ring
    /// masses, which conserve axial momentum exactly; experimental, docs/sph.md:
    /// the axial form).
    #[arg(long, value_enum, default_value_t = AxialArg::HoopSource)]
    axial_form: AxialArg,
    /// The time integrator: `verlet` (velocity Verlet with a trapezoidal
    /// corrector, one rate evaluation per step; the default, the library's
    /// `penetration::DEFAULT_INTEGRATOR`, validated on the Table 3 shots at
    /// CFL 0.4) or `midpoint` (the predictor-corrector, two evaluations per
    /// step; docs/sph.md, The model).
    #[arg(long, value_enum, default_value_t = IntegratorArg::Verlet)]
    integrator: IntegratorArg,
    /// The most tension the equation of state may give (a spall or hydro
    /// tensile limit), e.g. 2GPa, or `none` (default: 1.5GPa, the library's
    /// `penetration::DEFAULT_TENSION_CUTOFF`). Mie-Gruneisen's expansion branch
    /// is unbounded, so without one a torn particle's tension can run away.
    #[arg(long)]
    tension_cutoff: Option<String>,
    /// A free side and a rigid support under the target instead of the
    /// default absorbing (non-reflecting) side and bottom.
    #[arg(long)]
    reflecting: bool,
    /// Also run the shot at sqrt(2) and 2 times the spacing, and write the
    /// final depth's discretisation error (its grid convergence index read
    /// as a 95% band, docs/sph.md) as its standard uncertainty,
    /// final_depth_sd_mm; about 1.5 times the run's cost. Without it the
    /// shots table states half a spacing.
    #[arg(long)]
    convergence: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The value of `--flag` in SI, checked in the unit it was given in: every
/// quantity of an SPH shot is positive.
fn quantity(flag: &str, text: &str, q: Quantity) -> Result<f64> {
    let v = parse_quantity(text, q).map_err(|e| anyhow::anyhow!("--{flag}: {e}"))?;
    if !(v.is_finite() && v > 0.0) {
        bail!("--{flag}: expected a finite, positive {q}, got {}", text.trim());
    }
    Ok(v)
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Run(a) => {
            let speed = quantity("speed", &a.speed, Quantity::Velocity)?;
            shoot(&a.scene, &a.target, speed, &a.name)
        }
        Command::Sweep(a) => {
            let speeds = parse_speeds(&a.speeds).map_err(|e| anyhow::anyhow!("--speeds: {e}"))?;
            if a.targets.is_empty() {
                bail!("--targets: expected one or more target presets, comma-separated");
            }
            let all = sweep::jobs(&a.targets, &speeds);
            let (k, n) = match &a.shard {
                Some(t) => sweep::parse_shard(t).map_err(|e| anyhow::anyhow!("--{e}"))?,
                None => sweep::shard_from_slurm(|v| std::env::var(v).ok())?.unwrap_or((1, 1)),
            };
            let mine = sweep::shard(&all, k, n)?;
            println!("shard {k}/{n}: {} of {} jobs", mine.len(), all.len());
            for job in mine {
                let name = job.id();
                if a.skip_done && outputs(&a.scene.out, &name).iter().all(|p| p.exists()) {
                    println!(
                        "{name}: done (its four files are in {}), skipped",
                        a.scene.out.display()
                    );
                    continue;
                }
                shoot(&a.scene, &job.target, job.speed, &name)?;
            }
            Ok(())
        }
        Command::Merge(a) => merge(&a),
        Command::Gci(a) => crate::gci::run(&a),
    }
}

/// A shot's output files in `out`: shots, histories, snapshot, crater.
fn outputs(out: &std::path::Path, name: &str) -> [PathBuf; 4] {
    ["shots.csv", "histories.csv", "snapshot.csv", "crater.svg"].map(|end| out.join(format!("{name}_{end}")))
}

/// One shot: simulate, print the bookkeeping, write the shot files.
fn shoot(a: &SceneArgs, target_name: &str, speed: f64, name: &str) -> Result<()> {
    // The shot's files are named after it: refuse a name that leaves the
    // output folder before any work is done.
    penfit::io::check_file_stem("--name", name).map_err(crate::write_error)?;
    let (scene, target) = scene_of(a, target_name, speed)?;
    let threads = a.threads.unwrap_or_else(penfit::threads::available);
    // Refuse to overwrite before spending the run's time.
    if std::fs::metadata(&a.out).is_ok_and(|m| !m.is_dir()) {
        bail!(
            "--out {}: exists and is not a folder; give a folder for the shot's files",
            a.out.display()
        );
    }
    let [shots_path, histories_path, snapshot_path, crater_path] = outputs(&a.out, name);
    for p in [&shots_path, &histories_path, &snapshot_path, &crater_path] {
        if std::fs::metadata(p).is_ok_and(|m| !m.is_file()) {
            bail!(
                "{} exists and is not a regular file; penfit writes only regular files",
                p.display()
            );
        }
        if p.exists() && !a.force {
            bail!("{} exists; pass --force to replace it", p.display());
        }
    }
    let bar = crate::progress::progress_bar("SPH", a.quiet);
    let start = std::time::Instant::now();
    let outcome = scene.run(threads, &bar)?;
    let wall = start.elapsed().as_secs_f64();
    let last = outcome.history.last().map_or(0.0, |s| s.depth);
    let convergence = if a.convergence {
        Some(discretisation(&scene, threads, last, outcome.stopped)?)
    } else {
        None
    };
    // Every file first, then the summary: a closed stdout cannot cost the run.
    std::fs::create_dir_all(&a.out)?;
    let mut shot = scene.to_shot(&outcome, &target, name, &format!("penfit sph run ({name})"))?;
    if let (Some((c, _)), Some(depth)) = (&convergence, shot.final_depth.as_mut()) {
        depth.uncertainty = penfit::data::Uncertainty::StandardDeviation(c.standard_uncertainty());
    }
    let data = Dataset {
        shots: vec![shot],
        files: vec![],
    };
    let mut written = write_dataset(&data, &a.out, name, Format::Csv, a.force).map_err(crate::write_error)?;
    let csv = snapshot::csv(&outcome.target, &scene.material);
    atomic_write(&snapshot_path, csv.as_bytes(), a.force).map_err(crate::write_error)?;
    written.push(snapshot_path);
    let title = format!(
        "{name}: {} at {:.0} m/s, final state ({:.2} mm spacing)",
        target.name(),
        speed,
        scene.spacing * 1e3
    );
    let chart = penfit::report::crater_chart(
        &snapshot::FinalState::of(&outcome.target),
        last,
        scene.diameter,
        &scene.nose,
        &title,
    )?;
    atomic_write(&crater_path, chart.render().as_bytes(), a.force).map_err(crate::write_error)?;
    written.push(crater_path);
    print_summary(name, &scene, &outcome, wall, convergence.as_ref());
    for p in &written {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// The shot's scene from the flags: the target (shipped or from
/// --targets-file), its shock constants, the projectile and every numerical
/// setting, validated.
fn scene_of(a: &SceneArgs, target_name: &str, speed: f64) -> Result<(Penetration, penfit::Target)> {
    let mut targets = TargetLibrary::shipped();
    if let Some(p) = &a.targets_file {
        targets.extend(TargetLibrary::from_file(p)?);
    }
    let target = targets.get(target_name)?.clone();
    let spacing = match &a.spacing {
        Some(s) => quantity("spacing", s, Quantity::Length)?,
        None => penfit::sph::penetration::resolution_spacing(&a.resolution).ok_or_else(|| {
            anyhow::anyhow!(
                "--resolution {}: expected coarse or paper (or give --spacing)",
                a.resolution
            )
        })?,
    };
    // The shock constants: each flag overrides the target's shipped row; a
    // target without one needs all three flags.
    let shipped = ShockLibrary::shipped().get(target.name());
    let c0 = match (&a.c0, shipped) {
        (Some(t), _) => quantity("c0", t, Quantity::Velocity)?,
        (None, Some(s)) => s.c0,
        (None, None) => bail!(
            "target '{}' has no Mie-Gruneisen constants in data/sph_eos.csv (it has {}); pass --c0, --slope and --gamma",
            target.name(),
            ShockLibrary::shipped().names()
        ),
    };
    let (slope, gamma) = match (a.slope, a.gamma, shipped) {
        (Some(s), Some(g), _) => (s, g),
        (s, g, Some(row)) => (s.unwrap_or(row.s), g.unwrap_or(row.gamma0)),
        _ => bail!(
            "target '{}' has no Mie-Gruneisen constants in data/sph_eos.csv; pass --slope and --gamma with --c0",
            target.name()
        ),
    };
    let mut scene = Penetration::flat(
        &target,
        (c0, slope, gamma),
        quantity("mass", &a.mass, Quantity::Mass)?,
        quantity("diameter", &a.diameter, Quantity::Length)?,
        speed,
        spacing,
        quantity("target-radius", &a.target_radius, Quantity::Length)?,
        quantity("target-depth", &a.target_depth, Quantity::Length)?,
    )?;
    if std::path::Path::new(&a.nose).is_file() {
        // Checked before the run: the shot it would write cannot name it.
        bail!(
            "--nose {}: a profile nose cannot be written to a shots table (it holds flat, hemisphere, cone and ogive noses); use one of those",
            a.nose
        );
    }
    scene.nose = Nose::parse(&a.nose, scene.diameter).map_err(|e| anyhow::anyhow!("--nose: {e}"))?;
    scene.cfl = a.cfl;
    scene.viscosity = (a.alpha, a.beta);
    scene.acceleration_correction = a.acceleration_correction;
    scene.artificial_stress = a.artificial_stress;
    scene.density_diffusion = a.density_diffusion;
    scene.axial_form = match a.axial_form {
        AxialArg::HoopSource => AxialForm::HoopSource,
        AxialArg::RingSymmetric => AxialForm::RingSymmetric,
    };
    scene.integrator = match a.integrator {
        IntegratorArg::Midpoint => Integrator::Midpoint,
        IntegratorArg::Verlet => Integrator::Verlet,
    };
    scene.absorbing = !a.reflecting;
    match a.tension_cutoff.as_deref() {
        None => {}
        Some("none") => scene.material.tension_cutoff = f64::INFINITY,
        Some(t) => scene.material.tension_cutoff = quantity("tension-cutoff", t, Quantity::Pressure)?,
    }
    // A numerical setting's error names the flag that set it.
    scene.validate().map_err(|e| match &e {
        penfit::sph::SphError::Setting { field, .. } => anyhow::anyhow!("--{}: {e}", field.replace('_', "-")),
        _ => anyhow::Error::new(e),
    })?;
    Ok((scene, target))
}

/// The run's summary: particles, steps, speed, final depth, energy balance,
/// the energies, and the discretisation error if it was estimated.
fn print_summary(
    name: &str,
    scene: &Penetration,
    outcome: &penfit::sph::penetration::Outcome,
    wall: f64,
    convergence: Option<&(penfit::sph::convergence::GridConvergence, [f64; 3])>,
) {
    let last = outcome.history.last().map_or(0.0, |s| s.depth);
    println!(
        "{name}: {} particles, {} steps ({} integrator, {} rate evaluations) in {:.1} s ({:.2e} particle-steps/s); final depth {:.2} mm{}; energy balance {:+.2}%; {} contact corrections ({:.1}% of the impact momentum)",
        outcome.particles,
        outcome.steps,
        scene.integrator.name(),
        outcome.evaluations,
        wall,
        (outcome.particles * outcome.steps) as f64 / wall,
        last * 1e3,
        if outcome.stopped { "" } else { " (still moving at the time limit)" },
        outcome.energy_error() * 100.0,
        outcome.reflections,
        outcome.correction_share * 100.0
    );
    let e = &outcome.energies;
    println!(
        "energy (J): projectile {:.1} -> {:.1}; target kinetic {:.1}, internal {:.1}; dissipated into internal energy by the artificial viscosity {:.1} and by plastic work {:.1}; carried out through the absorbing boundary {:.1}; taken by contact corrections {:.1}",
        outcome.projectile_kinetic.0,
        outcome.projectile_kinetic.1,
        e.kinetic,
        e.internal,
        e.viscous,
        e.plastic,
        e.absorbed,
        e.contact
    );
    if let Some((c, depths)) = convergence {
        println!(
            "discretisation: final depths {:.2}, {:.2}, {:.2} mm at {:.3}, {:.3}, {:.3} mm spacing; observed order {:.2}{}, extrapolated {:.2} mm, GCI {:.1}%: final_depth_sd {:.3} mm",
            depths[0] * 1e3,
            depths[1] * 1e3,
            depths[2] * 1e3,
            scene.spacing * 1e3,
            scene.spacing * 2f64.sqrt() * 1e3,
            scene.spacing * 2.0 * 1e3,
            c.order,
            if c.oscillatory { " (oscillatory)" } else { "" },
            c.extrapolated * 1e3,
            c.gci_fine * 100.0,
            c.standard_uncertainty() * 1e3
        );
    }
}

/// The final depth's grid convergence over the run's spacing and sqrt(2)
/// and 2 times it (the coarser runs cost about half the fine one), with the
/// three depths, fine to coarse.
fn discretisation(
    scene: &Penetration,
    threads: usize,
    fine: f64,
    stopped: bool,
) -> Result<(penfit::sph::convergence::GridConvergence, [f64; 3])> {
    let stop_first = |h: f64| {
        format!("the shot at {:.3} mm spacing did not stop within its time limit, so its final depth cannot enter a convergence estimate", h * 1e3)
    };
    if !stopped {
        bail!("--convergence: {}", stop_first(scene.spacing));
    }
    let mut depths = [fine, 0.0, 0.0];
    for (k, factor) in [2f64.sqrt(), 2.0].into_iter().enumerate() {
        let mut coarse = scene.clone();
        coarse.spacing = scene.spacing * factor;
        let outcome = coarse.run(threads, &crate::progress::progress_bar("SPH", true))?;
        if !outcome.stopped {
            bail!("--convergence: {}", stop_first(coarse.spacing));
        }
        depths[k + 1] = outcome.history.last().map_or(0.0, |s| s.depth);
    }
    let spacings = [scene.spacing, scene.spacing * 2f64.sqrt(), scene.spacing * 2.0];
    let c = penfit::sph::convergence::grid_convergence(spacings, depths).map_err(|e| {
        let why = match e {
            penfit::sph::convergence::ConvergenceError::NoOrder { .. } => {
                "the differences do not shrink as the spacing does: the runs are not yet in the range where the depth converges"
            }
            _ => "two of them are equal",
        };
        anyhow::anyhow!(
            "--convergence: the final depths {:.2}, {:.2} and {:.2} mm at {:.3}, {:.3} and {:.3} mm spacing give no discretisation error ({why}); use a finer --spacing",
            depths[0] * 1e3,
            depths[1] * 1e3,
            depths[2] * 1e3,
            spacings[0] * 1e3,
            spacings[1] * 1e3,
            spacings[2] * 1e3
        )
    })?;
    Ok((c, depths))
}

/// Loads every shot file in the directory (the loader refuses duplicate ids)
/// and writes them as one data set.
fn merge(a: &MergeArgs) -> Result<()> {
    penfit::io::check_file_stem("--name", &a.name).map_err(crate::write_error)?;
    let mine = [format!("{}_shots.csv", a.name), format!("{}_histories.csv", a.name)];
    let mut files: Vec<PathBuf> = std::fs::read_dir(&a.dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            (name.ends_with("_shots.csv") || name.ends_with("_histories.csv")) && !mine.iter().any(|m| m == name)
        })
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("{}: no *_shots.csv or *_histories.csv files to merge", a.dir.display());
    }
    let (data, problems) = load(&files, &LoadOptions::default()).map_err(|problems| {
        anyhow::anyhow!(
            "{}",
            problems.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
        )
    })?;
    for p in &problems {
        eprintln!("{p}");
    }
    for p in write_dataset(&data, &a.dir, &a.name, Format::Csv, a.force).map_err(crate::write_error)? {
        println!("wrote {}", p.display());
    }
    println!("merged {} shots from {} files", data.shots.len(), files.len());
    Ok(())
}
