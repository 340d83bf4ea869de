//! The repository's citations of docs/ALGORITHM.md and docs/RESULTS.md
//! sections resolve, and the parameter defaults docs/ALGORITHM.md quotes
//! are the code's.
//!
//! - Every `ALGORITHM §n` / `ALGORITHM.md §n.m` citation (lists such as
//!   `§2, §3` and `§2 and §3`, ranges such as `§3–§5` or `§4.1–4.2`, a
//!   citation broken across comment lines) in the repository's `.rs`,
//!   `.md`, `.toml` and `.json` files names a numbered heading of
//!   docs/ALGORITHM.md; likewise every `HISTORY §n` / `HISTORY.md §n.m`
//!   against docs/HISTORY.md's (the measurement log) and `RESULTS §n`
//!   against docs/RESULTS.md's.
//! - Every row `| `key` | default | unit | … |` of a table headed
//!   `| key | default | unit |` in docs/ALGORITHM.md names a parameter of
//!   docs/PARAMETERS.md (full path, `method.mdrrf.k_f`) with the same
//!   default and unit.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    let p = root().join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The files that may cite: `.rs`, `.md`, `.toml`, `.json` at the top level
/// and under crates/, docs/, scenarios/ and scripts/, skipping target/,
/// hidden directories and anything named like a build output.
fn files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.starts_with('.') || name == "target" {
                continue;
            }
            if p.is_dir() {
                walk(&p, out);
            } else if is_text(&p) {
                out.push(p);
            }
        }
    }
    fn is_text(p: &Path) -> bool {
        matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("rs" | "md" | "toml" | "json")
        )
    }
    let root = root();
    let mut out = Vec::new();
    let mut top: Vec<_> = std::fs::read_dir(&root)
        .expect("repository root")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && is_text(p))
        .collect();
    top.sort();
    out.extend(top);
    for d in ["crates", "docs", "scenarios", "scripts"] {
        walk(&root.join(d), &mut out);
    }
    out
}

/// One cited section: the line it is on (1-based) and its name (`4.1`, `7b`).
#[derive(Clone, Debug, PartialEq)]
struct Cite {
    line: usize,
    section: String,
}

/// A section name at the start of `s`: digits, an optional lower-case
/// letter (`7b`), then `.digits` groups (`4.1`). A trailing full stop is
/// not part of it. Returns the name and its length in bytes.
fn section_at(s: &str) -> Option<(String, usize)> {
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    if i == 0 {
        return None;
    }
    // A letter directly after the number, not the start of a word.
    if i < b.len()
        && b[i].is_ascii_lowercase()
        && !b.get(i + 1).is_some_and(|c| c.is_ascii_alphanumeric())
    {
        i += 1;
    }
    while i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
    }
    Some((s[..i].to_string(), i))
}

/// Skips what may separate a document name from its `§` in a citation:
/// white space, line breaks and the comment or quote markers that start a
/// continued line (`//!`, `///`, `//`, `*`, `>`, `#`, and a literal `\n`
/// inside JSON strings).
fn skip_gap(s: &str) -> usize {
    let mut i = 0;
    let b = s.as_bytes();
    let mut newline = false;
    loop {
        if i < b.len() && (b[i] == b' ' || b[i] == b'\t' || b[i] == b'\r') {
            i += 1;
        } else if i < b.len() && b[i] == b'\n' {
            newline = true;
            i += 1;
        } else if s[i..].starts_with("\\n") {
            i += 2;
        } else if newline && i < b.len() && matches!(b[i], b'/' | b'!' | b'*' | b'>' | b'#') {
            i += 1;
        } else {
            return i;
        }
    }
}

