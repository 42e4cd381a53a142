//! How well each law-choice rule does when the truth is known.
//!
//! Synthetic flat-nose shots (3.6 g, 6.4 mm into aluminium-1, Bishop A0) are
//! drawn from a known b0 law with a known model error in ln Lf and a known 1%
//! measurement error, at `n` speeds evenly spaced over 0.5-2.5 km/s. Every
//! candidate form is calibrated on them ([`super::calibrate`]), and each rule
//! picks one from the same fits. The picked law then predicts fresh shots at
//! 41 speeds over the same range, and is scored by
//! - how often it is the true form,
//! - the RMS error of its median depth against the true law's (percent),
//! - the share of fresh shots inside its 95% prediction band,
//! - the mean log predictive density of those fresh shots (higher is better).
//!
//! Replicate `r` of each cell draws from its own generator, so the numbers do
//! not depend on the number of threads.

use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use super::calibration::{calibrate, log_density, SelectionRule};
use super::depth_law::{DepthLawFit, DepthLawOptions, DepthObservation};
use super::law::LawForm;
use crate::data::Source;
use crate::mc::chunk_rng;

/// A known b0 law that synthetic shots are drawn from (v0 in m/s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TrueLaw {
    /// b0 = 0.9.
    Constant,
    /// b0 = 1.2854 - 0.1971 v0 [km/s] (Shaw's linear law for aluminium-1).
    Linear,
    /// b0 = 0.5 + 1.2 exp(-v0 / 1 km/s).
    Bounded,
    /// b0 = 1.6 - 0.6 v0 + 0.08 v0^2 [km/s].
    Quadratic,
}

impl TrueLaw {
    /// Every law, in the order the study prints them.
    pub const ALL: [TrueLaw; 4] = [TrueLaw::Constant, TrueLaw::Linear, TrueLaw::Bounded, TrueLaw::Quadratic];

    /// Name as printed (the same as in the JSON).
    pub fn label(self) -> &'static str {
        match self {
            TrueLaw::Constant => "constant",
            TrueLaw::Linear => "linear",
            TrueLaw::Bounded => "bounded",
            TrueLaw::Quadratic => "quadratic",
        }
    }

    /// b0 at `v0` (m/s).
    pub fn b0(self, v0: f64) -> f64 {
        let v = v0 / 1e3;
        match self {
            TrueLaw::Constant => 0.9,
            TrueLaw::Linear => 1.2854 - 0.1971 * v,
            TrueLaw::Bounded => 0.5 + 1.2 * (-v).exp(),
            TrueLaw::Quadratic => 1.6 - 0.6 * v + 0.08 * v * v,
        }
    }

    /// The candidate form that has this law's shape.
    pub fn form(self) -> LawForm {
        match self {
            TrueLaw::Constant => LawForm::Constant,
            TrueLaw::Linear => LawForm::Polynomial(1),
            TrueLaw::Bounded => LawForm::Bounded,
            TrueLaw::Quadratic => LawForm::Polynomial(2),
        }
    }
}

/// What the study runs.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// True laws.
    pub truths: Vec<TrueLaw>,
    /// Shots per replicate.
    pub sizes: Vec<usize>,
    /// Replicates per (law, size).
    pub replicates: usize,
    /// Model error, standard deviation of ln Lf.
    pub tau: f64,
    /// Candidate forms.
    pub forms: Vec<LawForm>,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
}

/// A choice of law: one of the rules, or the true form as a reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chooser {
    /// A selection rule.
    Rule(SelectionRule),
    /// The true form, known in advance: the best any rule could do.
    TrueForm,
}

impl Chooser {
    /// Name as printed.
    pub fn label(self) -> &'static str {
        match self {
            Chooser::Rule(r) => r.label(),
            Chooser::TrueForm => "true form",
        }
    }
}

/// Every chooser, in the order the study prints them.
pub const CHOOSERS: [Chooser; 5] = [
    Chooser::Rule(SelectionRule::Aicc),
    Chooser::Rule(SelectionRule::AiccSimpler),
    Chooser::Rule(SelectionRule::Bic),
    Chooser::Rule(SelectionRule::Loo),
    Chooser::TrueForm,
];

