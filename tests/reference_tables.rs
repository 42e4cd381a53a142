//! Reproduces the tables of Shaw (2012), Mechanics of Materials 50:22-35, from the
//! data in data/reference/ (transcribed from the paper) and the re-derived values
//! of docs/physics.md, what the model reproduces. Each tolerance comes from `penfit::tolerance::accept`.

mod common;

use common::{csv_rows, scene};
use penfit::nose::{Cone, Flat, Hemisphere, Nose, Ogive};
use penfit::tolerance::accept::*;
use penfit::{A0Law, TargetLibrary};

const SPEEDS_KM_S: [f64; 9] = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5];

fn flat(target: &str, law: &str) -> penfit::PreparedScene {
    // Shaw (2012) Tables 3-4: flat nose, D0 = 6.4 mm, m = 3.6 g.
    scene(target, law, 3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0)
}

#[test]
fn table2_interface_stress_a0y0() {
    // Shaw (2012) Table 2, cavity-expansion column: 1.466 and 2.562 GPa.
    // docs/physics.md, resistive force: Bishop gives 1.4535 and 2.537 GPa.
    let lib = TargetLibrary::shipped();
    for (name, paper, bishop) in [("aluminium-1", 1.466, 1.4535), ("aluminium-2", 2.562, 2.537)] {
        let s = A0Law::Bishop.strength(lib.get(name).unwrap()).unwrap() / 1e9;
        assert!(
            ((s - paper) / paper).abs() < TABLE2_STRESS_REL,
            "{name}: {s} GPa vs Table 2 {paper}"
        );
        assert!((s - bishop).abs() < 5e-4, "{name}: {s} GPa vs docs/physics.md {bishop}");
    }
    // And the table's rows, against the SPH stress at rest (1.45-1.48 and 2.51-2.56 GPa).
    for row in csv_rows("data/reference/interface_stress.csv") {
        let s = A0Law::Bishop.strength(lib.get(&row["target"]).unwrap()).unwrap() / 1e9;
        let sph: f64 = row["stress_sph_gpa"].parse().unwrap();
        assert!(((s - sph) / sph).abs() < 0.025, "{row:?}: {s}");
    }
}

#[test]
fn table3_and_4_flat_nose_quartic() {
    // docs/physics.md, what the model reproduces, re-derived from the paper's equations (Tables 3 and 4).
    let expected = [
        (
            "aluminium-1",
            [7.4, 13.8, 20.9, 28.4, 36.3, 44.5, 52.9, 61.4, 69.9],
            [32.3, 43.0, 51.6, 59.0, 65.6, 71.6, 77.1, 82.2, 86.7],
        ),
        (
            "aluminium-2",
            [4.4, 8.6, 13.5, 19.0, 25.0, 31.5, 38.3, 45.2, 52.1],
            [19.1, 26.0, 32.0, 37.3, 42.3, 46.9, 51.2, 55.1, 58.7],
        ),
    ];
    for (target, depths, times) in expected {
        let s = flat(target, "quartic");
        for (i, v) in SPEEDS_KM_S.iter().enumerate() {
            let p = s.predict(v * 1e3).unwrap();
            assert_eq!(p.result.solver, penfit::Solver::ClosedForm);
            let lf = p.result.stop.depth().unwrap() * 1e3;
            let tf = p.result.stop.time().unwrap() * 1e6;
            assert!(
                (lf - depths[i]).abs() < REPRODUCED_DEPTH_MM,
                "{target} {v} km/s: Lf {lf} vs {}",
                depths[i]
            );
            assert!(
                (tf - times[i]).abs() < REPRODUCED_TIME_US,
                "{target} {v} km/s: tf {tf} vs {}",
                times[i]
            );
        }
    }
}

