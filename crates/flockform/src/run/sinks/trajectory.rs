//! `trajectory.csv`: every agent at every step
//! ([`TrajectoryWriter`]).

use crate::output::trajectory::TrajectoryWriter;
use crate::run::{RunSink, RunSummary, SinkError};
use crate::sim::Simulation;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Writes `trajectory.csv` into a folder.
pub struct TrajectorySink {
    dir: PathBuf,
    path: PathBuf,
    out: Option<TrajectoryWriter<BufWriter<File>>>,
}

impl TrajectorySink {
    /// The file name.
    pub const FILE: &'static str = "trajectory.csv";

    /// A sink writing `dir/trajectory.csv` (created when the run begins).
    pub fn new(dir: &Path) -> Self {
        TrajectorySink {
            dir: dir.to_path_buf(),
            path: dir.join(Self::FILE),
            out: None,
        }
    }
}

impl RunSink for TrajectorySink {
    fn name(&self) -> &str {
        "trajectory"
    }
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let (path, w) = super::create(&self.dir, Self::FILE)?;
        self.out = Some(TrajectoryWriter::new(w, sim).map_err(SinkError::io("writing", &path))?);
        Ok(())
    }
    fn step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        match self.out.as_mut() {
            Some(t) => t
                .write_step(sim)
                .map_err(SinkError::io("writing", &self.path)),
            None => Ok(()),
        }
    }
    fn finish(
        &mut self,
        _: &Simulation,
        _: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        if let Some(t) = self.out.take() {
            t.finish().map_err(SinkError::io("writing", &self.path))?;
        }
        Ok(vec![(None, self.path.clone())])
    }
}