/// Every citation of `doc` (`"ALGORITHM"` or `"RESULTS"`) in `text`:
/// `DOC §n`, `DOC.md §n`, with list continuations `, §m`, ` and §m`,
/// `; §m` and ranges `–§m`, `–m`, `-§m` (a range with whole-number ends
/// also cites every section between them).
fn citations(text: &str, doc: &str) -> Vec<Cite> {
    let line_of = |pos: usize| text[..pos].bytes().filter(|&c| c == b'\n').count() + 1;
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find(doc) {
        let start = from + k;
        from = start + doc.len();
        // A whole word: not part of a longer identifier.
        if text[..start]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue;
        }
        let mut i = from;
        if text[i..].starts_with(".md") {
            i += 3;
        }
        i += skip_gap(&text[i..]);
        if !text[i..].starts_with('§') {
            continue;
        }
        i += '§'.len_utf8();
        let Some((first, n)) = section_at(&text[i..]) else {
            continue;
        };
        out.push(Cite {
            line: line_of(i),
            section: first.clone(),
        });
        i += n;
        let mut last = first;
        loop {
            let rest = &text[i..];
            // A list separator, then the next `§` (on this line or the next).
            let listed = [",", ";", " and"].iter().find_map(|p| {
                let r = rest.strip_prefix(p)?;
                let g = skip_gap(r);
                r[g..]
                    .starts_with('§')
                    .then(|| p.len() + g + '§'.len_utf8())
            });
            let (sep, range) = if let Some(sep) = listed {
                (sep, false)
            } else if let Some(r) = rest.strip_prefix("–§") {
                (rest.len() - r.len(), true)
            } else if let Some(r) = rest.strip_prefix("-§") {
                (rest.len() - r.len(), true)
            } else if let Some(r) = rest.strip_prefix('–') {
                if section_at(r).is_some() {
                    (rest.len() - r.len(), true)
                } else {
                    break;
                }
            } else {
                break;
            };
            let Some((next, n)) = section_at(&rest[sep..]) else {
                break;
            };
            let line = line_of(i + sep);
            if range && let (Ok(a), Ok(b)) = (last.parse::<u32>(), next.parse::<u32>()) {
                for m in a + 1..b {
                    out.push(Cite {
                        line,
                        section: m.to_string(),
                    });
                }
            }
            out.push(Cite {
                line,
                section: next.clone(),
            });
            i += sep + n;
            last = next;
        }
    }
    out
}

/// The numbered headings of a Markdown text (`## 4.1 Title`, `## 7b. Title`,
/// `## 10. Title`), outside fenced code blocks.
fn headings(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let title = line.trim_start_matches('#');
        if !title.starts_with(' ') {
            continue;
        }
        if let Some((name, n)) = section_at(title.trim_start()) {
            let after = &title.trim_start()[n..];
            if after.is_empty() || after.starts_with(". ") || after.starts_with(' ') {
                out.insert(name);
            }
        }
    }
    out
}

/// Every citation of `doc` in the repository that names no heading of
/// `sections`, as `file:line: §n`, and how many citations were checked.
fn unresolved(doc: &str, sections: &BTreeSet<String>) -> (Vec<String>, usize) {
    let root = root();
    let (mut bad, mut count) = (Vec::new(), 0);
    for f in files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        let rel = f.strip_prefix(&root).unwrap_or(&f).display().to_string();
        for c in citations(&text, doc) {
            count += 1;
            if !sections.contains(&c.section) {
                bad.push(format!(
                    "{rel}:{}: {doc} §{} has no heading",
                    c.line, c.section
                ));
            }
        }
    }
    (bad, count)
}

/// The document names written so that this file's own samples are not
/// citations of the repository.
fn algo() -> String {
    ["ALGO", "RITHM"].concat()
}
fn history() -> String {
    ["HIST", "ORY"].concat()
}
fn results() -> String {
    ["RESU", "LTS"].concat()
}

