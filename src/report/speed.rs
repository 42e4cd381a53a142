//! Speed against error of each method, measured on one scene whose exact answer
//! is known (constant b0: the closed form is exact to rounding), and of Monte
//! Carlo band edges against exact quantiles (normal v0 into a monotone model).

use std::time::Instant;

use super::Table;
use crate::mc::{propagate, Dist, LawDraw, McInputs, McOptions};
use crate::scene::PreparedScene;
use crate::solver::{Solver, SolverChoice};

/// (method, relative error, seconds per call).
pub(crate) type Point = (String, f64, f64);

fn time<F: FnMut()>(mut f: F) -> f64 {
    // One call first, so the first method of a kind does not pay for cold caches.
    f();
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed().as_secs_f64() < 0.02 || n < 3 {
        f();
        n += 1;
    }
    start.elapsed().as_secs_f64() / n as f64
}

/// Measures each method on `scene` at v0 (b0 constant in the shot).
pub(crate) fn measure(
    scene: &PreparedScene,
    v0: f64,
    law: &crate::b0::NamedLaw,
) -> Result<(Vec<Point>, Vec<Point>), String> {
    let (motion, _, _) = scene.motion(v0).map_err(|e| e.to_string())?;
    let exact = motion
        .solve(SolverChoice::Auto, 1e-10)
        .map_err(|e| e.to_string())?
        .stop
        .depth()
        .ok_or("never stops")?;
    let mut solvers = Vec::new();
    let t = time(|| {
        std::hint::black_box(motion.solve(SolverChoice::Auto, 1e-10).ok());
    });
    solvers.push(("closed form".to_string(), f64::EPSILON, t));
    for (solver, name) in [(Solver::Quadrature, "quadrature"), (Solver::Ode, "ODE")] {
        for tol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
            let r = motion
                .solve(SolverChoice::Force(solver), tol)
                .map_err(|e| e.to_string())?;
            let err = ((r.stop.depth().unwrap_or(f64::NAN) - exact) / exact)
                .abs()
                .max(f64::EPSILON);
            let t = time(|| {
                std::hint::black_box(motion.solve(SolverChoice::Force(solver), tol).ok());
            });
            solvers.push((format!("{name}, tol {tol:.0e}"), err, t));
        }
    }
    // Monte Carlo: the 97.5% edge of Lf for v0 ~ N(v0, 20 m/s) against the exact quantile.
    let sd = 20.0;
    let target = &scene.scene().target;
    let mut inputs = McInputs::nominal(
        target,
        &scene.scene().projectile,
        vec![v0],
        scene.scene().a0,
        LawDraw::Fixed(law.clone()),
    );
    inputs.v0_scatter = Dist::Normal { mean: 0.0, sd };
    let q = scene
        .depth(v0 + Dist::Normal { mean: 0.0, sd }.quantile(0.975))
        .map_err(|e| e.to_string())?
        .ok_or("never stops")?;
    let mut mc = Vec::new();
    for samples in [4096usize, 16384, 65536, 262144] {
        let opts = McOptions {
            samples,
            percentiles: vec![97.5],
            ..Default::default()
        };
        let start = Instant::now();
        let r = propagate(&inputs, &opts, &|_, _| {})?;
        let t = start.elapsed().as_secs_f64();
        let e = r.bands[0].depth[0];
        mc.push((
            format!("Monte Carlo, {samples} samples (stated MC error {:.1e})", e.mc_se / q),
            ((e.value - q) / q).abs().max(f64::EPSILON),
            t,
        ));
    }
    Ok((solvers, mc))
}

/// The table of a measurement.
pub(crate) fn table(points: &[Point]) -> Table {
    Table {
        header: ["method", "relative error of Lf", "time per call"]
            .map(String::from)
            .to_vec(),
        rows: points
            .iter()
            .map(|(m, e, t)| {
                let time = if *t < 1e-6 {
                    format!("{:.0} ns", t * 1e9)
                } else if *t < 1e-3 {
                    format!("{:.2} us", t * 1e6)
                } else {
                    format!("{:.2} ms", t * 1e3)
                };
                vec![m.clone(), format!("{e:.1e}"), time]
            })
            .collect(),
    }
}
