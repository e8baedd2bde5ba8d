//! Streamed outputs: `telemetry.csv` and `sensors.csv` written row by row as the run goes, and
//! the summary's statistics accumulated beside them, so that a run of any length holds a
//! bounded amount in memory.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::stats::{RunStats, StatsPlan};
use super::{Columns, Sink};
use crate::error::{Error, Result};

/// Wall time between flushes of a streamed file: a reader (a `tail -f`, a plot) or a kill
/// sees at most this much of the run missing.
pub const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// Rows appended to a CSV file: a header, then one line per row, numbers in Rust's shortest
/// round-trip form (so the same run gives the same bytes), flushed every [`FLUSH_EVERY`].
pub struct CsvWriter {
    path: PathBuf,
    w: std::io::BufWriter<std::fs::File>,
    line: String,
    flushed: Instant,
}

impl CsvWriter {
    /// Creates (or truncates) `path` and writes the header.
    pub fn create(path: &Path, columns: &[String]) -> Result<CsvWriter> {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = CsvWriter {
            path: path.to_path_buf(),
            w: std::io::BufWriter::with_capacity(1 << 20, file),
            line: String::with_capacity(16 * columns.len()),
            flushed: Instant::now(),
        };
        w.line.push_str(&columns.join(","));
        w.line.push('\n');
        w.write_line()?;
        Ok(w)
    }

    fn write_line(&mut self) -> Result<()> {
        let io = |p: &Path, e| Error::io(p, e);
        self.w
            .write_all(self.line.as_bytes())
            .map_err(|e| io(&self.path, e))?;
        if self.flushed.elapsed() >= FLUSH_EVERY {
            self.w.flush().map_err(|e| io(&self.path, e))?;
            self.flushed = Instant::now();
        }
        Ok(())
    }

    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        use std::fmt::Write as _;
        self.line.clear();
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "{v}");
        }
        self.line.push('\n');
        self.write_line()
    }

    /// Flushes what is buffered and closes the file, reporting a failure to write it.
    pub fn finish(mut self) -> Result<()> {
        self.w.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// `telemetry.csv` (and `sensors.csv` when the run has sensors) in a folder, written as the rows
/// come. After a write fails the file takes no more rows (the error stops the run); the others
/// go on to the end and are closed by [`CsvSink::finish`].
pub struct CsvSink {
    dir: PathBuf,
    telemetry: Option<CsvWriter>,
    sensors: Option<CsvWriter>,
    has_sensors: bool,
}

impl CsvSink {
    pub fn new(dir: &Path) -> CsvSink {
        CsvSink {
            dir: dir.to_path_buf(),
            telemetry: None,
            sensors: None,
            has_sensors: false,
        }
    }

    /// Whether the run had a sensor table.
    pub fn has_sensors(&self) -> bool {
        self.has_sensors
    }

    /// Closes both files; the messages of those that could not be written to the end.
    pub fn finish(&mut self) -> Vec<String> {
        [self.telemetry.take(), self.sensors.take()]
            .into_iter()
            .flatten()
            .filter_map(|w| w.finish().err().map(|e| e.to_string()))
            .collect()
    }
}

/// A write to a file that fails closes it: the error goes to the run, which stops.
fn write_or_close(w: &mut Option<CsvWriter>, values: &[f64]) -> Result<()> {
    if let Some(f) = w {
        if let Err(e) = f.row(values) {
            *w = None;
            return Err(e);
        }
    }
    Ok(())
}

impl Sink for CsvSink {
    fn begin(&mut self, columns: &Columns) -> Result<()> {
        self.telemetry = Some(CsvWriter::create(
            &self.dir.join("telemetry.csv"),
            &columns.names,
        )?);
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        write_or_close(&mut self.telemetry, values)
    }
    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        self.has_sensors = true;
        self.sensors = Some(CsvWriter::create(&self.dir.join("sensors.csv"), columns)?);
        Ok(())
    }
    fn sensor_row(&mut self, values: &[f64]) -> Result<()> {
        write_or_close(&mut self.sensors, values)
    }
}

/// The summary's statistics of a run, accumulated as its rows come.
pub struct StatsSink {
    plan: Option<StatsPlan>,
    stats: Option<RunStats>,
}

impl StatsSink {
    pub fn new(plan: StatsPlan) -> StatsSink {
        StatsSink {
            plan: Some(plan),
            stats: None,
        }
    }

    /// The statistics of the rows received (none if the run never began).
    pub fn into_stats(self) -> RunStats {
        match (self.stats, self.plan) {
            (Some(s), _) => s,
            (None, plan) => RunStats::new(plan.unwrap_or_default(), &Columns::default()),
        }
    }
}

impl Sink for StatsSink {
    fn begin(&mut self, columns: &Columns) -> Result<()> {
        if let Some(plan) = self.plan.take() {
            self.stats = Some(RunStats::new(plan, columns));
        }
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        if let Some(s) = &mut self.stats {
            s.push(values);
        }
        Ok(())
    }
}

/// Several sinks fed the same run, in order; the first error stops the feeding.
pub struct Tee<'a>(pub Vec<&'a mut dyn Sink>);

impl Sink for Tee<'_> {
    fn begin(&mut self, columns: &Columns) -> Result<()> {
        self.0.iter_mut().try_for_each(|s| s.begin(columns))
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        self.0.iter_mut().try_for_each(|s| s.row(values))
    }
    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        self.0.iter_mut().try_for_each(|s| s.begin_sensors(columns))
    }
    fn sensor_row(&mut self, values: &[f64]) -> Result<()> {
        self.0.iter_mut().try_for_each(|s| s.sensor_row(values))
    }
    fn wants_rows(&self) -> bool {
        self.0.iter().any(|s| s.wants_rows())
    }
}
