//! The page headers of a Parquet file, checked against the file's own
//! metadata before polars decodes a single value.
//!
//! polars sizes its buffers from each data page's header. A header that
//! claims more values than its row group holds (a negative count, read as
//! about 2^64) makes the decoder reserve more memory than any machine has,
//! and the process aborts, which no error handling can catch. Every page is
//! therefore read here first, header only, and the table is refused with a
//! message unless every count is one the file can hold.

use std::io::Cursor;

use polars_buffer::Buffer;
use polars_parquet::parquet::page::{CompressedPage, DataPageHeader};
use polars_parquet::parquet::read::{get_page_iterator, read_metadata};

use crate::error::MEMORY_LIMIT_BYTES;

/// The most pages one column chunk may have: far more than a table of shots
/// or histories needs, and a bound on the work a hostile header can ask for.
const MAX_PAGES_PER_CHUNK: usize = 1 << 20;

/// Checks every page header of the Parquet file `bytes`: a flat schema, and
/// per data page a value count no larger than its row group's rows, a null
/// count no larger than its values and an uncompressed size within
/// [`MEMORY_LIMIT_BYTES`].
///
/// # Errors
/// A sentence saying which column, row group and page is wrong, and why.
pub(crate) fn check(bytes: &[u8]) -> Result<(), String> {
    let metadata = read_metadata(&mut Cursor::new(bytes)).map_err(|e| format!("its footer cannot be read: {e}"))?;
    let buffer = Buffer::from(bytes.to_vec());
    for (g, group) in metadata.row_groups.iter().enumerate() {
        let rows = group.num_rows();
        for column in group.parquet_columns() {
            let name = column.descriptor().path_in_schema.join(".");
            let place = |what: String| format!("column '{name}', row group {}: {what}", g + 1);
            if column.descriptor().descriptor.max_rep_level > 0 {
                return Err(place(
                    "a nested (list) column; penfit reads flat columns of numbers".into(),
                ));
            }
            let values = column.num_values();
            if usize::try_from(values).map_or(true, |v| v > rows) {
                return Err(place(format!(
                    "the metadata claims {values} values; a row group of {rows} rows holds 0 to {rows}"
                )));
            }
            let pages = get_page_iterator(column, Cursor::new(buffer.clone()), Vec::new(), bytes.len())
                .map_err(|e| place(format!("its pages cannot be found: {e}")))?;
            for (p, page) in pages.enumerate() {
                let at = |what: String| place(format!("page {}: {what}", p + 1));
                if p >= MAX_PAGES_PER_CHUNK {
                    return Err(place(format!("more than {MAX_PAGES_PER_CHUNK} pages")));
                }
                let page = page.map_err(|e| at(format!("its header cannot be read: {e}")))?;
                if let CompressedPage::Data(data) = &page {
                    page_counts(data.header(), data.uncompressed_size(), rows).map_err(at)?;
                }
            }
        }
    }
    Ok(())
}

/// One data page's counts against the `rows` of its row group.
fn page_counts(header: &DataPageHeader, uncompressed: usize, rows: usize) -> Result<(), String> {
    let (values, nulls, page_rows) = match header {
        DataPageHeader::V1(h) => (i64::from(h.num_values), 0, None),
        DataPageHeader::V2(h) => (
            i64::from(h.num_values),
            i64::from(h.num_nulls),
            Some(i64::from(h.num_rows)),
        ),
    };
    let within = |n: i64| usize::try_from(n).is_ok_and(|n| n <= rows);
    if !within(values) {
        return Err(format!(
            "the header claims {values} values; a page of a row group of {rows} rows holds 0 to {rows}"
        ));
    }
    if nulls < 0 || nulls > values {
        return Err(format!(
            "the header claims {nulls} nulls; a page of {values} values holds 0 to {values}"
        ));
    }
    if let Some(r) = page_rows.filter(|&r| !within(r)) {
        return Err(format!(
            "the header claims {r} rows; a page of a row group of {rows} rows holds 0 to {rows}"
        ));
    }
    if uncompressed as f64 > MEMORY_LIMIT_BYTES {
        return Err(format!(
            "the header claims {uncompressed} bytes uncompressed, over the limit of {MEMORY_LIMIT_BYTES:.0}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(df: &mut polars::prelude::DataFrame) -> Vec<u8> {
        let mut out = Vec::new();
        polars::prelude::ParquetWriter::new(&mut out).finish(df).unwrap();
        out
    }

    #[test]
    fn a_sound_file_passes() {
        let mut df = polars::df!("impact_velocity_km_s" => [1.0, 2.0, 3.0]).unwrap();
        assert_eq!(check(&write(&mut df)), Ok(()));
    }

    #[test]
    fn a_negative_value_count_is_refused_before_decoding() {
        // fuzz/known's file: one page header's num_values is negative, which
        // polars reads as about 2^64 and tries to reserve room for.
        let bytes = std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fuzz/known/parquet-page-reserve-abort.parquet"
        ))
        .unwrap();
        let e = check(&bytes).unwrap_err();
        assert!(
            e.contains("page 1") && e.contains("-19 values; a page of a row group of 18 rows holds 0 to 18"),
            "{e}"
        );
    }

    #[test]
    fn counts_are_checked_against_the_row_group() {
        assert_eq!(page_counts(&v2(5, 0, 5), 10, 5), Ok(()));
        assert!(page_counts(&v2(6, 0, 6), 10, 5).unwrap_err().contains("6 values"));
        assert!(page_counts(&v2(-1, 0, 1), 10, 5).unwrap_err().contains("-1 values"));
        assert!(page_counts(&v2(5, 6, 5), 10, 5).unwrap_err().contains("6 nulls"));
        assert!(page_counts(&v2(5, -1, 5), 10, 5).unwrap_err().contains("-1 nulls"));
        assert!(page_counts(&v2(5, 0, 7), 10, 5).unwrap_err().contains("7 rows"));
        assert_eq!(page_counts(&v2(5, 5, 5), MEMORY_LIMIT_BYTES as usize, 5), Ok(()));
        let big = MEMORY_LIMIT_BYTES as usize + 1;
        assert!(page_counts(&v2(5, 0, 5), big, 5).unwrap_err().contains("uncompressed"));
    }

    fn v2(values: i32, nulls: i32, rows: i32) -> DataPageHeader {
        DataPageHeader::V2(polars_parquet_format::DataPageHeaderV2 {
            num_values: values,
            num_nulls: nulls,
            num_rows: rows,
            encoding: polars_parquet_format::Encoding::PLAIN,
            definition_levels_byte_length: 0,
            repetition_levels_byte_length: 0,
            is_compressed: None,
            statistics: None,
        })
    }
}
