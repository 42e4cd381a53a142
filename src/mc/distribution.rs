//! Input distributions, parsed from text with units: `3.6g` (fixed),
//! `normal(3.6g, 0.02g)`, `lognormal(0.4GPa, 0.05)` (median and sigma of ln),
//! `uniform(0.1, 0.15)`, `truncnormal(3.6g, 0.05g, 3.5g, 3.7g)`,
//! `triangular(0.9km/s, 1km/s, 1.1km/s)` (low, mode, high).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{ContinuousCDF, Normal};

use crate::error::{ParseError, ParseKind};
use crate::units::{parse_quantity, Quantity};

/// A distribution of one input (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dist {
    /// Always this value.
    Fixed(f64),
    /// Normal(mean, sd).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
    /// exp(Normal(ln median, sigma)).
    LogNormal {
        /// Median.
        median: f64,
        /// Standard deviation of ln x.
        sigma: f64,
    },
    /// Uniform on [low, high].
    Uniform {
        /// Low end.
        low: f64,
        /// High end.
        high: f64,
    },
    /// Normal(mean, sd) restricted to [low, high].
    TruncatedNormal {
        /// Mean of the parent normal.
        mean: f64,
        /// Its sd.
        sd: f64,
        /// Low end.
        low: f64,
        /// High end.
        high: f64,
    },
    /// Triangular on [low, high] with its peak at mode.
    Triangular {
        /// Low end.
        low: f64,
        /// Peak.
        mode: f64,
        /// High end.
        high: f64,
    },
}

fn std_normal() -> Normal {
    // Normal::new(0, 1) cannot fail.
    Normal::new(0.0, 1.0).unwrap_or_else(|_| unreachable!("standard normal parameters are valid"))
}

