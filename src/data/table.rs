//! Reading one CSV or Parquet table with polars into checked columns.
//!
//! A CSV file is first read with its numeric columns typed as Float64 (fast);
//! if polars refuses a cell, it is read again as text so that every bad cell can
//! be reported with its row and column.

use std::collections::HashMap;
use std::path::Path;

use polars::prelude::*;

use super::columns::{match_column, Matched, TableKind};
use super::problem::{shorten, Collector, Problem, MAX_SHOWN};

/// File format, from the extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated text with a header row.
    Csv,
    /// Apache Parquet.
    Parquet,
}

impl Format {
    /// `.parquet` / `.pq` are Parquet; anything else is read as CSV.
    pub fn from_path(path: &Path) -> Format {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("parquet" | "pq") => Format::Parquet,
            _ => Format::Csv,
        }
    }
}

/// A column's values.
#[derive(Debug, Clone)]
pub(crate) enum Values {
    /// SI numbers (None where the cell is empty or was bad and reported).
    Number(Vec<Option<f64>>),
    /// Text (None where empty). A run of equal cells (a shot's id down its
    /// history) shares one string.
    Text(Vec<Option<Arc<str>>>),
}

/// A table that has been read and its header matched.
#[derive(Debug, Clone)]
pub(crate) struct RawTable {
    pub file: String,
    pub kind: TableKind,
    pub format: Format,
    pub rows: usize,
    pub columns: HashMap<&'static str, (String, Values)>,
    /// (data index, column base) of cells already reported as bad.
    pub bad: std::collections::HashSet<(usize, &'static str)>,
    /// SI factor of each numeric column's unit.
    pub factors: HashMap<&'static str, f64>,
}

impl RawTable {
    /// Row number as shown to the user for data index i.
    pub fn row(&self, i: usize) -> usize {
        match self.format {
            Format::Csv => i + 2,
            Format::Parquet => i + 1,
        }
    }
    pub fn number(&self, base: &str) -> Option<(&str, &[Option<f64>])> {
        match self.columns.get(base) {
            Some((name, Values::Number(v))) => Some((name.as_str(), v.as_slice())),
            _ => None,
        }
    }
    pub fn text(&self, base: &str) -> Option<(&str, &[Option<Arc<str>>])> {
        match self.columns.get(base) {
            Some((name, Values::Text(v))) => Some((name.as_str(), v.as_slice())),
            _ => None,
        }
    }
}

fn header_problems(file: &str, header: &[String], kind: TableKind, out: &mut Collector) -> Vec<Matched> {
    let mut matched: Vec<Matched> = Vec::new();
    for (index, name) in header.iter().enumerate() {
        match match_column(kind, name) {
            Ok((spec, factor)) => {
                if let Some(prev) = matched.iter().find(|m| m.spec.base == spec.base) {
                    out.push(
                        "duplicate column",
                        Problem::error(
                            file,
                            Some(1),
                            Some(name),
                            format!("duplicates column '{}'", header[prev.index]),
                        ),
                    );
                } else {
                    matched.push(Matched { spec, factor, index });
                }
            }
            Err(message) => out.push("column", Problem::error(file, Some(1), Some(name), message)),
        }
    }
    for spec in kind.columns().iter().filter(|s| s.required) {
        let misnamed = header
            .iter()
            .any(|h| h.to_ascii_lowercase().starts_with(spec.base) && match_column(kind, h).is_err());
        if !misnamed && !matched.iter().any(|m| m.spec.base == spec.base) {
            let expected = match spec.quantity {
                Some(q) => format!("{}_<unit> with one of: {}", spec.base, q.accepted_suffixes().join(", ")),
                None => spec.base.to_string(),
            };
            out.push(
                "missing column",
                Problem::error(
                    file,
                    Some(1),
                    Some(spec.base),
                    format!("missing required column: expected {expected}"),
                ),
            );
        }
    }
    matched
}

/// A row whose cell count is not the header's.
#[derive(Debug, Clone, PartialEq, Eq)]
struct RaggedRow {
    /// Line of the file where the row starts.
    line: usize,
    cells: usize,
    /// A quoted cell runs over the line end: a quote never closed.
    unclosed: bool,
}

/// The ragged rows of a CSV: the first 20, and how many there are in all.
type Ragged = (Vec<RaggedRow>, usize);

const RAGGED_SHOWN: usize = 20;

/// Whether every row has as many cells as the header. A short row (a file cut
/// off in its last row, a lost comma) would otherwise be read with empty
/// cells, and a long one with a cell dropped; each is an error naming its
/// line (the first 20 are listed).
fn rows_as_wide_as_header(file: &str, bytes: &[u8], width: usize, out: &mut Collector) -> bool {
    let (rows, count) = plain_ragged_rows(bytes, width).unwrap_or_else(|| parsed_ragged_rows(bytes, width));
    for row in &rows {
        let message = if row.unclosed {
            "a quoted cell opens in this row and is not closed before the line ends; expected a closing \" (or no quote)".to_string()
        } else {
            format!(
                "the row has {} cell(s) and the header {width}; expected {width} comma-separated cells (is the file cut off in this row, or a comma lost or added?)",
                row.cells
            )
        };
        out.push("ragged", Problem::error(file, Some(row.line), None, message));
    }
    if count > rows.len() {
        out.push(
            "ragged",
            Problem::error(
                file,
                None,
                None,
                format!("{} more rows have the wrong number of cells", count - rows.len()),
            ),
        );
    }
    count == 0
}

/// The ragged rows, found by the `csv` crate's parser (quotes and all). A
/// record the parser cannot read ends the search: the table reader reports it.
fn parsed_ragged_rows(bytes: &[u8], width: usize) -> Ragged {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(bytes);
    let (mut rows, mut count) = (Vec::new(), 0usize);
    // The parser's own line numbers do not count blank lines; the line of a
    // row is counted from its byte offset instead, from the last row listed.
    let (mut counted_to, mut line) = (0usize, 1usize);
    let mut record = csv::ByteRecord::new();
    while let Ok(true) = reader.read_byte_record(&mut record) {
        if record.len() == width {
            continue;
        }
        count += 1;
        if rows.len() < RAGGED_SHOWN {
            let mut at = record
                .position()
                .map_or(0, |p| p.byte() as usize)
                .clamp(counted_to, bytes.len());
            // The offset is where the last row ended: skip the blank lines.
            while matches!(bytes.get(at), Some(b'\r' | b'\n')) {
                at += 1;
            }
            line += memchr::memchr_iter(b'\n', &bytes[counted_to..at]).count();
            counted_to = at;
            rows.push(RaggedRow {
                line,
                cells: record.len(),
                unclosed: record.iter().any(|c| c.contains(&b'\n')),
            });
        }
    }
    (rows, count)
}

/// The ragged rows of a CSV without quotes whose line ends are `\n` or
/// `\r\n`: there a row's cells are its commas plus one, and counting commas
/// is several times faster than parsing. Rows are numbered and blank lines
/// skipped as [`parsed_ragged_rows`] does, the first row being the header.
/// None when the file has a quote or a lone `\r`, and needs the parser.
fn plain_ragged_rows(bytes: &[u8], width: usize) -> Option<Ragged> {
    for at in memchr::memchr2_iter(b'"', b'\r', bytes) {
        if bytes[at] == b'"' || bytes.get(at + 1) != Some(&b'\n') {
            return None;
        }
    }
    let (mut rows, mut count) = (Vec::new(), 0usize);
    let mut header_seen = false;
    let mut end_row = |text: &[u8], line: usize, commas: usize| {
        if text.is_empty() || text == b"\r" {
            return;
        }
        if !header_seen {
            header_seen = true;
        } else if commas + 1 != width {
            count += 1;
            if rows.len() < RAGGED_SHOWN {
                rows.push(RaggedRow {
                    line,
                    cells: commas + 1,
                    unclosed: false,
                });
            }
        }
    };
    let (mut line, mut start, mut commas) = (1usize, 0usize, 0usize);
    for at in memchr::memchr2_iter(b',', b'\n', bytes) {
        if bytes[at] == b',' {
            commas += 1;
            continue;
        }
        end_row(&bytes[start..at], line, commas);
        line += 1;
        start = at + 1;
        commas = 0;
    }
    end_row(&bytes[start..], line, commas);
    Some((rows, count))
}

/// The CSV text as penfit reads it: without the UTF-8 byte-order mark that
/// spreadsheet programs write at the start, and without blank lines at the
/// end (which would otherwise read as an empty shot). Neither changes a row
/// number, so every message still names the line of the original file.
fn csv_body(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    let end = bytes
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    if end < bytes.len() {
        bytes.truncate(end);
        bytes.push(b'\n');
    }
    bytes
}

/// Whether the CSV is UTF-8 text; if not, an error naming the row and column
/// of the first byte that is not.
fn utf8_text(file: &str, bytes: &[u8], out: &mut Collector) -> bool {
    let Err(e) = std::str::from_utf8(bytes) else {
        return true;
    };
    let at = e.valid_up_to();
    let before = &bytes[..at];
    let row = before.iter().filter(|b| **b == b'\n').count() + 1;
    let line_start = before.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let cell = before[line_start..].iter().filter(|b| **b == b',').count();
    let header: Vec<String> =
        String::from_utf8_lossy(&bytes[..bytes.iter().position(|b| *b == b'\n').unwrap_or(bytes.len())])
            .split(',')
            .map(|c| c.trim().trim_matches('"').to_string())
            .collect();
    let column = header.get(cell).cloned();
    out.push(
        "encoding",
        Problem::error(
            file,
            Some(row),
            column.as_deref(),
            format!(
                "byte {} of the file (0x{:02x}) is not UTF-8 text; expected a UTF-8 CSV (save it as \"CSV UTF-8\")",
                at + 1,
                bytes[at]
            ),
        ),
    );
    false
}

/// Checks the first line of a CSV file: empty, headerless or wrongly delimited.
fn csv_header(file: &str, bytes: &[u8], out: &mut Collector) -> Option<Vec<String>> {
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(65536)]);
    let first = text.lines().next().unwrap_or("").trim_end_matches('\r');
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        out.push(
            "empty",
            Problem::error(
                file,
                None,
                None,
                "the file is empty; expected a header row of column names",
            ),
        );
        return None;
    }
    let cells: Vec<String> = first
        .split(',')
        .map(|c| c.trim().trim_matches('"').to_string())
        .collect();
    if cells.len() == 1 {
        for (sep, name) in [(';', "semicolons"), ('\t', "tabs"), ('|', "bars")] {
            if first.contains(sep) {
                out.push(
                    "delimiter",
                    Problem::error(
                        file,
                        Some(1),
                        None,
                        format!("the header is separated by {name}; expected commas (CSV)"),
                    ),
                );
                return None;
            }
        }
        if first.split_whitespace().count() > 1 {
            out.push(
                "delimiter",
                Problem::error(
                    file,
                    Some(1),
                    None,
                    "the header is separated by spaces; expected commas (CSV). For a two-column hydrocode export use `penfit data import`",
                ),
            );
            return None;
        }
    }
    if cells.iter().any(|c| !c.is_empty() && c.parse::<f64>().is_ok()) {
        out.push(
            "no header",
            Problem::error(
                file,
                Some(1),
                None,
                format!(
                    "the first row '{}' looks like data; expected a header of column names such as shot_id,t_us,depth_mm",
                    shorten(first, 2 * MAX_SHOWN)
                ),
            ),
        );
        return None;
    }
    Some(cells)
}

