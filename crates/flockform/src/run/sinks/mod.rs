//! The run folder's files as [`RunSink`](super::RunSink)s, one file each:
//! `trajectory.csv`, `timeseries.csv`, `events.json`, `recording.jsonl`,
//! `run.mcap` (feature `mcap`), and the pictures drawn from the recording
//! at the end. The
//! [`outputs`](super::outputs) registry makes them by name.

pub mod events;
#[cfg(feature = "mcap")]
pub mod mcap;
#[cfg(feature = "render")]
pub mod pictures;
pub mod recording;
pub mod series;
pub mod trajectory;

use super::SinkError;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Creates `dir/name` for buffered writing.
pub(crate) fn create(dir: &Path, name: &str) -> Result<(PathBuf, BufWriter<File>), SinkError> {
    let path = dir.join(name);
    let f = File::create(&path).map_err(SinkError::io("creating", &path))?;
    Ok((path, BufWriter::with_capacity(1 << 16, f)))
}
