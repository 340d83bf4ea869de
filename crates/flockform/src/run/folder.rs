//! [`RunFolder`]: a run's folder, kept whole. Files are written into a
//! staging folder inside it and moved in only when the run succeeded,
//! `summary.json` last and listing them, so a folder holding
//! `summary.json` holds one whole run. An earlier run in the folder stays
//! untouched until the new one is moved in (a new run that fails, is
//! killed or fills the disk leaves it as it was); then the files its
//! `summary.json` lists are replaced or removed, and never a file this
//! library did not write. The folder is locked ([`FolderLock`]) while a
//! run writes it.

use super::RunSummary;
use super::lock::FolderLock;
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
    // Held until the run is committed or abandoned.
    _lock: FolderLock,
}

impl RunFolder {
    /// Begins a run in `out`: creates it, locks it (another command writing
    /// it is bad input naming the holder), and makes an empty staging
    /// folder to write into. An earlier run's files stay until
    /// [`RunFolder::commit`]. A folder holding a comparison
    /// (`journal.jsonl`, `table.md`) or a `summary.json` that is not a
    /// run's is refused, never overwritten.
    pub fn begin(out: &Path) -> Result<RunFolder, FolderError> {
        RunFolder::begin_guarded(out, &[])
    }

    /// [`RunFolder::begin`], also refusing when one of `inputs` (the files
    /// the run reads, such as its scenario file) is a file the run would
    /// replace in `out` (its `scenario.toml`, or a file the earlier run's
    /// `summary.json` lists).
    pub fn begin_guarded(out: &Path, inputs: &[&Path]) -> Result<RunFolder, FolderError> {
        create_out_dir(out)?;
        let lock = FolderLock::acquire(out)?;
        refuse_foreign(out)?;
        refuse_inputs(out, inputs)?;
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
            _lock: lock,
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

    /// Ends a run that succeeded: removes the earlier run's `summary.json`
    /// (from here until the new one is written the folder is visibly not a
    /// finished run) and the files it lists that this run did not write,
    /// moves every staged file into the folder (each a rename, replacing
    /// the earlier run's file of that name), then writes `summary` (with
    /// [`RunSummary::files`] set to them and `summary.json`) as
    /// `summary.json`, last; removes the staging folder (and the temporary
    /// recording pictures were drawn from). Returns the summary as written.
    pub fn commit(self, summary: &RunSummary) -> Result<RunSummary, FolderError> {
        let stage = &self.stage;
        let _ = std::fs::remove_file(stage.join(TEMP_RECORDING));
        let mut names: Vec<String> = std::fs::read_dir(stage)
            .map_err(io(format!("reading {}", stage.display())))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n != "summary.json")
            .collect();
        names.sort();
        let earlier = self.out.join("summary.json");
        if earlier.is_file() {
            let old = earlier_files(&self.out, &earlier);
            remove(&earlier)?;
            for n in old {
                if plain_name(&n) && !names.contains(&n) {
                    remove(&self.out.join(n))?;
                }
            }
        }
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

/// Whether `n`, a name read from an earlier `summary.json`, is a plain
/// file name (never a path, `.`, `..` or empty).
fn plain_name(n: &str) -> bool {
    !n.is_empty() && !n.contains(['/', '\\', '\0']) && n != ".." && n != "."
}

/// Refuses a folder written by another command: a comparison's
/// (`journal.jsonl`, `table.md`), or one whose `summary.json` is not a
/// run's.
fn refuse_foreign(out: &Path) -> Result<(), FolderError> {
    for marker in ["journal.jsonl", "table.md"] {
        if out.join(marker).exists() {
            return Err(FolderError::Bad(format!(
                "{}: the folder holds a comparison ({marker}); a run would overwrite its summary.json\n  hint: give --out another folder",
                out.display()
            )));
        }
    }
    let summary = out.join("summary.json");
    if std::fs::symlink_metadata(&summary).is_ok() && !is_run_summary(&summary) {
        return Err(FolderError::Bad(format!(
            "{}: not the summary.json of a flockform run; a run would overwrite it\n  hint: give --out another folder, or move that file away",
            summary.display()
        )));
    }
    Ok(())
}

/// Whether `path` is a file holding a run's `summary.json` (a JSON object
/// with the run's `state_hash` and `scenario`).
pub(crate) fn is_run_summary(path: &Path) -> bool {
    path.is_file()
        && std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v.get("state_hash").is_some() && v.get("scenario").is_some())
}

/// Refuses inputs the run would overwrite in `out`.
fn refuse_inputs(out: &Path, inputs: &[&Path]) -> Result<(), FolderError> {
    let Ok(dir) = out.canonicalize() else {
        return Ok(());
    };
    let summary = out.join("summary.json");
    let mut written: Vec<String> = LEGACY_RUN_FILES.iter().map(|s| s.to_string()).collect();
    written.push("summary.json".into());
    if summary.is_file() {
        written.extend(earlier_files(out, &summary));
    }
    for input in inputs {
        let Ok(path) = input.canonicalize() else {
            continue;
        };
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let replaced = written.iter().any(|w| w == name) || name.starts_with("plot_");
        if path.parent() == Some(dir.as_path()) && replaced {
            return Err(FolderError::Bad(format!(
                "{}: --out {} would overwrite this input file (the run writes its own {name} there)\n  hint: give --out another folder, or copy the input out of that folder first",
                input.display(),
                out.display()
            )));
        }
    }
    Ok(())
}

fn remove(path: &Path) -> Result<(), FolderError> {
    // Only files and links: a folder of that name is the user's.
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return Ok(());
    }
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
pub(crate) fn clear_stage(stage: &Path) -> Result<(), FolderError> {
    let Ok(meta) = std::fs::symlink_metadata(stage) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(FolderError::Bad(format!(
            "{}: not a staging folder of flockform's (a file or link of that name)\n  hint: move it away; flockform keeps that name for its unfinished files",
            stage.display()
        )));
    }
    // Not a link (checked above), so this removes only what is inside.
    std::fs::remove_dir_all(stage).map_err(io(format!("removing {}", stage.display())))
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