impl Dist {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`ParseError`] naming the bad parameter.
    pub fn validate(self) -> Result<Self, ParseError> {
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        let ok = match self {
            Dist::Fixed(v) => finite(&[v]),
            Dist::Normal { mean, sd } => finite(&[mean, sd]) && sd > 0.0,
            Dist::LogNormal { median, sigma } => finite(&[median, sigma]) && median > 0.0 && sigma > 0.0,
            Dist::Uniform { low, high } => finite(&[low, high]) && high > low,
            Dist::TruncatedNormal { mean, sd, low, high } => finite(&[mean, sd, low, high]) && sd > 0.0 && high > low,
            Dist::Triangular { low, mode, high } => {
                finite(&[low, mode, high]) && low <= mode && mode <= high && high > low
            }
        };
        if ok {
            Ok(self)
        } else {
            Err(ParseError::new(
                ParseKind::Distribution,
                format!("{self:?}: parameters must be finite, spreads > 0 and low < high (low <= mode <= high)"),
            ))
        }
    }

    /// Whether it is a fixed value.
    pub fn is_fixed(&self) -> bool {
        matches!(self, Dist::Fixed(_))
    }

    /// One draw.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Dist::Fixed(v) => v,
            Dist::Normal { mean, sd } => mean + sd * Distribution::<f64>::sample(&StandardNormal, rng),
            Dist::LogNormal { median, sigma } => {
                median * (sigma * Distribution::<f64>::sample(&StandardNormal, rng)).exp()
            }
            Dist::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            Dist::Triangular { .. } | Dist::TruncatedNormal { .. } => self.quantile(rng.random::<f64>()),
        }
    }

    /// `out.len()` draws from one generator. Normal and lognormal draws come
    /// from the ziggurat as a column, then one affine map or exponential over
    /// it; the others from [`Dist::sample`]; a fixed value draws nothing.
    pub fn fill<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        match *self {
            Dist::Fixed(v) => out.fill(v),
            Dist::Normal { mean, sd } => {
                standard_normals(rng, out);
                for o in out.iter_mut() {
                    *o = mean + sd * *o;
                }
            }
            Dist::LogNormal { median, sigma } => lognormals(rng, median, sigma, out, None),
            _ => {
                for o in out.iter_mut() {
                    *o = self.sample(rng);
                }
            }
        }
    }

    /// As [`Dist::fill`], the same draws; a lognormal also leaves ln(value /
    /// median) = sigma z of each draw in `logs` (before the exponential) and
    /// returns its median, so a consumer of ln Y0 needs no logarithm. Other
    /// distributions clear `logs` and return None.
    pub fn fill_keeping_log<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64], logs: &mut Vec<f64>) -> Option<f64> {
        logs.clear();
        match *self {
            Dist::LogNormal { median, sigma } => {
                lognormals(rng, median, sigma, out, Some(logs));
                Some(median)
            }
            _ => {
                self.fill(rng, out);
                None
            }
        }
    }

    /// The quantile function at p in (0, 1) (clamped, so statrs never panics).
    /// Parameters that [`Dist::validate`] refuses give meaningless values or
    /// NaN, never a panic.
    pub fn quantile(&self, p: f64) -> f64 {
        let p = p.clamp(1e-15, 1.0 - 1e-15);
        let z = |p: f64| {
            if p.is_nan() {
                f64::NAN
            } else {
                std_normal().inverse_cdf(p.clamp(1e-15, 1.0 - 1e-15))
            }
        };
        match *self {
            Dist::Fixed(v) => v,
            Dist::Normal { mean, sd } => mean + sd * z(p),
            Dist::LogNormal { median, sigma } => median * (sigma * z(p)).exp(),
            Dist::Uniform { low, high } => low + (high - low) * p,
            Dist::TruncatedNormal { mean, sd, low, high } => {
                let n = std_normal();
                let (a, b) = (n.cdf((low - mean) / sd), n.cdf((high - mean) / sd));
                // max/min rather than clamp: clamp panics when low > high.
                (mean + sd * z(a + p * (b - a))).max(low).min(high)
            }
            Dist::Triangular { low, mode, high } => {
                let f = (mode - low) / (high - low);
                if p < f {
                    low + ((high - low) * (mode - low) * p).sqrt()
                } else {
                    high - ((high - low) * (high - mode) * (1.0 - p)).sqrt()
                }
            }
        }
    }

    /// The distribution of `k x` for x drawn from this one (`k` > 0): a
    /// multiplier's distribution scaled to a nominal value. A lognormal
    /// keeps its sigma.
    pub fn scaled(self, k: f64) -> Dist {
        match self {
            Dist::Fixed(v) => Dist::Fixed(k * v),
            Dist::Normal { mean, sd } => Dist::Normal {
                mean: k * mean,
                sd: k * sd,
            },
            Dist::LogNormal { median, sigma } => Dist::LogNormal {
                median: k * median,
                sigma,
            },
            Dist::Uniform { low, high } => Dist::Uniform {
                low: k * low,
                high: k * high,
            },
            Dist::TruncatedNormal { mean, sd, low, high } => Dist::TruncatedNormal {
                mean: k * mean,
                sd: k * sd,
                low: k * low,
                high: k * high,
            },
            Dist::Triangular { low, mode, high } => Dist::Triangular {
                low: k * low,
                mode: k * mode,
                high: k * high,
            },
        }
    }

    /// The mean (the nominal value of the delta method).
    pub fn mean(&self) -> f64 {
        match *self {
            Dist::Fixed(v) => v,
            Dist::Normal { mean, .. } => mean,
            Dist::LogNormal { median, sigma } => median * (0.5 * sigma * sigma).exp(),
            Dist::Uniform { low, high } => 0.5 * (low + high),
            Dist::Triangular { low, mode, high } => (low + mode + high) / 3.0,
            Dist::TruncatedNormal { .. } => self.moments().0,
        }
    }

    /// The standard deviation.
    pub fn sd(&self) -> f64 {
        match *self {
            Dist::Fixed(_) => 0.0,
            Dist::Normal { sd, .. } => sd,
            Dist::LogNormal { median, sigma } => median * ((sigma * sigma).exp_m1() * (sigma * sigma).exp()).sqrt(),
            Dist::Uniform { low, high } => (high - low) / 12f64.sqrt(),
            Dist::Triangular { low, mode, high } => {
                ((low * low + mode * mode + high * high - low * mode - low * high - mode * high) / 18.0).sqrt()
            }
            Dist::TruncatedNormal { .. } => self.moments().1,
        }
    }

    /// Mean and sd by quadrature of the quantile function (truncated normal).
    fn moments(&self) -> (f64, f64) {
        let n = 2000;
        let xs: Vec<f64> = (0..n).map(|i| self.quantile((i as f64 + 0.5) / n as f64)).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        (m, (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt())
    }

    /// Parses a fixed value or a distribution with units of `quantity`.
    ///
    /// # Errors
    /// [`ParseError`] naming the expected forms and units.
    pub fn parse(text: &str, quantity: Quantity) -> Result<Dist, ParseError> {
        let t = text.trim();
        let refuse = |message: String| ParseError::new(ParseKind::Distribution, message);
        let value = |s: &str| parse_quantity(s, quantity);
        let Some((name, rest)) = t.split_once('(') else {
            return value(t).map(Dist::Fixed);
        };
        let inner = rest
            .strip_suffix(')')
            .ok_or_else(|| refuse(format!("'{text}': missing ')'")))?;
        let args: Vec<&str> = inner.split(',').map(str::trim).collect();
        let need = |n: usize| {
            if args.len() == n {
                Ok(())
            } else {
                Err(refuse(format!("'{text}': {name} takes {n} values, got {}", args.len())))
            }
        };
        let d = match name.trim().to_ascii_lowercase().as_str() {
            "normal" => {
                need(2)?;
                Dist::Normal {
                    mean: value(args[0])?,
                    sd: value(args[1])?,
                }
            }
            "lognormal" => {
                need(2)?;
                let sigma: f64 = args[1]
                    .parse()
                    .map_err(|_| refuse(format!("'{text}': the lognormal sigma is a plain number (sd of ln x)")))?;
                Dist::LogNormal {
                    median: value(args[0])?,
                    sigma,
                }
            }
            "uniform" => {
                need(2)?;
                Dist::Uniform {
                    low: value(args[0])?,
                    high: value(args[1])?,
                }
            }
            "truncnormal" | "truncated_normal" => {
                need(4)?;
                Dist::TruncatedNormal {
                    mean: value(args[0])?,
                    sd: value(args[1])?,
                    low: value(args[2])?,
                    high: value(args[3])?,
                }
            }
            "triangular" => {
                need(3)?;
                Dist::Triangular {
                    low: value(args[0])?,
                    mode: value(args[1])?,
                    high: value(args[2])?,
                }
            }
            other => {
                return Err(refuse(format!(
                    "'{other}' is not normal, lognormal, uniform, truncnormal or triangular"
                )))
            }
        };
        d.validate().map_err(|e| refuse(format!("'{text}': {e}")))
    }
}

