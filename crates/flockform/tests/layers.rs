//! The library's module layering (issue 22, point 4): every source file of
//! `crates/flockform/src` belongs to its top-level module, and a module may
//! use only modules declared below it in [`LAYERS`] (the same order as the
//! crate documentation in `lib.rs` lists). The test reads the sources as
//! text, collects every `crate::<module>` path (`use crate::a::b`,
//! `use crate::{a, b::{c, d}}`, `crate::a::f()` in expressions and types,
//! `$crate::a` in macros, `super::` chains that climb to the crate root,
//! `crate::some_macro!` resolved to the module exporting the macro) with
//! comments, string and character literals blanked out first, and fails
//! naming the file, the line and the edge when an edge goes up or sideways
//! in the order, or when the module graph has a cycle. Unit tests inside
//! the sources count like any other code. Modules named in the order but
//! absent from the tree (a module not written yet) are accepted; a module
//! in the tree but not in the order is an error.
//!
//! Self-checks keep the parser honest: it must find known edges of the
//! real tree, every path form in a sample text, and report a sample with a
//! forbidden import and a cyclic graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The declared order, lowest layer first: a module may use modules of
/// lower layers only (not of its own layer). `planner` sits above `robot`
/// (and so above the rest of that layer): the agent planner plans for the
/// robot it drives, from the robot's ray fan and limits (`RayFan`,
/// `RobotParams`). `run` (one scenario with outputs) sits below
/// `experiment` (many runs), which runs each job through it.
const LAYERS: &[&[&str]] = &[
    &["math"],
    &["rng"],
    &["params"],
    &["geometry"],
    &["world", "robot", "formation", "orca"],
    &["planner"],
    &["guidance"],
    &["spatial"],
    &["methods"],
    &["sim"],
    &["output"],
    &["metrics"],
    &["render"],
    &["scenario"],
    &["run"],
    &["experiment", "learn"],
    &["bench"],
];

/// The order as one line, as `lib.rs` documents it:
/// `` `math` < `rng` < … < {`world`, `robot`, …} < … ``.
fn order_text() -> String {
    LAYERS
        .iter()
        .map(|l| {
            let names: Vec<String> = l.iter().map(|m| format!("`{m}`")).collect();
            if names.len() == 1 {
                names[0].clone()
            } else {
                format!("{{{}}}", names.join(", "))
            }
        })
        .collect::<Vec<_>>()
        .join(" < ")
}

/// Layer of `module` (index into [`LAYERS`]).
fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// One source file: its path (for messages), its top-level module, its
/// depth below the crate root (`src/a.rs` and `src/a/mod.rs`: 1,
/// `src/a/b.rs`: 2; `lib.rs`: 0) and its text.
struct Source {
    name: String,
    module: String,
    depth: usize,
    text: String,
}

/// One use of a crate-root name: `name` as written after `crate::` (or
/// after enough `super::` to reach the root) on `line` (1-based).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct RootUse {
    line: usize,
    name: String,
}

/// An edge of the module graph with the place that makes it.
#[derive(Debug, Clone)]
struct Edge {
    from: String,
    to: String,
    place: String,
}

