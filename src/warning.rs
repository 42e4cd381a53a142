//! Warnings: results that are computed but deserve a word of caution.

use std::fmt;

/// A caution attached to a prediction.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A polynomial b0 law was evaluated outside the range it was fitted on.
    OutsideFittedRange {
        /// The law's name.
        law: String,
        /// Impact speed (m/s).
        v0: f64,
        /// Fitted range (m/s).
        lo: f64,
        /// Fitted range (m/s).
        hi: f64,
        /// The extrapolated b0.
        b0: f64,
    },
    /// v0/c is above the rigid-projectile limit.
    NotRigid {
        /// Impact speed (m/s).
        v0: f64,
        /// v0 / c.
        ratio: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::OutsideFittedRange { law, v0, lo, hi, b0 } => {
                write!(
                    f,
                    "b0 law '{law}' used at v0 = {:.3} km/s, outside its fitted range {:.3}-{:.3} km/s: \
                     extrapolated b0 = {b0:.4}",
                    v0 / 1e3,
                    lo / 1e3,
                    hi / 1e3
                )?;
                if *b0 < 0.5 && *v0 > *hi {
                    write!(f, ", below the modified-Bernoulli limit 0.5 that b0 tends to at high speed")?;
                } else if *v0 > *hi {
                    write!(f, "; a polynomial does not respect the high-speed limit b0 -> 0.5")?;
                }
                Ok(())
            }
            Warning::NotRigid { v0, ratio } => write!(
                f,
                "v0 = {:.3} km/s is {ratio:.3} of the elastic wave speed; above {} the projectile is unlikely to stay rigid",
                v0 / 1e3,
                crate::tolerance::RIGID_LIMIT_V_OVER_C
            ),
        }
    }
}

impl Warning {
    /// Impact speed the warning is about (m/s).
    pub fn v0(&self) -> f64 {
        match self {
            Warning::OutsideFittedRange { v0, .. } | Warning::NotRigid { v0, .. } => *v0,
        }
    }

    /// Warnings of one kind share a key; they differ only in the speed.
    fn kind(&self) -> String {
        match self {
            Warning::OutsideFittedRange { law, lo, hi, .. } => format!("range {law} {lo} {hi}"),
            Warning::NotRigid { .. } => "rigid".into(),
        }
    }

    /// One line for `count` warnings of this kind over `speeds` speeds from
    /// `lo` to `hi` (m/s).
    fn grouped(&self, count: usize, speeds: usize, lo: f64, hi: f64) -> String {
        let at = format!(
            "at {} of {} speeds, from {} to {} km/s",
            thousands(count),
            thousands(speeds),
            lo / 1e3,
            hi / 1e3
        );
        match self {
            Warning::OutsideFittedRange { law, lo, hi, .. } => format!(
                "b0 law '{law}' used outside its fitted range {:.3}-{:.3} km/s {at}: b0 there is extrapolated",
                lo / 1e3,
                hi / 1e3
            ),
            Warning::NotRigid { .. } => format!(
                "v0 is above {} of the elastic wave speed {at}; there the projectile is unlikely to stay rigid",
                crate::tolerance::RIGID_LIMIT_V_OVER_C
            ),
        }
    }
}

/// More warnings of one kind than this are given as one line.
pub const GROUP_ABOVE: usize = 3;

/// The lines to print for the warnings of a run over `speeds` speeds. A kind
/// of warning raised at more than [`GROUP_ABOVE`] speeds becomes one line
/// with the count and the speed range, so a grid of a million speeds gives
/// a few lines, not a million. Kinds keep the order they first appear in.
pub fn summarise<'a>(warnings: impl IntoIterator<Item = &'a Warning>, speeds: usize) -> Vec<String> {
    let mut kinds: Vec<(String, Vec<&Warning>)> = Vec::new();
    for w in warnings {
        let k = w.kind();
        match kinds.iter_mut().find(|(key, _)| *key == k) {
            Some((_, list)) => list.push(w),
            None => kinds.push((k, vec![w])),
        }
    }
    let mut lines = Vec::new();
    for (_, list) in kinds {
        if list.len() <= GROUP_ABOVE {
            lines.extend(list.iter().map(|w| w.to_string()));
        } else {
            let lo = list.iter().map(|w| w.v0()).fold(f64::INFINITY, f64::min);
            let hi = list.iter().map(|w| w.v0()).fold(f64::NEG_INFINITY, f64::max);
            lines.push(list[0].grouped(list.len(), speeds, lo, hi));
        }
    }
    lines
}

/// 1000000 as "1,000,000".
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rigid(v0: f64) -> Warning {
        Warning::NotRigid { v0, ratio: v0 / 5000.0 }
    }

    #[test]
    fn a_few_warnings_are_listed_and_many_are_one_line() {
        let few: Vec<Warning> = [3000.0, 4000.0, 5000.0].map(rigid).to_vec();
        let lines = summarise(&few, 10);
        assert_eq!(lines, few.iter().map(|w| w.to_string()).collect::<Vec<_>>());
        let mut many: Vec<Warning> = (0..1_000_000).map(|i| rigid(1.0 + i as f64)).collect();
        many.push(Warning::OutsideFittedRange {
            law: "q".into(),
            v0: 3000.0,
            lo: 500.0,
            hi: 2500.0,
            b0: 0.4,
        });
        let lines = summarise(&many, 1_000_000);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert_eq!(
            lines[0],
            format!(
                "v0 is above {} of the elastic wave speed at 1,000,000 of 1,000,000 speeds, from 0.001 to 1000 km/s; there the projectile is unlikely to stay rigid",
                crate::tolerance::RIGID_LIMIT_V_OVER_C
            )
        );
        assert!(
            lines[1].starts_with("b0 law 'q' used at v0 = 3.000 km/s"),
            "{}",
            lines[1]
        );
    }

    #[test]
    fn thousands_are_separated() {
        assert_eq!(thousands(7), "7");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(999_001), "999,001");
        assert_eq!(thousands(12_345_678), "12,345,678");
    }
}
