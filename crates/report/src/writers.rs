//! Writing a [`Tape`] as CSV or Parquet, and [`EventRecord`]s as JSON.
//!
//! All three writers are deterministic: the same input gives byte-identical files.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

#[cfg(feature = "parquet")]
pub use self::parquet_writer::{
    arrow_schema, arrow_schema_meta, write_parquet, write_parquet_meta_to, write_parquet_to,
    write_sources_to, ColumnSource, ParquetStream,
};
use sacm_core::control::{EventData, PlantChange, SwitchReason};
use sacm_core::sim::tape::{EventRecord, Tape};
use serde::Serialize;

use crate::error::ReportError;

#[cfg(feature = "parquet")]
/// Key of the per-field Parquet/Arrow metadata entry holding the column's unit.
pub const UNIT_METADATA_KEY: &str = "unit";
#[cfg(feature = "parquet")]
/// Key of the schema-level Parquet/Arrow metadata entry holding the joint names (a JSON array).
pub const JOINTS_METADATA_KEY: &str = "joints";

/// Checks that every column has the same number of rows, and returns it.
pub(crate) fn checked_len(tape: &Tape, path: &Path) -> Result<usize, ReportError> {
    let n = tape.len();
    if let Some(c) = tape.columns.iter().find(|c| c.values.len() != n) {
        return Err(ReportError::InvalidTape {
            path: path.to_path_buf(),
            reason: format!(
                "column `{}` has {} rows, but `{}` has {n}",
                c.name,
                c.values.len(),
                tape.columns[0].name
            ),
        });
    }
    Ok(n)
}

fn create(path: &Path) -> Result<BufWriter<File>, ReportError> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| ReportError::io(path, e))
}

/// Quotes a CSV header field if it needs it (RFC 4180).
fn csv_field(name: &str) -> std::borrow::Cow<'_, str> {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\"")).into()
    } else {
        name.into()
    }
}

/// Writes the tape as CSV: a header row of the plain column names (`t,q1,...`), then one row
/// per sample. Values are written with `{:?}` of `f64`: the shortest text that parses back to
/// the same bits, always with a `.` or an exponent (`0.0`, `1.5`, `1e-17`), so that readers
/// such as polars infer a float column even when a column starts with whole numbers; `NaN`,
/// `inf` and `-inf` for non-finite values. Lines end with `\n`.
pub fn write_csv(tape: &Tape, path: impl AsRef<Path>) -> Result<(), ReportError> {
    let path = path.as_ref();
    let n = checked_len(tape, path)?;
    let mut w = CsvStream::create(path, tape)?;
    w.rows(tape, 0..n)?;
    w.close()
}

/// A CSV file as [`write_csv`] writes it, the rows appended as they come.
pub struct CsvStream {
    w: BufWriter<File>,
    path: std::path::PathBuf,
}

impl CsvStream {
    /// Creates the file with the header of `tape`'s columns.
    pub fn create(path: &Path, tape: &Tape) -> Result<Self, ReportError> {
        let mut w = create(path)?;
        let header: Vec<_> = tape.columns.iter().map(|c| csv_field(&c.name)).collect();
        writeln!(w, "{}", header.join(",")).map_err(|e| ReportError::io(path, e))?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
        })
    }

    /// Appends the rows `rows` of `tape`.
    pub fn rows(
        &mut self,
        tape: &Tape,
        rows: impl IntoIterator<Item = usize>,
    ) -> Result<(), ReportError> {
        let io = |e| ReportError::io(&self.path, e);
        for row in rows {
            for (j, c) in tape.columns.iter().enumerate() {
                if j > 0 {
                    self.w.write_all(b",").map_err(io)?;
                }
                write!(self.w, "{:?}", c.values[row]).map_err(io)?;
            }
            self.w.write_all(b"\n").map_err(io)?;
        }
        Ok(())
    }

    pub fn close(mut self) -> Result<(), ReportError> {
        self.w.flush().map_err(|e| ReportError::io(&self.path, e))
    }
}

/// One event as JSON: `t`, `kind`, `detail`, then its typed fields.
struct EventJson<'a>(&'a EventRecord);

/// The events as the JSON array [`write_events_json`] writes (a non-finite number as
/// `null`): what a host hands its users in memory.
pub fn events_value(events: &[EventRecord]) -> serde_json::Value {
    let list: Vec<EventJson<'_>> = events.iter().map(EventJson).collect();
    serde_json::to_value(&list).expect("events are plain numbers and strings")
}

