//! `events.json`: every event of the run (overlap onsets, arrivals), as a
//! pretty JSON array, written at the end (times at 1 µs,
//! [`output::numbers`](crate::output::numbers)).

use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::{Event, Simulation};
use std::path::{Path, PathBuf};

/// Writes `events.json` into a folder.
pub struct EventsSink {
    path: PathBuf,
    events: Vec<Event>,
}

impl EventsSink {
    /// The file name.
    pub const FILE: &'static str = "events.json";

    /// A sink writing `dir/events.json` at the end.
    pub fn new(dir: &Path) -> Self {
        EventsSink {
            path: dir.join(Self::FILE),
            events: Vec::new(),
        }
    }
}

impl RunSink for EventsSink {
    fn name(&self) -> &str {
        "events"
    }
    fn event(&mut self, event: &Event) -> Result<(), SinkError> {
        self.events.push(*event);
        Ok(())
    }
    fn finish(
        &mut self,
        _: &Simulation,
        _: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        let text = crate::output::numbers::to_json_pretty(&self.events)
            .map_err(|e| SinkError::io("writing", &self.path)(e.into()))?;
        std::fs::write(&self.path, text).map_err(SinkError::io("writing", &self.path))?;
        Ok(vec![(None, self.path.clone())])
    }
}