/// `text` with comments (line, block, nested block, doc), string literals
/// (plain, byte, raw with any number of `#`) and character literals
/// replaced by spaces; newlines are kept, so line numbers stay.
fn blank_out(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out: Vec<char> = c.clone();
    let blank = |out: &mut Vec<char>, a: usize, b: usize| {
        for ch in &mut out[a..b.min(c.len())] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
    };
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            let end = c[i..]
                .iter()
                .position(|&x| x == '\n')
                .map_or(c.len(), |p| i + p);
            blank(&mut out, i, end);
            i = end;
        } else if c[i] == '/' && next == Some('*') {
            let (mut depth, mut j) = (1, i + 2);
            while j < c.len() && depth > 0 {
                if c[j] == '/' && c.get(j + 1) == Some(&'*') {
                    depth += 1;
                    j += 2;
                } else if c[j] == '*' && c.get(j + 1) == Some(&'/') {
                    depth -= 1;
                    j += 2;
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j);
            i = j;
        } else if c[i] == 'r'
            && (i == 0 || !ident(c[i - 1]) || (c[i - 1] == 'b' && (i < 2 || !ident(c[i - 2]))))
            && matches!(next, Some('"') | Some('#'))
        {
            // A raw string `r"…"`, `r#"…"#`, … (or an identifier `r#ident`).
            let hashes = c[i + 1..].iter().take_while(|&&x| x == '#').count();
            if c.get(i + 1 + hashes) != Some(&'"') {
                i += 1;
                continue;
            }
            let mut j = i + 2 + hashes;
            while j < c.len() {
                if c[j] == '"'
                    && c[j + 1..]
                        .iter()
                        .take(hashes)
                        .filter(|&&x| x == '#')
                        .count()
                        == hashes
                {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            blank(&mut out, i, j);
            i = j;
        } else if c[i] == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                j += if c[j] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, i, j + 1);
            i = j + 1;
        } else if c[i] == '\'' {
            // A character literal ('x', '\n', '\u{..}') or a lifetime/label.
            if next == Some('\\') {
                // The escaped character, then the closing quote.
                let end = c[i + 3..]
                    .iter()
                    .position(|&x| x == '\'')
                    .map_or(c.len(), |p| i + 3 + p);
                blank(&mut out, i, end + 1);
                i = end + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                blank(&mut out, i, i + 3);
                i += 3;
            } else {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out.into_iter().collect()
}

/// A token of blanked-out source: an identifier (`$crate` included) or
/// one punctuation character (`::` as one token), with its line.
fn tokens(text: &str) -> Vec<(String, usize)> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch.is_alphanumeric() || ch == '_' || (ch == '$' && c.get(i + 1) == Some(&'c')) {
            let start = i;
            i += 1;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push((c[start..i].iter().collect(), line));
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push(("::".into(), line));
            i += 2;
        } else {
            out.push((ch.to_string(), line));
            i += 1;
        }
    }
    out
}

/// The first segment of every path a `{ … }` group starting at `toks[at]`
/// names (`{a, b::c, d::{e, f}}`: a, b, d), and the index past the group.
fn group_heads(toks: &[(String, usize)], at: usize) -> (Vec<(String, usize)>, usize) {
    let mut heads = Vec::new();
    let (mut depth, mut i, mut expect_head) = (0, at, true);
    while i < toks.len() {
        let t = toks[i].0.as_str();
        match t {
            "{" => {
                depth += 1;
                expect_head = depth == 1;
            }
            "}" => {
                depth -= 1;
                if depth == 0 {
                    return (heads, i + 1);
                }
            }
            "," if depth == 1 => expect_head = true,
            _ if expect_head && depth == 1 => {
                heads.push(toks[i].clone());
                expect_head = false;
            }
            _ => {}
        }
        i += 1;
    }
    (heads, i)
}

