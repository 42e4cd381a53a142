//! Fuzzes the scene-file reader and, for scenes that read, the scene's
//! construction and prediction; and the saved-fit reader with its checks,
//! and the law it yields. Any result is fine; a panic, abort or hang is a bug.
//! Run: `cargo +nightly fuzz run scenes -- -max_total_time=600`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use penfit::b0::LawLibrary;
use penfit::fit::artifact::Artifact;
use penfit::scene_spec::SceneSpec;
use penfit::{PreparedScene, TargetLibrary};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(spec) = SceneSpec::from_toml(text, "fuzz.toml") {
        let targets = TargetLibrary::shipped();
        let laws = LawLibrary::shipped();
        if let Ok(scene) = spec.build(&targets, &laws) {
            if scene.speeds.len() <= 64 {
                if let Ok(prepared) = PreparedScene::new(scene) {
                    let _ = prepared.predict_all();
                }
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fit.toml");
    std::fs::write(&path, data).unwrap();
    if let Ok(fit) = Artifact::load(&path) {
        let _ = fit.named_law();
        let _ = fit.model_error_draw();
        let _ = fit.a0();
    }
});
