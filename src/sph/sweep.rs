//! Sweeps over targets and speeds split into independent jobs: shard K of N
//! takes every job whose index is K-1 modulo N, so the shards partition the
//! sweep (no job lost, none run twice) whatever N is. Under a Slurm job array
//! the shard comes from the array's environment.

use super::SphError;

/// One job of a sweep: a target preset and an impact speed (m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Target preset name.
    pub target: String,
    /// Impact speed (m/s).
    pub speed: f64,
}

impl Job {
    /// The shot id and file stem: `aluminium-1-1000ms` (speed in whole m/s
    /// rounded to 0.1, so ids stay unique and readable).
    pub fn id(&self) -> String {
        let v = (self.speed * 10.0).round() / 10.0;
        if v.fract() == 0.0 {
            format!("{}-{}ms", self.target, v as i64)
        } else {
            format!("{}-{v}ms", self.target)
        }
    }
}

/// Every (target, speed) pair, targets outer, in the order given.
pub fn jobs(targets: &[String], speeds: &[f64]) -> Vec<Job> {
    targets
        .iter()
        .flat_map(|t| {
            speeds.iter().map(move |&v| Job {
                target: t.clone(),
                speed: v,
            })
        })
        .collect()
}

/// Shard k of n (1-based): the jobs whose index is k - 1 modulo n.
///
/// # Errors
/// [`SphError::Parameter`] unless 1 <= k <= n.
pub fn shard(jobs: &[Job], k: usize, n: usize) -> Result<Vec<Job>, SphError> {
    if n == 0 || k == 0 || k > n {
        return Err(SphError::Parameter(format!(
            "shard {k}/{n}: expected K/N with 1 <= K <= N"
        )));
    }
    Ok(jobs
        .iter()
        .enumerate()
        .filter(|(i, _)| i % n == k - 1)
        .map(|(_, j)| j.clone())
        .collect())
}

/// Parses `K/N`.
///
/// # Errors
/// [`SphError::Parameter`] naming the text and the form expected.
pub fn parse_shard(text: &str) -> Result<(usize, usize), SphError> {
    let bad = || SphError::Parameter(format!("shard '{text}': expected K/N with 1 <= K <= N, e.g. 2/8"));
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The shard of a Slurm job array from its environment: K = task id - min + 1,
/// N = task count (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN,
/// SLURM_ARRAY_TASK_COUNT). None outside an array.
///
/// # Errors
/// [`SphError::Parameter`] if the variables are present but inconsistent.
pub fn shard_from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<(usize, usize)>, SphError> {
    let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
        return Ok(None);
    };
    let num = |name: &str, text: Option<String>| -> Result<usize, SphError> {
        let t = text.ok_or_else(|| SphError::Parameter(format!("SLURM_ARRAY_TASK_ID is set but {name} is not")))?;
        t.trim()
            .parse()
            .map_err(|_| SphError::Parameter(format!("{name} = '{t}': expected a whole number")))
    };
    let id = num("SLURM_ARRAY_TASK_ID", Some(id))?;
    let min = num("SLURM_ARRAY_TASK_MIN", var("SLURM_ARRAY_TASK_MIN"))?;
    let count = num("SLURM_ARRAY_TASK_COUNT", var("SLURM_ARRAY_TASK_COUNT"))?;
    if id < min || id - min >= count {
        return Err(SphError::Parameter(format!(
            "SLURM_ARRAY_TASK_ID {id} lies outside the array ({min} to {})",
            min + count.saturating_sub(1)
        )));
    }
    Ok(Some((id - min + 1, count)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_sweep_for_any_count() {
        let targets = vec!["aluminium-1".to_string(), "aluminium-2".to_string()];
        let speeds: Vec<f64> = (1..=5).map(|i| 500.0 * i as f64).collect();
        let all = jobs(&targets, &speeds);
        assert_eq!(all.len(), 10);
        for n in 1..=12 {
            let mut seen: Vec<String> = (1..=n)
                .flat_map(|k| shard(&all, k, n).unwrap())
                .map(|j| j.id())
                .collect();
            seen.sort();
            let mut want: Vec<String> = all.iter().map(Job::id).collect();
            want.sort();
            assert_eq!(seen, want, "{n} shards");
        }
        assert_eq!(all[0].id(), "aluminium-1-500ms");
        assert!(shard(&all, 0, 3).is_err() && shard(&all, 4, 3).is_err());
    }

    #[test]
    fn shard_text_and_slurm_environment() {
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        for bad in ["0/3", "4/3", "2", "a/b", "1/0"] {
            assert!(parse_shard(bad).unwrap_err().to_string().contains("K/N"), "{bad}");
        }
        let env = |pairs: &[(&'static str, &'static str)]| {
            let pairs = pairs.to_vec();
            move |k: &str| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
        };
        assert_eq!(shard_from_slurm(env(&[])).unwrap(), None);
        let array = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "10"),
        ];
        assert_eq!(shard_from_slurm(env(&array)).unwrap(), Some((4, 10)));
        let outside = [
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "10"),
        ];
        assert!(shard_from_slurm(env(&outside)).is_err());
        assert!(shard_from_slurm(env(&[("SLURM_ARRAY_TASK_ID", "1")])).is_err());
    }
}