/// Every use of a crate-root name in a file at `depth` below the root:
/// `crate::x`, `$crate::x`, `crate::{x, y::z}`, and `super::…::x` where
/// the `super`s climb to the root (inline `mod m { … }` blocks count as
/// one level each). `self` in a group names the root itself and is left
/// out.
fn root_uses(text: &str, depth: usize) -> Vec<RootUse> {
    let toks = tokens(&blank_out(text));
    let mut out = Vec::new();
    let mut push = |name: &str, line: usize| {
        if name != "self" {
            out.push(RootUse {
                line,
                name: name.to_string(),
            });
        }
    };
    // Brace depth, and the brace depths at which inline modules opened.
    let (mut braces, mut mods): (usize, Vec<usize>) = (0, Vec::new());
    let is = |i: usize, s: &str| toks.get(i).is_some_and(|t| t.0 == s);
    let mut i = 0;
    while i < toks.len() {
        let (t, line) = (&toks[i].0, toks[i].1);
        match t.as_str() {
            "{" => {
                if i >= 2 && toks[i - 2].0 == "mod" {
                    mods.push(braces);
                }
                braces += 1;
            }
            "}" => {
                braces = braces.saturating_sub(1);
                if mods.last() == Some(&braces) {
                    mods.pop();
                }
            }
            "crate" | "$crate" if is(i + 1, "::") && !(i > 0 && is(i - 1, "::")) => {
                if is(i + 2, "{") {
                    let (heads, end) = group_heads(&toks, i + 2);
                    for (h, l) in heads {
                        push(&h, l);
                    }
                    i = end;
                    continue;
                } else if let Some(n) = toks.get(i + 2) {
                    push(&n.0, line);
                }
            }
            "super" if !(i > 0 && is(i - 1, "::")) => {
                let mut k = i;
                let mut ups = 0;
                while is(k, "super") && is(k + 1, "::") {
                    ups += 1;
                    k += 2;
                }
                if ups > 0 && ups >= depth + mods.len() {
                    if is(k, "{") {
                        let (heads, end) = group_heads(&toks, k);
                        for (h, l) in heads {
                            push(&h, l);
                        }
                        i = end;
                        continue;
                    } else if let Some(n) = toks.get(k) {
                        push(&n.0, line);
                    }
                }
                i = k.max(i + 1);
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Names of the `#[macro_export]` macros a text defines (they live at the
/// crate root: `crate::name!` uses the module that defines them).
fn exported_macros(text: &str) -> Vec<String> {
    let toks = tokens(&blank_out(text));
    let mut out = Vec::new();
    for w in toks.windows(7) {
        let s: Vec<&str> = w.iter().map(|t| t.0.as_str()).collect();
        if s[..5] == ["#", "[", "macro_export", "]", "macro_rules"] && s[5] == "!" {
            out.push(s[6].to_string());
        }
    }
    out
}

/// The module graph's edges of `sources` (uses of a module's own items
/// left out), and the problems met on the way (a root name that is
/// neither a module nor an exported macro).
fn edges(sources: &[Source]) -> (Vec<Edge>, Vec<String>) {
    let modules: BTreeSet<&str> = sources
        .iter()
        .filter(|s| s.depth > 0)
        .map(|s| s.module.as_str())
        .collect();
    let mut macros: BTreeMap<String, String> = BTreeMap::new();
    for s in sources {
        for m in exported_macros(&s.text) {
            macros.insert(m, s.module.clone());
        }
    }
    let (mut out, mut problems) = (Vec::new(), Vec::new());
    for s in sources.iter().filter(|s| s.depth > 0) {
        for u in root_uses(&s.text, s.depth) {
            let place = format!("{}:{}", s.name, u.line);
            let to = if modules.contains(u.name.as_str()) || layer(&u.name).is_some() {
                u.name.clone()
            } else if let Some(m) = macros.get(&u.name) {
                m.clone()
            } else {
                problems.push(format!(
                    "{place}: `crate::{}` is neither a module nor an exported macro",
                    u.name
                ));
                continue;
            };
            if to != s.module {
                out.push(Edge {
                    from: s.module.clone(),
                    to,
                    place,
                });
            }
        }
    }
    (out, problems)
}

/// A cycle of the graph `edges` makes, as `a -> b (place) -> … -> a`, if
/// there is one.
fn find_cycle(edges: &[Edge]) -> Option<String> {
    let mut next: BTreeMap<&str, Vec<&Edge>> = BTreeMap::new();
    for e in edges {
        next.entry(e.from.as_str()).or_default().push(e);
    }
    // Depth-first search: 0 unvisited, 1 on the stack, 2 done.
    fn visit<'a>(
        m: &'a str,
        next: &BTreeMap<&'a str, Vec<&'a Edge>>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a Edge>,
    ) -> Option<String> {
        state.insert(m, 1);
        for e in next.get(m).into_iter().flatten() {
            match state.get(e.to.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path
                        .iter()
                        .position(|p| p.from == e.to)
                        .unwrap_or(path.len());
                    let mut s = e.to.clone();
                    for p in path[start..].iter().chain(std::iter::once(e)) {
                        s += &format!(" -> {} ({})", p.to, p.place);
                    }
                    return Some(s);
                }
                0 => {
                    path.push(e);
                    if let Some(c) = visit(&e.to, next, state, path) {
                        return Some(c);
                    }
                    path.pop();
                }
                _ => {}
            }
        }
        state.insert(m, 2);
        None
    }
    let mut state = BTreeMap::new();
    let starts: Vec<&str> = next.keys().copied().collect();
    for m in starts {
        if state.get(m).copied().unwrap_or(0) == 0
            && let Some(c) = visit(m, &next, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// Everything wrong with the layering of `sources`: undeclared modules,
/// edges against the order (with file:line), a cycle.
fn check(sources: &[Source]) -> Vec<String> {
    let mut out = Vec::new();
    let modules: BTreeSet<&str> = sources
        .iter()
        .filter(|s| s.depth > 0)
        .map(|s| s.module.as_str())
        .collect();
    for m in &modules {
        if layer(m).is_none() {
            out.push(format!(
                "module `{m}` is not in the declared order (tests/layers.rs LAYERS, lib.rs)"
            ));
        }
    }
    let (edges, problems) = edges(sources);
    out.extend(problems);
    for e in &edges {
        if let (Some(a), Some(b)) = (layer(&e.from), layer(&e.to))
            && b >= a
        {
            let how = if a == b {
                "its own layer"
            } else {
                "a higher layer"
            };
            out.push(format!(
                "{}: {} -> {} goes against the declared order ({} is in {how})",
                e.place, e.from, e.to, e.to
            ));
        }
    }
    if let Some(c) = find_cycle(&edges) {
        out.push(format!("the module graph has a cycle: {c}"));
    }
    out
}

/// A source attributed from its path relative to `src` (`a.rs`,
/// `a/mod.rs`, `a/b.rs`, `lib.rs`).
fn source(rel: &Path, text: String) -> Source {
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let first = parts[0].trim_end_matches(".rs").to_string();
    let mut depth = parts.len();
    if parts.last().is_some_and(|p| p == "mod.rs") {
        depth -= 1;
    }
    if first == "lib" && parts.len() == 1 {
        depth = 0;
    }
    Source {
        name: format!("src/{}", parts.join("/")),
        module: first,
        depth,
        text,
    }
}

/// Every `.rs` file of the library, attributed.
fn library() -> Vec<Source> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut dirs = vec![root.clone()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).expect("src is readable") {
            let p = e.expect("a directory entry").path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).expect("a source file is UTF-8");
            source(p.strip_prefix(&root).expect("under src"), text)
        })
        .collect()
}

#[test]
fn modules_respect_the_declared_order() {
    let problems = check(&library());
    assert!(
        problems.is_empty(),
        "the module layering is broken:\n  {}\n(declared order: {})",
        problems.join("\n  "),
        order_text()
    );
}

#[test]
fn lib_rs_documents_the_declared_order() {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"))
        .expect("lib.rs");
    let doc: String = lib
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("//!"))
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        doc.contains(&order_text()),
        "lib.rs's documentation must list the layers as\n{}",
        order_text()
    );
}

fn sample(path: &str, text: &str) -> Source {
    source(Path::new(path), text.to_string())
}

/// The parser finds every form of path, and nothing in comments, strings
/// or characters.
#[test]
fn parser_finds_every_form_and_skips_comments_and_strings() {
    let text = r####"
use crate::math::Real;
use crate::{rng::Rng, world::{World, Obstacle}, self};
use super::frf;
pub(crate) fn f<'a>(x: &'a str) -> crate::geometry::Ellipse {
    let c = '"'; let d = '\''; let e = b'{';
    let v = crate::formation::spline(x);
    // use crate::scenario::X;
    /* crate::scenario /* nested */ crate::scenario */
    let s = "crate::scenario \" crate::scenario";
    let r = r#"crate::scenario "# ;
    ::std::vec::Vec::<u8>::new();
    crate::declare_params! { x }
}
/// Doc: [`crate::scenario::Scenario`].
macro_rules! m { () => { $crate::params::Range } }
mod tests {
    use super::*;
    use super::super::orca::X;
    mod deep { use super::super::super::{robot, planner::Y}; }
}
"####;
    let uses = root_uses(text, 1);
    let names: Vec<(&str, usize)> = uses.iter().map(|u| (u.name.as_str(), u.line)).collect();
    assert_eq!(
        names,
        [
            ("math", 2),
            ("rng", 3),
            ("world", 3),
            ("frf", 4),
            ("geometry", 5),
            ("formation", 7),
            ("declare_params", 13),
            ("params", 16),
            ("orca", 19),
            ("robot", 20),
            ("planner", 20),
        ]
    );
    // Deeper files need more `super`s to reach the root.
    assert!(root_uses("use super::x; mod t { use super::super::y; }", 2).is_empty());
    let macros = exported_macros("#[macro_export]\nmacro_rules! declare_params { () => {} }");
    assert_eq!(macros, ["declare_params"]);
}

