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