/// Lognormal draws into `out`: sigma z, kept in `logs` if given, then
/// median e^(sigma z).
fn lognormals<R: Rng + ?Sized>(rng: &mut R, median: f64, sigma: f64, out: &mut [f64], logs: Option<&mut Vec<f64>>) {
    standard_normals(rng, out);
    for o in out.iter_mut() {
        *o *= sigma;
    }
    if let Some(logs) = logs {
        logs.extend_from_slice(out);
    }
    super::kernel::scaled_exp(median, out);
}

/// Standard normal draws into `out` by rand_distr's ziggurat (Marsaglia and
/// Tsang 2000), exact in distribution. It is scalar, but its common case is one
/// word, a table lookup and a comparison: 3.7 ns a draw on this EPYC, against
/// about 10 ns for the vectorised Box-Muller transform penfit used before
/// (a logarithm, a square root and a sine-cosine pair per two draws).
fn standard_normals<R: Rng + ?Sized>(rng: &mut R, out: &mut [f64]) {
    for o in out.iter_mut() {
        *o = StandardNormal.sample(rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn normal_draws_are_standard_normal() {
        // Kolmogorov-Smirnov against the normal CDF (statrs) on 2^18 draws from
        // a fixed seed: the 1% critical value is 1.628/sqrt(n); and the first
        // four moments.
        let n = 1 << 18;
        let mut rng = super::super::chunk_rng(7, 0, 0);
        let mut z = vec![0.0; n];
        standard_normals(&mut rng, &mut z);
        assert!(z.iter().all(|v| v.is_finite()));
        let nf = n as f64;
        let mean = z.iter().sum::<f64>() / nf;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / nf;
        let kurt = z.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / nf / (var * var);
        assert!(mean.abs() < 4.0 / nf.sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 4.0 * (2.0 / nf).sqrt(), "var {var}");
        assert!((kurt - 3.0).abs() < 4.0 * (24.0 / nf).sqrt(), "kurtosis {kurt}");
        z.sort_unstable_by(f64::total_cmp);
        let phi = Normal::standard();
        let d = z
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let f = phi.cdf(v);
                (f - i as f64 / nf).abs().max(((i + 1) as f64 / nf - f).abs())
            })
            .fold(0.0, f64::max);
        assert!(d < 1.628 / nf.sqrt(), "KS distance {d}");
    }

    #[test]
    fn parameters_validate_refuses_never_panic() {
        let nan = f64::NAN;
        let bad = [
            Dist::TruncatedNormal {
                mean: 0.0,
                sd: 1.0,
                low: 2.0,
                high: 1.0,
            },
            Dist::TruncatedNormal {
                mean: 0.0,
                sd: 0.0,
                low: -1.0,
                high: 1.0,
            },
            Dist::TruncatedNormal {
                mean: nan,
                sd: 1.0,
                low: -1.0,
                high: 1.0,
            },
            Dist::Triangular {
                low: 2.0,
                mode: 1.0,
                high: 0.0,
            },
            Dist::Uniform { low: 1.0, high: 0.0 },
            Dist::LogNormal {
                median: -1.0,
                sigma: 0.1,
            },
            Dist::Normal { mean: 0.0, sd: nan },
        ];
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let mut out = [0.0; 8];
        for d in bad {
            assert!(d.validate().is_err(), "{d:?}");
            for p in [0.0, 0.3, 1.0, nan] {
                let _ = d.quantile(p);
            }
            let _ = (d.sample(&mut rng), d.mean(), d.sd());
            d.fill(&mut rng, &mut out);
        }
        // Reversed ends stay within them in the one order that makes sense.
        let q = Dist::TruncatedNormal {
            mean: 0.0,
            sd: 1.0,
            low: 2.0,
            high: 1.0,
        }
        .quantile(0.5);
        assert_eq!(q, 1.0);
    }

    #[test]
    fn parse_and_moments() {
        let d = Dist::parse("normal(3.6g, 0.02g)", Quantity::Mass).unwrap();
        assert_eq!(d, Dist::Normal { mean: 3.6e-3, sd: 2e-5 });
        assert_eq!(Dist::parse("3.6g", Quantity::Mass).unwrap(), Dist::Fixed(3.6e-3));
        assert!(Dist::parse("normal(3.6g)", Quantity::Mass).is_err());
        assert!(Dist::parse("normal(3.6g, -1g)", Quantity::Mass).is_err());
        let t = Dist::parse("triangular(0, 1, 4)", Quantity::Dimensionless).unwrap();
        assert!((t.mean() - 5.0 / 3.0).abs() < 1e-12);
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let n = 200_000;
        for d in [
            t,
            Dist::Uniform { low: 1.0, high: 3.0 },
            Dist::LogNormal {
                median: 2.0,
                sigma: 0.3,
            },
            Dist::TruncatedNormal {
                mean: 0.0,
                sd: 1.0,
                low: -0.5,
                high: 2.0,
            },
        ] {
            let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut rng)).collect();
            let m = xs.iter().sum::<f64>() / n as f64;
            let s = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt();
            assert!(
                (m - d.mean()).abs() < 5.0 * d.sd() / (n as f64).sqrt(),
                "{d:?}: mean {m} vs {}",
                d.mean()
            );
            assert!((s / d.sd() - 1.0).abs() < 0.02, "{d:?}: sd {s} vs {}", d.sd());
        }
    }
}
