//! Fit artifacts: a fitted b0 law saved as human-readable TOML under fits/, with
//! its form, parameters, covariance, units, valid range, the points it came
//! from, the model comparison, the data's provenance (paths and SHA-256 of the
//! files) and the penfit version. Written atomically; an existing artifact is
//! replaced only when asked (`--force`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::law::{B0Point, LawFit, LawForm};
use super::select::Comparison;
use crate::b0::{B0Law, Bounded, Constant, NamedLaw, Polynomial};
use crate::data::FileInfo;
use crate::io::WriteError;
use crate::target::Target;

/// A saved fit that cannot be read, or holds what it should not.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ArtifactError {
    /// The file cannot be read.
    #[error("{}: {message}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        message: String,
    },
    /// The file is not TOML of a saved fit (a key missing, misspelt or of
    /// the wrong type).
    #[error("{}: {message}", file.display())]
    Format {
        /// The file.
        file: PathBuf,
        /// What the TOML reader found, with its line and column.
        message: String,
    },
    /// A key holds a value that is not valid, or the values disagree.
    #[error("{message}")]
    Invalid {
        /// The key and what was expected.
        message: String,
    },
    /// A read file did not pass [`Artifact::check`].
    #[error("{}: {source}", file.display())]
    InFile {
        /// The file.
        file: PathBuf,
        /// What is wrong in it.
        source: Box<ArtifactError>,
    },
}

fn invalid(message: impl Into<String>) -> ArtifactError {
    ArtifactError::Invalid {
        message: message.into(),
    }
}

/// The target an artifact belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtifactTarget {
    /// Preset name.
    pub name: String,
    /// rho_t (kg/m^3).
    pub density_kg_m3: f64,
    /// E (GPa).
    pub youngs_modulus_gpa: f64,
    /// nu.
    pub poisson_ratio: f64,
    /// Y0 (GPa).
    pub yield_stress_gpa: f64,
}

/// One per-shot b0 the law was fitted to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtifactPoint {
    /// Shot id.
    pub shot_id: String,
    /// Impact speed (m/s).
    pub v0_m_s: f64,
    /// b0.
    pub b0: f64,
    /// Its standard error.
    pub se: Option<f64>,
}

/// One form of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtifactScore {
    /// Form.
    pub form: String,
    /// AIC (absent if the form could not be fitted).
    pub aic: Option<f64>,
    /// AICc (absent if infinite).
    pub aicc: Option<f64>,
    /// BIC.
    pub bic: Option<f64>,
    /// Leave-one-out CV score.
    pub loo: Option<f64>,
    /// Why it could not be fitted.
    pub error: Option<String>,
}

/// A data file the fit used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtifactFile {
    /// Path as given.
    pub path: String,
    /// SHA-256 of its bytes.
    pub sha256: String,
}

/// One source's model error in a saved fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtifactSourceError {
    /// The source (sph, experiment, synthetic).
    pub source: String,
    /// Shots from it.
    pub shots: usize,
    /// Between-shot standard deviation.
    pub tau: f64,
    /// Its profile-likelihood interval at the artifact's level.
    pub interval: [f64; 2],
}

/// An offset of ln b0 for a source other than the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtifactOffset {
    /// The source.
    pub source: String,
    /// ln(b0 of this source / b0 of the law).
    pub value: f64,
    /// Its standard error.
    pub se: f64,
}

/// How far shots scatter about the law beyond their own errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtifactModelError {
    /// Where it enters: ln-depth (a share of Lf) or ln-b0.
    pub form: String,
    /// The reference source, whose tau a prediction draws.
    pub source: String,
    /// That source's tau.
    pub tau: f64,
    /// Every source's model error.
    pub sources: Vec<ArtifactSourceError>,
    /// Offsets of the other sources' b0.
    #[serde(default)]
    pub offsets: Vec<ArtifactOffset>,
    /// How the law was chosen: the rule and each form's weight.
    pub selection_rule: String,
}

