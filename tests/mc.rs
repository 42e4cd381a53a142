//! Monte Carlo propagation and Sobol indices against known answers.

mod common;

use common::repo;
use penfit::b0::LawLibrary;
use penfit::fit::artifact::Artifact;
use penfit::mc::{propagate, sobol, Dist, LawDraw, McInputs, McOptions};
use penfit::nose::{Flat, Nose};
use penfit::{A0Law, PreparedScene, Projectile, Scene, TargetLibrary};

fn inputs(law: LawDraw, v0_scatter: Dist) -> McInputs {
    McInputs {
        speeds: vec![800.0, 1500.0],
        v0_scatter,
        mass: Dist::Fixed(3.6e-3),
        diameter: Dist::Fixed(6.4e-3),
        density: Dist::Fixed(2710.0),
        youngs_modulus: Dist::Fixed(68.9e9),
        poisson_ratio: Dist::Fixed(0.33),
        yield_stress: Dist::Fixed(0.4e9),
        friction: Dist::Fixed(0.0),
        nose: Nose::Flat(Flat),
        a0: A0Law::Bishop,
        law,
        model_error: penfit::mc::ModelErrorDraw::None,
    }
}

fn constant_law() -> LawDraw {
    LawDraw::Fixed(LawLibrary::shipped().resolve("forrestal1988", None).unwrap())
}

#[test]
fn bands_equal_the_exact_quantiles_for_a_monotone_model() {
    // v0 ~ Normal(grid, 20 m/s), all else fixed: Lf(v0) is increasing, so the
    // p-quantile of Lf is Lf at the p-quantile of v0.
    let v0 = Dist::Normal { mean: 0.0, sd: 20.0 };
    let opts = McOptions::default()
        .with_samples(40_000)
        .unwrap()
        .with_percentiles(vec![2.5, 16.0, 50.0, 84.0, 97.5])
        .unwrap();
    let r = propagate(&inputs(constant_law(), v0), &opts, &|_, _| {}).unwrap();
    let t = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
    let p = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap();
    let law = LawLibrary::shipped().resolve("forrestal1988", None).unwrap();
    let scene = PreparedScene::new(Scene::new(t, p, vec![], law, A0Law::Bishop)).unwrap();
    for band in &r.bands {
        for e in &band.depth {
            let exact = scene
                .depth(band.v0 + v0.quantile(e.percentile / 100.0))
                .unwrap()
                .unwrap();
            assert!(e.mc_se > 0.0);
            assert!(
                (e.value - exact).abs() < 4.0 * e.mc_se,
                "v0 {} p{}: {} vs exact {exact} (se {})",
                band.v0,
                e.percentile,
                e.value,
                e.mc_se
            );
        }
        assert!(band.delta_agrees, "{band:?}");
        assert_eq!((band.invalid, band.never_stop), (0, 0));
    }
}

