//! `penfit report`: the whole chain on the shipped data, as HTML and Markdown.

use std::path::PathBuf;

use anyhow::{anyhow, Result};
use penfit::report::{build, to_html, to_markdown, ReportOptions};

#[derive(clap::Args)]
pub struct Args {
    /// Folder of the shipped data.
    #[arg(long, default_value = "data")]
    data: PathBuf,
    /// Output folder (penfit-report.html, penfit-report.md, plots/).
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Monte Carlo seed.
    #[arg(long, default_value_t = 20120322)]
    seed: u64,
    /// Monte Carlo samples per speed.
    #[arg(long, default_value_t = 16384)]
    samples: usize,
}

pub fn run(args: Args) -> Result<()> {
    if args.samples == 0 {
        anyhow::bail!("--samples: expected at least 1 Monte Carlo sample per speed");
    }
    let start = std::time::Instant::now();
    let options = ReportOptions {
        data_dir: args.data.clone(),
        seed: args.seed,
        samples: args.samples,
    };
    let (report, _) = build(&options).map_err(|e| anyhow!("{e}"))?;
    // Everything is built before anything is written; each file is written atomically.
    let html = to_html(&report);
    let (md, plots) = to_markdown(&report);
    let plot_dir = args.out.join("plots");
    std::fs::create_dir_all(&plot_dir).map_err(|e| anyhow!("cannot create {}: {e}", plot_dir.display()))?;
    for (name, svg) in &plots {
        penfit::io::atomic_write(&plot_dir.join(name), svg.as_bytes(), true).map_err(crate::write_error)?;
    }
    let html_path = args.out.join("penfit-report.html");
    let md_path = args.out.join("penfit-report.md");
    penfit::io::atomic_write(&md_path, md.as_bytes(), true).map_err(crate::write_error)?;
    penfit::io::atomic_write(&html_path, html.as_bytes(), true).map_err(crate::write_error)?;
    for s in &report.sections {
        if s.heading.starts_with("b0 refitted") {
            if let Some(t) = s.text.get(1) {
                println!("{}: {t}", s.heading);
            }
        }
    }
    println!(
        "wrote {} and {} ({} plots) in {:.1} s",
        html_path.display(),
        md_path.display(),
        plots.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
