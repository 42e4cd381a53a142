//! The at-rest interface stress study of the README (SPH section): a flat
//! punch of 6.4 mm driven at constant speed into aluminium-1 (Shaw 2012,
//! Table 1), with the mean interface stress F/(pi R^2) in eight depth windows
//! and over the last 40% of the depth. Shaw's Table 2 has 1.45-1.48 GPa when
//! the nose comes to rest; Bishop's A0 Y0 is 1.4535 GPa.
//!
//! ```text
//! cargo run --release --example indent -- SPACING_MM SPEED_M_S DEPTH_MM ALPHA BETA TARGET_RADIUS_MM
//! cargo run --release --example indent -- 0.4 100 8 0.5 1 20
//! ```
//! The target is twice as thick as its radius, with absorbing side and bottom.

use penfit::nose::{Flat, Nose};
use penfit::sph::penetration::{aluminium, Penetration};

fn main() -> Result<(), String> {
    const USAGE: &str = "usage: indent SPACING_MM SPEED_M_S DEPTH_MM ALPHA BETA TARGET_RADIUS_MM";
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|x| x.parse::<f64>().map_err(|e| format!("{x:?}: {e}; {USAGE}")))
        .collect::<Result<_, _>>()?;
    let [dx, speed, depth, alpha, beta, radius] = a[..] else {
        return Err(USAGE.into());
    };
    let scene = Penetration {
        material: aluminium(0.4e9),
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
        absorbing: true,
    };
    let start = std::time::Instant::now();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let series = scene.indent(depth * 1e-3, threads).map_err(|e| e.to_string())?;
    let mean = |lo: f64, hi: f64| {
        let w: Vec<f64> = series
            .iter()
            .filter(|(d, _)| *d > lo * 1e-3 && *d <= hi * 1e-3)
            .map(|(_, p)| *p)
            .collect();
        w.iter().sum::<f64>() / w.len().max(1) as f64 / 1e9
    };
    for k in 0..8 {
        let (lo, hi) = (k as f64 * depth / 8.0, (k + 1) as f64 * depth / 8.0);
        println!("depth {lo:5.2}-{hi:5.2} mm: {:.3} GPa", mean(lo, hi));
    }
    println!(
        "mean over the last 40%: {:.3} GPa ({:.1} s)",
        mean(0.6 * depth, depth),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