/// A saved fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Artifact {
    /// penfit version that wrote it.
    pub penfit_version: String,
    /// The artifact's name (its file stem).
    pub name: String,
    /// Always "b0-law".
    pub kind: String,
    /// constant, linear, polyN or bounded.
    pub form: String,
    /// Unit of every velocity here.
    pub velocity_unit: String,
    /// Polynomial basis u = (v0 - center)/scale.
    pub center_m_s: f64,
    /// See `center_m_s`.
    pub scale_m_s: f64,
    /// Names of the parameters.
    pub parameter_names: Vec<String>,
    /// Values.
    pub parameters: Vec<f64>,
    /// Covariance, row by row.
    pub covariance: Vec<Vec<f64>>,
    /// Confidence level of `intervals`.
    pub level: f64,
    /// Student-t intervals of the parameters.
    pub intervals: Vec<[f64; 2]>,
    /// Points and degrees of freedom.
    pub n: usize,
    /// n - p.
    pub dof: usize,
    /// Weighted residual sum of squares.
    pub chi2: f64,
    /// Speeds the law was fitted on (m/s): it is valid there.
    pub valid_range_m_s: [f64; 2],
    /// The A0 law the per-shot fits used.
    pub a0_law: String,
    /// The target.
    pub target: ArtifactTarget,
    /// Why this form.
    pub recommended_reason: String,
    /// The per-shot b0 values.
    pub points: Vec<ArtifactPoint>,
    /// The model comparison.
    pub selection: Vec<ArtifactScore>,
    /// The data files.
    pub provenance: Vec<ArtifactFile>,
    /// The law's model error, when it was calibrated on final depths.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_error: Option<ArtifactModelError>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Artifact {
    /// An artifact for `fit`, chosen in `comparison`, of `points` on `target`.
    pub fn new(
        name: &str,
        fit: &LawFit,
        comparison: &Comparison,
        points: &[B0Point],
        target: &Target,
        a0_law: &str,
        files: &[FileInfo],
    ) -> Self {
        Artifact {
            penfit_version: env!("CARGO_PKG_VERSION").into(),
            name: name.into(),
            kind: "b0-law".into(),
            form: fit.form.label(),
            velocity_unit: "m/s".into(),
            center_m_s: fit.center,
            scale_m_s: fit.scale,
            parameter_names: fit.names.clone(),
            parameters: fit.parameters.clone(),
            covariance: (0..fit.p())
                .map(|i| (0..fit.p()).map(|j| fit.covariance[(i, j)]).collect())
                .collect(),
            level: fit.level,
            intervals: fit.intervals.iter().map(|&(a, b)| [a, b]).collect(),
            n: fit.n,
            dof: fit.dof,
            chi2: fit.chi2,
            valid_range_m_s: [fit.range.0, fit.range.1],
            a0_law: a0_law.into(),
            target: ArtifactTarget {
                name: target.name().into(),
                density_kg_m3: target.density(),
                youngs_modulus_gpa: target.youngs_modulus() / 1e9,
                poisson_ratio: target.poisson_ratio(),
                yield_stress_gpa: target.yield_stress() / 1e9,
            },
            recommended_reason: comparison.reason.clone(),
            points: points
                .iter()
                .map(|p| ArtifactPoint {
                    shot_id: p.shot_id.clone(),
                    v0_m_s: p.v0,
                    b0: p.b0,
                    se: p.se,
                })
                .collect(),
            selection: comparison
                .scores
                .iter()
                .map(|s| match &s.fit {
                    Ok(f) => ArtifactScore {
                        form: s.form.label(),
                        aic: finite(f.aic()),
                        aicc: finite(f.aicc()),
                        bic: finite(f.bic()),
                        loo: finite(f.loo),
                        error: None,
                    },
                    Err(e) => ArtifactScore {
                        form: s.form.label(),
                        aic: None,
                        aicc: None,
                        bic: None,
                        loo: None,
                        error: Some(e.to_string()),
                    },
                })
                .collect(),
            provenance: files
                .iter()
                .map(|f| ArtifactFile {
                    path: f.path.clone(),
                    sha256: f.sha256.clone(),
                })
                .collect(),
            model_error: None,
        }
    }

    /// The artifact of a law calibrated on final depths: `fit`, chosen by
    /// `cal` among the forms, with its model error; `r` gives the per-shot
    /// points and the b0-space comparison, `a0` the A0 law (named
    /// `a0_label`), scaled by the fitted A0 factor if there is one.
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] if the fitted A0 factor has no A0 to scale,
    /// or the fit has no model error.
    pub fn calibrated(
        name: &str,
        r: &super::Refit,
        cal: &super::Calibration,
        fit: &super::DepthLawFit,
        a0: crate::cavity::A0Law,
        a0_label: &str,
        files: &[FileInfo],
    ) -> Result<Artifact, ArtifactError> {
        let a0_label = match fit.a0_factor {
            Some(f) => {
                let base = a0
                    .a0(&r.target)
                    .map_err(|e| invalid(e.to_string()))?
                    .ok_or_else(|| invalid(format!("target '{}' has no A0 (Y0 = 0)", r.target.name())))?;
                format!("{}", base * f.value)
            }
            None => a0_label.to_string(),
        };
        let mut artifact = Artifact::new(name, &fit.law, &r.comparison, &r.points, &r.target, &a0_label, files);
        artifact.recommended_reason = cal.reason.clone();
        artifact.selection = cal
            .forms
            .iter()
            .map(|f| match &f.fit {
                Ok(x) => ArtifactScore {
                    form: f.form.label(),
                    aic: None,
                    aicc: x.aicc().is_finite().then(|| x.aicc()),
                    bic: x.bic().is_finite().then(|| x.bic()),
                    loo: f.elpd_loo.is_finite().then_some(f.elpd_loo),
                    error: None,
                },
                Err(e) => ArtifactScore {
                    form: f.form.label(),
                    aic: None,
                    aicc: None,
                    bic: None,
                    loo: None,
                    error: Some(e.to_string()),
                },
            })
            .collect();
        let sources: Vec<_> = fit
            .model_error
            .iter()
            .map(|m| ArtifactSourceError {
                source: m.source.label().into(),
                shots: m.shots,
                tau: m.tau,
                interval: [m.interval.0, m.interval.1],
            })
            .collect();
        let reference = fit
            .model_error
            .first()
            .ok_or_else(|| invalid("the fit has no model error"))?;
        artifact.model_error = Some(ArtifactModelError {
            form: fit.error_form.label().into(),
            source: reference.source.label().into(),
            tau: reference.tau,
            sources,
            offsets: fit
                .offsets
                .iter()
                .map(|(s, c)| ArtifactOffset {
                    source: s.label().into(),
                    value: c.value,
                    se: c.se,
                })
                .collect(),
            selection_rule: cal.rule.label().into(),
        });
        Ok(artifact)
    }

    /// The model error a prediction band draws.
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] if its form is not ln-depth or ln-b0, or
    /// its tau is not a finite number >= 0.
    pub fn model_error_draw(&self) -> Result<crate::mc::ModelErrorDraw, ArtifactError> {
        use crate::mc::ModelErrorDraw;
        let Some(m) = &self.model_error else {
            return Ok(ModelErrorDraw::None);
        };
        if !(m.tau.is_finite() && m.tau >= 0.0) {
            return Err(invalid(format!(
                "model_error.tau = {} must be a finite number >= 0",
                m.tau
            )));
        }
        match m.form.as_str() {
            "ln-depth" => Ok(ModelErrorDraw::LnDepth(m.tau)),
            "ln-b0" => Ok(ModelErrorDraw::LnB0(m.tau)),
            _ => Err(invalid(format!(
                "model_error.form = '{}' is not ln-depth or ln-b0",
                m.form
            ))),
        }
    }

    /// Writes the artifact to `dir/<name>.toml`, atomically; refuses to replace an
    /// existing file unless `overwrite`.
    ///
    /// # Errors
    /// [`WriteError`]: the file exists (without `overwrite`) or cannot be
    /// written, or the name cannot name a file inside `dir`
    /// ([`crate::io::check_file_stem`]).
    pub fn save(&self, dir: &Path, overwrite: bool) -> Result<PathBuf, WriteError> {
        crate::io::check_file_stem("the fit's name", &self.name)?;
        std::fs::create_dir_all(dir).map_err(|e| WriteError::Io {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let path = dir.join(format!("{}.toml", self.name));
        let text = toml::to_string(self).map_err(|e| WriteError::Content(e.to_string()))?;
        let header = format!(
            "# penfit fit artifact: b0 law '{}' for target '{}'. Velocities in m/s.\n",
            self.name, self.target.name
        );
        crate::io::atomic_write(&path, format!("{header}{text}").as_bytes(), overwrite)?;
        Ok(path)
    }

    /// Reads an artifact.
    ///
    /// # Errors
    /// [`ArtifactError`] naming the file and what is wrong.
    pub fn load(path: &Path) -> Result<Artifact, ArtifactError> {
        let text = std::fs::read_to_string(path).map_err(|e| ArtifactError::Read {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let a: Artifact = toml::from_str(&text).map_err(|e| ArtifactError::Format {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        a.check().map_err(|e| ArtifactError::InFile {
            file: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(a)
    }

    /// Checks a read artifact as strictly as a data file: every field holds
    /// what its name says, the sizes agree with the form, and the law gives a
    /// finite b0 >= 0 over its valid range.
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] naming the key and what was expected.
    pub fn check(&self) -> Result<(), ArtifactError> {
        if self.kind != "b0-law" {
            return Err(invalid(format!("kind = '{}'; expected 'b0-law'", self.kind)));
        }
        if self.velocity_unit != "m/s" {
            return Err(invalid(format!(
                "velocity_unit = '{}'; penfit writes every velocity of a fit in m/s and reads only 'm/s'",
                self.velocity_unit
            )));
        }
        let form = self.law_form().map_err(|e| invalid(format!("form: {e}")))?;
        let p = form.parameters();
        let sized = |key: &str, len: usize| {
            if len == p {
                Ok(())
            } else {
                Err(invalid(format!(
                    "{key} has {len} entries; the form '{}' has {p} parameters",
                    self.form
                )))
            }
        };
        sized("parameters", self.parameters.len())?;
        sized("parameter_names", self.parameter_names.len())?;
        sized("intervals", self.intervals.len())?;
        sized("covariance", self.covariance.len())?;
        for (i, row) in self.covariance.iter().enumerate() {
            if row.len() != p {
                return Err(invalid(format!(
                    "covariance row {} has {} entries; expected {p}",
                    i + 1,
                    row.len()
                )));
            }
        }
        let finite_all = |key: &str, values: Vec<f64>| match values.into_iter().find(|v| !v.is_finite()) {
            Some(v) => Err(invalid(format!("{key} holds {v}; expected finite numbers"))),
            None => Ok(()),
        };
        finite_all("parameters", self.parameters.clone())?;
        finite_all("covariance", self.covariance.iter().flatten().copied().collect())?;
        finite_all("intervals", self.intervals.iter().flatten().copied().collect())?;
        for i in 0..p {
            if self.covariance[i][i] < 0.0 {
                return Err(invalid(format!(
                    "covariance[{i}][{i}] = {} is a negative variance",
                    self.covariance[i][i]
                )));
            }
            for j in 0..i {
                let (a, b) = (self.covariance[i][j], self.covariance[j][i]);
                if (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(f64::MIN_POSITIVE) {
                    return Err(invalid(format!(
                        "covariance is not symmetric: [{i}][{j}] = {a}, [{j}][{i}] = {b}"
                    )));
                }
            }
        }
        if !(self.level > 0.0 && self.level < 1.0) {
            return Err(invalid(format!(
                "level = {}; expected a confidence level in (0, 1)",
                self.level
            )));
        }
        if !(self.center_m_s.is_finite() && self.scale_m_s.is_finite() && self.scale_m_s > 0.0) {
            return Err(invalid(format!(
                "center_m_s = {}, scale_m_s = {}; expected finite numbers, the scale > 0",
                self.center_m_s, self.scale_m_s
            )));
        }
        let [lo, hi] = self.valid_range_m_s;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
            return Err(invalid(format!(
                "valid_range_m_s = [{lo}, {hi}]; expected two finite speeds >= 0, low to high"
            )));
        }
        crate::cavity::A0Law::parse(&self.a0_law).map_err(|e| invalid(format!("a0_law: {e}")))?;
        let law = self.law()?;
        // The law must be usable where it claims to be valid: a tampered or
        // negative coefficient would otherwise make every band NaN.
        for k in 0..=100 {
            let v = lo + (hi - lo) * k as f64 / 100.0;
            let b0 = match &law {
                B0Law::Constant(c) => c.value(),
                B0Law::Polynomial(q) => q.eval(v),
                B0Law::Bounded(b) => b.eval(v),
                B0Law::MasriDurban(_) => break,
            };
            if !(b0.is_finite() && b0 >= 0.0) {
                return Err(invalid(format!(
                    "the law gives b0 = {b0} at {v:.0} m/s, inside its valid range {lo:.0}-{hi:.0} m/s; b0 must be finite and >= 0"
                )));
            }
        }
        self.model_error_draw().map(|_| ())
    }

    /// The A0 law the fit was made with; predictions with the fit use it
    /// unless told otherwise.
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] if `a0_law` is not 'bishop', 'tate' or a
    /// number.
    pub fn a0(&self) -> Result<crate::cavity::A0Law, ArtifactError> {
        crate::cavity::A0Law::parse(&self.a0_law).map_err(|e| invalid(format!("a0_law: {e}")))
    }

    /// The form.
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] if the form is unknown.
    pub fn law_form(&self) -> Result<LawForm, ArtifactError> {
        LawForm::parse(&self.form).map_err(|e| invalid(e.message))
    }

    /// The law with the given parameters (the fitted ones, or a Monte Carlo draw).
    ///
    /// # Errors
    /// [`ArtifactError::Invalid`] if the parameters are not as many as the
    /// form has, or do not make a valid law.
    pub fn law_with(&self, parameters: &[f64]) -> Result<B0Law, ArtifactError> {
        let range = Some((self.valid_range_m_s[0], self.valid_range_m_s[1]));
        let form = self.law_form()?;
        if parameters.len() != form.parameters() {
            return Err(invalid(format!(
                "{} parameters given; the form '{}' has {}",
                parameters.len(),
                self.form,
                form.parameters()
            )));
        }
        let refused = |e: crate::ParamError| invalid(e.to_string());
        Ok(match form {
            LawForm::Constant => B0Law::Constant(Constant::new(parameters[0]).map_err(refused)?),
            LawForm::Polynomial(_) => B0Law::Polynomial(
                Polynomial::centered(parameters.to_vec(), self.center_m_s, self.scale_m_s, range).map_err(refused)?,
            ),
            LawForm::Bounded => B0Law::Bounded(Bounded::new(0.5, parameters[0], parameters[1]).map_err(refused)?),
        })
    }

    /// The fitted law.
    ///
    /// # Errors
    /// As [`Artifact::law_with`].
    pub fn law(&self) -> Result<B0Law, ArtifactError> {
        self.law_with(&self.parameters)
    }

    /// The fitted law with its name, for `predict`.
    ///
    /// # Errors
    /// As [`Artifact::law_with`].
    pub fn named_law(&self) -> Result<NamedLaw, ArtifactError> {
        Ok(NamedLaw {
            name: self.name.clone(),
            source: format!("penfit {} fit ({}) of {} shots", self.penfit_version, self.form, self.n),
            target: Some(self.target.name.clone()),
            law: self.law()?,
        })
    }
}

/// Resolves `fit:NAME` (fits/NAME.toml) or a path ending in `.toml` to an
/// artifact path; None for other law names.
pub fn artifact_path(name: &str, fits_dir: &Path) -> Option<PathBuf> {
    if let Some(n) = name.strip_prefix("fit:") {
        return Some(fits_dir.join(format!("{n}.toml")));
    }
    name.ends_with(".toml").then(|| PathBuf::from(name))
}