/// Reads a table, reporting header and cell problems into `out`. Returns None
/// when the file cannot be read at all.
pub(crate) fn read_table(path: &Path, out: &mut Collector) -> Option<(RawTable, Vec<u8>)> {
    let file = path.display().to_string();
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) => {
            out.push(
                "io",
                Problem::error(&file, None, None, format!("cannot read the file: {e}")),
            );
            return None;
        }
    };
    let format = Format::from_path(path);
    let bytes = match format {
        Format::Csv => csv_body(bytes),
        Format::Parquet => bytes,
    };
    let (header, df) = match format {
        Format::Csv => {
            if !utf8_text(&file, &bytes, out) {
                return None;
            }
            let header = csv_header(&file, &bytes, out)?;
            if !rows_as_wide_as_header(&file, &bytes, header.len(), out) {
                return None;
            }
            (header, None)
        }
        Format::Parquet => {
            if let Err(e) = super::parquet_pages::check(&bytes) {
                out.push(
                    "parquet",
                    Problem::error(&file, None, None, format!("not a readable Parquet file: {e}")),
                );
                return None;
            }
            let read = guarded(|| ParquetReader::new(std::io::Cursor::new(bytes.as_slice())).finish());
            let df = match read {
                Ok(df) => df,
                Err(e) => {
                    out.push(
                        "parquet",
                        Problem::error(&file, None, None, format!("not a readable Parquet file: {e}")),
                    );
                    return None;
                }
            };
            let header = df.get_column_names().iter().map(|s| s.to_string()).collect();
            (header, Some(df))
        }
    };
    let Some(kind) = TableKind::from_header(&header) else {
        out.push(
            "kind",
            Problem::error(
                &file,
                Some(1),
                None,
                "cannot tell the table's kind: a shots table needs impact_velocity_<unit>, a history table t_<unit> and depth_<unit>",
            ),
        );
        return None;
    };
    let matched = header_problems(&file, &header, kind, out);
    if out.has_errors() && matched.len() < header.len() {
        // Unknown columns: the rest would only repeat the header's problems.
        return None;
    }
    let df = match df {
        Some(df) => df,
        None => read_csv(&bytes, &header, &matched, &file, out)?,
    };
    let rows = df.height();
    let mut columns = HashMap::new();
    let mut bad = std::collections::HashSet::new();
    let factors = matched.iter().map(|m| (m.spec.base, m.factor)).collect();
    for m in &matched {
        let name = &header[m.index];
        let Ok(col) = df.column(name) else { continue };
        let values = if m.spec.text {
            Values::Text(text_values(col))
        } else {
            let before = out.problems.len();
            let v = number_values(col, m.factor, &file, name, format, out);
            if out.problems.len() > before || v.iter().any(Option::is_none) {
                for (i, x) in v.iter().enumerate() {
                    if x.is_none()
                        && col
                            .get(i)
                            .is_ok_and(|c| !c.is_null() && c.get_str().is_none_or(|s| !s.trim().is_empty()))
                    {
                        bad.insert((i, m.spec.base));
                    }
                }
            }
            Values::Number(v)
        };
        columns.insert(m.spec.base, (name.clone(), values));
    }
    Some((
        RawTable {
            file,
            kind,
            format,
            rows,
            columns,
            bad,
            factors,
        },
        bytes,
    ))
}

