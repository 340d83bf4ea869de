//! Every command the README shows runs, in the README's order, in one
//! scratch folder, and exits 0: an example that breaks fails CI.
//!
//! Which blocks run: every fenced block whose info string is exactly `sh`
//! (```` ```sh ````). A block is left out when the last non-blank line
//! before its fence is `<!-- no-test -->`, or when it is fenced otherwise
//! (```` ``` ````, ```` ```text ````, ```` ```toml ````: terminal transcripts
//! with `$ ` prompts, file contents). New `sh` blocks are picked up
//! automatically.
//!
//! Each line of a block is one command (a ` # comment` is dropped). It
//! must start with `flockform ` or `cargo run --release -- ` (the same
//! binary); `cargo test …` lines are skipped (the suite itself); anything
//! else fails the test, naming the line, so the README cannot show a
//! command nobody checks. Commands run through `sh -c` (so `> file`
//! works) with the binary first on `PATH`, in a folder holding a link to
//! the repository's `scenarios/` and `examples/`. To stay quick, they are cut down:
//! `--seeds N` becomes `--seeds 2` (a `sweep` without it gets it), `--steps N` at most 40, and a bare
//! `flockform bench` (the fixed workloads, up to 100,000 agents) times
//! only the tunnel workload for 40 steps. Runs are whole.
//!
//! The sizes the README states for the default run (`about N MB in all`)
//! are checked against the folder the first example writes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One command of the README: its 1-based line and text.
#[derive(Debug, Clone, PartialEq)]
struct Example {
    line: usize,
    text: String,
}

/// The commands of the README's `sh` blocks, in order (see the module doc).
fn examples(readme: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut fence: Option<(bool, bool)> = None; // (is sh, skipped)
    let mut last_text = "";
    for (i, line) in readme.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(info) = trimmed.strip_prefix("```") {
            fence = match fence {
                Some(_) => None,
                None => Some((info.trim() == "sh", last_text == "<!-- no-test -->")),
            };
            last_text = trimmed;
            continue;
        }
        if !trimmed.is_empty() {
            last_text = trimmed;
        }
        let Some((true, false)) = fence else { continue };
        let cmd = match line.find(" #") {
            Some(k) => &line[..k],
            None => line,
        }
        .trim();
        if !cmd.is_empty() && !cmd.starts_with('#') {
            out.push(Example {
                line: i + 1,
                text: cmd.to_string(),
            });
        }
    }
    out
}

/// The command to run for `ex` (`None`: skipped), cut down as the module
/// doc says; an error names a line the test cannot run.
fn runnable(ex: &Example) -> Result<Option<String>, String> {
    let t = ex.text.as_str();
    if t.starts_with("cargo test") || t.starts_with("scripts/test") {
        return Ok(None);
    }
    let args = if let Some(rest) = t.strip_prefix("cargo run --release -- ") {
        rest
    } else if t == "cargo run --release" {
        ""
    } else if let Some(rest) = t.strip_prefix("flockform ") {
        rest
    } else {
        return Err(format!(
            "README.md:{}: `{t}` is neither a flockform command nor `cargo run --release -- …`; \
             mark its block with a `<!-- no-test -->` line before the fence, or fence it as ```text",
            ex.line
        ));
    };
    let mut words: Vec<String> = args.split_whitespace().map(String::from).collect();
    for k in 0..words.len().saturating_sub(1) {
        if words[k] == "--seeds" {
            words[k + 1] = "2".into();
        }
        if words[k] == "--steps"
            && let Ok(n) = words[k + 1].parse::<u64>()
        {
            words[k + 1] = n.min(40).to_string();
        }
    }
    let sweep = words.first().is_some_and(|w| w == "sweep");
    if sweep && words.get(1).is_some_and(|w| w != "merge") && !words.iter().any(|w| w == "--seeds")
    {
        words.extend(["--seeds", "2"].map(String::from));
    }
    if words == ["bench"] {
        words.extend(["--workload", "tunnel", "--steps", "40"].map(String::from));
    }
    Ok(Some(format!("flockform {}", words.join(" "))))
}

