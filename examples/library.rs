//! penfit as a library: load experiments, calibrate a b0 law on their final
//! depths with its model error, and draw the 95% prediction band of the next
//! shot. Run with `cargo run --release --example library`.

use penfit::data::{load, LoadOptions};
use penfit::fit::artifact::Artifact;
use penfit::fit::{calibrate, observations, refit, DepthLawOptions, SelectionRule, ShotFitOptions, DEFAULT_FORMS};
use penfit::mc::{propagate, BandKind, LawDraw, McInputs, McOptions};
use penfit::{nose::Nose, A0Law, Projectile};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let files = ["data/forrestal1988/shots.csv"];
    let (data, _warnings) = load(&files, &LoadOptions::default()).map_err(|p| format!("{p:?}"))?;
    let r = refit(&data, Some("aluminium-1"), &ShotFitOptions::default(), &DEFAULT_FORMS)?;
    let shots: Vec<_> = data.shots.iter().collect();
    let (obs, _) = observations(&shots, &r.shots, A0Law::Bishop);
    let cal = calibrate(
        &obs,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::DEFAULT,
    );
    let law = cal.best().ok_or(cal.reason.clone())?;
    let fit = Artifact::calibrated("example", &r, &cal, law, A0Law::Bishop, "bishop", &data.files)?;
    let ogive = Projectile::new(23.7e-3, 7.1e-3, Nose::parse("ogive:3", 7.1e-3)?, 0.04)?;
    let speeds = vec![800.0, 1000.0, 1200.0];
    let inputs = McInputs::nominal(
        &r.target,
        &ogive,
        speeds,
        A0Law::Bishop,
        LawDraw::Artifact(Box::new(fit)),
    );
    let bands = propagate(
        &inputs.for_band(BandKind::Prediction)?,
        &McOptions::default(),
        &|_, _| {},
    )?;
    for b in &bands.bands {
        let (lo, hi) = (b.depth[0].value * 1e3, b.depth[2].value * 1e3);
        println!("{:.0} m/s: Lf in [{lo:.1}, {hi:.1}] mm (95% prediction)", b.v0);
    }
    Ok(())
}
