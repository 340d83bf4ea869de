//! A comparison's journal: one JSON line per finished run, appended as each
//! run finishes, so a comparison killed at any moment resumes where it
//! stopped and recomputes nothing it finished.
//!
//! The first line names the comparison (`key`: a hash of everything its
//! results depend on); each further line is a [`RunRecord`], and in
//! format 2 (since flockform 0.1's issue 29) a comparison's line carries
//! the key too, as its first field `journal_key`, so a line copied from
//! another comparison's journal is refused whatever it holds. Format 1
//! journals (no key on their lines) are still read, by their header. A line cut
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

/// The format new journals are written in: 2, lines of a comparison
/// with the key (`journal_key`).
const FORMAT: u32 = 2;

/// The oldest format still read: 1, the key in the header only.
const OLDEST_FORMAT: u32 = 1;

/// The field of a comparison's journal line that holds the key.
const LINE_KEY: &str = "journal_key";

/// Why a journal cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// Reading or writing failed.
    #[error("{path}: reading or writing the journal failed")]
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
    /// Written in another journal format (another flockform version).
    #[error(
        "{path}: a journal in format {found}; this flockform reads formats {OLDEST_FORMAT} to {FORMAT}"
    )]
    OtherVersion {
        /// The journal file.
        path: PathBuf,
        /// Its format version.
        found: u32,
    },
    /// Not a regular file (a folder, a device, a link to one).
    #[error("{path}: not a journal file ({what})")]
    NotAFile {
        /// The journal's path.
        path: PathBuf,
        /// What it is instead.
        what: &'static str,
    },
    /// A line is a run this comparison does not have (another comparison's
    /// line copied in), or a second, different record of a run.
    #[error("{path}:{line}: {why}")]
    Foreign {
        /// The journal file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What does not fit.
        why: String,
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

/// An open journal, appending records (shareable between worker threads).
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    key: String,
    file: Mutex<File>,
}

/// A journal's row: a record with an identity (a second, different row of
/// one identity is refused).
pub trait Row: serde::de::DeserializeOwned + PartialEq {
    /// Whether each line carries the journal's key (`journal_key`,
    /// checked on reading): a comparison's runs do; a sweep's rows are
    /// named by their `run_id` and `runs.jsonl` is read as written.
    const KEYED: bool = false;
    /// What the row is of, in words (`frf on seed 3`).
    fn id(&self) -> String;
}

impl Row for RunRecord {
    const KEYED: bool = true;
    fn id(&self) -> String {
        format!("{} on seed {}", self.method, self.seed)
    }
}

/// One journal line of `row` (newline included): its JSON, with the key
/// as the first field `journal_key` when `keyed`.
fn line_of<R: Serialize>(row: &R, key: &str, keyed: bool) -> serde_json::Result<Vec<u8>> {
    let body = serde_json::to_vec(row)?;
    let mut line = Vec::with_capacity(body.len() + key.len() + 20);
    match body.strip_prefix(b"{") {
        Some(rest) if keyed => {
            line.push(b'{');
            line.extend_from_slice(&serde_json::to_vec(LINE_KEY)?);
            line.push(b':');
            line.extend_from_slice(&serde_json::to_vec(key)?);
            if rest != b"}" {
                line.push(b',');
            }
            line.extend_from_slice(rest);
        }
        _ => line.extend_from_slice(&body),
    }
    line.push(b'\n');
    Ok(line)
}

