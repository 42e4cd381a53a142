//! Helpers shared by the integration tests.
#![allow(dead_code)]

use penfit::b0::LawLibrary;
use penfit::nose::Nose;
use penfit::{A0Law, PreparedScene, Projectile, Scene, TargetLibrary};

/// Path of a file in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Rows of a CSV file as (header -> cell) maps.
pub fn csv_rows(path: &str) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(repo(path)).unwrap();
    let headers = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            headers
                .iter()
                .zip(rec.iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// A prepared scene for a shipped target and law.
pub fn scene(target: &str, law: &str, mass: f64, diameter: f64, nose: Nose, mu: f64) -> PreparedScene {
    let t = TargetLibrary::shipped().get(target).unwrap().clone();
    let law = LawLibrary::shipped().resolve(law, Some(target)).unwrap();
    let p = Projectile::new(mass, diameter, nose, mu).unwrap();
    PreparedScene::new(Scene::new(t, p, vec![], law, A0Law::Bishop)).unwrap()
}

/// The path of the built penfit binary.
pub fn penfit() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_penfit"))
}

/// `penfit sph run` of Shaw's 3.6 g, 6.4 mm flat nose into aluminium-1; the
/// caller adds the speed, resolution and outputs.
pub fn sph_run_al1() -> std::process::Command {
    let mut c = penfit();
    c.args([
        "sph",
        "run",
        "--target",
        "aluminium-1",
        "--mass",
        "3.6g",
        "--diameter",
        "6.4mm",
    ]);
    c
}

/// Shaw's 3.6 g, 6.4 mm projectile into aluminium-1, as flags.
pub const SHAW_FLAT_AL1: [&str; 6] = ["--target", "aluminium-1", "--mass", "3.6g", "--diameter", "6.4mm"];

/// `penfit data synth ARGS --out OUT`: the synthetic shots and histories
/// tables it writes (shots, then histories).
pub fn synthetic_data(out: &std::path::Path, args: &[&str]) -> Vec<std::path::PathBuf> {
    let run = penfit()
        .args(["data", "synth"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    vec![out.join("synthetic_shots.csv"), out.join("synthetic_histories.csv")]
}

/// A data set of its own: synthetic shots on a target defined in a targets
/// file ("my-alloy", with aluminium-1's properties), written twice, in SI and
/// in the units of a US range (grains, inches, feet per second, ksi,
/// lb/in^3). Every other shot has no depth-time history, only its final
/// depth and stop time.
pub struct OwnData {
    /// Shots, histories (SI).
    pub si: Vec<std::path::PathBuf>,
    /// Shots, histories (imperial).
    pub imperial: Vec<std::path::PathBuf>,
    /// The target preset (SI).
    pub targets_si: std::path::PathBuf,
    /// The target preset (imperial).
    pub targets_imperial: std::path::PathBuf,
    /// The shots with a history.
    pub with_history: Vec<String>,
    /// The shots without one.
    pub without_history: Vec<String>,
}

/// Writes [`OwnData`] under `dir`.
pub fn own_target_data(dir: &std::path::Path) -> OwnData {
    let synth = dir.join("synth");
    synthetic_data(
        &synth,
        &[
            "--seed",
            "99",
            "--speeds",
            "0.6:2.2:0.2km/s",
            "--samples",
            "60",
            "--truth",
            "aluminium-1=quartic-0.4gpa",
        ],
    );
    let read = |name: &str| {
        let mut r = csv::Reader::from_path(synth.join(name)).unwrap();
        let headers: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<std::collections::HashMap<String, f64>> = r
            .records()
            .map(|rec| {
                headers
                    .iter()
                    .zip(rec.unwrap().iter())
                    .filter_map(|(h, v)| v.parse().ok().map(|x| (h.clone(), x)))
                    .collect()
            })
            .collect();
        let ids: Vec<String> = csv::Reader::from_path(synth.join(name))
            .unwrap()
            .records()
            .map(|rec| rec.unwrap()[0].to_string())
            .collect();
        (ids, rows)
    };
    let (shot_ids, shots) = read("synthetic_shots.csv");
    let (sample_ids, samples) = read("synthetic_histories.csv");
    let with_history: Vec<String> = shot_ids.iter().step_by(2).cloned().collect();
    let without_history: Vec<String> = shot_ids.iter().skip(1).step_by(2).cloned().collect();
    let unit = |s: &str| penfit::units::lookup(s).unwrap();
    // (SI column, imperial column, the SI unit, the imperial unit).
    let shot_columns: [(&str, &str, &str, &str); 8] = [
        ("mass_g", "mass_gr", "g", "gr"),
        ("diameter_mm", "diameter_in", "mm", "in"),
        ("impact_velocity_m_s", "impact_velocity_ft_s", "m/s", "ft/s"),
        ("final_depth_mm", "final_depth_in", "mm", "in"),
        ("final_depth_sd_mm", "final_depth_sd_in", "mm", "in"),
        ("stop_time_us", "stop_time_us", "us", "us"),
        ("stop_time_resolution_us", "stop_time_resolution_us", "us", "us"),
        ("depth_noise_mm", "depth_noise_in", "mm", "in"),
    ];
    type Column = (&'static str, &'static str, &'static str, &'static str);
    let write = |imperial: bool| -> Vec<std::path::PathBuf> {
        let pick = |c: &Column| -> &'static str {
            if imperial {
                c.1
            } else {
                c.0
            }
        };
        let convert = |c: &Column, v: f64| {
            if imperial {
                unit(c.3).from_si(unit(c.2).to_si(v))
            } else {
                v
            }
        };
        let mut text = format!(
            "shot_id,source,target,nose,friction,{}\n",
            shot_columns.iter().map(pick).collect::<Vec<_>>().join(",")
        );
        for (id, row) in shot_ids.iter().zip(&shots) {
            let cells: Vec<String> = shot_columns
                .iter()
                .map(|c| format!("{}", convert(c, row[c.0])))
                .collect();
            text += &format!("{id},experiment,my-alloy,flat,0,{}\n", cells.join(","));
        }
        let tag = if imperial { "imperial" } else { "si" };
        let shots_file = dir.join(format!("shots_{tag}.csv"));
        std::fs::write(&shots_file, text).unwrap();
        let depth = ("depth_mm", "depth_in", "mm", "in");
        let mut text = format!("shot_id,t_us,{}\n", pick(&depth));
        for (id, row) in sample_ids.iter().zip(&samples) {
            if with_history.contains(id) {
                text += &format!("{id},{},{}\n", row["t_us"], convert(&depth, row["depth_mm"]));
            }
        }
        let histories_file = dir.join(format!("histories_{tag}.csv"));
        std::fs::write(&histories_file, text).unwrap();
        vec![shots_file, histories_file]
    };
    let targets_si = dir.join("targets_si.csv");
    std::fs::write(
        &targets_si,
        "name,density_kg_m3,youngs_modulus_gpa,poisson_ratio,yield_stress_gpa\nmy-alloy,2710,68.9,0.33,0.4\n",
    )
    .unwrap();
    let targets_imperial = dir.join("targets_imperial.csv");
    std::fs::write(
        &targets_imperial,
        format!(
            "name,density_lb_in3,youngs_modulus_ksi,poisson_ratio,yield_stress_ksi\nmy-alloy,{},{},0.33,{}\n",
            unit("lb/in^3").from_si(2710.0),
            unit("ksi").from_si(68.9e9),
            unit("ksi").from_si(0.4e9)
        ),
    )
    .unwrap();
    OwnData {
        si: write(false),
        imperial: write(true),
        targets_si,
        targets_imperial,
        with_history,
        without_history,
    }
}