fn read_csv(
    bytes: &[u8],
    header: &[String],
    matched: &[Matched],
    file: &str,
    out: &mut Collector,
) -> Option<DataFrame> {
    let schema: Schema = header
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let numeric = matched.iter().any(|m| m.index == i && !m.spec.text);
            (
                name.as_str().into(),
                if numeric { DataType::Float64 } else { DataType::String },
            )
        })
        .collect();
    match read_csv_with(bytes, schema) {
        Ok(df) => Some(df),
        Err(_) => {
            // Find every bad cell: read everything as text, then parse ourselves.
            let all_text: Schema = header.iter().map(|n| (n.as_str().into(), DataType::String)).collect();
            match read_csv_with(bytes, all_text) {
                Ok(df) => Some(df),
                Err(e) => {
                    out.push(
                        "csv",
                        Problem::error(file, None, None, format!("not readable as CSV: {e}")),
                    );
                    None
                }
            }
        }
    }
}

/// Reads CSV bytes with a header and the given column types.
fn read_csv_with(bytes: &[u8], schema: Schema) -> Result<DataFrame, String> {
    guarded(|| {
        CsvReadOptions::default()
            .with_has_header(true)
            .with_schema(Some(Arc::new(schema)))
            .into_reader_with_file_handle(std::io::Cursor::new(bytes))
            .finish()
    })
}