impl Serialize for EventJson<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let e = self.0;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("t", &e.t)?;
        m.serialize_entry("kind", &e.kind)?;
        m.serialize_entry("detail", &e.detail)?;
        match e.data {
            EventData::None => {}
            EventData::Switch {
                from,
                to,
                reason,
                signal,
                threshold,
                spread_ratio,
                residual_ratio,
                criterion,
                value,
                limit,
            } => {
                m.serialize_entry("from", from.name())?;
                m.serialize_entry("to", to.name())?;
                m.serialize_entry("reason", reason.name())?;
                match reason {
                    SwitchReason::ChangeDetected => {
                        m.serialize_entry("signal", &signal)?;
                        m.serialize_entry("threshold", &threshold)?;
                    }
                    SwitchReason::SafeMode => {}
                    SwitchReason::Converged => {
                        m.serialize_entry("spread_ratio", &spread_ratio)?;
                        m.serialize_entry("residual_ratio", &residual_ratio)?;
                        m.serialize_entry("criterion", criterion)?;
                        m.serialize_entry("value", &value)?;
                        m.serialize_entry("limit", &limit)?;
                    }
                }
            }
            EventData::IdentificationDone => m.serialize_entry("phase_over", "identification")?,
            EventData::IdentificationRestarted => {
                m.serialize_entry("restarted", "identification")?
            }
            EventData::EstimateRestored => m.serialize_entry("restored", "estimate")?,
            EventData::Guard { guard } => m.serialize_entry("guard", guard)?,
            EventData::Plant(c) => match c {
                PlantChange::Payload {
                    body,
                    m: mass,
                    e,
                    delta,
                } => {
                    m.serialize_entry("change", "payload")?;
                    m.serialize_entry("body", &body)?;
                    m.serialize_entry("m", &mass)?;
                    m.serialize_entry("e", &e)?;
                    m.serialize_entry("delta", &delta)?;
                }
                PlantChange::Attach { body, mass } | PlantChange::Detach { body, mass } => {
                    let what = if matches!(c, PlantChange::Attach { .. }) {
                        "attach"
                    } else {
                        "detach"
                    };
                    m.serialize_entry("change", what)?;
                    m.serialize_entry("body", &body)?;
                    m.serialize_entry("mass", &mass)?;
                }
                PlantChange::MassDrift { body, rate, until } => {
                    m.serialize_entry("change", "mass-drift")?;
                    m.serialize_entry("body", &body)?;
                    m.serialize_entry("rate", &rate)?;
                    m.serialize_entry("until", &until)?;
                }
                PlantChange::Friction {
                    joint,
                    viscous,
                    coulomb,
                } => {
                    m.serialize_entry("change", "friction")?;
                    m.serialize_entry("joint", &joint)?;
                    m.serialize_entry("viscous", &viscous)?;
                    m.serialize_entry("coulomb", &coulomb)?;
                }
            },
            EventData::SensorInvalid { reason, joint } => {
                m.serialize_entry("reason", reason)?;
                m.serialize_entry("joint", &joint.map(|j| j + 1))?;
            }
            EventData::SensorValid { invalid_for } => {
                m.serialize_entry("invalid_for", &invalid_for)?
            }
            EventData::SafeMode { entered, reason } => {
                m.serialize_entry("entered", &entered)?;
                m.serialize_entry("reason", reason)?;
            }
            EventData::Fault { kind, joint, start } => {
                m.serialize_entry("fault", kind)?;
                m.serialize_entry("joint", &joint.map(|j| j + 1))?;
                m.serialize_entry("start", &start)?;
            }
            EventData::Stop { diverged } => m.serialize_entry("diverged", &diverged)?,
        }
        m.end()
    }
}

