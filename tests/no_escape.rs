//! Whatever name a user gives (`--name`, a data set's stem, `--shot-id`), a
//! write lands inside the folder they named or is refused: a property over
//! arbitrary strings, checked by listing everything under a sandbox.

mod common;

use common::repo;
use penfit::data::{load, write_dataset, Format, LoadOptions};
use penfit::fit::artifact::Artifact;
use proptest::prelude::*;

/// Every file under `root`, recursively.
fn files_under(root: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// Names a user might type, hostile ones over-represented.
fn names() -> impl Strategy<Value = String> {
    prop_oneof![
        ".{0,24}",
        "[./\\\\a-z]{0,12}",
        Just(String::new()),
        Just("..".to_string()),
        Just("../evil".to_string()),
        Just("/tmp/evil".to_string()),
        Just("a/../../evil".to_string()),
        Just(".hidden".to_string()),
        Just("x\0y".to_string()),
        Just("-rf".to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn a_saved_fit_or_data_set_never_lands_outside_its_folder(name in names()) {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        std::fs::create_dir(&out).unwrap();
        let mut fit = Artifact::load(&repo("fits/aluminium-1-b0.toml")).unwrap();
        fit.name = name.clone();
        let saved = fit.save(&out, false);
        let (data, _) = load(&[repo("tests/data/good/shots.csv")], &LoadOptions::default()).unwrap();
        let written = write_dataset(&data, &out, &name, Format::Csv, false);
        for f in files_under(root.path()) {
            prop_assert!(f.starts_with(&out), "{name:?} wrote {}", f.display());
            prop_assert_eq!(f.parent(), Some(out.as_path()), "{:?} made a subfolder: {}", name, f.display());
        }
        // A refused name leaves nothing; an accepted one is a plain stem.
        if saved.is_err() && written.is_err() {
            prop_assert!(files_under(root.path()).is_empty());
        }
        if saved.is_ok() {
            prop_assert!(penfit::io::check_file_stem("name", &name).is_ok());
        }
    }
}