/// One (law, size, chooser) cell of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyRow {
    /// The true law.
    pub truth: TrueLaw,
    /// Shots per replicate.
    pub n: usize,
    /// The chooser's name.
    pub rule: String,
    /// Replicates scored (a replicate where the chooser's form could not be
    /// fitted counts in `failed`).
    pub replicates: usize,
    /// Replicates where no form was chosen.
    pub failed: usize,
    /// Share of replicates that chose the true form.
    pub true_form_rate: f64,
    /// How often each form was chosen, by label.
    pub picks: Vec<(String, usize)>,
    /// RMS relative error of the median depth against the true law (percent).
    pub rmse_percent: f64,
    /// Share of fresh shots inside the 95% prediction band.
    pub coverage_95: f64,
    /// Mean log predictive density of a fresh shot's ln Lf.
    pub log_score: f64,
}

/// The shot that the study's projectile makes at `v0` under `b0` (its depth is
/// the law's, without error).
pub fn synthetic_observation(id: String, v0: f64, b0: f64) -> DepthObservation {
    let area = std::f64::consts::PI * 0.0064f64.powi(2) / 4.0;
    let mut o = DepthObservation {
        shot_id: id,
        source: Source::Synthetic,
        nose: "flat".into(),
        target: "aluminium-1".into(),
        v0,
        mass: 3.6e-3,
        strength_force: area * 1.4535e9,
        inertia_per_b0: area * 2710.0,
        depth: 1.0,
        depth_sd: 0.0,
        derived: false,
    };
    o.depth = o.ln_depth_and_slope(b0, 0.0).0.exp();
    o
}

const MEASUREMENT: f64 = 0.01;
const FRESH: usize = 41;

fn speeds(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 500.0 + 2000.0 * i as f64 / (n.max(2) - 1) as f64)
        .collect()
}

/// Sums over the replicates of one chooser in one cell.
#[derive(Default, Clone)]
struct Tally {
    scored: usize,
    failed: usize,
    true_form: usize,
    picks: Vec<usize>,
    sq_err: f64,
    sq_count: usize,
    covered: usize,
    fresh: usize,
    log_score: f64,
}

impl Tally {
    fn add(&mut self, other: &Tally) {
        self.scored += other.scored;
        self.failed += other.failed;
        self.true_form += other.true_form;
        if self.picks.len() < other.picks.len() {
            self.picks.resize(other.picks.len(), 0);
        }
        for (a, b) in self.picks.iter_mut().zip(&other.picks) {
            *a += b;
        }
        self.sq_err += other.sq_err;
        self.sq_count += other.sq_count;
        self.covered += other.covered;
        self.fresh += other.fresh;
        self.log_score += other.log_score;
    }
}

/// Scores `fit` on fresh shots: `fresh` at the true law's depth, `draws` their
/// errors in ln Lf.
fn score(fit: &DepthLawFit, fresh: &[DepthObservation], draws: &[f64], tally: &mut Tally) -> bool {
    let mut local = Tally::default();
    for (o, z) in fresh.iter().zip(draws) {
        let Some(p) = fit.predict(o) else { return false };
        let Ok(t) = StudentsT::new(0.0, 1.0, p.dof) else {
            return false;
        };
        let mu_true = o.depth.ln();
        local.sq_err += (p.mu - mu_true).powi(2);
        local.sq_count += 1;
        let mut shot = o.clone();
        shot.depth = (mu_true + z).exp();
        let q = t.inverse_cdf(0.975) * p.sd_prediction;
        if (shot.depth.ln() - p.mu).abs() <= q {
            local.covered += 1;
        }
        local.fresh += 1;
        let Some((l, _)) = log_density(fit, &shot) else {
            return false;
        };
        local.log_score += l;
    }
    tally.add(&local);
    true
}

