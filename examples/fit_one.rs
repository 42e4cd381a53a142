//! Fits b0 to each synthetic history shipped in data/synthetic and prints it
//! beside the truth (data/synthetic/truth.toml). Run: `cargo run --example fit_one`.

use penfit::data::{load, LoadOptions};
use penfit::fit::{fit_shot, ShotFitOptions};

fn main() {
    let files = [
        "data/synthetic/synthetic_shots.csv",
        "data/synthetic/synthetic_histories.csv",
    ];
    let (data, _) = load(&files, &LoadOptions::default()).expect("the shipped data load");
    let truth: toml::Table = std::fs::read_to_string("data/synthetic/truth.toml")
        .unwrap()
        .parse()
        .unwrap();
    let mut true_b0 = std::collections::HashMap::new();
    for t in truth["target"].as_array().unwrap() {
        for s in t["shots"].as_array().unwrap() {
            true_b0.insert(s["id"].as_str().unwrap().to_string(), s["b0"].as_float().unwrap());
        }
    }
    for shot in &data.shots {
        for fit_a0 in [false, true] {
            let f = fit_shot(
                shot,
                &ShotFitOptions {
                    fit_a0,
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "{:<24} b0 {:.5} +- {:.5} [{:.5}, {:.5}] truth {:.5}  A0 {:?}  rms {:.4} mm  evals {} {:?}",
                f.shot_id,
                f.b0.value,
                f.b0.se,
                f.b0.interval.0,
                f.b0.interval.1,
                true_b0[&f.shot_id],
                f.a0.map(|a| (a.value, a.se)),
                f.residual_rms * 1e3,
                f.evaluations,
                f.warnings
            );
        }
    }
}
