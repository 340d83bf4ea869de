//! [`RunFolder`]: a run's folder, kept whole. Files are written into a
//! staging folder inside it and moved in only when the run succeeded,
//! `summary.json` last and listing them, so a folder holding
//! `summary.json` holds one whole run; a new run first removes the files
//! the earlier run's `summary.json` lists, and never a file this library
//! did not write.

use super::RunSummary;
use std::path::{Path, PathBuf};

/// Where the recording goes when pictures are drawn but the recording is
/// not kept (removed when the run is committed).
pub const TEMP_RECORDING: &str = ".recording.jsonl.tmp";

/// The folder inside a run folder that a run writes into before its files
/// are moved in (on the same file system, so each move is a rename).
pub const STAGE_DIR: &str = ".partial";

/// Files an earlier flockform (before `summary.json` listed its files) may
/// have left in a run folder; removed only where that run's `summary.json`
/// shows the folder is a flockform run folder.
const LEGACY_RUN_FILES: &[&str] = &[
    "trajectory.csv",
    "timeseries.csv",
    "events.json",
    "recording.json",
    "recording.jsonl",
    TEMP_RECORDING,
    "scenario.toml",
    "snapshot.svg",
    "snapshot.png",
    "sheet.svg",
    "sheet.png",
    "run.gif",
    "replay.html",
];

/// Why a run folder could not be made or finished.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The user can fix it (a file where the folder should be, a folder
    /// they cannot write); the message says how.
    #[error("{0}")]
    Bad(String),
    /// A file operation failed.
    #[error("{what}")]
    Io {
        /// What was being done, with the path.
        what: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> FolderError {
    move |source| FolderError::Io { what, source }
}

/// A run folder being written: [`RunFolder::begin`], then sinks write into
/// [`RunFolder::stage`], then [`RunFolder::commit`] (or
/// [`RunFolder::abandon`] on failure).
#[derive(Debug)]
pub struct RunFolder {
    out: PathBuf,
    stage: PathBuf,
}

impl RunFolder {
    /// Begins a run in `out`: creates it, removes the earlier run's files
    /// (the ones its `summary.json` lists, `summary.json` first: the folder
    /// never mixes two runs, and never looks complete while a run is under
    /// way), and makes an empty staging folder to write into. Files this
    /// library did not write are never touched.
    pub fn begin(out: &Path) -> Result<RunFolder, FolderError> {
        create_out_dir(out)?;
        let summary = out.join("summary.json");
        if summary.is_file() {
            let names = earlier_files(out, &summary);
            remove(&summary)?;
            for n in names {
                // Names from the file are plain file names, never paths.
                if !n.contains(['/', '\\']) && n != ".." && n != "." {
                    remove(&out.join(n))?;
                }
            }
        }
        let stage = out.join(STAGE_DIR);
        clear_stage(&stage)?;
        std::fs::create_dir(&stage).map_err(|e| {
            FolderError::Bad(format!(
                "{}: cannot create the staging folder: {e}\n  hint: give --out a folder you can write",
                stage.display()
            ))
        })?;
        Ok(RunFolder {
            out: out.to_path_buf(),
            stage,
        })
    }

    /// The run folder.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// The staging folder the run's files are written into.
    pub fn stage(&self) -> &Path {
        &self.stage
    }

    /// Writes `name` (a plain file name) into the staging folder.
    pub fn write(&self, name: &str, text: &str) -> Result<(), FolderError> {
        let path = self.stage.join(name);
        std::fs::write(&path, text).map_err(io(format!("writing {}", path.display())))
    }

    /// Ends a run that succeeded: moves every staged file into the folder,
    /// then writes `summary` (with [`RunSummary::files`] set to them and
    /// `summary.json`) as `summary.json`, last; removes the staging folder
    /// (and the temporary recording pictures were drawn from). Returns the
    /// summary as written.
    pub fn commit(self, summary: &RunSummary) -> Result<RunSummary, FolderError> {
        let stage = &self.stage;
        let _ = std::fs::remove_file(stage.join(TEMP_RECORDING));
        let mut names: Vec<String> = std::fs::read_dir(stage)
            .map_err(io(format!("reading {}", stage.display())))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n != "summary.json")
            .collect();
        names.sort();
        for n in &names {
            let (from, to) = (stage.join(n), self.out.join(n));
            std::fs::rename(&from, &to).map_err(io(format!(
                "moving {} to {}",
                from.display(),
                to.display()
            )))?;
        }
        names.push("summary.json".into());
        let mut summary = summary.clone();
        summary.files = names;
        let text = summary.to_json().map_err(|e| FolderError::Io {
            what: "writing summary.json".into(),
            source: e.into(),
        })?;
        let staged = stage.join("summary.json");
        std::fs::write(&staged, text).map_err(io(format!("writing {}", staged.display())))?;
        let to = self.out.join("summary.json");
        std::fs::rename(&staged, &to).map_err(io(format!(
            "moving {} to {}",
            staged.display(),
            to.display()
        )))?;
        std::fs::remove_dir(stage).map_err(io(format!("removing {}", stage.display())))?;
        Ok(summary)
    }

    /// Ends a run that failed: removes what it staged (best effort; the
    /// error that ended the run is the one to report).
    pub fn abandon(self) {
        let _ = clear_stage(&self.stage);
    }
}

/// The files an earlier run's `summary.json` lists; for a folder from
/// before the listing, the fixed names and its plots.
fn earlier_files(out: &Path, summary: &Path) -> Vec<String> {
    let listed = std::fs::read_to_string(summary)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            v.get("files").and_then(|f| f.as_array()).map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect::<Vec<_>>()
            })
        });
    listed.unwrap_or_else(|| {
        let mut names: Vec<String> = LEGACY_RUN_FILES.iter().map(|s| s.to_string()).collect();
        if let Ok(dir) = std::fs::read_dir(out) {
            names.extend(dir.filter_map(|e| {
                let n = e.ok()?.file_name().into_string().ok()?;
                (n.starts_with("plot_") && (n.ends_with(".png") || n.ends_with(".svg")))
                    .then_some(n)
            }));
        }
        names
    })
}

fn remove(path: &Path) -> Result<(), FolderError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(FolderError::Io {
            what: format!("removing the earlier run's {}", path.display()),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Removes a staging folder a failed or killed run left (its files, then
/// the folder: it only ever holds this library's files).
fn clear_stage(stage: &Path) -> Result<(), FolderError> {
    if !stage.exists() {
        return Ok(());
    }
    let entries = std::fs::read_dir(stage).map_err(io(format!("reading {}", stage.display())))?;
    for entry in entries {
        let path = entry
            .map_err(io(format!("reading {}", stage.display())))?
            .path();
        std::fs::remove_file(&path).map_err(io(format!("removing {}", path.display())))?;
    }
    std::fs::remove_dir(stage).map_err(io(format!("removing {}", stage.display())))
}

/// Creates the output folder `out`. What the user can fix (a file where a
/// folder should be, a folder they cannot write) is [`FolderError::Bad`].
pub fn create_out_dir(out: &Path) -> Result<(), FolderError> {
    if out.exists() && !out.is_dir() {
        return Err(FolderError::Bad(format!(
            "{}: --out names a file, not a folder\n  hint: give a folder (it is created if missing)",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        FolderError::Bad(format!(
            "{}: cannot create the output folder: {e}\n  hint: give --out a folder you can write, whose parents are folders, not files",
            out.display()
        ))
    })
}