/// One replicate: draws the shots, calibrates, and tallies each chooser.
fn replicate(config: &StudyConfig, truth: TrueLaw, n: usize, cell: u64, rep: usize, tallies: &mut [Tally]) {
    let mut rng = chunk_rng(config.seed, cell, rep as u64);
    let sd = (config.tau.powi(2) + MEASUREMENT.powi(2)).sqrt();
    let obs: Vec<DepthObservation> = speeds(n)
        .into_iter()
        .enumerate()
        .map(|(i, v0)| {
            let mut o = synthetic_observation(format!("s{i}"), v0, truth.b0(v0));
            let z: f64 = StandardNormal.sample(&mut rng);
            o.depth *= (sd * z).exp();
            o.depth_sd = MEASUREMENT * o.depth;
            o
        })
        .collect();
    let fresh: Vec<DepthObservation> = speeds(FRESH)
        .into_iter()
        .enumerate()
        .map(|(i, v0)| {
            let mut o = synthetic_observation(format!("new{i}"), v0, truth.b0(v0));
            o.depth_sd = MEASUREMENT * o.depth;
            o
        })
        .collect();
    let draws: Vec<f64> = (0..FRESH)
        .map(|_| {
            let z: f64 = StandardNormal.sample(&mut rng);
            sd * z
        })
        .collect();
    let calibration = calibrate(&obs, &config.forms, &DepthLawOptions::default(), SelectionRule::Loo);
    for (chooser, tally) in CHOOSERS.iter().zip(tallies.iter_mut()) {
        if tally.picks.len() < config.forms.len() {
            tally.picks.resize(config.forms.len(), 0);
        }
        let pick = match chooser {
            Chooser::Rule(rule) => calibration.pick(*rule),
            Chooser::TrueForm => calibration
                .forms
                .iter()
                .position(|f| f.form == truth.form() && f.fit.is_ok()),
        };
        let fit = pick.and_then(|i| calibration.forms[i].fit.as_ref().ok().map(|f| (i, f)));
        match fit {
            Some((i, f)) if score(f, &fresh, &draws, tally) => {
                tally.scored += 1;
                tally.picks[i] += 1;
                if calibration.forms[i].form == truth.form() {
                    tally.true_form += 1;
                }
            }
            _ => tally.failed += 1,
        }
    }
}

/// Runs the study: one row per (true law, size, chooser).
pub fn run_study(config: &StudyConfig) -> Vec<StudyRow> {
    let mut rows = Vec::new();
    let threads = crate::threads::clamp(config.threads);
    for (t, &truth) in config.truths.iter().enumerate() {
        for &n in &config.sizes {
            let cell = (t as u64) << 32 | n as u64;
            // Each replicate's tallies, summed in replicate order afterwards,
            // so the sums do not depend on how replicates met threads.
            let per_rep: Vec<(usize, Vec<Tally>)> = crate::threads::map(config.replicates, threads, |rep| {
                let mut tallies = vec![Tally::default(); CHOOSERS.len()];
                replicate(config, truth, n, cell, rep, &mut tallies);
                (rep, tallies)
            });
            for (c, chooser) in CHOOSERS.iter().enumerate() {
                let mut total = Tally::default();
                for (_, tallies) in &per_rep {
                    total.add(&tallies[c]);
                }
                let share = |k: usize, of: usize| if of == 0 { f64::NAN } else { k as f64 / of as f64 };
                rows.push(StudyRow {
                    truth,
                    n,
                    rule: chooser.label().to_string(),
                    replicates: total.scored,
                    failed: total.failed,
                    true_form_rate: share(total.true_form, total.scored),
                    picks: config
                        .forms
                        .iter()
                        .zip(total.picks.iter().chain(std::iter::repeat(&0)))
                        .map(|(f, &k)| (f.label(), k))
                        .collect(),
                    rmse_percent: 100.0 * (total.sq_err / total.sq_count.max(1) as f64).sqrt(),
                    coverage_95: share(total.covered, total.fresh),
                    log_score: total.log_score / total.fresh.max(1) as f64,
                });
            }
        }
    }
    rows
}
