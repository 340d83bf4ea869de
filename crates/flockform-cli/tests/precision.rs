//! Every number in every JSON and CSV file that `run` and `compare` write
//! is at its documented precision, read from the text (no float noise such
//! as `114.60000000000001`): the streamed files at `output::PRECISION`,
//! the summaries by the unit their key names (`output::numbers`). Only a
//! comparison's journal keeps full precision (a resumed comparison must be
//! bit-exact).

use flockform::output::numbers::{SIGNIFICANT_DIGITS, decimals_for};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn flockform(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_flockform"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("flockform starts");
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// (decimals, significant digits) of a number's text.
fn digits(text: &str) -> (usize, usize) {
    let mantissa = text.split(['e', 'E']).next().unwrap_or(text);
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    let all: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let all = all.trim_start_matches('0');
    // Trailing zeros of a decimal (`1234570.0`) are not significant.
    let sig = match mantissa.contains('.') {
        true => all.trim_end_matches('0').len(),
        false => all.len(),
    };
    (decimals, sig)
}

/// Where a number breaks its promise: `rule(key)` gives the decimals
/// allowed (`None`: [`SIGNIFICANT_DIGITS`] significant digits).
fn check(
    file: &str,
    key: &str,
    text: &str,
    rule: &dyn Fn(&str) -> Option<usize>,
) -> Option<String> {
    // Integers (counts, steps) are exact.
    if !text.contains(['.', 'e', 'E']) {
        return None;
    }
    let (decimals, sig) = digits(text);
    let bad = match rule(key) {
        Some(d) => decimals > d,
        None => sig > SIGNIFICANT_DIGITS,
    };
    bad.then(|| format!("{file}: `{key}` = {text} ({:?})", rule(key)))
}

/// Every number of a JSON text with the key it stands under (array items
/// under the array's key), read from the text itself.
fn json_numbers(text: &str) -> Vec<(String, String)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    // Each open object or array: its key and whether it is an array.
    let mut stack: Vec<(String, bool)> = vec![(String::new(), false)];
    let mut last = String::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'"' => {
                let start = i + 1;
                i += 1;
                while b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                if text[i + 1..].trim_start().starts_with(':') {
                    last = text[start..i].to_string();
                }
            }
            c @ (b'{' | b'[') => {
                let key = match last.is_empty() {
                    true => stack.last().map(|s| s.0.clone()).unwrap_or_default(),
                    false => last.clone(),
                };
                stack.push((key, c == b'['));
                last.clear();
            }
            b'}' | b']' => {
                stack.pop();
                last.clear();
            }
            b',' if stack.last().is_some_and(|s| s.1) => last.clear(),
            c if c == b'-' || c.is_ascii_digit() => {
                let start = i;
                while i < b.len() && matches!(b[i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9')
                {
                    i += 1;
                }
                let key = match last.is_empty() {
                    true => stack.last().map(|s| s.0.clone()).unwrap_or_default(),
                    false => last.clone(),
                };
                out.push((key, text[start..i].to_string()));
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Every number of a CSV text with its column's name.
fn csv_numbers(text: &str) -> Vec<(String, String)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut out = Vec::new();
    for line in lines {
        // Quoted cells (reasons) hold no numbers to check.
        if line.contains('"') {
            continue;
        }
        for (k, cell) in header.iter().zip(line.split(',')) {
            if cell.parse::<f64>().is_ok() && !cell.is_empty() {
                out.push((k.to_string(), cell.to_string()));
            }
        }
    }
    out
}

/// The streamed files' precision (output::PRECISION) by column or key.
fn streamed(key: &str) -> Option<usize> {
    Some(match key {
        "t" | "t_s" => 6,
        "heading" | "omega" | "theta" | "h" => 3,
        _ => 4,
    })
}

/// The summaries' precision (output::numbers), `state_hash` aside.
fn summary(key: &str) -> Option<usize> {
    decimals_for(key)
}

fn scan(dir: &Path, problems: &mut Vec<String>, counted: &mut usize) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name == "journal.jsonl" || name == "scenario.toml" {
            continue;
        }
        let text = match path.extension().and_then(|e| e.to_str()) {
            Some("json" | "jsonl" | "csv") => std::fs::read_to_string(&path).unwrap(),
            _ => continue,
        };
        let rule: &dyn Fn(&str) -> Option<usize> = match name.as_str() {
            "trajectory.csv" | "timeseries.csv" | "recording.jsonl" => &streamed,
            _ => &summary,
        };
        let numbers = match name.ends_with(".csv") {
            true => csv_numbers(&text),
            false => json_numbers(&text),
        };
        assert!(!numbers.is_empty(), "{name} has numbers");
        *counted += numbers.len();
        for (key, number) in numbers {
            if key == "state_hash" || key == "seed" {
                continue;
            }
            problems.extend(check(&name, &key, &number, rule));
        }
    }
}

#[test]
fn digits_are_read_from_the_text() {
    assert_eq!(digits("114.60000000000001"), (14, 17));
    assert_eq!(digits("-0.0021"), (4, 2));
    assert_eq!(digits("1.90735e-6"), (5, 6));
    assert_eq!(digits("20"), (0, 2));
    assert_eq!(digits("1234570.0"), (1, 6));
    let n = json_numbers(r#"{"a_s": 1.5, "xs": [1, 2.25], "o": {"t": 3}, "k": "v,1"}"#);
    assert_eq!(
        n,
        [("a_s", "1.5"), ("xs", "1"), ("xs", "2.25"), ("t", "3")]
            .map(|(k, v)| (k.to_string(), v.to_string()))
    );
    assert!(check("f", "t", "114.60000000000001", &summary).is_some());
    assert!(check("f", "order_mean", "0.9698170372192075", &summary).is_some());
    assert!(check("f", "order_mean", "0.969817", &summary).is_none());
}

#[test]
fn no_output_of_run_or_compare_has_more_digits_than_promised() {
    let dir = tempfile::tempdir().unwrap();
    // The crossing (two groups, posts) cut to 20 s, east's goal near:
    // arrivals, events and metrics with undefined values alike.
    let text = std::fs::read_to_string(repo().join("scenarios/crossing.toml"))
        .unwrap()
        .replace("time_limit = 600.0", "time_limit = 20.0")
        .replace(
            "goal = { position = [7.0, 0.0]",
            "goal = { position = [-6.2, 0.0]",
        );
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let run = dir.path().join("run");
    let cmp = dir.path().join("cmp");
    let scene = scene.to_str().unwrap();
    flockform(&[
        "run",
        scene,
        "--out",
        run.to_str().unwrap(),
        "--outputs",
        "trajectory,timeseries,events,recording",
    ]);
    flockform(&[
        "compare",
        scene,
        "--methods",
        "mdrrf-ls,frf",
        "--seeds",
        "2",
        "--out",
        cmp.to_str().unwrap(),
    ]);
    let (mut problems, mut counted) = (Vec::new(), 0);
    scan(&run, &mut problems, &mut counted);
    scan(&cmp, &mut problems, &mut counted);
    assert!(counted > 10_000, "{counted} numbers read");
    assert!(
        problems.is_empty(),
        "{} numbers finer than promised, e.g.:\n{}",
        problems.len(),
        problems[..problems.len().min(20)].join("\n")
    );
    // runs.csv's strings are bare, like `method`.
    let runs = std::fs::read_to_string(cmp.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "g0.method").unwrap();
    let row: Vec<&str> = runs.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[0], row[col]), ("mdrrf-ls", "mdrrf-ls"), "{runs}");
}
