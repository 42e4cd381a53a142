//! Leave-one-nose-out validation on the Forrestal, Okajima & Luk (1988)
//! experiments shipped in data/forrestal1988 (Shaw 2012, Tables 6-8): the law
//! is calibrated on two noses and predicts the third.

mod common;

use penfit::data::{load, LoadOptions};
use penfit::fit::validate::{validate, GroupBy};
use penfit::fit::{observations, DepthLawOptions, SelectionRule, DEFAULT_FORMS};
use penfit::A0Law;

/// The final depths of the shots on aluminium-1 in the shipped `files`.
fn depths(files: &[&str]) -> Vec<penfit::fit::DepthObservation> {
    let paths: Vec<_> = files.iter().map(|f| common::repo(f)).collect();
    let (d, _) = load(&paths, &LoadOptions::default()).unwrap();
    let shots: Vec<_> = d.shots.iter().filter(|s| s.target.name() == "aluminium-1").collect();
    let (obs, skipped) = observations(&shots, &[], A0Law::Bishop);
    assert!(skipped.is_empty(), "{skipped:?}");
    obs
}

fn forrestal() -> Vec<penfit::fit::DepthObservation> {
    let obs = depths(&["data/forrestal1988/shots.csv"]);
    assert_eq!(obs.len(), 21);
    obs
}

/// docs/validation.md, "Calibration against experiments", with the adopted
/// rule for a held-out nose (leave-one-nose-out selection inside each fold):
/// 19 of 21 inside the 95% prediction band (at least 19 asked), a median
/// relative half-width of 10.6% (at most 15% asked), and an RMSE of 5.79 mm,
/// at or below the paper's model on the same shots (5.96 mm).
#[test]
fn leave_one_nose_out_holds_its_coverage_sharpness_and_the_papers_rmse() {
    let v = validate(
        &forrestal(),
        GroupBy::Nose,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        GroupBy::Nose.matching_rule(),
    )
    .unwrap();
    assert_eq!(v.rule, "loo-nose");
    assert_eq!(v.n, 21);
    let inside95 = (v.coverage["0.95"] * 21.0).round() as usize;
    assert!(inside95 >= 19, "{inside95} of 21");
    assert!(v.median_relative_half_width <= 0.15, "{}", v.median_relative_half_width);
    assert!(
        (v.median_relative_half_width - 0.106).abs() < 0.001,
        "{}",
        v.median_relative_half_width
    );
    assert!(v.rmse_mm <= 5.9, "rmse {}", v.rmse_mm);
    assert!((v.rmse_mm - 5.79).abs() < 0.01, "rmse {}", v.rmse_mm);
    assert!((v.interval_score - 35.12).abs() < 0.01, "{}", v.interval_score);
    let forms: Vec<&str> = v.folds.iter().map(|f| f.form.as_str()).collect();
    assert_eq!(forms, ["bounded", "bounded", "constant"]);
    // Per nose, against the paper's model's 5.18, 7.86 and 4.08 mm.
    let per_nose: Vec<(usize, f64)> = v
        .folds
        .iter()
        .map(|f| {
            let g = v.for_group(&f.group);
            (g.n, g.rmse_mm)
        })
        .collect();
    assert_eq!(per_nose.iter().map(|p| p.0).collect::<Vec<_>>(), [8, 7, 6]);
    for ((_, rmse), expected) in per_nose.iter().zip([5.41, 6.96, 4.68]) {
        assert!((rmse - expected).abs() < 0.01, "{per_nose:?}");
    }
    // The unreachable ogive (44 mm where b0 = 0 gives 35.5 mm) is still scored.
    let ogive1 = v.shots.iter().find(|s| s.shot_id == "forrestal-ogival-1").unwrap();
    assert!(ogive1.pit > 0.99);
    assert_eq!(v.pit_histogram.iter().sum::<usize>(), 21);
}

/// Leave-one-out selection inside each fold extrapolates the ogives' fold
/// with a linear law: 7.43 mm, which is why a held-out nose is chosen for by
/// leave-one-nose-out.
#[test]
fn leave_one_shot_out_selection_misses_the_papers_rmse_on_a_new_nose() {
    let v = validate(
        &forrestal(),
        GroupBy::Nose,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::Loo,
    )
    .unwrap();
    assert!((v.rmse_mm - 7.43).abs() < 0.01, "rmse {}", v.rmse_mm);
    assert_eq!(v.folds[2].form, "linear");
}

