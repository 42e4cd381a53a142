//! `penfit sph gci`: the discretisation error of a number simulated at three
//! spacings.

use anyhow::{anyhow, bail, Result};
use clap::Args as ClapArgs;
use penfit::sph::convergence::grid_convergence;
use penfit::units::{lookup, parse_quantity, Quantity};

#[derive(ClapArgs)]
#[command(
    after_help = "Example (the flat 1 km/s shot of docs/sph.md): penfit sph gci --spacings 0.2,0.4,0.8mm --values 21.00,18.44,14.62mm"
)]
pub struct GciArgs {
    /// The three spacings, fine to coarse, with their unit at the end, e.g. 0.2,0.4,0.8mm.
    #[arg(long)]
    spacings: String,
    /// The number at each spacing, in the same order, e.g. 21.00,18.44,14.62mm
    /// (a length or a time, or no unit).
    #[arg(long)]
    values: String,
}

/// Three comma-separated numbers with one unit at the end, as written.
fn three(flag: &str, text: &str) -> Result<([f64; 3], &'static str, f64)> {
    let t = text.trim();
    let unit_at = t.rfind(|c: char| c.is_ascii_digit() || c == '.').map_or(0, |i| i + 1);
    let (numbers, unit) = t.split_at(unit_at);
    let unit = unit.trim();
    let (symbol, factor) = if unit.is_empty() {
        ("", 1.0)
    } else {
        match lookup(unit).filter(|u| matches!(u.quantity, Quantity::Length | Quantity::Time)) {
            Some(u) => (u.symbol, u.factor()),
            None => bail!("--{flag}: '{unit}' is not a unit of length or time; expected e.g. 0.2,0.4,0.8mm"),
        }
    };
    let values: Vec<f64> = numbers
        .split(',')
        .map(|n| {
            n.trim().parse::<f64>().map_err(|_| {
                anyhow!(
                    "--{flag}: '{}' is not a number; expected three numbers and a unit, e.g. 0.2,0.4,0.8mm",
                    n.trim()
                )
            })
        })
        .collect::<Result<_>>()?;
    let values: [f64; 3] = values
        .try_into()
        .map_err(|v: Vec<f64>| anyhow!("--{flag}: expected three values, fine to coarse, got {}", v.len()))?;
    Ok((values.map(|v| v * factor), symbol, factor))
}

pub fn run(args: &GciArgs) -> Result<()> {
    let (spacings, _, _) = three("spacings", &args.spacings)?;
    if spacings
        .iter()
        .any(|h| parse_quantity(&format!("{h}m"), Quantity::Length).is_err())
    {
        bail!("--spacings: expected lengths, e.g. 0.2,0.4,0.8mm");
    }
    let (values, unit, factor) = three("values", &args.values)?;
    use penfit::sph::convergence::ConvergenceError as E;
    let c = grid_convergence(spacings, values).map_err(|e| match e {
        E::NotRefined(_) => anyhow!("--spacings {}: expected three spacings from fine to coarse, each smaller than the next", args.spacings),
        E::NoChange { .. } => anyhow!("--values {}: two successive values are equal, so no order of convergence can be observed", args.values),
        E::NoOrder { .. } => anyhow!(
            "--values {}: the differences do not shrink as the spacing does, so no order of convergence fits (are the values in the order of --spacings, fine to coarse?)",
            args.values
        ),
        e => anyhow!("{e}"),
    })?;
    let show = |v: f64| format!("{:.4}{}{unit}", v / factor, if unit.is_empty() { "" } else { " " });
    println!("spacing ratios     {:.4}, {:.4}", c.ratios.0, c.ratios.1);
    println!(
        "observed order     {:.3}{}",
        c.order,
        if c.oscillatory { " (oscillatory)" } else { "" }
    );
    println!("extrapolated       {}", show(c.extrapolated));
    println!("fine value         {}", show(c.fine));
    println!(
        "GCI (fine)         {:.2}% (Roache, safety factor 1.25)",
        100.0 * c.gci_fine
    );
    println!(
        "standard uncertainty {} (the GCI as a 95% band; final_depth_sd_<unit> in a shots table)",
        show(c.standard_uncertainty())
    );
    Ok(())
}