#[test]
fn table3_and_4_against_the_printed_model_columns() {
    // Shaw (2012) Table 3 `depth_shaw_model_mm` and Table 4 `stop_time_shaw_model_us`.
    // The printed tf of aluminium-1 strays from the paper's own equations by up to
    // 4.9% (docs/physics.md, what the model reproduces), hence the 5% limit on time.
    for row in csv_rows("data/reference/flat_sph_depth.csv") {
        let s = flat(&row["target"], "quartic");
        let v: f64 = row["impact_velocity_km_s"].parse().unwrap();
        let printed: f64 = row["depth_shaw_model_mm"].parse().unwrap();
        let lf = s.predict(v * 1e3).unwrap().result.stop.depth().unwrap() * 1e3;
        let ok = (lf - printed).abs() <= PRINTED_DEPTH_MM || ((lf - printed) / printed).abs() <= PRINTED_DEPTH_REL;
        assert!(ok, "{row:?}: Lf {lf}");
    }
    for row in csv_rows("data/reference/flat_sph_time.csv") {
        let s = flat(&row["target"], "quartic");
        let v: f64 = row["impact_velocity_km_s"].parse().unwrap();
        let printed: f64 = row["stop_time_shaw_model_us"].parse().unwrap();
        let tf = s.predict(v * 1e3).unwrap().result.stop.time().unwrap() * 1e6;
        assert!(((tf - printed) / printed).abs() <= PRINTED_TIME_REL, "{row:?}: tf {tf}");
    }
}

fn forrestal_rows(nose: &str) -> Vec<std::collections::HashMap<String, String>> {
    csv_rows("data/reference/forrestal1988.csv")
        .into_iter()
        .filter(|r| r["nose"] == nose)
        .collect()
}

fn forrestal_depth(row: &std::collections::HashMap<String, String>, nose: Nose) -> f64 {
    let mu: f64 = row["friction"].parse().unwrap();
    let m: f64 = row["mass_g"].parse::<f64>().unwrap() * 1e-3;
    let d: f64 = row["diameter_mm"].parse::<f64>().unwrap() * 1e-3;
    let v: f64 = row["impact_velocity_m_s"].parse().unwrap();
    let s = scene("aluminium-1", "quartic", m, d, nose, mu);
    s.predict(v).unwrap().result.stop.depth().unwrap() * 1e3
}

fn check_nose_table(nose_name: &str, nose: Nose, expected: &[f64], tol_mm: f64, printed_check: bool) {
    let rows = forrestal_rows(nose_name);
    assert_eq!(rows.len(), expected.len());
    for (row, want) in rows.iter().zip(expected) {
        let lf = forrestal_depth(row, nose.clone());
        assert!(
            (lf - want).abs() < tol_mm,
            "{nose_name} {row:?}: Lf {lf} vs docs/physics.md {want}"
        );
        if printed_check {
            let printed: f64 = row["depth_shaw_model_mm"].parse().unwrap();
            let ok = (lf - printed).abs() <= PRINTED_NOSE_DEPTH_MM
                || ((lf - printed) / printed).abs() <= PRINTED_NOSE_DEPTH_REL;
            assert!(ok, "{nose_name} {row:?}: Lf {lf} vs printed {printed}");
        }
    }
}

#[test]
fn table6_hemisphere() {
    // Forrestal et al. (1988) shots as quoted in Shaw (2012) Table 6, mu = 0.125.
    // docs/physics.md, what the model reproduces: 30.5 76.2 111.6 142.4 150.4 34.9 80.2 121.1 mm.
    let want = [30.5, 76.2, 111.6, 142.4, 150.4, 34.9, 80.2, 121.1];
    check_nose_table(
        "spherical",
        Nose::Hemisphere(Hemisphere),
        &want,
        REPRODUCED_DEPTH_MM,
        true,
    );
}

#[test]
fn table8_ogive() {
    // Shaw (2012) Table 8, ogive s = 21.3 mm on D0 = 7.1 mm (CRH 3), mu = 0.04.
    // docs/physics.md, what the model reproduces: 34.6 92.0 106.1 165.4 253.7 333.2 mm.
    let want = [34.6, 92.0, 106.1, 165.4, 253.7, 333.2];
    let ogive = Nose::Ogive(Ogive::from_radius(21.3e-3, 7.1e-3).unwrap());
    check_nose_table("ogival", ogive, &want, REPRODUCED_DEPTH_MM, true);
}

