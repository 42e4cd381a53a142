//! The `penfit` command: argument parsing and printing only; the library does the work.

mod data;
mod fit;
mod gci;
mod mc;
mod predict;
mod progress;
mod report;
mod sph;
mod study;
mod validate;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Fit, check and propagate rigid-projectile penetration models (Shaw 2012).
#[derive(Parser)]
#[command(name = "penfit", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Final depth Lf and stop time tf (and optionally a time history) for a scene.
    #[command(args_override_self = true)]
    Predict(predict::Args),
    /// Check, summarise, import and generate penetration data.
    #[command(subcommand)]
    Data(data::Command),
    /// Fit b0 per shot, or b0(v0) across shots.
    #[command(subcommand)]
    Fit(fit::Command),
    /// The whole chain for one target: per-shot fits, law comparison, artifact, report.
    Refit(fit::RefitArgs),
    /// Monte Carlo bands of Lf and tf over a grid of speeds: prediction (the next shot) or confidence (the mean law).
    #[command(args_override_self = true)]
    Mc(mc::Args),
    /// The main job: refit, choose the law, Monte Carlo, report (HTML and Markdown) on the shipped data or on your own files.
    Report(report::Args),
    /// Leave-one-group-out validation: coverage, PIT, interval score, bias and RMSE of held-out shots.
    Validate(validate::Args),
    /// Simulation studies of penfit's own methods, such as the law-choice rule.
    #[command(subcommand)]
    Study(study::Command),
    /// Simulate a penetration with SPH (axisymmetric target, rigid projectile).
    #[command(subcommand)]
    Sph(sph::Command),
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed pipe (`penfit ... | head`)
    // would panic; a command-line tool should end quietly instead, as `cat` does.
    // Every output file is written atomically, so no partial file is left.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default, before any thread
    // starts, has no other effect on the program.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // An SPH step allocates and frees arrays of megabytes (states with their
    // ghosts, rates, neighbour lists). By default glibc maps each such array
    // afresh and hands the memory back on free, so every step pays page faults
    // and the kernel's zeroing of those pages (5% of a `paper` shot's profile).
    // Serving them from the heap and keeping freed memory avoids that; 32 MiB
    // is the largest threshold glibc accepts.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes the allocator's thresholds, before any
    // thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
    let cli = match with_negative_numbers(Cli::command())
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Predict(args) => predict::run(args).map(|()| 0),
        Command::Data(command) => data::run(command),
        Command::Fit(command) => fit::run(command).map(|()| 0),
        Command::Refit(args) => fit::run_refit(args).map(|()| 0),
        Command::Mc(args) => mc::run(args).map(|()| 0),
        Command::Report(args) => report::run(args).map(|()| 0),
        Command::Sph(command) => sph::run(command).map(|()| 0),
        Command::Validate(args) => validate::run(args).map(|()| 0),
        Command::Study(command) => study::run(command).map(|()| 0),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}

/// A write's error as the command line says it: an output that exists names
/// the flag that replaces it.
pub(crate) fn write_error(e: penfit::io::WriteError) -> anyhow::Error {
    match e.existing() {
        Some(path) => anyhow::anyhow!("{} exists; pass --force to replace it", path.display()),
        None => anyhow::Error::new(e),
    }
}

/// Every option that takes a value accepts a negative number after a space
/// (`--friction -0.1`), so such a value reaches penfit's own check, which names
/// the flag and the range expected, instead of clap's "unexpected argument".
fn with_negative_numbers(command: clap::Command) -> clap::Command {
    command
        .mut_args(|a| {
            if a.get_action().takes_values() && !a.is_positional() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(with_negative_numbers)
}
