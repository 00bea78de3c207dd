//! A window of a recording as a table for pandas (`hil inspect --csv`, `--parquet`): one row a
//! sample, with the command that answered it (its columns empty where none did). One list of
//! columns ([`columns`]) makes both files, so that they cannot disagree.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use bridge::sample::{Channels, Command, SensorSample};
use parquet::basic::Compression;
use parquet::data_type::{DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;

use crate::recording::Recording;

/// One cell of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cell {
    /// An integer (the numbers, the nanosecond stamps, the flags).
    Int(u64),
    /// A float.
    Float(f64),
    /// No value: the sample has no recorded answer.
    Empty,
}

/// A row's cell of a column, from its sample and the recorded answer to it.
type CellOf = Box<dyn Fn(&SensorSample, Option<&Command>) -> Cell>;

/// A column: its name, whether it is a float (else an integer), whether it may be empty (the
/// command's columns), and its cell of a row.
struct Column {
    name: String,
    float: bool,
    optional: bool,
    cell: CellOf,
}

fn sample(name: &str, float: bool, f: impl Fn(&SensorSample) -> Cell + 'static) -> Column {
    Column { name: name.into(), float, optional: false, cell: Box::new(move |s, _| f(s)) }
}

fn answer(name: &str, float: bool, f: impl Fn(&Command) -> Cell + 'static) -> Column {
    Column { name: name.into(), float, optional: true, cell: Box::new(move |_, c| c.map_or(Cell::Empty, &f)) }
}

/// The table's columns, in order.
fn columns() -> Vec<Column> {
    let mut c = vec![
        sample("seq", false, |s| Cell::Int(s.seq)),
        sample("tick_time_ns", false, |s| Cell::Int(s.tick_time_ns)),
        sample("send_time_ns", false, |s| Cell::Int(s.send_time_ns)),
        sample("sim_time_s", true, |s| Cell::Float(s.sim_time_s)),
    ];
    for (i, name) in Channels::NAMES.iter().enumerate() {
        c.push(sample(name, true, move |s| Cell::Float(s.channels.as_array()[i])));
    }
    c.extend([
        sample("applied_torque_nm", true, |s| Cell::Float(s.applied_torque_nm)),
        sample("flags", false, |s| Cell::Int(u64::from(s.flags))),
        sample("round_trip_ns", false, |s| Cell::Int(u64::from(s.round_trip_ns))),
        answer("command_seq", false, |c| Cell::Int(c.seq)),
        answer("torque_demand_nm", true, |c| Cell::Float(c.torque_demand_nm)),
        answer("command_flags", false, |c| Cell::Int(u64::from(c.flags))),
        answer("receive_time_ns", false, |c| Cell::Int(c.receive_time_ns)),
    ]);
    c
}

/// The window's rows: the samples between `from_s` and `to_s` of simulated time, each with the
/// recorded answer to it.
fn rows(r: &Recording, (from_s, to_s): (Option<f64>, Option<f64>)) -> Vec<(&SensorSample, Option<&Command>)> {
    let answers: BTreeMap<u64, &Command> = r.commands.iter().map(|(_, c)| (c.answers_seq, c)).collect();
    r.samples
        .iter()
        .filter(|s| from_s.is_none_or(|f| s.sim_time_s >= f) && to_s.is_none_or(|t| s.sim_time_s <= t))
        .map(|s| (s, answers.get(&s.seq).copied()))
        .collect()
}

/// Writes the window as CSV (a header line, then a line a row; an empty cell for no value);
/// returns the rows written.
pub fn write_csv(path: &Path, r: &Recording, window: (Option<f64>, Option<f64>)) -> Result<usize> {
    let columns = columns();
    let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    let mut text = names.join(",");
    text.push('\n');
    let rows = rows(r, window);
    for &(s, c) in &rows {
        for (i, col) in columns.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            let _ = match (col.cell)(s, c) {
                Cell::Int(v) => write!(text, "{sep}{v}"),
                Cell::Float(v) => write!(text, "{sep}{v}"),
                Cell::Empty => write!(text, "{sep}"),
            };
        }
        text.push('\n');
    }
    bridge_runtime::files::write_atomic(path, text.as_bytes())?;
    Ok(rows.len())
}

/// The Parquet schema of the columns: unsigned 64-bit integers and doubles, the answer's
/// columns optional.
fn parquet_schema(columns: &[Column]) -> String {
    let mut schema = String::from("message resonant_eha_samples {\n");
    for c in columns {
        let repetition = if c.optional { "optional" } else { "required" };
        let (kind, annotation) = if c.float { ("DOUBLE", "") } else { ("INT64", " (INTEGER(64, false))") };
        let _ = writeln!(schema, "  {repetition} {kind} {}{annotation};", c.name);
    }
    schema.push('}');
    schema
}

/// Writes the window as Parquet (one row group, zstd pages), to a temporary file renamed into
/// place; returns the rows written.
pub fn write_parquet(path: &Path, r: &Recording, window: (Option<f64>, Option<f64>)) -> Result<usize> {
    let columns = columns();
    let schema = Arc::new(parquet::schema::parser::parse_message_type(&parquet_schema(&columns))?);
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(parquet::basic::ZstdLevel::default()))
        .set_created_by(concat!("hil ", env!("CARGO_PKG_VERSION")).into())
        .build();
    let rows = rows(r, window);
    let tmp = path.with_extension("parquet.partial");
    let file = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut writer = SerializedFileWriter::new(file, schema, Arc::new(props))?;
    let mut group = writer.next_row_group()?;
    for col in &columns {
        let Some(mut w) = group.next_column()? else { anyhow::bail!("the Parquet schema lost column {}", col.name) };
        let cells: Vec<Cell> = rows.iter().map(|&(s, c)| (col.cell)(s, c)).collect();
        let levels: Vec<i16> = cells.iter().map(|c| i16::from(*c != Cell::Empty)).collect();
        let def = col.optional.then_some(levels.as_slice());
        if col.float {
            let v: Vec<f64> =
                cells.iter().filter_map(|c| if let Cell::Float(x) = c { Some(*x) } else { None }).collect();
            w.typed::<DoubleType>().write_batch(&v, def, None)?;
        } else {
            // Parquet's INT64 holds the bits; the annotation says they are unsigned.
            let v: Vec<i64> =
                cells.iter().filter_map(|c| if let Cell::Int(x) = c { Some(*x as i64) } else { None }).collect();
            w.typed::<Int64Type>().write_batch(&v, def, None)?;
        }
        w.close()?;
    }
    group.close()?;
    writer.close()?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(rows.len())
}
