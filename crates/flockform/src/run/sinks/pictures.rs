//! The pictures (sheet, snapshot, plots, GIF, replay page), drawn at the
//! end of the run in one pass over the recording
//! ([`draw_folder`](crate::run::draw::draw_folder)). Comes after the
//! recording sink, whose file it reads, and needs `scenario.toml` in the
//! folder ([`RunFolder`](crate::run::RunFolder) writes it before the run).

use crate::render::Pictures;
use crate::run::draw::{DrawOptions, draw_folder, labelled};
use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::Simulation;
use std::path::{Path, PathBuf};

/// Draws the pictures into a folder at the end of the run.
pub struct PicturesSink {
    dir: PathBuf,
    recording: PathBuf,
    opts: DrawOptions,
    pictures: Pictures,
}

impl PicturesSink {
    /// A sink drawing `pictures` as `opts` says into `dir` from the
    /// recording at `recording`.
    pub fn new(dir: &Path, recording: &Path, opts: DrawOptions, pictures: Pictures) -> Self {
        PicturesSink {
            dir: dir.to_path_buf(),
            recording: recording.to_path_buf(),
            opts,
            pictures,
        }
    }
}

impl RunSink for PicturesSink {
    fn name(&self) -> &str {
        "pictures"
    }
    fn finish(
        &mut self,
        _: &Simulation,
        _: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        let files = draw_folder(&self.dir, &self.opts, self.pictures, Some(&self.recording))?;
        Ok(labelled(&files))
    }
}
