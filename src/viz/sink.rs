//! [`RerunSink`]: the simulation thread's side of a recording.

use rerun::RecordingStream;

use super::scenery::Scenery;
use super::stream::{Msg, Streamer};
use crate::error::{Error, Result};
use crate::telemetry::{Columns, Recording, Sink};

/// Streams a run to Rerun and keeps its rows (for the CSV files). The chunks are built and
/// sent on a worker thread, so that on a machine with a second core the simulation does not
/// wait for them; the rows reach the worker in blocks of simulated time.
pub struct RerunSink {
    /// The rows, as a plain [`Recording`] keeps them.
    pub recording: Recording,
    tx: Option<std::sync::mpsc::Sender<Msg>>,
    worker: Option<std::thread::JoinHandle<(RecordingStream, Result<()>)>>,
    flushed: usize,
    sensors_flushed: usize,
    chunk_rows: usize,
}

impl RerunSink {
    /// Simulated time per block of rows sent to a file (s): Rerun's cost per chunk is high
    /// (≈0.1 ms), so blocks are long when nobody watches live.
    pub const CHUNK_S: f64 = 4.0;
    /// The same for a live viewer (`--spawn`, `--connect`): its latency.
    pub const LIVE_CHUNK_S: f64 = 0.25;

    /// A sink whose rows go out every [`Self::CHUNK_S`], or every [`Self::LIVE_CHUNK_S`] if
    /// `live`.
    pub fn new(rec: RecordingStream, scenery: Scenery, control_hz: f64, live: bool) -> RerunSink {
        let chunk_s = if live {
            Self::LIVE_CHUNK_S
        } else {
            Self::CHUNK_S
        };
        let (tx, rx) = std::sync::mpsc::channel::<Msg>();
        let mut streamer = Streamer {
            rec,
            scenery,
            columns: Columns::default(),
            groups: Vec::new(),
            sensor_groups: Vec::new(),
            traced_pieces: 0,
            last_tip: None,
            t_col: 0,
        };
        let worker = std::thread::Builder::new()
            .name("boomlab-rerun".into())
            .spawn(move || {
                let mut result = Ok(());
                for msg in rx {
                    // After a failure, drain the channel without sending more.
                    if result.is_ok() {
                        result = streamer.handle(msg);
                    }
                }
                (streamer.rec, result)
            })
            .expect("spawn the recording thread");
        RerunSink {
            recording: Recording::default(),
            tx: Some(tx),
            worker: Some(worker),
            flushed: 0,
            sensors_flushed: 0,
            chunk_rows: ((chunk_s * control_hz).round() as usize).max(1),
        }
    }

    fn send(&self, msg: Msg) {
        if let Some(tx) = &self.tx {
            // A closed channel means the worker has stopped; `finish` reports why.
            let _ = tx.send(msg);
        }
    }

    /// Hands the rows not sent yet to the worker.
    pub fn flush(&mut self) {
        // (The rows may have been taken out of `recording` after a flush: nothing is left.)
        let rows = self
            .recording
            .rows
            .get(self.flushed..)
            .unwrap_or(&[])
            .to_vec();
        self.flushed = self.recording.rows.len();
        let sensor_rows = match &self.recording.sensors {
            Some(s) => {
                let r = s.rows.get(self.sensors_flushed..).unwrap_or(&[]).to_vec();
                self.sensors_flushed = s.rows.len();
                r
            }
            None => Vec::new(),
        };
        if !rows.is_empty() || !sensor_rows.is_empty() {
            self.send(Msg::Rows(rows, sensor_rows));
        }
    }

    /// Logs a message on the `events` entity at simulated time `t_s` (the error that stopped a
    /// run, so that the recording says why it ends).
    pub fn note_error(&mut self, t_s: f64, msg: &str) {
        self.flush();
        self.send(Msg::Error(t_s, msg.to_string()));
    }

    /// Sends what is left and waits until the sinks have it (the file is then complete).
    pub fn finish(&mut self) -> Result<()> {
        self.flush();
        self.tx = None;
        let Some(worker) = self.worker.take() else {
            return Ok(());
        };
        let (rec, result) = worker
            .join()
            .map_err(|_| Error::Recording("the recording thread panicked".into()))?;
        rec.flush_blocking()
            .map_err(|e| Error::Recording(e.to_string()))?;
        result
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

impl Sink for RerunSink {
    fn begin(&mut self, columns: &Columns) -> Result<()> {
        self.recording.begin(columns)?;
        self.send(Msg::Begin(columns.clone()));
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        self.recording.row(values)?;
        if self.recording.rows.len() - self.flushed >= self.chunk_rows {
            self.flush();
        }
        Ok(())
    }
    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        self.recording.begin_sensors(columns)?;
        self.send(Msg::BeginSensors);
        Ok(())
    }
    fn sensor_row(&mut self, values: &[f64]) -> Result<()> {
        self.recording.sensor_row(values)
    }
}