#[test]
fn leave_one_shot_out_covers_at_least_nineteen_of_twenty_one() {
    let v = validate(
        &forrestal(),
        GroupBy::Shot,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::Loo,
    )
    .unwrap();
    assert_eq!(v.folds.len(), 21);
    assert!((v.coverage["0.95"] * 21.0).round() as usize >= 19, "{:?}", v.coverage);
}

#[test]
fn one_group_cannot_be_validated() {
    let obs: Vec<_> = forrestal().into_iter().filter(|o| o.nose == "hemisphere").collect();
    let e = validate(
        &obs,
        GroupBy::Nose,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::Loo,
    )
    .unwrap_err();
    assert!(e.to_string().contains("at least two groups; the data hold 1"), "{e}");
}

/// With Shaw's flat-nose SPH shots (data/shaw2012, aluminium-1) always in the
/// training data as a second source with its own model error and b0 offset,
/// and the linear law: 20 of 21 inside the 95% band, half-width 8.6%, RMSE
/// 5.92 mm, against 5.97 mm for the paper's model on the same shots
/// (the reference depths of Shaw 2012 Tables 6-8 in tests/reference_tables.rs).
#[test]
fn with_the_sph_shots_as_a_second_source_the_rmse_meets_the_papers_model() {
    use penfit::data::Source;
    use penfit::fit::validate::validate_held;
    use penfit::fit::LawForm;
    let obs = depths(&["data/forrestal1988/shots.csv", "data/shaw2012/flat_sph_shots.csv"]);
    let options = DepthLawOptions {
        source_offsets: true,
        ..Default::default()
    };
    let v = validate_held(
        &obs,
        GroupBy::Nose,
        &[LawForm::Polynomial(1)],
        &options,
        SelectionRule::Loo,
        Some(Source::Experiment),
    )
    .unwrap();
    assert_eq!(v.n, 21);
    assert_eq!((v.coverage["0.95"] * 21.0).round() as usize, 20);
    assert!(
        (v.median_relative_half_width - 0.086).abs() < 0.001,
        "{}",
        v.median_relative_half_width
    );
    // The paper's model: sqrt(mean squared error) of the reference depths
    // against the measured ones is 5.97 mm.
    assert!(v.rmse_mm <= 5.97 && (v.rmse_mm - 5.92).abs() < 0.01, "{}", v.rmse_mm);
}

/// Three folds of the 21 experiments: every shot is held out once, each fold
/// spans the speeds (every third shot by speed), and the scores are those of
/// its held-out predictions.
#[test]
fn folds_hold_every_shot_out_once_across_the_speeds() {
    let obs = forrestal();
    let v = penfit::fit::validate::validate_in_folds(
        &obs,
        3,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::Loo,
    )
    .unwrap();
    assert_eq!((v.by.as_str(), v.n, v.folds.len()), ("fold", 21, 3));
    let mut ids: Vec<&str> = v.shots.iter().map(|s| s.shot_id.as_str()).collect();
    ids.sort_unstable();
    let mut all: Vec<&str> = obs.iter().map(|o| o.shot_id.as_str()).collect();
    all.sort_unstable();
    assert_eq!(ids, all, "each shot held out exactly once");
    // In order of speed, equal speeds in the data's order.
    let mut by_speed: Vec<(usize, &penfit::fit::DepthObservation)> = obs.iter().enumerate().collect();
    by_speed.sort_by(|a, b| a.1.v0.total_cmp(&b.1.v0).then(a.0.cmp(&b.0)));
    for (rank, (_, o)) in by_speed.iter().enumerate() {
        let held = v.shots.iter().find(|s| s.shot_id == o.shot_id).unwrap();
        assert_eq!(held.group, format!("fold {}", rank % 3 + 1), "{}", o.shot_id);
    }
    for f in &v.folds {
        assert_eq!(f.shots, 7, "{}", f.group);
    }
    let inside = v
        .shots
        .iter()
        .filter(|s| (s.bands_mm[2][0]..=s.bands_mm[2][1]).contains(&s.observed_mm))
        .count();
    assert_eq!(v.coverage["0.95"], inside as f64 / 21.0);
    assert!(penfit::fit::validate::validate_in_folds(
        &obs[..1],
        3,
        &DEFAULT_FORMS,
        &DepthLawOptions::default(),
        SelectionRule::Loo
    )
    .is_err());
}
