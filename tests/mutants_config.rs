//! The cargo-mutants configuration names files and test binaries that
//! exist, so a renamed module or test does not silently drop out of the
//! mutation campaign (docs/validation.md, mutation testing).

use std::path::Path;

fn config() -> toml::Table {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/.cargo/mutants.toml")).unwrap();
    text.parse().unwrap()
}

fn strings(t: &toml::Table, key: &str) -> Vec<String> {
    t[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is not a list"))
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

/// The .rs files under `dir`, recursively.
fn rust_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out
}

#[test]
fn every_glob_matches_source_and_every_test_binary_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let c = config();
    for glob in strings(&c, "examine_globs").iter().chain(&strings(&c, "exclude_globs")) {
        let matched = match glob.strip_suffix("/**/*.rs") {
            Some(dir) => !rust_files(&root.join(dir)).is_empty(),
            None => {
                assert!(
                    !glob.contains('*'),
                    "{glob}: only FILE or DIR/**/*.rs globs are checked here"
                );
                root.join(glob).is_file()
            }
        };
        assert!(matched, "{glob} matches no source file");
    }
    let args = strings(&c, "additional_cargo_test_args");
    let tests: Vec<&String> = args
        .iter()
        .zip(args.iter().skip(1))
        .filter(|(flag, _)| flag.as_str() == "--test")
        .map(|(_, name)| name)
        .collect();
    assert!(tests.len() >= 10, "{tests:?}");
    for t in tests {
        assert!(
            root.join("tests").join(format!("{t}.rs")).is_file(),
            "--test {t}: no tests/{t}.rs"
        );
    }
    assert!(args.contains(&"--lib".to_string()), "the library's own tests must run");
}

#[test]
fn the_core_is_mutated_and_the_slow_parts_are_not() {
    let c = config();
    let globs = strings(&c, "examine_globs");
    for core in [
        "src/b0/**/*.rs",
        "src/nose/**/*.rs",
        "src/solver/**/*.rs",
        "src/fit/**/*.rs",
        "src/mc/**/*.rs",
        "src/data/**/*.rs",
        "src/units.rs",
        "src/io.rs",
    ] {
        assert!(globs.iter().any(|g| g == core), "{core} is not mutated");
    }
    assert!(!globs
        .iter()
        .any(|g| g.starts_with("src/sph") || g.starts_with("src/bin") || g.starts_with("src/report")));
}