/// Writes the events as a pretty-printed JSON array of `{"t", "kind", "detail", ...}`
/// objects (in that key order, then the event's typed fields: a switch's `from`, `to`,
/// `reason` and the values that decided it; a plant change's `change` and its values; a
/// guard's `guard`; a refused sample's `reason` and `joint` (1-based, as the scenario numbers
/// joints; null: every joint); the sensors' `invalid_for` when valid again; a safe mode's
/// `entered` and `reason`; an injected fault's `fault`, `joint` and `start`; a stop's
/// `diverged`), followed by a newline. A non-finite number is
/// written as `null`.
pub fn write_events_json(
    events: &[EventRecord],
    path: impl AsRef<Path>,
) -> Result<(), ReportError> {
    let path = path.as_ref();
    let list: Vec<EventJson<'_>> = events.iter().map(EventJson).collect();
    let mut w = create(path)?;
    serde_json::to_writer_pretty(&mut w, &list).map_err(|source| ReportError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    w.write_all(b"\n").map_err(|e| ReportError::io(path, e))?;
    w.flush().map_err(|e| ReportError::io(path, e))
}

/// Parquet output (feature `parquet`, on by default).
#[cfg(feature = "parquet")]
mod parquet_writer {
    use std::collections::HashMap;
    use std::fs::File;
    use std::path::Path;
    use std::sync::Arc;

    use arrow_array::{ArrayRef, Float64Array, RecordBatch};
    use arrow_schema::{DataType, Field, Schema};
    use parquet::arrow::ArrowWriter;
    use parquet::basic::{Compression, Encoding, ZstdLevel};
    use parquet::file::properties::WriterProperties;
    use sacm_core::sim::tape::Tape;

    use super::{checked_len, JOINTS_METADATA_KEY, UNIT_METADATA_KEY};
    use crate::error::ReportError;

    /// The Arrow schema of a tape: one non-nullable `Float64` field per column, in tape order,
    /// each with field metadata `"unit"`; the joint names go in schema metadata `"joints"`.
    pub fn arrow_schema(tape: &Tape) -> Schema {
        arrow_schema_meta(tape, &[])
    }

    /// [`arrow_schema`] with extra schema metadata entries.
    pub fn arrow_schema_meta(tape: &Tape, extra: &[(&str, &str)]) -> Schema {
        let names = tape
            .columns
            .iter()
            .map(|c| (c.name.as_str(), c.unit.as_str()));
        schema_of(names, &tape.joints, extra)
    }

    fn schema_of<'a>(
        columns: impl Iterator<Item = (&'a str, &'a str)>,
        joints: &[String],
        extra: &[(&str, &str)],
    ) -> Schema {
        let fields: Vec<Field> = columns
            .map(|(name, unit)| {
                Field::new(name, DataType::Float64, false).with_metadata(HashMap::from([(
                    UNIT_METADATA_KEY.to_string(),
                    unit.to_string(),
                )]))
            })
            .collect();
        // One entry per metadata map keeps the encoded schema independent of hash order.
        let joints = serde_json::to_string(joints).expect("a Vec<String> always serialises");
        let mut meta = HashMap::from([(JOINTS_METADATA_KEY.to_string(), joints)]);
        meta.extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
        Schema::new(fields).with_metadata(meta)
    }

    /// A column written from borrowed series: the element-wise sum of `parts` (one part: the
    /// series itself), formed one row group at a time.
    pub struct ColumnSource<'a> {
        pub name: String,
        pub unit: String,
        pub parts: Vec<&'a [f64]>,
    }

    /// Rows per row group of the time series (8.7 MB of values for 66 columns): a writer
    /// holds a group's compressed pages until the group is complete, so a streamed run's
    /// writers hold about 5 MB (65 536 rows held 17 MB more at a 10-minute run's peak).
    const ROW_GROUP: usize = 16_384;

    /// Bytes of values per data page (Parquet's default is 1 MiB): a writer holds one open page
    /// per column uncompressed, 66 MiB for 66 columns at the default; 64 KiB pages hold 4 MiB
    /// and the files are 1 % larger (BENCHMARKS.md).
    const PAGE_BYTES: usize = 64 * 1024;

    /// Writes the tape as a Parquet file (one `Float64` column per tape column, field
    /// metadata `"unit"`, row groups of [`ROW_GROUP`] rows), readable by pyarrow, pandas
    /// and polars: each column's bytes split into streams (BYTE_STREAM_SPLIT: the exponents
    /// and high mantissa bytes of a smooth series repeat) and compressed with zstd level 1
    /// (level 3's context per column is 2.4 times larger, 770 kB against 325 kB, for files
    /// 0.5 % smaller; BENCHMARKS.md gives the ratio).
    pub fn write_parquet(tape: &Tape, path: impl AsRef<Path>) -> Result<(), ReportError> {
        let path = path.as_ref();
        checked_len(tape, path)?;
        let file = File::create(path).map_err(|e| ReportError::io(path, e))?;
        write_parquet_to(tape, file, path)
    }

    /// [`write_parquet`] into any writer (a `Vec<u8>` gives the file's bytes in memory);
    /// `path` names it in errors.
    pub fn write_parquet_to<W: std::io::Write + Send>(
        tape: &Tape,
        sink: W,
        path: &Path,
    ) -> Result<(), ReportError> {
        write_parquet_meta_to(tape, sink, path, &[])
    }

    /// [`write_parquet_to`] with extra schema metadata entries.
    pub fn write_parquet_meta_to<W: std::io::Write + Send>(
        tape: &Tape,
        sink: W,
        path: &Path,
        extra: &[(&str, &str)],
    ) -> Result<(), ReportError> {
        checked_len(tape, path)?;
        let sources: Vec<ColumnSource> = tape
            .columns
            .iter()
            .map(|c| ColumnSource {
                name: c.name.clone(),
                unit: c.unit.clone(),
                parts: vec![&c.values[..]],
            })
            .collect();
        write_sources_to(&sources, &tape.joints, sink, path, extra)
    }

    /// Writes `sources` as a Parquet file as [`write_parquet`] does, each column formed a row
    /// group at a time (nothing of the whole length is copied); `joints` go in the schema's
    /// metadata with `extra`. Every part must have the first's length.
    pub fn write_sources_to<W: std::io::Write + Send>(
        sources: &[ColumnSource],
        joints: &[String],
        sink: W,
        path: &Path,
        extra: &[(&str, &str)],
    ) -> Result<(), ReportError> {
        let rows = sources
            .first()
            .and_then(|c| c.parts.first())
            .map_or(0, |p| p.len());
        if let Some(c) = sources
            .iter()
            .find(|c| c.parts.iter().any(|p| p.len() != rows))
        {
            return Err(ReportError::InvalidTape {
                path: path.to_path_buf(),
                reason: format!("column '{}' is not {rows} rows long", c.name),
            });
        }
        let names = sources.iter().map(|c| (c.name.as_str(), c.unit.as_str()));
        let mut stream = ParquetStream::new(names, joints, extra, sink, path)?;
        // Row group by row group: the copy handed to Arrow is one group's, not the tape's.
        let mut start = 0;
        while start < rows && !sources.is_empty() {
            let end = (start + ROW_GROUP).min(rows);
            let columns: Vec<Vec<f64>> = sources
                .iter()
                .map(|c| {
                    let mut v = c.parts[0][start..end].to_vec();
                    for p in &c.parts[1..] {
                        v.iter_mut().zip(&p[start..end]).for_each(|(a, b)| *a += b);
                    }
                    v
                })
                .collect();
            stream.write(columns)?;
            start = end;
        }
        stream.close()
    }

    /// A Parquet file written as [`write_parquet`] writes it, a batch of rows at a time
    /// (Arrow gathers them into row groups of [`ROW_GROUP`] rows): what a run streaming its
    /// rows to disk holds is one row group's encoded values.
    pub struct ParquetStream<W: std::io::Write + Send> {
        writer: ArrowWriter<W>,
        schema: Arc<Schema>,
        path: std::path::PathBuf,
        rows: usize,
    }

    impl<W: std::io::Write + Send> ParquetStream<W> {
        /// Columns `(name, unit)`; `joints` and `extra` go in the schema's metadata; `path`
        /// names the file in errors.
        pub fn new<'a>(
            columns: impl Iterator<Item = (&'a str, &'a str)>,
            joints: &[String],
            extra: &[(&str, &str)],
            sink: W,
            path: &Path,
        ) -> Result<Self, ReportError> {
            let schema = Arc::new(schema_of(columns, joints, extra));
            let props = WriterProperties::builder()
                .set_compression(Compression::ZSTD(
                    ZstdLevel::try_new(1).expect("zstd level 1 exists"),
                ))
                .set_dictionary_enabled(false)
                .set_encoding(Encoding::BYTE_STREAM_SPLIT)
                .set_max_row_group_row_count(Some(ROW_GROUP))
                .set_data_page_size_limit(PAGE_BYTES)
                .build();
            let writer =
                ArrowWriter::try_new(sink, schema.clone(), Some(props)).map_err(|source| {
                    ReportError::Parquet {
                        path: path.to_path_buf(),
                        source,
                    }
                })?;
            Ok(Self {
                writer,
                schema,
                path: path.to_path_buf(),
                rows: 0,
            })
        }

        /// Appends rows: one vector per column, all of one length.
        pub fn write(&mut self, columns: Vec<Vec<f64>>) -> Result<(), ReportError> {
            let arrays: Vec<ArrayRef> = columns
                .into_iter()
                .map(|v| Arc::new(Float64Array::from(v)) as ArrayRef)
                .collect();
            let batch = RecordBatch::try_new(self.schema.clone(), arrays).map_err(|source| {
                ReportError::Arrow {
                    path: self.path.clone(),
                    source,
                }
            })?;
            self.rows += batch.num_rows();
            self.writer
                .write(&batch)
                .map_err(|source| ReportError::Parquet {
                    path: self.path.clone(),
                    source,
                })
        }

        /// Finishes the file (an empty one still has its schema).
        pub fn close(mut self) -> Result<(), ReportError> {
            let err = |source| ReportError::Parquet {
                path: self.path.clone(),
                source,
            };
            if self.rows == 0 {
                self.writer
                    .write(&RecordBatch::new_empty(self.schema.clone()))
                    .map_err(err)?;
            }
            self.writer.close().map_err(err)?;
            Ok(())
        }
    }
}
