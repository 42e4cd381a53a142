//! Problems found in data files, each located by file, row and column.

use std::fmt;

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Suspicious but usable.
    Warning,
    /// The data cannot be used as it is.
    Error,
}

/// One problem in one place.
///
/// Rows are numbered as a spreadsheet shows them: in a CSV file the header is row 1
/// and the first data row is row 2; in a Parquet file (no header line) the first
/// record is row 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Error or warning.
    pub severity: Severity,
    /// The file.
    pub file: String,
    /// The row, if the problem is in one.
    pub row: Option<usize>,
    /// The column, if the problem is in one.
    pub column: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl Problem {
    /// An error.
    pub fn error(file: &str, row: Option<usize>, column: Option<&str>, message: impl Into<String>) -> Self {
        Problem {
            severity: Severity::Error,
            file: file.into(),
            row,
            column: column.map(Into::into),
            message: message.into(),
        }
    }
    /// A warning.
    pub fn warning(file: &str, row: Option<usize>, column: Option<&str>, message: impl Into<String>) -> Self {
        Problem {
            severity: Severity::Warning,
            ..Problem::error(file, row, column, message)
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{level}: {}", self.file)?;
        if let Some(r) = self.row {
            write!(f, ": row {r}")?;
        }
        if let Some(c) = &self.column {
            write!(f, ", column '{}'", shorten(c, MAX_SHOWN))?;
        }
        write!(f, ": {}", self.message)
    }
}

/// The most characters of a column name or cell a message shows.
pub const MAX_SHOWN: usize = 40;

/// `text` cut to at most `max` characters, with "..." marking the cut, so a
/// 10,000-character cell does not fill the terminal.
pub fn shorten(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let kept: String = text.chars().take(max.saturating_sub(3)).collect();
        format!("{kept}...")
    }
}

/// Problems collected while reading; repeated problems of one kind in one column
/// are capped so a million bad rows do not print a million lines.
#[derive(Debug, Default)]
pub(crate) struct Collector {
    pub problems: Vec<Problem>,
    counts: std::collections::HashMap<(String, Option<String>, &'static str), usize>,
}

/// At most this many problems of one kind per file and column are listed.
pub(crate) const MAX_PER_KIND: usize = 20;

impl Collector {
    pub fn push(&mut self, kind: &'static str, p: Problem) {
        let key = (p.file.clone(), p.column.clone(), kind);
        let n = self.counts.entry(key).or_insert(0);
        *n += 1;
        if *n <= MAX_PER_KIND {
            self.problems.push(p);
        }
    }

    /// Adds one line per capped kind saying how many more there were.
    pub fn finish(mut self) -> Vec<Problem> {
        let mut extra: Vec<_> = self.counts.iter().filter(|(_, &n)| n > MAX_PER_KIND).collect();
        extra.sort_by(|a, b| a.0.cmp(b.0));
        for ((file, column, kind), n) in extra {
            let severity = self
                .problems
                .iter()
                .find(|p| &p.file == file && &p.column == column)
                .map_or(Severity::Error, |p| p.severity);
            self.problems.push(Problem {
                severity,
                file: file.clone(),
                row: None,
                column: column.clone(),
                message: format!("{} more problems of this kind ({kind}) not listed", n - MAX_PER_KIND),
            });
        }
        self.problems
    }

    pub fn has_errors(&self) -> bool {
        self.problems.iter().any(|p| p.severity == Severity::Error)
    }
}
