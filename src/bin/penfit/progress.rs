//! A progress bar with an ETA on standard error, shown only on a terminal.

use std::io::IsTerminal;

/// `bar(done, total)` redraws the bar; silent with `quiet` or without a terminal.
pub fn progress_bar(label: &'static str, quiet: bool) -> impl Fn(f64, f64) + Sync {
    let show = !quiet && std::io::stderr().is_terminal();
    let start = std::time::Instant::now();
    move |done: f64, total: f64| {
        if !show {
            return;
        }
        let frac = (done / total).clamp(0.0, 1.0);
        let filled = (frac * 30.0) as usize;
        let eta = start.elapsed().as_secs_f64() * (1.0 - frac) / frac.max(1e-9);
        eprint!(
            "\r{label} [{}{}] {:3.0}% ETA {:.1}s ",
            "#".repeat(filled),
            " ".repeat(30 - filled),
            frac * 100.0,
            eta
        );
        if done >= total {
            eprintln!();
        }
    }
}
