//! A table of flat rows (JSON scalars by column name) as a zstd-compressed Parquet file:
//! the per-case results of a sweep. Each column's type follows its values: `Boolean`,
//! `Int64`, `Float64`, else `Utf8` (a value of another type in a typed column is written as
//! its JSON text); a missing or null value is a null.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use serde_json::{Map, Value};

use crate::error::ReportError;

/// The type a column's non-null values share.
fn column_type<'a>(values: impl Iterator<Item = &'a Value>) -> DataType {
    let (mut bools, mut ints, mut nums, mut any) = (true, true, true, false);
    for v in values.filter(|v| !v.is_null()) {
        any = true;
        bools &= v.is_boolean();
        ints &= v.is_i64();
        nums &= v.is_number();
    }
    match (any, bools, ints, nums) {
        (false, ..) => DataType::Utf8,
        (true, true, _, _) => DataType::Boolean,
        (true, _, true, _) => DataType::Int64,
        (true, _, _, true) => DataType::Float64,
        _ => DataType::Utf8,
    }
}

fn text(v: &Value) -> Option<String> {
    match v {
        Value::Null => None,
        Value::String(s) => Some(s.clone()),
        other => Some(other.to_string()),
    }
}

/// Writes `rows` with the columns `columns` (in that order) to `path`: one row group,
/// zstd level 3, deterministic bytes.
pub fn write_rows_parquet(
    rows: &[Map<String, Value>],
    columns: &[String],
    path: impl AsRef<Path>,
) -> Result<(), ReportError> {
    let path = path.as_ref();
    let file = File::create(path).map_err(|e| ReportError::io(path, e))?;
    write_rows_parquet_to(rows, columns, file, path)
}

/// [`write_rows_parquet`] into any writer (a `Vec<u8>`: the file's bytes in memory); `path`
/// names it in errors.
pub fn write_rows_parquet_to<W: std::io::Write + Send>(
    rows: &[Map<String, Value>],
    columns: &[String],
    sink: W,
    path: &Path,
) -> Result<(), ReportError> {
    let null = Value::Null;
    let get = |r: &'_ Map<String, Value>, c: &str| -> Value { r.get(c).unwrap_or(&null).clone() };
    let mut fields = vec![];
    let mut arrays: Vec<ArrayRef> = vec![];
    for c in columns {
        let vals: Vec<Value> = rows.iter().map(|r| get(r, c)).collect();
        let ty = column_type(vals.iter());
        let array: ArrayRef = match ty {
            DataType::Boolean => Arc::new(BooleanArray::from(
                vals.iter().map(Value::as_bool).collect::<Vec<_>>(),
            )),
            DataType::Int64 => Arc::new(Int64Array::from(
                vals.iter().map(Value::as_i64).collect::<Vec<_>>(),
            )),
            DataType::Float64 => Arc::new(Float64Array::from(
                vals.iter().map(Value::as_f64).collect::<Vec<_>>(),
            )),
            _ => Arc::new(StringArray::from(vals.iter().map(text).collect::<Vec<_>>())),
        };
        fields.push(Field::new(c, ty, true));
        arrays.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let arrow_err = |source| ReportError::Arrow {
        path: path.to_path_buf(),
        source,
    };
    let batch = if arrays.is_empty() {
        RecordBatch::new_empty(schema.clone())
    } else {
        RecordBatch::try_new(schema.clone(), arrays).map_err(arrow_err)?
    };
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(3).expect("level 3")))
        .build();
    let pq_err = |source| ReportError::Parquet {
        path: path.to_path_buf(),
        source,
    };
    let mut writer = ArrowWriter::try_new(sink, schema, Some(props)).map_err(pq_err)?;
    writer.write(&batch).map_err(pq_err)?;
    writer.close().map_err(pq_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_types_follow_the_values() {
        let v = |s: &str| -> Vec<Value> { serde_json::from_str(s).unwrap() };
        assert_eq!(
            column_type(v("[true, null, false]").iter()),
            DataType::Boolean
        );
        assert_eq!(column_type(v("[1, null, 3]").iter()), DataType::Int64);
        assert_eq!(column_type(v("[1, 2.5]").iter()), DataType::Float64);
        assert_eq!(column_type(v("[1, \"a\"]").iter()), DataType::Utf8);
        assert_eq!(column_type(v("[null]").iter()), DataType::Utf8);
    }
}