/// Runs a polars reader, turning a panic inside it (malformed input it does not
/// expect) into an error, so penfit reports the file instead of aborting.
fn guarded<F: FnOnce() -> PolarsResult<DataFrame>>(read: F) -> Result<DataFrame, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    std::panic::set_hook(hook);
    match result {
        Ok(Ok(df)) => Ok(df),
        Ok(Err(e)) => Err(e.to_string()),
        Err(_) => Err("the reader failed on malformed input".into()),
    }
}

fn text_values(col: &Column) -> Vec<Option<Arc<str>>> {
    let Ok(c) = col.cast(&DataType::String) else {
        return vec![None; col.len()];
    };
    let Ok(s) = c.str() else {
        return vec![None; col.len()];
    };
    let mut last: Option<Arc<str>> = None;
    s.iter()
        .map(|v| {
            let x = v.map(str::trim).filter(|x| !x.is_empty())?;
            match &last {
                Some(l) if **l == *x => Some(l.clone()),
                _ => {
                    let a: Arc<str> = Arc::from(x);
                    last = Some(a.clone());
                    Some(a)
                }
            }
        })
        .collect()
}

fn number_values(
    col: &Column,
    factor: f64,
    file: &str,
    name: &str,
    format: Format,
    out: &mut Collector,
) -> Vec<Option<f64>> {
    let row = |i: usize| match format {
        Format::Csv => i + 2,
        Format::Parquet => i + 1,
    };
    let check = |i: usize, v: f64, out: &mut Collector| -> Option<f64> {
        let si = v * factor;
        if si.is_finite() {
            return Some(si);
        }
        let message = if v.is_finite() {
            format!(
                "{} overflows when converted to SI units; expected a finite value of physical size",
                crate::units::compact(v)
            )
        } else {
            format!("the value is {v}; expected a finite number (the cell is inf or nan, or beyond 1.8e308)")
        };
        out.push("non-finite", Problem::error(file, Some(row(i)), Some(name), message));
        None
    };
    if let DataType::String = col.dtype() {
        let Ok(s) = col.str() else { return vec![None; col.len()] };
        s.iter()
            .enumerate()
            .map(|(i, cell)| {
                let cell = cell.map(str::trim).filter(|c| !c.is_empty())?;
                match cell.parse::<f64>() {
                    Ok(v) => check(i, v, out),
                    Err(_) => {
                        out.push(
                            "non-numeric",
                            Problem::error(
                                file,
                                Some(row(i)),
                                Some(name),
                                format!("'{}' is not a number", shorten(cell, MAX_SHOWN)),
                            ),
                        );
                        None
                    }
                }
            })
            .collect()
    } else {
        // A boolean or a date casts to a number too, but is not one.
        let cast = if is_numeric(col.dtype()) {
            col.cast(&DataType::Float64).ok()
        } else {
            None
        };
        let Some(c) = cast else {
            out.push(
                "dtype",
                Problem::error(
                    file,
                    None,
                    Some(name),
                    format!(
                        "the column holds {} values; expected numbers (floating-point, integer or decimal)",
                        col.dtype()
                    ),
                ),
            );
            return vec![None; col.len()];
        };
        let c = c.rechunk();
        let Ok(f) = c.f64() else { return vec![None; col.len()] };
        f.iter()
            .enumerate()
            .map(|(i, v)| v.and_then(|v| check(i, v, out)))
            .collect()
    }
}