#[test]
fn the_parser_finds_every_citation_form() {
    let (a, r) = (algo(), results());
    let text = format!(
        "x ({a} §2; the paper)\n\
         y ({a}.md §3 (eq. 2)) and {a} §2, §3, and {a} §3–§5\n\
         z {a}.md §4.1–4.2, {a} §7b): {a} §8.\n\
         /// (our addition to {a}.md\n\
         /// §5): {a} §5's rule, {a}'s rule, {a}.md with, {a}S §1\n\
         {r} §10 row 15, docs/{r}.md §16.1–16.2, {r}.md\n  /// §19 and §19.6\n\
         \"{a} §3\\nhas\" {a} §2 and §99, {a} §1,\n/// §6"
    );
    let got: Vec<(usize, String)> = citations(&text, &a)
        .into_iter()
        .map(|c| (c.line, c.section))
        .collect();
    let want: Vec<(usize, String)> = [
        (1, "2"),
        (2, "3"),
        (2, "2"),
        (2, "3"),
        (2, "3"),
        (2, "4"),
        (2, "5"),
        (3, "4.1"),
        (3, "4.2"),
        (3, "7b"),
        (3, "8"),
        (5, "5"),
        (5, "5"),
        (8, "3"),
        (8, "2"),
        (8, "99"),
        (8, "1"),
        (9, "6"),
    ]
    .iter()
    .map(|&(l, s)| (l, s.to_string()))
    .collect();
    assert_eq!(got, want);
    let got: Vec<String> = citations(&text, &r)
        .into_iter()
        .map(|c| c.section)
        .collect();
    assert_eq!(got, ["10", "16.1", "16.2", "19", "19.6"]);
    // Headings: numbered ones only, code blocks skipped.
    let h = headings(
        "# Title\n## 1. One\n### 4.1 Sub\n## 7b. Route\n```sh\n# 12 comment\n```\n#### tunnel, none\n## 10. Ten\n",
    );
    assert_eq!(h.into_iter().collect::<Vec<_>>(), ["1", "10", "4.1", "7b"]);
}

#[test]
fn a_wrong_citation_is_reported() {
    let sections = headings(&read("docs/ALGORITHM.md"));
    let sample = format!("a {} §99 b", algo());
    let bad: Vec<String> = citations(&sample, &algo())
        .into_iter()
        .filter(|c| !sections.contains(&c.section))
        .map(|c| c.section)
        .collect();
    assert_eq!(bad, ["99"]);
}

#[test]
fn algorithm_citations_name_sections_that_exist() {
    let sections = headings(&read("docs/ALGORITHM.md"));
    for s in ["1", "2", "3", "4", "4.1", "4.2", "5", "6", "7", "7b", "8"] {
        assert!(sections.contains(s), "docs/ALGORITHM.md lacks §{s}");
    }
    let (bad, count) = unresolved(&algo(), &sections);
    println!("{count} ALGORITHM citations checked");
    assert!(
        count > 50,
        "the parser found only {count} ALGORITHM citations"
    );
    assert!(bad.is_empty(), "unresolved citations:\n{}", bad.join("\n"));
}

#[test]
fn history_citations_name_sections_that_exist() {
    let sections = headings(&read("docs/HISTORY.md"));
    assert!(
        sections.len() > 20 && sections.contains("19.6"),
        "docs/HISTORY.md's numbered headings: {sections:?}"
    );
    let (bad, count) = unresolved(&history(), &sections);
    println!("{count} HISTORY citations checked");
    assert!(
        count > 30,
        "the parser found only {count} HISTORY citations"
    );
    assert!(bad.is_empty(), "unresolved citations:\n{}", bad.join("\n"));
}

#[test]
fn results_citations_name_sections_that_exist() {
    let sections = headings(&read("docs/RESULTS.md"));
    assert!(
        sections.len() >= 5,
        "docs/RESULTS.md's numbered headings: {sections:?}"
    );
    let (bad, count) = unresolved(&results(), &sections);
    println!("{count} RESULTS citations checked");
    assert!(bad.is_empty(), "unresolved citations:\n{}", bad.join("\n"));
}

