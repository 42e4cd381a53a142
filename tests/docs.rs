//! The user documentation matches the program: docs/cli.md holds the help
//! of every subcommand as the binary prints it, and docs/data-formats.md
//! names every column and every unit the loader accepts.
//!
//! After a change to the flags, regenerate the reference part of cli.md:
//!
//! ```sh
//! PENFIT_BLESS=1 cargo test --test docs
//! ```

use std::path::Path;
use std::process::Command;

use penfit::units::UNITS;

/// The line of docs/cli.md after which the generated reference starts.
const MARKER: &str = "<!-- The reference below is generated: PENFIT_BLESS=1 cargo test --test docs -->";

fn help(path: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_penfit"))
        .args(path)
        .arg("--help")
        .output()
        .expect("the binary runs");
    assert!(out.status.success(), "penfit {path:?} --help failed");
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The subcommands a help text lists under "Commands:", `help` left out.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// The reference: every command path's help, depth first, in the order the
/// binary lists them.
fn reference() -> String {
    let mut out = String::new();
    let mut stack: Vec<Vec<String>> = vec![vec![]];
    while let Some(path) = stack.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(&args);
        let title = if path.is_empty() {
            "penfit".to_string()
        } else {
            format!("penfit {}", path.join(" "))
        };
        out.push_str(&format!("\n### `{title}`\n\n```text\n{}\n```\n", text.trim_end()));
        for sub in subcommands(&text).into_iter().rev() {
            let mut p = path.clone();
            p.push(sub);
            stack.push(p);
        }
    }
    out
}

#[test]
fn the_cli_reference_is_the_binarys_own_help() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cli.md");
    let doc = std::fs::read_to_string(&path).expect("docs/cli.md exists");
    let (intro, _) = doc
        .split_once(MARKER)
        .expect("docs/cli.md has the generated-reference marker");
    let want = format!("{intro}{MARKER}\n{}", reference());
    if std::env::var_os("PENFIT_BLESS").is_some() {
        std::fs::write(&path, &want).expect("docs/cli.md is writable");
        return;
    }
    assert!(
        doc == want,
        "docs/cli.md is out of date with the binary's help; run PENFIT_BLESS=1 cargo test --test docs"
    );
}

#[test]
fn the_reference_covers_every_subcommand() {
    let top = subcommands(&help(&[]));
    for want in [
        "predict", "data", "fit", "refit", "mc", "report", "validate", "study", "sph",
    ] {
        assert!(top.iter().any(|c| c == want), "{want} missing from {top:?}");
    }
    assert!(subcommands(&help(&["sph"])).iter().any(|c| c == "sweep"));
    let text = reference();
    assert!(text.contains("### `penfit sph merge`") && text.contains("### `penfit fit law`"));
}

#[test]
fn the_data_formats_page_names_every_column_and_unit() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/data-formats.md"))
        .expect("docs/data-formats.md exists");
    for kind in [penfit::data::TableKind::Shots, penfit::data::TableKind::History] {
        for c in kind.columns() {
            assert!(
                doc.contains(&format!("| `{}` |", c.base)),
                "column {} is not documented",
                c.base
            );
        }
    }
    for u in UNITS {
        assert!(
            doc.contains(&format!("`_{}`", u.suffix)),
            "unit _{} is not documented",
            u.suffix
        );
    }
}

#[test]
fn the_readme_library_example_is_the_example_ci_builds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example = std::fs::read_to_string(root.join("examples/library.rs")).unwrap();
    let body = example[example.find("fn main()").expect("a main")..].trim_end();
    assert!(
        readme.contains(&format!("```rust\n{body}\n```")),
        "README.md's library example differs from examples/library.rs"
    );
}

/// docs/sph.md shows scripts/sweep.sbatch, the job array CI submits to
/// Slurm, as it is (less its comment lines).
#[test]
fn the_documented_job_array_is_the_shipped_script() {
    let script = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/sweep.sbatch")).unwrap();
    let shown: Vec<&str> = script.lines().filter(|l| !l.starts_with("# ") && *l != "#").collect();
    let docs = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/sph.md")).unwrap();
    assert!(
        docs.contains(&shown.join("\n")),
        "docs/sph.md does not show scripts/sweep.sbatch as it is"
    );
}