/// Whether a Parquet column's type holds numbers. A boolean or a date casts to
/// a number too, but reading `true` as 1 g is not what the file says.
fn is_numeric(dtype: &DataType) -> bool {
    dtype.is_float() || dtype.is_integer() || matches!(dtype, DataType::Decimal(..))
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn row(line: usize, cells: usize) -> RaggedRow {
        RaggedRow {
            line,
            cells,
            unclosed: false,
        }
    }

    #[test]
    fn plain_count_finds_short_and_long_rows_with_their_lines() {
        let text = b"a,b,c\n1,2,3\n1,2\n\n1,2,3,4\r\n1,2,";
        let expected = (vec![row(3, 2), row(5, 4)], 2);
        assert_eq!(plain_ragged_rows(text, 3), Some(expected.clone()));
        assert_eq!(parsed_ragged_rows(text, 3), expected);
    }

    #[test]
    fn plain_count_lists_twenty_rows_and_counts_all() {
        let mut text = b"a,b\n".to_vec();
        for _ in 0..25 {
            text.extend_from_slice(b"1\n");
        }
        let (rows, count) = plain_ragged_rows(&text, 2).unwrap();
        assert_eq!((rows.len(), count), (RAGGED_SHOWN, 25));
        assert_eq!(rows[19], row(21, 1));
    }

    #[test]
    fn a_quote_or_a_lone_carriage_return_needs_the_parser() {
        assert_eq!(plain_ragged_rows(b"a,b\n\"1,2\",3\n", 2), None);
        assert_eq!(plain_ragged_rows(b"a,b\r1,2\r", 2), None);
        assert_eq!(plain_ragged_rows(b"a,b\r", 2), None);
        assert!(plain_ragged_rows(b"a,b\r\n1,2\r\n", 2).is_some());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

        /// Counting commas gives what the parser gives on a file without
        /// quotes, with blank lines and both kinds of line end.
        #[test]
        fn plain_count_agrees_with_the_parser(
            tokens in proptest::collection::vec(prop::sample::select(vec!["a", " ", ",", ",", "\n", "\n", "\r\n"]), 0..60),
            width in 1usize..5,
        ) {
            let text = tokens.concat().into_bytes();
            let plain = plain_ragged_rows(&text, width);
            prop_assert_eq!(plain, Some(parsed_ragged_rows(&text, width)));
        }

        /// With quotes and lone carriage returns as well, the count either
        /// declines or agrees.
        #[test]
        fn plain_count_declines_or_agrees(
            text in proptest::collection::vec(prop::sample::select(b"a ,,\n\n\r\"".to_vec()), 0..12),
            width in 1usize..4,
        ) {
            if let Some(plain) = plain_ragged_rows(&text, width) {
                prop_assert_eq!(plain, parsed_ragged_rows(&text, width));
            }
        }
    }
}