#[test]
fn readme_blocks_are_found_and_marked_blocks_left_out() {
    let text = "intro\n```sh\nflockform run   # a comment\n\nflockform scenarios\n```\n\
                <!-- no-test -->\n\n```sh\nflockform never\n```\n```\n$ flockform transcript\n```\n\
                ```toml\nname = 1\n```\n```sh\ncargo run --release -- run hairpin\ncargo test --workspace\n```\n";
    let ex = examples(text);
    let lines: Vec<&str> = ex.iter().map(|e| e.text.as_str()).collect();
    assert_eq!(
        lines,
        [
            "flockform run",
            "flockform scenarios",
            "cargo run --release -- run hairpin",
            "cargo test --workspace"
        ]
    );
    assert_eq!(ex[0].line, 3);
    assert_eq!(
        runnable(&ex[2]).unwrap().as_deref(),
        Some("flockform run hairpin")
    );
    assert_eq!(runnable(&ex[3]).unwrap(), None);
    let cut = |t: &str| {
        runnable(&Example {
            line: 1,
            text: t.into(),
        })
    };
    assert_eq!(
        cut("flockform compare tunnel --seeds 20").unwrap().unwrap(),
        "flockform compare tunnel --seeds 2"
    );
    assert_eq!(
        cut("flockform bench open-field --steps 400")
            .unwrap()
            .unwrap(),
        "flockform bench open-field --steps 40"
    );
    assert_eq!(
        cut("flockform bench").unwrap().unwrap(),
        "flockform bench --workload tunnel --steps 40"
    );
    let err = cut("python3 plot.py").unwrap_err();
    assert!(
        err.contains("README.md:1") && err.contains("no-test"),
        "{err}"
    );
}

/// "about N MB in all" after the default run's folder, in bytes.
fn stated_size(readme: &str) -> f64 {
    let at = readme
        .find("out/tunnel-mdrrf-ls-seed1/` (about ")
        .expect("README states the default run's size");
    let rest = &readme[at..];
    let rest = &rest[rest.find("(about ").unwrap() + 7..];
    let mb: f64 = rest.split_whitespace().next().unwrap().parse().unwrap();
    assert!(rest.split_whitespace().nth(1) == Some("MB"), "{rest:.40}");
    mb * 1e6
}

fn folder_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap())
        .filter(|m| m.is_file())
        .map(|m| m.len())
        .sum()
}

#[cfg(unix)]
#[test]
fn every_readme_example_runs_in_order() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let bin_dir = dir.path().join("bin");
    let work = dir.path().join("work");
    std::fs::create_dir_all(&bin_dir).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_flockform"), bin_dir.join("flockform")).unwrap();
    for shared in ["scenarios", "examples"] {
        std::os::unix::fs::symlink(repo().join(shared), work.join(shared)).unwrap();
    }
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let all = examples(&readme);
    assert!(all.len() >= 20, "only {} examples found", all.len());
    let mut ran = 0;
    for ex in &all {
        let cmd = runnable(ex).unwrap_or_else(|e| panic!("{e}"));
        let Some(cmd) = cmd else { continue };
        let o = Command::new("sh")
            .arg("-c")
            .arg(&cmd)
            .current_dir(&work)
            .env("PATH", &path)
            .output()
            .expect("sh starts");
        assert!(
            o.status.success(),
            "README.md:{}: `{}` (run as `{cmd}`) exited {:?}:\n{}",
            ex.line,
            ex.text,
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 20, "{ran} examples ran");
    // The size the README states for the default run, within a quarter.
    let stated = stated_size(&readme);
    let got = folder_size(&work.join("out/tunnel-mdrrf-ls-seed1")) as f64;
    assert!(
        (got / stated - 1.0).abs() < 0.25,
        "the default run wrote {:.1} MB; README.md says about {:.1} MB",
        got / 1e6,
        stated / 1e6
    );
}
