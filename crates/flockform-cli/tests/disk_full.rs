//! A full disk (issue 29): on a small tmpfs, a re-run that fills the disk
//! exits 2 saying so and leaves the finished run in its folder as it was,
//! and a comparison that fills it exits 2 without `table.md` (the
//! "finished" marker) and without temporary files left behind.
//!
//! The tmpfs is mounted in a private mount namespace (`unshare -r -m`);
//! where that is not allowed the test prints why and passes without
//! checking.

use std::path::Path;
use std::process::Command;

const SCRIPT: &str = r#"
set -u
T="$1"; B="$2"
mount -t tmpfs -o size=1m none "$T" 2>/dev/null || { echo "SKIP: cannot mount a tmpfs here"; exit 0; }
"$B" run corridor --outputs summary --out "$T/run" >/dev/null 2>&1
echo "first=$?"
echo "sum-before=$(cksum < "$T/run/summary.json")"
"$B" run corridor --outputs trajectory --out "$T/run" >/dev/null 2>"$T/err1"
echo "rerun=$?"
echo "rerun-err=$(tr '\n' ' ' < "$T/err1")"
rm -f "$T/err1"
echo "sum-after=$(cksum < "$T/run/summary.json")"
echo "run-files=$(ls -A "$T/run" | tr '\n' ' ')"
avail=$(df --output=avail -B1 "$T" | tail -1)
head -c $((avail - 24576)) /dev/zero > "$T/filler" 2>/dev/null
"$B" compare corridor --methods frf --seeds 1 --out "$T/cmp" >/dev/null 2>"$T/err2"
echo "compare=$?"
echo "compare-err=$(tr '\n' ' ' < "$T/err2")"
echo "cmp-files=$(ls -A "$T/cmp" | tr '\n' ' ')"
"#;

fn field<'a>(out: &'a str, key: &str) -> &'a str {
    out.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in:\n{out}"))
}

#[test]
fn a_full_disk_keeps_the_finished_run_and_leaves_no_finished_marker_or_temp_files() {
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("small");
    std::fs::create_dir(&mnt).unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = match Command::new("unshare")
        .args(["-r", "-m", "sh", "-c", SCRIPT, "sh"])
        .arg(&mnt)
        .arg(env!("CARGO_BIN_EXE_flockform"))
        .current_dir(&repo)
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            eprintln!(
                "SKIP: no private mount namespace here (unshare: {})",
                String::from_utf8_lossy(&o.stderr).trim()
            );
            return;
        }
        Err(e) => {
            eprintln!("SKIP: unshare cannot run here ({e})");
            return;
        }
    };
    if out.contains("SKIP") {
        eprintln!("{}", out.trim());
        return;
    }
    assert_eq!(field(&out, "first"), "0", "{out}");
    // The re-run fills the disk: exit 2, says so, the old run intact.
    assert_eq!(field(&out, "rerun"), "2", "{out}");
    assert!(field(&out, "rerun-err").contains("disk is full"), "{out}");
    assert_eq!(field(&out, "sum-before"), field(&out, "sum-after"), "{out}");
    let files = field(&out, "run-files");
    assert_eq!(files.trim(), "scenario.toml summary.json", "{out}");
    // The comparison fills it: exit 2, no table.md, no temporary files.
    assert_eq!(field(&out, "compare"), "2", "{out}");
    assert!(field(&out, "compare-err").contains("disk is full"), "{out}");
    let cmp = field(&out, "cmp-files");
    assert!(!cmp.contains("table.md"), "{out}");
    assert!(!cmp.contains(".tmp"), "{out}");
    assert!(!cmp.contains(".flockform.lock"), "{out}");
}

/// A file-size limit (`ulimit -f`, issue 29): the write past it fails
/// with EFBIG instead of SIGXFSZ killing the process, so the run exits 2
/// naming the cause, and the finished run in the folder stays as it was.
const LIMITED: &str = r#"
set -u
B="$1"; D="$2"
"$B" run corridor --outputs summary --out "$D/run" >/dev/null 2>&1
echo "first=$?"
echo "sum-before=$(cksum < "$D/run/summary.json")"
( ulimit -f 64; exec "$B" run corridor --outputs trajectory --out "$D/run" ) >/dev/null 2>"$D/err"
echo "limited=$?"
echo "limited-err=$(tr '\n' ' ' < "$D/err")"
echo "sum-after=$(cksum < "$D/run/summary.json")"
echo "run-files=$(ls -A "$D/run" | tr '\n' ' ')"
"#;

#[test]
fn a_file_size_limit_exits_2_and_keeps_the_finished_run() {
    let dir = tempfile::tempdir().unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new("sh")
        .args(["-c", LIMITED, "sh"])
        .arg(env!("CARGO_BIN_EXE_flockform"))
        .arg(dir.path())
        .current_dir(&repo)
        .output()
        .expect("sh runs");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(field(&out, "first"), "0", "{out}");
    // 153 = 128 + SIGXFSZ: the signal would have killed it.
    assert_eq!(field(&out, "limited"), "2", "{out}");
    assert!(
        field(&out, "limited-err").contains("refuses a file this large"),
        "{out}"
    );
    assert_eq!(field(&out, "sum-before"), field(&out, "sum-after"), "{out}");
    assert_eq!(
        field(&out, "run-files").trim(),
        "scenario.toml summary.json",
        "{out}"
    );
}
