//! A progress bar with an ETA on standard error, shown only on a terminal.

use std::io::IsTerminal;

/// `bar(done, total)` redraws the bar, and ends its line once done reaches
/// total; silent with `quiet` or without a terminal. An SPH shot passes its
/// time and its estimated stop time (`penfit::sph::stop_clock`), so total
/// may move as the run goes.
pub fn progress_bar(label: &'static str, quiet: bool) -> impl Fn(f64, f64) + Sync {
    let show = !quiet && std::io::stderr().is_terminal();
    let start = std::time::Instant::now();
    move |done: f64, total: f64| {
        if !show {
            return;
        }
        eprint!("\r{}", line(label, done, total, start.elapsed().as_secs_f64()));
        if done >= total {
            eprintln!();
        }
    }
}

/// The bar's text after `elapsed` seconds with `done` of `total`: 30 cells,
/// the percentage and the ETA, elapsed (1 - f)/f for the fraction f (a total
/// that is not positive counts as done).
fn line(label: &str, done: f64, total: f64, elapsed: f64) -> String {
    let frac = if total > 0.0 {
        (done / total).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let frac = if frac.is_nan() { 0.0 } else { frac };
    let filled = (frac * 30.0) as usize;
    let eta = elapsed * (1.0 - frac) / frac.max(1e-9);
    format!(
        "{label} [{}{}] {:3.0}% ETA {:.1}s ",
        "#".repeat(filled),
        " ".repeat(30 - filled),
        frac * 100.0,
        eta
    )
}

#[cfg(test)]
mod tests {
    use super::line;

    #[test]
    fn the_bar_shows_the_fraction_and_the_time_left_at_the_rate_so_far() {
        // A quarter done in 10 s: 30 s to go.
        assert_eq!(
            line("SPH", 25e-6, 100e-6, 10.0),
            format!("SPH [{}{}]  25% ETA 30.0s ", "#".repeat(7), " ".repeat(23))
        );
        // Done (an SPH shot ends with its time as the total): full, no time left.
        assert_eq!(
            line("SPH", 72e-6, 72e-6, 460.0),
            format!("SPH [{}] 100% ETA 0.0s ", "#".repeat(30))
        );
        // Past the total, a total of 0 and a NaN stay within the bar.
        assert!(line("SPH", 2.0, 1.0, 5.0).contains("100% ETA 0.0s"));
        assert!(line("SPH", 0.0, 0.0, 5.0).contains("100%"));
        assert!(line("SPH", f64::NAN, 1.0, 5.0).contains("  0%"));
    }
}