/// A forbidden import is reported with its file, line and edge; a
/// sideways edge too; an exported macro resolves to its module.
#[test]
fn forbidden_imports_are_reported() {
    let sources = [
        sample(
            "params.rs",
            "#[macro_export]\nmacro_rules! declare_params {}\n",
        ),
        sample("scenario/mod.rs", "crate::declare_params! {}\n"),
        sample("math.rs", "\n\nuse crate::scenario::Problem;\n"),
        sample(
            "world/map.rs",
            "fn f() -> crate::robot::RobotParams { todo!() }\n",
        ),
        sample("robot/mod.rs", "use crate::math::Real;\n"),
    ];
    let problems = check(&sources);
    let joined = problems.join("\n");
    assert!(
        joined.contains("src/math.rs:3: math -> scenario goes against the declared order"),
        "{joined}"
    );
    assert!(
        joined.contains("src/world/map.rs:1: world -> robot goes against the declared order (robot is in its own layer)"),
        "{joined}"
    );
    assert_eq!(problems.len(), 2, "{joined}");
    let undeclared = check(&[sample("extra.rs", "use crate::math::Real;")]);
    assert!(undeclared[0].contains("module `extra` is not in the declared order"));
    let unknown = check(&[sample("sim/mod.rs", "crate::nothing();")]);
    assert!(unknown[0].contains("src/sim/mod.rs:1: `crate::nothing` is neither"));
}

