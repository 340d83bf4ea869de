//! A comparison's journal: one JSON line per finished run, appended as each
//! run finishes, so a comparison killed at any moment resumes where it
//! stopped and recomputes nothing it finished.
//!
//! The first line names the comparison (`key`: a hash of everything its
//! results depend on); each further line is a [`RunRecord`]. A line cut
//! short by a kill is dropped (and cut from the file) when the journal is
//! opened again. Floats are written in the shortest form that reads back to
//! the same bits, so records read from a journal equal the records run.

use super::RunRecord;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The journal's first line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Header {
    /// Format version.
    flockform_journal: u32,
    /// What the comparison's results depend on, hashed.
    key: String,
}

const FORMAT: u32 = 1;

/// Why a journal cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The journal file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The journal belongs to another comparison (other scenario, methods,
    /// seeds or settings).
    #[error("{path} belongs to another comparison (key {found}, this one is {wanted})")]
    OtherComparison {
        /// The journal file.
        path: PathBuf,
        /// Its key.
        found: String,
        /// This comparison's key.
        wanted: String,
    },
    /// The file is not a journal.
    #[error("{path}:{line}: not a flockform journal line")]
    Corrupt {
        /// The journal file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
    },
}

/// The rows of a journal's bytes for `key` and the length of its whole
/// lines (a last line without its newline is not counted).
fn parse_rows<R: serde::de::DeserializeOwned>(
    bytes: &[u8],
    path: &Path,
    key: &str,
) -> Result<(Vec<R>, usize), JournalError> {
    let mut records = Vec::new();
    let mut keep = 0usize;
    let mut line_no = 0;
    let mut start = 0;
    while let Some(n) = bytes[start..].iter().position(|&b| b == b'\n') {
        let line = &bytes[start..start + n];
        line_no += 1;
        let corrupt = || JournalError::Corrupt {
            path: path.to_path_buf(),
            line: line_no,
        };
        if line_no == 1 {
            let h: Header = serde_json::from_slice(line).map_err(|_| corrupt())?;
            if h.key != key || h.flockform_journal != FORMAT {
                return Err(JournalError::OtherComparison {
                    path: path.to_path_buf(),
                    found: h.key,
                    wanted: key.to_string(),
                });
            }
        } else {
            records.push(serde_json::from_slice(line).map_err(|_| corrupt())?);
        }
        start += n + 1;
        keep = start;
    }
    Ok((records, keep))
}

/// The rows of the journal at `path` for `key`, read only (a last line
/// cut short is left out, and left in the file).
pub fn read_rows<R: serde::de::DeserializeOwned>(
    path: &Path,
    key: &str,
) -> Result<Vec<R>, JournalError> {
    let bytes = std::fs::read(path).map_err(|source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(parse_rows(&bytes, path, key)?.0)
}

/// An open journal, appending records (shareable between worker threads).
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

impl Journal {
    /// Opens the journal at `path` for the comparison `key`, creating it if
    /// missing, and returns the records it already holds, in file order.
    /// A last line without its newline (a kill mid-write) is dropped and
    /// cut from the file; any other unreadable line is an error, as is a
    /// journal of another comparison.
    pub fn open(path: &Path, key: &str) -> Result<(Journal, Vec<RunRecord>), JournalError> {
        Self::open_rows(path, key)
    }

    /// [`Journal::open`] for journals of other rows (a sweep's).
    pub fn open_rows<R: serde::de::DeserializeOwned>(
        path: &Path,
        key: &str,
    ) -> Result<(Journal, Vec<R>), JournalError> {
        let io_err = |source| JournalError::Io {
            path: path.to_path_buf(),
            source,
        };
        let (records, keep) = match std::fs::read(path) {
            Ok(bytes) => parse_rows(&bytes, path, key)?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => (Vec::new(), 0),
            Err(e) => return Err(io_err(e)),
        };
        let header = Header {
            flockform_journal: FORMAT,
            key: key.to_string(),
        };
        let mut file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)
            .map_err(io_err)?;
        file.set_len(keep as u64).map_err(io_err)?;
        if keep == 0 {
            let mut line = serde_json::to_vec(&header).map_err(|e| io_err(e.into()))?;
            line.push(b'\n');
            file.write_all(&line).map_err(io_err)?;
        }
        use std::io::Seek;
        file.seek(io::SeekFrom::End(0)).map_err(io_err)?;
        Ok((
            Journal {
                path: path.to_path_buf(),
                file: Mutex::new(file),
            },
            records,
        ))
    }

    /// Appends one finished run as one line, written by one call (a kill
    /// leaves at most this line cut short).
    pub fn append(&self, r: &RunRecord) -> Result<(), JournalError> {
        self.append_row(r)
    }

    /// [`Journal::append`] for other rows.
    pub fn append_row<R: Serialize>(&self, r: &R) -> Result<(), JournalError> {
        let io_err = |source| JournalError::Io {
            path: self.path.clone(),
            source,
        };
        let mut line = serde_json::to_vec(r).map_err(|e| io_err(e.into()))?;
        line.push(b'\n');
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        f.write_all(&line).map_err(io_err)?;
        f.flush().map_err(io_err)
    }

    /// The first line of a journal for `key`, newline included.
    pub fn header_line(key: &str) -> String {
        let h = Header {
            flockform_journal: FORMAT,
            key: key.to_string(),
        };
        serde_json::to_string(&h).unwrap_or_default() + "\n"
    }

    /// The journal's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(seed: u64) -> RunRecord {
        let (mut sc, _) = crate::scenario::load("open-field").expect("built-in");
        sc.seed = seed;
        sc.time_limit = 2.0;
        super::super::run_one(&sc).expect("valid")
    }

    #[test]
    fn records_read_back_equal_and_a_cut_last_line_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (a, b) = (record(1), record(2));
        {
            let (j, kept) = Journal::open(&path, "k1").unwrap();
            assert!(kept.is_empty());
            j.append(&a).unwrap();
            j.append(&b).unwrap();
        }
        let (_, kept) = Journal::open(&path, "k1").unwrap();
        assert_eq!(kept, vec![a.clone(), b.clone()], "bit-exact round trip");
        // A kill in the middle of the third line.
        let whole = std::fs::read(&path).unwrap();
        let mut cut = whole.clone();
        let third = serde_json::to_vec(&record(3)).unwrap();
        cut.extend_from_slice(&third[..third.len() / 2]);
        std::fs::write(&path, &cut).unwrap();
        let (j, kept) = Journal::open(&path, "k1").unwrap();
        assert_eq!(kept, vec![a.clone(), b.clone()]);
        assert_eq!(
            std::fs::read(&path).unwrap(),
            whole,
            "the cut line is removed"
        );
        j.append(&a).unwrap();
        drop(j);
        assert_eq!(Journal::open(&path, "k1").unwrap().1.len(), 3);
        // Another comparison's key, and a damaged line, are errors.
        assert!(matches!(
            Journal::open(&path, "k2"),
            Err(JournalError::OtherComparison { .. })
        ));
        let mut bad = whole.clone();
        bad.extend_from_slice(b"{\"method\": 1}\n");
        bad.extend_from_slice(&whole[whole.iter().position(|&c| c == b'\n').unwrap() + 1..]);
        std::fs::write(&path, &bad).unwrap();
        assert!(matches!(
            Journal::open(&path, "k1"),
            Err(JournalError::Corrupt { line: 4, .. })
        ));
    }
}
