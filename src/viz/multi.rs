//! Several runs in one `.rrd` file: each run a recording of its own, all of one application
//! (so one blueprint lays out each, and the viewer lists them side by side).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use rerun::sink::{FileSink, LogSink, SinkFlushError};
use rerun::RecordingStreamBuilder;

use super::extra::ExtraPlots;
use super::scenery::Scenery;
use super::sink::RerunSink;
use crate::error::{Error, Result};

/// One file sink shared by every recording stream of a [`MultiRecording`].
struct SharedFile(Arc<FileSink>);

impl LogSink for SharedFile {
    fn send(&self, msg: rerun::log::LogMsg) {
        LogSink::send(&*self.0, msg);
    }
    fn flush_blocking(&self, timeout: Duration) -> std::result::Result<(), SinkFlushError> {
        LogSink::flush_blocking(&*self.0, timeout)
    }
}

/// An `.rrd` file that several runs are recorded into, one recording each.
pub struct MultiRecording {
    file: Arc<FileSink>,
    path: PathBuf,
    app: &'static str,
}

impl MultiRecording {
    /// Creates `path` (its folder must exist) for recordings of the application `app`.
    pub fn create(path: &Path, app: &'static str) -> Result<MultiRecording> {
        std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let file = FileSink::new(path)
            .map_err(|e| Error::Recording(format!("{}: {e}", path.display())))?;
        Ok(MultiRecording {
            file: Arc::new(file),
            path: path.to_path_buf(),
            app,
        })
    }

    /// A sink for one more run: a recording named `name`, with `extra`'s series beside the
    /// run's. Finish it before the next.
    pub fn sink(
        &self,
        name: &str,
        scenery: Scenery,
        control_hz: f64,
        extra: Option<Arc<ExtraPlots>>,
    ) -> Result<RerunSink> {
        let rec = RecordingStreamBuilder::new(self.app)
            .recording_name(name)
            .set_sinks(vec![
                Box::new(SharedFile(self.file.clone())) as Box<dyn LogSink>
            ])
            .map_err(|e| Error::Recording(format!("{}: {e}", self.path.display())))?;
        Ok(RerunSink::with_extra(
            rec, scenery, control_hz, false, extra,
        ))
    }

    /// Writes out what is left (the footer: the file is complete when this returns).
    pub fn finish(self) -> Result<()> {
        let MultiRecording { file, path, .. } = self;
        LogSink::flush_blocking(&*file, Duration::from_secs(600))
            .map_err(|e| Error::Recording(format!("{}: {e}", path.display())))?;
        // The last reference (the runs' streams have let theirs go when they finished, perhaps
        // on their own threads a moment later): dropping it writes the footer.
        let mut file = file;
        for _ in 0..1000 {
            match Arc::try_unwrap(file) {
                Ok(f) => {
                    drop(f);
                    return Ok(());
                }
                Err(f) => {
                    file = f;
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
        }
        Err(Error::Recording(format!(
            "{}: a run's recording stream did not close",
            path.display()
        )))
    }
}