/// The cells of a Markdown table row, trimmed (`None` if not a row).
fn cells(line: &str) -> Option<Vec<String>> {
    let t = line.trim();
    let inner = t.strip_prefix('|')?.strip_suffix('|')?;
    Some(inner.split('|').map(|c| c.trim().to_string()).collect())
}

/// docs/PARAMETERS.md as full key path → (default, unit): the section
/// `## [method.mdrrf.morph]` prefixes its keys with `method.mdrrf.morph.`,
/// `## top level` with nothing; other sections (the library's measures)
/// are left out.
fn parameters() -> BTreeMap<String, (String, String)> {
    let mut out = BTreeMap::new();
    let mut prefix: Option<String> = None;
    for line in read("docs/PARAMETERS.md").lines() {
        if let Some(h) = line.strip_prefix("## ") {
            let h = h.trim();
            prefix = if h == "top level" {
                Some(String::new())
            } else {
                h.strip_prefix('[')
                    .map(|s| s.trim_start_matches('[').trim_end_matches(']'))
                    .map(|s| format!("{s}."))
            };
            continue;
        }
        let (Some(prefix), Some(c)) = (&prefix, cells(line)) else {
            continue;
        };
        // | key | kind | unit | default | valid range | meaning |
        if c.len() >= 6
            && let Some(key) = c[0].strip_prefix('`').and_then(|k| k.strip_suffix('`'))
        {
            out.insert(format!("{prefix}{key}"), (c[3].clone(), c[2].clone()));
        }
    }
    out
}

/// The rows of docs/ALGORITHM.md's constant tables (header
/// `| key | default | unit | …`): (line, key, default, unit).
fn quoted_defaults() -> Vec<(usize, String, String, String)> {
    let mut out = Vec::new();
    let mut in_table = false;
    for (n, line) in read("docs/ALGORITHM.md").lines().enumerate() {
        let Some(c) = cells(line) else {
            in_table = false;
            continue;
        };
        if c.len() >= 3 && c[0] == "key" && c[1] == "default" && c[2] == "unit" {
            in_table = true;
            continue;
        }
        if !in_table || c[0].starts_with("---") {
            continue;
        }
        let key = c[0].trim_matches('`').to_string();
        out.push((n + 1, key, c[1].clone(), c[2].clone()));
    }
    out
}

/// Equal as numbers when both are numbers (`0.10` = `0.1`), else as text.
fn same_value(a: &str, b: &str) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

#[test]
fn algorithm_quotes_the_code_defaults() {
    let params = parameters();
    assert!(
        params.len() > 150 && params.contains_key("method.mdrrf.morph.k_c"),
        "docs/PARAMETERS.md parsed to {} keys",
        params.len()
    );
    let quoted = quoted_defaults();
    println!("{} parameter defaults cross-checked", quoted.len());
    assert!(
        quoted.len() > 100,
        "docs/ALGORITHM.md's tables gave only {} rows",
        quoted.len()
    );
    let mut bad = Vec::new();
    let mut seen = BTreeSet::new();
    for (line, key, default, unit) in &quoted {
        if !seen.insert(key.clone()) {
            bad.push(format!("docs/ALGORITHM.md:{line}: `{key}` listed twice"));
        }
        match params.get(key) {
            None => bad.push(format!(
                "docs/ALGORITHM.md:{line}: `{key}` is not in docs/PARAMETERS.md"
            )),
            Some((d, u)) => {
                if !same_value(default, d) {
                    bad.push(format!(
                        "docs/ALGORITHM.md:{line}: `{key}` default {default}, docs/PARAMETERS.md {d}"
                    ));
                }
                if unit != u {
                    bad.push(format!(
                        "docs/ALGORITHM.md:{line}: `{key}` unit {unit}, docs/PARAMETERS.md {u}"
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // The check itself can fail: a wrong default is caught.
    assert!(!same_value(
        "0.98",
        &params["method.mdrrf.morph.k_c"].0.replace("98", "97")
    ));
}
