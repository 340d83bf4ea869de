//! `recording.jsonl`: the recorded frames and every planned route
//! ([`RecordingWriter`]), what pictures and replays are drawn from.

use crate::output::recording::RecordingWriter;
use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::Simulation;
use crate::sim::record::Frame;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Writes a recording into a folder.
pub struct RecordingSink {
    dir: PathBuf,
    name: String,
    path: PathBuf,
    every: u64,
    out: Option<RecordingWriter<BufWriter<File>>>,
}

impl RecordingSink {
    /// The file name of a kept recording.
    pub const FILE: &'static str = "recording.jsonl";

    /// A sink writing `dir/name` (`recording.jsonl`, or a temporary name
    /// when only the pictures want it), with frames every `every` steps.
    pub fn new(dir: &Path, name: &str, every: u64) -> Self {
        RecordingSink {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            path: dir.join(name),
            every: every.max(1),
            out: None,
        }
    }

    /// The recording's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl RunSink for RecordingSink {
    fn name(&self) -> &str {
        "recording"
    }
    fn wants_frames(&self) -> bool {
        true
    }
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let (path, w) = super::create(&self.dir, &self.name)?;
        let header = sim.new_recording(self.every);
        self.out = Some(RecordingWriter::new(w, &header).map_err(SinkError::io("writing", &path))?);
        Ok(())
    }
    fn frame(&mut self, sim: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        let Some(r) = self.out.as_mut() else {
            return Ok(());
        };
        // Routes planned since the last frame come first.
        r.new_routes(sim)
            .and_then(|()| r.frame(frame))
            .map_err(SinkError::io("writing", &self.path))
    }
    fn finish(
        &mut self,
        sim: &Simulation,
        _: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        if let Some(mut r) = self.out.take() {
            r.new_routes(sim)
                .and_then(|()| r.finish().map(drop))
                .map_err(SinkError::io("writing", &self.path))?;
        }
        Ok(vec![(None, self.path.clone())])
    }
}