/// The cycle search finds a cycle that the order check alone would not
/// name as such.
#[test]
fn cycles_are_reported() {
    let e = |from: &str, to: &str, place: &str| Edge {
        from: from.into(),
        to: to.into(),
        place: place.into(),
    };
    let cyclic = [
        e("methods", "sim", "a.rs:1"),
        e("sim", "metrics", "b.rs:2"),
        e("metrics", "methods", "c.rs:3"),
        e("render", "sim", "d.rs:4"),
    ];
    assert_eq!(
        find_cycle(&cyclic).as_deref(),
        Some("methods -> sim (a.rs:1) -> metrics (b.rs:2) -> methods (c.rs:3)")
    );
    assert_eq!(find_cycle(&cyclic[1..]), None);
}

/// Known edges of the real tree are found, so an empty problem list means
/// the parser read the sources.
#[test]
fn parser_finds_known_edges_of_the_tree() {
    let lib = library();
    assert!(lib.len() > 50, "{} files", lib.len());
    let (edges, problems) = edges(&lib);
    assert!(problems.is_empty(), "{problems:?}");
    let has = |from: &str, to: &str| edges.iter().any(|e| e.from == from && e.to == to);
    for (from, to) in [
        ("methods", "formation"),
        ("methods", "planner"),
        ("sim", "methods"),
        ("scenario", "params"),
        ("robot", "params"),
        ("render", "output"),
    ] {
        assert!(has(from, to), "no edge {from} -> {to} found");
    }
}
