//! The repository and the report describe penfit as it is. How it came to
//! be lives in git history and CHANGELOG.md, so no file a user or a
//! contributor reads, and no report penfit writes, narrates its development:
//! no work sessions or numbered periods, no tracker numbers, no "we tried",
//! no dated measurements.

use std::path::{Path, PathBuf};

/// Phrases that narrate development, matched case-insensitively.
const PHRASES: &[&str] = &[
    "this session",
    "work session",
    "work period",
    "we tried",
    "we first",
    "previously",
    "no longer",
    "formerly",
    "used to be",
    "originally",
    "earlier version",
    "before the fix",
    "after the fix",
    "was changed to",
    "until now",
    "tracker",
];

/// Where `text` narrates, as (line number, what matched), if anywhere.
fn narration(text: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let lower = line.to_lowercase();
        for p in PHRASES {
            if lower.contains(p) {
                found.push((n + 1, (*p).to_string()));
            }
        }
        if let Some(what) = tracker_number(&lower)
            .or_else(|| numbered_period(&lower))
            .or_else(|| date(&lower))
        {
            found.push((n + 1, what));
        }
    }
    found
}

/// "#26" or "(#7)": a hash and one to three digits, not a colour or an id.
fn tracker_number(line: &str) -> Option<String> {
    let b = line.as_bytes();
    for i in 0..b.len() {
        if b[i] != b'#' || (i > 0 && !matches!(b[i - 1], b' ' | b'(' | b'[')) {
            continue;
        }
        let digits = b[i + 1..].iter().take_while(|c| c.is_ascii_digit()).count();
        let after = b.get(i + 1 + digits);
        if (1..=3).contains(&digits) && !after.is_some_and(|c| c.is_ascii_alphanumeric()) {
            return Some(line[i..i + 1 + digits].to_string());
        }
    }
    None
}

/// "issue 26", "session 4", "step 3 of the plan": a numbered stretch of work.
fn numbered_period(line: &str) -> Option<String> {
    for word in ["issue ", "session ", "iteration ", "milestone ", "sprint "] {
        let mut from = 0;
        while let Some(k) = line[from..].find(word) {
            let at = from + k;
            let starts_word = at == 0 || !line.as_bytes()[at - 1].is_ascii_alphabetic();
            if starts_word && line[at + word.len()..].starts_with(|c: char| c.is_ascii_digit()) {
                return Some(line[at..(at + word.len() + 1).min(line.len())].to_string());
            }
            from = at + word.len();
        }
    }
    None
}

/// A calendar date, 2020-01-31: a measurement dated in the text.
fn date(line: &str) -> Option<String> {
    let b = line.as_bytes();
    let digit = |i: usize| b.get(i).is_some_and(|c| c.is_ascii_digit());
    (0..b.len().saturating_sub(9)).find_map(|i| {
        let shape = b[i] == b'2'
            && b[i + 1] == b'0'
            && digit(i + 2)
            && digit(i + 3)
            && b[i + 4] == b'-'
            && digit(i + 5)
            && digit(i + 6)
            && b[i + 7] == b'-'
            && digit(i + 8)
            && digit(i + 9);
        shape.then(|| line[i..i + 10].to_string())
    })
}

/// Every text file under `dir` (recursively) whose extension is one of `exts`.
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            // Test inputs are data, not prose.
            if p.file_name().is_some_and(|n| n == "data") && p.parent().is_some_and(|d| d.ends_with("tests")) {
                continue;
            }
            files(&p, exts, out);
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| exts.contains(&x))
        {
            out.push(p);
        }
    }
}

#[test]
fn the_checks_see_narration_and_leave_plain_text_alone() {
    for bad in [
        "This session moved the solver.",
        "see #26 for the reason",
        "(#7)",
        "added in work period 3",
        "fixed for issue 26",
        "measured 2026-12-21 on this machine",
        "We tried the midpoint rule first.",
        "It previously used Bishop.",
    ] {
        assert!(!narration(bad).is_empty(), "not seen: {bad}");
    }
    for fine in [
        "color #1f77b4 and #2ca02c, black #000000",
        "#[derive(Debug)] and #![doc]",
        "the periodic edge, its period 0.2 m",
        "converge at first order",
        "Shaw (2012), Mechanics of Materials 50:22-35",
        "id shaw-aluminium-1-v1000",
    ] {
        assert_eq!(narration(fine), vec![], "false alarm on {fine:?}");
    }
}

#[test]
fn no_file_a_reader_meets_narrates_development() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = vec![root.join("README.md"), root.join("data/README.md")];
    for dir in ["docs", "src", "tests", "benches", "examples", "fuzz/fuzz_targets"] {
        files(&root.join(dir), &["rs", "md", "toml", "sh"], &mut paths);
    }
    let me = root.join("tests/no_narrative.rs");
    let mut bad = Vec::new();
    for p in paths.iter().filter(|p| **p != me) {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        for (line, what) in narration(&text) {
            bad.push(format!(
                "{}:{line}: {what}",
                p.strip_prefix(root).unwrap_or(p).display()
            ));
        }
    }
    assert!(bad.is_empty(), "development narrative found:\n{}", bad.join("\n"));
}

#[test]
fn a_fresh_report_does_not_narrate_development() {
    let mut options =
        penfit::report::ReportOptions::shipped(Path::new(env!("CARGO_MANIFEST_DIR")).join("data")).unwrap();
    options.config.samples = 4096;
    let (report, _) = penfit::report::build(&options).unwrap();
    let (markdown, _) = penfit::report::to_markdown(&report);
    let html = penfit::report::to_html(&report);
    let mut found = narration(&markdown);
    found.extend(narration(&html));
    assert!(found.is_empty(), "the report narrates: {found:?}");
}
