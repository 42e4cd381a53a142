//! Speed against error of each method, measured on one scene whose exact answer
//! is known (constant b0: the closed form is exact to rounding), and of Monte
//! Carlo band edges against exact quantiles (normal v0 into a monotone model).

use crate::report::ReportError;
use std::time::Instant;

use crate::b0::LawLibrary;
use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::mc::{propagate, Dist, LawDraw, McInputs, McOptions};
use crate::report::figures::{flat_projectile, COLORS};
use crate::report::svg::{Chart, Series};
use crate::report::{Section, Table};
use crate::scene::PreparedScene;
use crate::scene::Scene;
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
) -> Result<(Vec<Point>, Vec<Point>), ReportError> {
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
        let opts = McOptions::default()
            .with_samples(samples)?
            .with_percentiles(vec![97.5])?;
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

/// The speed-against-error section: every solver forced at several
/// tolerances on one scene with an exact answer, and a Monte Carlo band
/// edge against its exact value.
///
/// # Errors
/// A message if the scene cannot be prepared or a solver fails.
pub(crate) fn section(sph: &Dataset) -> Result<Section, ReportError> {
    let target = sph.shots[0].target.clone();
    let law = LawLibrary::shipped()
        .resolve("forrestal1988", None)
        .map_err(|e| e.to_string())?;
    let scene = PreparedScene::new(Scene::new(
        target,
        flat_projectile()?,
        vec![],
        law.clone(),
        A0Law::Bishop,
    ))
    .map_err(|e| e.to_string())?;
    let (solvers, mc) = measure(&scene, 1500.0, &law)?;
    let group = |prefix: &str, pts: &[Point]| {
        pts.iter()
            .filter(|p| p.0.starts_with(prefix))
            .map(|p| (p.1, p.2))
            .collect::<Vec<_>>()
    };
    let speed_chart = Chart {
        title: format!("Speed against error (Lf, {}, 1.5 km/s)", scene.scene().target.name()),
        x_label: "relative error of Lf".into(),
        y_label: "time per call (s)".into(),
        log_x: true,
        log_y: true,
        equal_aspect: false,
        series: vec![
            Series::Points {
                name: "closed form".into(),
                color: COLORS[0],
                points: group("closed", &solvers),
                errors: None,
            },
            Series::Line {
                name: "quadrature".into(),
                color: COLORS[1],
                points: group("quadrature", &solvers),
                dashed: false,
            },
            Series::Line {
                name: "ODE".into(),
                color: COLORS[2],
                points: group("ODE", &solvers),
                dashed: false,
            },
            Series::Line {
                name: "Monte Carlo band edge".into(),
                color: COLORS[3],
                points: group("Monte", &mc),
                dashed: true,
            },
        ],
    };
    Ok(Section {
        heading: "Speed against error".into(),
        text: vec![
            format!("One scene with an exact answer (constant b0, so the closed form is exact to rounding): each solver forced at several tolerances, timed on this machine ({} build). Monte Carlo: the 97.5% edge of Lf for v0 ~ N(1.5 km/s, 20 m/s) against its exact value (the model is monotone in v0), with the stated MC error beside the true error.", if cfg!(debug_assertions) { "debug" } else { "release" }),
            "The solver penfit chooses is the cheapest exact one: the closed form whenever b0 is fixed during the shot.".into(),
        ],
        plots: vec![("speed-error".into(), speed_chart.render())],
        tables: vec![table(&solvers), table(&mc)],
    })
}