/// A row line read back: the row, after the line's key (when it has one)
/// is checked against the journal's. `Err(None)`: not a row at all.
fn row_of<R: Row>(line: &[u8], key: &str, format: u32) -> Result<R, Option<String>> {
    let mut v: serde_json::Value = serde_json::from_slice(line).map_err(|_| None)?;
    let written = v.as_object_mut().and_then(|o| o.remove(LINE_KEY));
    let row: R = serde_json::from_value(v).map_err(|_| None)?;
    match written {
        Some(serde_json::Value::String(k)) if k == key => Ok(row),
        Some(k) => Err(Some(format!(
            "the line belongs to another comparison (its key {k}, this journal's \"{key}\"): it was copied from another comparison's journal; delete it"
        ))),
        None if R::KEYED && format >= 2 => Err(Some(
            "the line has no `journal_key`, which every line of this journal has: it was copied from an older journal; delete it".into(),
        )),
        None => Ok(row),
    }
}

/// A journal path that exists must be a file.
fn check_file(path: &Path) -> Result<(), JournalError> {
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
    {
        return Err(JournalError::NotAFile {
            path: path.to_path_buf(),
            what: if meta.is_dir() {
                "a folder"
            } else {
                "a device or other special file"
            },
        });
    }
    Ok(())
}

/// The rows of a journal's bytes for `key`, each checked by `accept`, and
/// the length of its whole lines (a last line without its newline is not
/// counted).
fn parse_rows<R: Row>(
    bytes: &[u8],
    path: &Path,
    key: &str,
    accept: &dyn Fn(&R) -> Result<(), String>,
) -> Result<(Vec<R>, usize), JournalError> {
    // Each row's identity → its index in `records` and its line.
    let mut seen: std::collections::HashMap<String, (usize, usize)> = Default::default();
    let mut records: Vec<R> = Vec::new();
    let mut keep = 0usize;
    let mut line_no = 0;
    let mut start = 0;
    let mut format = FORMAT;
    while let Some(n) = bytes[start..].iter().position(|&b| b == b'\n') {
        let line = &bytes[start..start + n];
        line_no += 1;
        let corrupt = || JournalError::Corrupt {
            path: path.to_path_buf(),
            line: line_no,
        };
        if line_no == 1 {
            let h: Header = serde_json::from_slice(line).map_err(|_| corrupt())?;
            format = h.flockform_journal;
            if !(OLDEST_FORMAT..=FORMAT).contains(&format) {
                return Err(JournalError::OtherVersion {
                    path: path.to_path_buf(),
                    found: h.flockform_journal,
                });
            }
            if h.key != key {
                return Err(JournalError::OtherComparison {
                    path: path.to_path_buf(),
                    found: h.key,
                    wanted: key.to_string(),
                });
            }
        } else {
            let foreign = |why: String| JournalError::Foreign {
                path: path.to_path_buf(),
                line: line_no,
                why,
            };
            let r: R = row_of(line, key, format).map_err(|e| match e {
                Some(why) => foreign(why),
                None => corrupt(),
            })?;
            accept(&r).map_err(foreign)?;
            match seen.get(&r.id()) {
                Some(&(i, _)) if records[i] == r => {}
                Some(&(_, first)) => {
                    return Err(foreign(format!(
                        "lines {first} and {line_no} are two different records of {}: the journal was edited or mixed; delete the line that does not belong",
                        r.id()
                    )));
                }
                None => {
                    seen.insert(r.id(), (records.len(), line_no));
                    records.push(r);
                }
            }
        }
        start += n + 1;
        keep = start;
    }
    Ok((records, keep))
}

