//! The law-choice study: its bookkeeping, its determinism, and the true-form
//! reference that every rule is measured against.

mod common;

use penfit::fit::selection_study::{run_study, StudyConfig, StudyRow, TrueLaw};
use penfit::fit::DEFAULT_FORMS;

fn config(truths: Vec<TrueLaw>, sizes: Vec<usize>, replicates: usize, threads: usize) -> StudyConfig {
    StudyConfig {
        truths,
        sizes,
        replicates,
        tau: 0.05,
        forms: DEFAULT_FORMS.to_vec(),
        seed: 7,
        threads,
    }
}

fn row<'a>(rows: &'a [StudyRow], truth: TrueLaw, n: usize, rule: &str) -> &'a StudyRow {
    rows.iter()
        .find(|r| r.truth == truth && r.n == n && r.rule == rule)
        .unwrap_or_else(|| panic!("no row {truth:?} {n} {rule}"))
}

#[test]
fn the_study_is_the_same_on_one_thread_and_two() {
    let a = run_study(&config(vec![TrueLaw::Linear], vec![6], 6, 1));
    let b = run_study(&config(vec![TrueLaw::Linear], vec![6], 6, 2));
    assert_eq!(a, b);
    assert_eq!(a.len(), 5, "four rules and the true form");
    // The table and the JSON name each law the same way.
    for t in TrueLaw::ALL {
        assert_eq!(serde_json::to_value(t).unwrap(), t.label());
    }
}

#[test]
fn picks_add_up_and_the_true_form_is_the_reference() {
    let reps = 24;
    let rows = run_study(&config(vec![TrueLaw::Linear, TrueLaw::Bounded], vec![5, 12], reps, 2));
    for r in &rows {
        let picked: usize = r.picks.iter().map(|(_, k)| k).sum();
        assert_eq!(picked, r.replicates, "{r:?}");
        assert_eq!(r.replicates + r.failed, reps, "{r:?}");
        assert!(r.rmse_percent.is_finite() && r.rmse_percent > 0.0, "{r:?}");
        assert!(r.log_score.is_finite(), "{r:?}");
    }
    for truth in [TrueLaw::Linear, TrueLaw::Bounded] {
        let reference = row(&rows, truth, 12, "true form");
        assert_eq!(reference.true_form_rate, 1.0);
        // The true form's 95% prediction band holds about 95% of fresh shots
        // (24 replicates x 41 fresh shots; the replicates' own coefficient
        // errors make the shots within one replicate correlated).
        assert!(
            (0.92..=0.98).contains(&reference.coverage_95),
            "{truth:?}: {}",
            reference.coverage_95
        );
        // More shots, a better law.
        assert!(reference.rmse_percent < row(&rows, truth, 5, "true form").rmse_percent);
        // No rule beats knowing the form, on average over the replicates.
        for rule in ["aicc", "bic", "loo"] {
            assert!(
                row(&rows, truth, 12, rule).rmse_percent >= reference.rmse_percent * 0.98,
                "{rule}"
            );
        }
    }
    // With five shots, AICc's small-sample penalty sends a linear truth to the
    // constant law nearly every time; leave-one-out does not.
    let aicc = row(&rows, TrueLaw::Linear, 5, "aicc");
    let loo = row(&rows, TrueLaw::Linear, 5, "loo");
    let constant = |r: &StudyRow| r.picks.iter().find(|(f, _)| f == "constant").map_or(0, |(_, k)| *k);
    assert!(constant(aicc) > reps * 3 / 4, "{aicc:?}");
    assert!(constant(loo) < reps / 2, "{loo:?}");
}

#[test]
fn the_study_command_prints_json_and_refuses_bad_flags() {
    let out = common::penfit()
        .args(["study", "selection", "--replicates", "2", "--sizes", "5", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 4 * 5, "four laws x (four rules + true form)");
    for key in [
        "truth",
        "n",
        "rule",
        "true_form_rate",
        "rmse_percent",
        "coverage_95",
        "log_score",
        "picks",
    ] {
        assert!(!rows[0][key].is_null(), "{key}");
    }
    for (args, message) in [
        (vec!["--sizes", "2"], "--sizes: 2 shots is too few"),
        (vec!["--tau", "0"], "--tau 0 is not a model error"),
        (vec!["--replicates", "0"], "--replicates must be at least 1"),
        (vec!["--threads", "0"], "--threads must be at least 1"),
    ] {
        let out = common::penfit()
            .args(["study", "selection"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
    }
}