#[test]
fn same_seed_same_numbers_with_one_and_two_threads() {
    let v0 = Dist::Normal { mean: 0.0, sd: 30.0 };
    let mut x = inputs(constant_law(), v0);
    x.yield_stress = Dist::LogNormal {
        median: 0.4e9,
        sigma: 0.1,
    };
    x.friction = Dist::Uniform { low: 0.0, high: 0.1 };
    let one = propagate(
        &x,
        &McOptions::default().with_samples(20_000).unwrap().with_threads(1),
        &|_, _| {},
    )
    .unwrap();
    let two = propagate(
        &x,
        &McOptions::default().with_samples(20_000).unwrap().with_threads(2),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(one, two);
    let other = propagate(
        &x,
        &McOptions::default()
            .with_samples(20_000)
            .unwrap()
            .with_threads(2)
            .with_seed(7),
        &|_, _| {},
    )
    .unwrap();
    assert_ne!(one.bands[0].depth[1].value, other.bands[0].depth[1].value);
}

#[test]
fn precision_keeps_sampling_until_every_edge_is_known() {
    let x = inputs(constant_law(), Dist::Normal { mean: 0.0, sd: 50.0 });
    let r = propagate(
        &x,
        &McOptions::default()
            .with_samples(4096)
            .unwrap()
            .with_precision(0.005e-3, 5_000_000)
            .unwrap(),
        &|_, _| {},
    )
    .unwrap();
    assert!(r.samples > 4096);
    assert!(r.bands.iter().all(|b| b.depth.iter().all(|e| e.mc_se <= 0.005e-3)));
    assert!(r.notes.iter().any(|n| n.contains("known to")), "{:?}", r.notes);
    // The doublings keep the chunks already run (a chunk's draws depend only on
    // the seed and its index), so the bands are those of one run of that size.
    let plain = propagate(&x, &McOptions::default().with_samples(r.samples).unwrap(), &|_, _| {}).unwrap();
    assert_eq!(plain.samples, r.samples);
    for (a, b) in r.bands.iter().zip(&plain.bands) {
        assert_eq!(a.depth, b.depth);
        assert_eq!(a.time, b.time);
        assert_eq!((a.depth_mean, a.depth_sd), (b.depth_mean, b.depth_sd));
    }
}

#[test]
fn fitted_coefficients_are_drawn_jointly_from_the_artifact() {
    let a = Artifact::load(&repo("fits/aluminium-1-b0.toml")).unwrap();
    let x = inputs(LawDraw::Artifact(Box::new(a)), Dist::Fixed(0.0));
    let r = propagate(&x, &McOptions::default().with_samples(40_000).unwrap(), &|_, _| {}).unwrap();
    for b in &r.bands {
        // Only the law is uncertain: the median is the nominal depth, the band is
        // not degenerate, and first-order propagation agrees for this small spread.
        assert!(
            (b.depth[1].value - b.depth_nominal).abs() < 4.0 * b.depth[1].mc_se + 1e-9,
            "{b:?}"
        );
        assert!(b.depth[2].value > b.depth[0].value);
        assert!(b.delta_agrees, "{b:?}");
    }
}

#[test]
fn a_strongly_nonlinear_spread_is_flagged_against_the_delta_method() {
    let mut x = inputs(constant_law(), Dist::Fixed(0.0));
    x.yield_stress = Dist::LogNormal {
        median: 0.4e9,
        sigma: 1.2,
    };
    let r = propagate(&x, &McOptions::default().with_samples(20_000).unwrap(), &|_, _| {}).unwrap();
    assert!(r.bands.iter().any(|b| !b.delta_agrees), "{:?}", r.bands);
    assert!(r.notes.iter().any(|n| n.contains("delta method")));
}

#[test]
fn sobol_indices_of_the_ishigami_function() {
    // Ishigami & Homma (1990), a = 7, b = 0.1, x ~ U(-pi, pi); published values
    // S1 = 0.314, 0.442, 0; ST = 0.558, 0.442, 0.244. A fourth input is ignored.
    let pi = std::f64::consts::PI;
    let u = Dist::Uniform { low: -pi, high: pi };
    let f = |x: &[f64]| x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin();
    let idx = sobol(f, &[u, u, u, u], 100_000, 42);
    let want_s1 = [0.314, 0.442, 0.0, 0.0];
    let want_st = [0.558, 0.442, 0.244, 0.0];
    for i in 0..4 {
        let s = idx[i];
        assert!(
            (s.first - want_s1[i]).abs() < 4.0 * s.first_se + 0.005,
            "S1[{i}] = {} +- {}",
            s.first,
            s.first_se
        );
        assert!(
            (s.total - want_st[i]).abs() < 4.0 * s.total_se + 0.005,
            "ST[{i}] = {} +- {}",
            s.total,
            s.total_se
        );
    }
    // The ignored input: exactly zero effect.
    assert_eq!((idx[3].first, idx[3].total), (0.0, 0.0));
}

/// The model error's draw: with every input and the law fixed, Lf is the
/// nominal depth times exp(tau z), so its 2.5 and 97.5 percentiles are the
/// nominal times exp(-+1.959964 tau), within their stated MC errors.
#[test]
fn the_model_error_spreads_lf_as_a_lognormal_factor() {
    use penfit::mc::ModelErrorDraw;
    let law = LawDraw::Fixed(LawLibrary::shipped().resolve("quartic", Some("aluminium-1")).unwrap());
    let mut i = inputs(law, Dist::Fixed(0.0));
    i.speeds = vec![1000.0];
    let nominal = propagate(&i, &McOptions::default().with_samples(4096).unwrap(), &|_, _| {})
        .unwrap()
        .bands[0]
        .depth_nominal;
    for draw in [ModelErrorDraw::LnDepth(0.1), ModelErrorDraw::LnB0(0.3)] {
        i.model_error = draw;
        let o = McOptions::default()
            .with_samples(200_000)
            .unwrap()
            .with_percentiles(vec![2.5, 50.0, 97.5])
            .unwrap();
        let b = &propagate(&i, &o, &|_, _| {}).unwrap().bands[0];
        let want: Vec<f64> = match draw {
            ModelErrorDraw::LnDepth(t) => [-1.959964, 0.0, 1.959964]
                .iter()
                .map(|z| nominal * (z * t).exp())
                .collect(),
            _ => {
                // Lf falls as b0 rises, so the upper b0 quantile gives the lower
                // Lf edge. Shaw's quartic at 1 km/s (Shaw 2012, eq. 19):
                // 0.0019 - 0.0373 + 0.2860 - 1.0059 + 1.8603 = 1.1050.
                let (t, b0) = (draw.tau(), 0.0019 - 0.0373 + 0.2860 - 1.0059 + 1.8603);
                let area = std::f64::consts::PI * 6.4e-3f64.powi(2) / 4.0;
                let target = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
                let f0 = area * A0Law::Bishop.strength(&target).unwrap();
                [1.959964, 0.0, -1.959964]
                    .iter()
                    .map(|z: &f64| {
                        let k = area * target.density() * b0 * (z * t).exp();
                        penfit::solver::closed_form_depth(3.6e-3, 1000.0, f0, k).unwrap()
                    })
                    .collect()
            }
        };
        for (e, w) in b.depth.iter().zip(&want) {
            assert!(
                (e.value - w).abs() <= 4.0 * e.mc_se + 1e-9,
                "{draw:?} p{}: {} vs {w} (mc se {})",
                e.percentile,
                e.value,
                e.mc_se
            );
        }
        // The delta method carries the model error too.
        assert!(b.delta_agrees, "{draw:?}: delta sd {} vs MC {}", b.delta_sd, b.depth_sd);
    }
}

/// Options are checked as they are set, so a run never starts with options
/// that cannot give bands.
#[test]
fn options_refuse_what_cannot_give_bands_when_set() {
    let o = McOptions::default();
    assert!(o.clone().with_samples(0).is_err());
    assert!(o.clone().with_percentiles(vec![]).is_err());
    for bad in [0.0, 100.0, -1.0, f64::NAN] {
        let e = o.clone().with_percentiles(vec![50.0, bad]).unwrap_err();
        assert!(e.to_string().contains("must be between 0 and 100"), "{bad}: {e}");
    }
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(o.clone().with_precision(bad, 1 << 20).is_err(), "{bad}");
    }
    assert_eq!(o.clone().with_threads(0).threads(), 1);
    assert_eq!(o.clone().with_threads(1000).threads(), penfit::threads::MAX_THREADS);
    let set = o.with_samples(8192).unwrap().with_precision(1e-5, 1 << 20).unwrap();
    assert_eq!((set.samples(), set.precision()), (8192, Some(1e-5)));
}