/// The rows of the journal at `path` for `key`, read only (a last line
/// cut short is left out, and left in the file).
pub fn read_rows<R: Row>(path: &Path, key: &str) -> Result<Vec<R>, JournalError> {
    check_file(path)?;
    let bytes = std::fs::read(path).map_err(|source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(parse_rows(&bytes, path, key, &|_| Ok(()))?.0)
}

impl Journal {
    /// Opens the journal at `path` for the comparison `key`, creating it if
    /// missing, and returns the records it already holds, in file order.
    /// A last line without its newline (a kill mid-write) is dropped and
    /// cut from the file; any other unreadable line is an error, as is a
    /// journal of another comparison.
    pub fn open(path: &Path, key: &str) -> Result<(Journal, Vec<RunRecord>), JournalError> {
        Journal::open_checked(path, key, &|_| Ok(()))
    }

    /// [`Journal::open`], also checking each record: `accept` says why a
    /// record is not one of this comparison's runs (an unknown method or
    /// seed, another agent count: a line copied from another comparison),
    /// and a second record of the same (method, seed) that differs from
    /// the first is refused too (an identical repeat is dropped).
    pub fn open_checked<R: Row>(
        path: &Path,
        key: &str,
        accept: &dyn Fn(&R) -> Result<(), String>,
    ) -> Result<(Journal, Vec<R>), JournalError> {
        let io_err = |source| JournalError::Io {
            path: path.to_path_buf(),
            source,
        };
        check_file(path)?;
        let header = Header {
            flockform_journal: FORMAT,
            key: key.to_string(),
        };
        let (records, keep) = match std::fs::read(path) {
            Ok(bytes) => parse_rows(&bytes, path, key, accept)?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => (Vec::new(), 0),
            Err(e) => return Err(io_err(e)),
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
                key: key.to_string(),
                file: Mutex::new(file),
            },
            records,
        ))
    }

    /// [`Journal::open`] for journals of other rows (a sweep's).
    pub fn open_rows<R: Row>(path: &Path, key: &str) -> Result<(Journal, Vec<R>), JournalError> {
        Journal::open_checked(path, key, &|_| Ok(()))
    }

    /// The first line of a journal for `key`, newline included.
    pub fn header_line(key: &str) -> String {
        let h = Header {
            flockform_journal: FORMAT,
            key: key.to_string(),
        };
        serde_json::to_string(&h).unwrap_or_default() + "\n"
    }

    /// Appends one finished run as one line, written by one call (a kill
    /// leaves at most this line cut short).
    /// The line carries the journal's key (`journal_key`).
    pub fn append(&self, r: &RunRecord) -> Result<(), JournalError> {
        self.write_line(r, RunRecord::KEYED)
    }

    /// [`Journal::append`] for other rows (written as they serialize,
    /// unless their [`Row::KEYED`]).
    pub fn append_row<R: Row + Serialize>(&self, r: &R) -> Result<(), JournalError> {
        self.write_line(r, R::KEYED)
    }

    /// The journal line of a row of this journal (newline included), as
    /// [`Journal::append`] writes it.
    pub fn line<R: Row + Serialize>(key: &str, r: &R) -> String {
        let line = line_of(r, key, R::KEYED).unwrap_or_default();
        String::from_utf8(line).unwrap_or_default()
    }

    fn write_line<R: Serialize>(&self, r: &R, keyed: bool) -> Result<(), JournalError> {
        let io_err = |source| JournalError::Io {
            path: self.path.clone(),
            source,
        };
        let line = line_of(r, &self.key, keyed).map_err(|e| io_err(e.into()))?;
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        f.write_all(&line).map_err(io_err)?;
        f.flush().map_err(io_err)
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
        sc.time_limit = Some(2.0);
        super::super::run_one(&sc).expect("valid")
    }

    /// A journal at `path` for key `k1` holding `rows`, appended in order.
    fn write_journal(path: &Path, rows: &[&RunRecord]) {
        let (j, _) = Journal::open(path, "k1").unwrap();
        for r in rows {
            j.append(r).unwrap();
        }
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
        let third = Journal::line("k1", &record(3)).into_bytes();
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
        // An identical repeat of a record is the same run, kept once.
        assert_eq!(Journal::open(&path, "k1").unwrap().1.len(), 2);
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

    #[test]
    fn a_foreign_line_a_conflicting_duplicate_another_version_and_a_folder_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (a, b) = (record(1), record(2));
        write_journal(&path, &[&a, &a]);
        let only_seed_1 = |r: &RunRecord| match r.seed {
            1 => Ok(()),
            s => Err(format!("seed {s} is not this comparison's")),
        };
        // An identical repeat is one run.
        let (_, kept) = Journal::open_checked(&path, "k1", &only_seed_1).unwrap();
        assert_eq!(kept, vec![a.clone()]);
        // A line of another comparison (seed 2) is refused, with its line.
        let whole = std::fs::read(&path).unwrap();
        let mut mixed = whole.clone();
        mixed.extend_from_slice(Journal::line("k1", &b).as_bytes());
        std::fs::write(&path, &mixed).unwrap();
        let err = Journal::open_checked(&path, "k1", &only_seed_1).unwrap_err();
        assert!(
            matches!(err, JournalError::Foreign { line: 4, .. }),
            "{err}"
        );
        assert!(err.to_string().contains("seed 2"), "{err}");
        // A second, different record of the same run.
        let mut other = a.clone();
        other.state_hash = "0".into();
        let mut twice = whole.clone();
        twice.extend_from_slice(Journal::line("k1", &other).as_bytes());
        std::fs::write(&path, &twice).unwrap();
        let err = Journal::open_checked(&path, "k1", &only_seed_1).unwrap_err();
        assert!(
            err.to_string()
                .contains("lines 2 and 4 are two different records of"),
            "{err}"
        );
        // Another format version says so (not "another comparison").
        std::fs::write(&path, "{\"flockform_journal\":3,\"key\":\"k1\"}\n").unwrap();
        let err = Journal::open(&path, "k1").unwrap_err().to_string();
        assert!(
            err.contains("format 3") && !err.contains("another comparison"),
            "{err}"
        );
        // A folder in the journal's place.
        let folder = dir.path().join("dir.jsonl");
        std::fs::create_dir(&folder).unwrap();
        let err = Journal::open(&folder, "k1").unwrap_err().to_string();
        assert!(err.contains("not a journal file (a folder)"), "{err}");
    }

    /// Each line carries the comparison's key: a line of another
    /// comparison (same methods and seeds, other settings) is refused by
    /// its line, and so is a line without a key in a keyed journal; an old
    /// format-1 journal (key in the header only) is still read.
    #[test]
    fn a_line_with_another_comparisons_key_is_refused_and_format_1_is_read_by_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let (a, b) = (record(1), record(2));
        write_journal(&path, &[&a]);
        let whole = std::fs::read_to_string(&path).unwrap();
        assert!(
            whole
                .lines()
                .nth(1)
                .unwrap()
                .starts_with("{\"journal_key\":\"k1\","),
            "{whole}"
        );
        // The same run from a comparison with other settings (key k2).
        let copied = format!("{whole}{}", Journal::line("k2", &b));
        std::fs::write(&path, &copied).unwrap();
        let err = Journal::open(&path, "k1").unwrap_err();
        assert!(
            matches!(err, JournalError::Foreign { line: 3, .. }),
            "{err}"
        );
        assert!(err.to_string().contains("another comparison"), "{err}");
        // A line without the key in a journal that keys its lines.
        let bare = format!("{whole}{}\n", serde_json::to_string(&b).unwrap());
        std::fs::write(&path, &bare).unwrap();
        let err = Journal::open(&path, "k1").unwrap_err().to_string();
        assert!(
            err.contains(":3:") && err.contains("no `journal_key`"),
            "{err}"
        );
        // Format 1: the header's key vouches for lines without one; new
        // lines appended to it carry the key and read back equal.
        let old = format!(
            "{{\"flockform_journal\":1,\"key\":\"k1\"}}\n{}\n",
            serde_json::to_string(&a).unwrap()
        );
        std::fs::write(&path, &old).unwrap();
        {
            let (j, kept) = Journal::open(&path, "k1").unwrap();
            assert_eq!(kept, vec![a.clone()]);
            j.append(&b).unwrap();
        }
        assert_eq!(Journal::open(&path, "k1").unwrap().1, vec![a, b]);
    }
}