#[test]
fn table7_cone_with_the_sin_squared_correction() {
    // Shaw (2012) Table 7, cone half-angle 18.352 deg, mu = 0.1. With the sin^2(phi)
    // that the printed eq. 29 drops (docs/physics.md, nose factors and what the model reproduces):
    // 40.0 65.5 127.7 144.0 163.2 189.8 257.4 mm (paper prints 41 68 132 149 169 197 270).
    let want = [40.0, 65.5, 127.7, 144.0, 163.2, 189.8, 257.4];
    let cone = Nose::Cone(Cone::new(18.352f64.to_radians()).unwrap());
    check_nose_table("conical", cone, &want, CONE_DEPTH_MM, false);
}

#[test]
fn table3_masri_durban_column() {
    // docs/physics.md, what the model reproduces, Masri-Durban flat nose 3.6 g, Lf by quadrature.
    let expected = [
        ("aluminium-1", [7.6, 14.0, 20.3, 26.3, 31.7, 36.8, 41.5, 45.9, 50.1]),
        ("aluminium-2", [4.8, 9.4, 14.5, 19.6, 24.5, 29.2, 33.7, 38.0, 42.1]),
    ];
    for (target, depths) in expected {
        let s = flat(target, "masri-durban");
        for (i, v) in SPEEDS_KM_S.iter().enumerate() {
            let p = s.predict(v * 1e3).unwrap();
            assert_eq!(p.result.solver, penfit::Solver::Quadrature);
            let lf = p.result.stop.depth().unwrap() * 1e3;
            assert!(
                (lf - depths[i]).abs() < MASRI_DURBAN_DEPTH_MM,
                "{target} {v}: {lf} vs {}",
                depths[i]
            );
        }
    }
    // Against the printed column of Table 3 (`depth_masri_durban_mm`): 6% or 1 mm.
    for row in csv_rows("data/reference/flat_sph_depth.csv") {
        let s = flat(&row["target"], "masri-durban");
        let v: f64 = row["impact_velocity_km_s"].parse().unwrap();
        let printed: f64 = row["depth_masri_durban_mm"].parse().unwrap();
        let lf = s.predict(v * 1e3).unwrap().result.stop.depth().unwrap() * 1e3;
        let ok =
            (lf - printed).abs() <= PRINTED_MD_DEPTH_MM || ((lf - printed) / printed).abs() <= PRINTED_MD_DEPTH_REL;
        assert!(ok, "{row:?}: {lf}");
    }
}

#[test]
fn the_shipped_b0_laws_are_the_papers_coefficients() {
    // Shaw (2012) eq. 19 (quartics) and the linear fits beside it, v0 in km/s,
    // valid 0.5-2.5 km/s; Forrestal, Okajima & Luk (1988) b0 = 1.041. Pinned
    // exactly: a change in the fourth significant digit moves no depth of the
    // reference tables past their 0.15 mm tolerance, so only this sees it.
    use penfit::b0::{B0Law, LawLibrary};
    let lib = LawLibrary::shipped();
    let polynomial = |name: &str| match lib.resolve(name, None).unwrap().law {
        B0Law::Polynomial(p) => {
            // Coefficients of v in m/s: c_k (km/s) = coefficient * scale^k.
            let scale = p.scale();
            assert_eq!(p.center(), 0.0, "{name}");
            let km: Vec<f64> = p
                .coefficients()
                .iter()
                .enumerate()
                .map(|(k, c)| c * (scale / 1e3).powi(k as i32))
                .collect();
            (km, p.range())
        }
        other => panic!("{name}: {other:?}"),
    };
    for (name, paper) in [
        ("quartic-0.4gpa", vec![1.8603, -1.0059, 0.2860, -0.0373, 0.0019]),
        ("quartic-0.8gpa", vec![2.8697, -2.1346, 0.7877, -0.1369, 0.0092]),
        ("linear-0.4gpa", vec![1.2854, -0.1971]),
        ("linear-0.8gpa", vec![1.5650, -0.2582]),
    ] {
        let (km, range) = polynomial(name);
        assert_eq!(km.len(), paper.len(), "{name}");
        for (k, (a, b)) in km.iter().zip(&paper).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs(),
                "{name} c{k}: {a} against the paper's {b}"
            );
        }
        assert_eq!(range, Some((500.0, 2500.0)), "{name}");
    }
    match lib.resolve("forrestal1988", None).unwrap().law {
        B0Law::Constant(c) => assert_eq!(c.value(), 1.041),
        other => panic!("{other:?}"),
    }
}
