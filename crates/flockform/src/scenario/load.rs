//! Reading scenarios: built-ins and generators by name, files (size
//! limits, plain TOML messages), ROS maps, and `[[groups]]` inheriting the
//! top-level tables.

use super::*;
use crate::world::World;
use crate::world::map::{MapError, OccupancyMap};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

/// A built-in scenario written as a TOML file: its name and source (the
/// generators are in [`generators::GENERATORS`]).
pub struct Builtin {
    /// Name as the CLI spells it.
    pub name: &'static str,
    /// The scenario file.
    pub source: &'static str,
}

/// The built-in scenario files, embedded in the binary.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "open-field",
        source: include_str!("../../../../scenarios/open-field.toml"),
    },
    Builtin {
        name: "corridor",
        source: include_str!("../../../../scenarios/corridor.toml"),
    },
    Builtin {
        name: "hairpin",
        source: include_str!("../../../../scenarios/hairpin.toml"),
    },
    Builtin {
        name: "crossing",
        source: include_str!("../../../../scenarios/crossing.toml"),
    },
];

/// Name of the default built-in scenario.
pub const DEFAULT_SCENARIO: &str = "tunnel";

/// Looks up a built-in scenario file by name.
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// One entry of the built-in catalogue (generators and files).
#[derive(Clone, Debug)]
pub struct BuiltinInfo {
    /// Name as the CLI spells it.
    pub name: &'static str,
    /// One-line description.
    pub description: String,
    /// Generator parameters (empty for scenario files).
    pub params: &'static [generators::ParamDoc],
    /// Rules between generator parameters (empty for scenario files).
    pub rules: &'static [generators::Rule],
}

/// Every built-in scenario in listing order; the first is the default.
pub fn catalog() -> Vec<BuiltinInfo> {
    let mut v: Vec<BuiltinInfo> = generators::GENERATORS
        .iter()
        .map(|g| BuiltinInfo {
            name: g.name,
            description: g.description.into(),
            params: g.params,
            rules: g.rules,
        })
        .collect();
    for b in BUILTINS {
        let description = parse(b.source, b.name)
            .map(|sc| sc.description)
            .unwrap_or_default();
        v.push(BuiltinInfo {
            name: b.name,
            description,
            params: &[],
            rules: &[],
        });
    }
    v
}

/// Names of every built-in scenario, comma separated (for messages).
pub(super) fn builtin_names() -> String {
    catalog()
        .iter()
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Generates a built-in scenario: a generator with `params` (NAME, VALUE)
/// applied to its defaults and random content drawn from `seed`, or a
/// built-in file (which takes no parameters) with its seed set to `seed`.
/// The result is validated.
pub fn generate(
    name: &str,
    params: &[(String, String)],
    seed: u64,
) -> Result<Scenario, ScenarioError> {
    generate_opt(name, params, Some(seed))
}

fn generate_opt(
    name: &str,
    params: &[(String, String)],
    seed: Option<u64>,
) -> Result<Scenario, ScenarioError> {
    if let Some(g) = generators::generator(name) {
        return g.generate(params, seed.unwrap_or(1));
    }
    let Some(b) = builtin(name) else {
        return Err(ScenarioError::UnknownBuiltin {
            name: name.into(),
            available: builtin_names(),
        });
    };
    if let Some((k, _)) = params.first() {
        return Err(no_params(name, k));
    }
    let mut sc = parse(b.source, &format!("builtin:{}", b.name))?;
    if let Some(s) = seed {
        sc.seed = s;
    }
    Ok(sc)
}

pub(super) fn no_params(scenario: &str, name: &str) -> ScenarioError {
    ScenarioError::UnknownParam {
        scenario: scenario.into(),
        name: name.into(),
        valid: format!(
            "none (`{scenario}` has no parameters; generators with parameters are: {})",
            generators::GENERATORS
                .iter()
                .map(|g| g.name)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Largest scenario file `load` reads, bytes (16 MiB).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// Reads a UTF-8 text file of at most `limit` bytes. Refuses, with a
/// message saying why, what is not a regular file (a folder, a device such
/// as /dev/zero, a FIFO, a socket) and files over the limit, so reading
/// never blocks or grows without bound.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(std::io::Error::from(std::io::ErrorKind::IsADirectory));
    }
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "not a regular file (a device, FIFO or socket); give a file",
        ));
    }
    let too_big = || {
        std::io::Error::other(format!(
            "the file is larger than the {} MiB limit",
            limit >> 20
        ))
    };
    if meta.len() > limit {
        return Err(too_big());
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(too_big());
    }
    Ok(text)
}

/// Loads a scenario from a file path, or a built-in by name when no such
/// file exists. Returns the scenario and the label used in messages.
pub fn load(arg: &str) -> Result<(Scenario, String), ScenarioError> {
    load_with(arg, &[], None)
}

/// When `path` names a file (or a link, so a dangling link or a link loop
/// is reported as what it is rather than as a missing file): its text and
/// label; generator parameters are refused for a file.
pub(super) fn file_text(
    path: &Path,
    params: &[(String, String)],
) -> Option<Result<(String, String), ScenarioError>> {
    path.symlink_metadata().ok()?;
    let label = path.display().to_string();
    if path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"))
    {
        return Some(Err(ScenarioError::MapNotScenario { path: label }));
    }
    if let Some((k, _)) = params.first() {
        return Some(Err(no_params(&label, k)));
    }
    Some(
        read_text(path, MAX_SCENARIO_BYTES)
            .map(|text| (text, label))
            .map_err(|e| ScenarioError::Io {
                path: path.into(),
                source: e,
            }),
    )
}

/// [`load`] with generator parameters and a seed: a generator draws its
/// random content from `seed` (default 1). Files take no parameters; their
/// seed is left to [`Scenario::with`].
pub fn load_with(
    arg: &str,
    params: &[(String, String)],
    seed: Option<u64>,
) -> Result<(Scenario, String), ScenarioError> {
    let path = Path::new(arg);
    if let Some(read) = file_text(path, params) {
        let (text, label) = read?;
        return Ok((parse_at(&text, &label, path.parent())?, label));
    }
    if generators::generator(arg).is_some() || builtin(arg).is_some() {
        return Ok((generate_opt(arg, params, seed)?, format!("builtin:{arg}")));
    }
    Err(not_found(arg))
}

/// `arg` is neither a file nor a built-in: a missing file when it looks
/// like a path, else an unknown built-in naming the ones there are.
pub(super) fn not_found(arg: &str) -> ScenarioError {
    if arg.ends_with(".toml") || arg.contains('/') {
        ScenarioError::Io {
            path: arg.into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        }
    } else {
        ScenarioError::UnknownBuiltin {
            name: arg.into(),
            available: builtin_names(),
        }
    }
}

/// [`load_with`] with a scene perturbation: `perturb` (m, in [0, 0.5])
/// overrides a file's own `perturb`; a generator also moves its widths
/// ([`generators::Generator::generate_perturbed`]) and returns the scene
/// already perturbed. A file's perturbation is applied with its final
/// seed, after overrides: see [`Scenario::perturbed`] (validation and
/// [`build_world`] apply it too).
pub fn load_perturbed(
    arg: &str,
    params: &[(String, String)],
    seed: Option<u64>,
    perturb: Option<f64>,
) -> Result<(Scenario, String), ScenarioError> {
    let s = perturb.unwrap_or(0.0);
    if !Path::new(arg).exists()
        && s != 0.0
        && let Some(g) = generators::generator(arg)
    {
        let sc = g.generate_perturbed(params, seed.unwrap_or(1), s)?;
        return Ok((sc, format!("builtin:{arg}")));
    }
    let (mut sc, label) = load_with(arg, params, seed)?;
    if let Some(s) = perturb {
        sc.perturb = s;
    }
    Ok((sc, label))
}

/// Keys whose value is one point or size `[x, y]`, and keys whose value is
/// a list of them.
const PAIR_KEYS: &[&str] = &["min", "max", "position", "center", "size"];
const PAIR_LIST_KEYS: &[&str] = &["points", "waypoints"];
/// Other keys of fixed-length arrays, with their length (serde would drop
/// extra numbers silently too).
const FIXED_LEN_KEYS: &[(&str, usize)] = &[("w_sens", 8)];

/// Points and sizes with more than two numbers (serde reads the first two
/// and would drop the rest silently): one problem per such array.
fn pair_lengths(text: &str) -> Vec<Problem> {
    fn walk(v: &toml::Value, path: &str, key: &str, out: &mut Vec<Problem>) {
        let bad = |path: String, n: usize| Problem {
            path,
            line: None,
            message: format!("has {n} numbers; a point or size is exactly [x, y]"),
            hint: "write two numbers, [x, y] (the world is planar)".into(),
        };
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(v, &p, k, out);
                }
            }
            toml::Value::Array(a) if PAIR_KEYS.contains(&key) && a.len() != 2 => {
                out.push(bad(path.to_string(), a.len()));
            }
            toml::Value::Array(_) if PAIR_KEYS.contains(&key) => {}
            toml::Value::Array(a)
                if let Some((_, n)) = FIXED_LEN_KEYS.iter().find(|(k, _)| *k == key)
                    && a.len() != *n =>
            {
                out.push(Problem {
                    path: path.to_string(),
                    line: None,
                    message: format!("has {} numbers; `{key}` is exactly {n}", a.len()),
                    hint: format!("write {n} numbers, one per sensor, node 0 (front) first"),
                });
            }
            toml::Value::Array(a) if PAIR_LIST_KEYS.contains(&key) => {
                for (i, q) in a.iter().enumerate() {
                    if let toml::Value::Array(q) = q
                        && q.len() != 2
                    {
                        out.push(bad(format!("{path}[{i}]"), q.len()));
                    }
                }
            }
            toml::Value::Array(a) => {
                for (i, q) in a.iter().enumerate() {
                    walk(q, &format!("{path}[{i}]"), key, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(t) = text.parse::<toml::Table>() {
        walk(&toml::Value::Table(t), "", "", &mut out);
    }
    out
}

/// A TOML/serde message in the user's words: Rust type names become what
/// a file holds ("expected usize" → "expected a whole number, 0 or more"),
/// and a date/time value (read as a map) is called one. `at` is the text
/// at the error's place.
fn plain_message(msg: &str, at: &str) -> String {
    let b = at.trim_start().as_bytes();
    let digits =
        |r: std::ops::Range<usize>| b.len() >= r.end && b[r].iter().all(u8::is_ascii_digit);
    let datetime =
        (digits(0..4) && b.get(4) == Some(&b'-')) || (digits(0..2) && b.get(2) == Some(&b':'));
    let mut m = msg.to_string();
    if datetime {
        m = m.replace("invalid type: map", "invalid type: a TOML date/time");
    }
    for (rust, plain) in [
        ("invalid type: map", "invalid type: a table"),
        ("invalid type: sequence", "invalid type: an array"),
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected u64", "expected a whole number, 0 or more"),
        ("expected u32", "expected a whole number, 0 or more"),
        ("expected u16", "expected a whole number, 0 or more"),
        ("expected u8", "expected a whole number, 0 or more"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected a sequence", "expected an array, [a, b, …]"),
        ("expected a borrowed string", "expected a string"),
        ("integer `", "whole number `"),
        ("floating point `", "number `"),
    ] {
        m = m.replace(rust, plain);
    }
    m
}

/// Parses and validates scenario text; `label` names it in messages. A
/// `[world] map` is read relative to the working folder.
pub fn parse(text: &str, label: &str) -> Result<Scenario, ScenarioError> {
    parse_at(text, label, None)
}

/// [`parse`] for the text of a file in folder `base`: a relative
/// `[world] map` path is read relative to it.
pub fn parse_at(text: &str, label: &str, base: Option<&Path>) -> Result<Scenario, ScenarioError> {
    parse_built(text, label, base).map(|(sc, _)| sc)
}

/// [`parse_at`], keeping the world its validation built (for the scene
/// that runs: perturbed when `perturb` is set).
pub(super) fn parse_built(
    text: &str,
    label: &str,
    base: Option<&Path>,
) -> Result<(Scenario, World), ScenarioError> {
    let sc = parse_unchecked(text, label, base)?;
    let (problems, world) = validate_built(&sc);
    match world {
        Some(w) if problems.is_empty() => Ok((sc, w)),
        _ => Err(located(text, label, problems)),
    }
}

/// Parses scenario text up to validation: TOML and schema errors, group
/// tables inherited, points of two numbers and the map read; those
/// problems come back with their places.
fn parse_unchecked(
    text: &str,
    label: &str,
    base: Option<&Path>,
) -> Result<Scenario, ScenarioError> {
    let sc: Scenario = toml::from_str(text).map_err(|e| {
        let place = e.span().map(|s| s.start);
        let place = obstacle_error_place(text, place).or(place);
        let line = place.map(|s| locate::line_col(text, s));
        let at = e.span().and_then(|s| text.get(s)).unwrap_or("");
        let msg = plain_message(e.message().trim(), at);
        let hint = if msg.contains("unknown field") {
            "remove the field or fix its spelling; `flockform scenarios show open-field` prints every field".into()
        } else if msg.contains("missing field") {
            "add the field; `flockform scenarios show open-field` shows a complete file".into()
        } else if msg.contains("invalid length") {
            "points and sizes take exactly two numbers, [x, y]".into()
        } else if msg.contains("unknown variant") {
            "use one of the listed names".into()
        } else if msg.contains("invalid value") {
            "the value does not fit the field (e.g. a negative count); `flockform params` lists every field's range".into()
        } else if msg.contains("invalid type") {
            "give the value the type the schema expects (numbers as 1.0, points as [x, y])".into()
        } else {
            "fix the TOML syntax at this place".into()
        };
        ScenarioError::Invalid { file: label.into(), problems: vec![Problem { path: String::new(), line, message: msg, hint }] }
    })?;
    let mut sc = if sc.groups.is_empty() {
        sc
    } else {
        inherit_group_tables(text)
            .and_then(|v| Scenario::deserialize(v).ok())
            .unwrap_or(sc)
    };
    let mut problems = pair_lengths(text);
    if problems.is_empty()
        && let Err(p) = attach_map(&mut sc, base)
    {
        problems.push(p);
    }
    if !problems.is_empty() {
        return Err(located(text, label, problems));
    }
    Ok(sc)
}

/// Where a schema error inside `[[world.obstacles]]` is: serde reads an
/// obstacle (tagged by `kind`) through a buffer that forgets places, so the
/// error itself points at the first obstacle. Each obstacle is read again
/// alone; the first that fails is the one at fault, and within it the key
/// the message names (an unknown field), or the point that has not two
/// numbers, or else the obstacle's own header. `None`: the error's place
/// `at` is not an obstacle's start, or no obstacle fails alone (the error
/// is elsewhere, and its own place stands).
fn obstacle_error_place(text: &str, at: Option<usize>) -> Option<usize> {
    let doc: toml::Table = toml::from_str(text).ok()?;
    let obstacles = doc.get("world")?.get("obstacles")?.as_array()?;
    let starts: Vec<Option<usize>> = (0..obstacles.len())
        .map(|k| locate::locate(text, &format!("world.obstacles[{k}]")))
        .collect();
    if !starts.contains(&at) {
        return None;
    }
    let (i, o, err) = obstacles.iter().enumerate().find_map(|(i, o)| {
        let err = o.clone().try_into::<ObstacleSpec>().err()?;
        Some((i, o, err))
    })?;
    let path = format!("world.obstacles[{i}]");
    let table = o.as_table()?;
    let message = err.message();
    let not_two = |v: &toml::Value| v.as_array().is_some_and(|a| a.len() != 2);
    let key = if let Some(name) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next())
    {
        Some(name.to_string())
    } else {
        table.iter().find_map(|(k, v)| {
            let a = v.as_array()?;
            if a.iter().all(|x| x.is_float() || x.is_integer()) {
                return not_two(v).then(|| k.clone());
            }
            let j = a.iter().position(not_two)?;
            Some(format!("{k}[{j}]"))
        })
    };
    let full = key.map_or(path.clone(), |k| format!("{path}.{k}"));
    locate::locate(text, &full).or_else(|| locate::locate(text, &path))
}

/// Problems of scenario text `label` with their lines and columns.
fn located(text: &str, label: &str, mut problems: Vec<Problem>) -> ScenarioError {
    {
        for p in &mut problems {
            // A group's field it did not write comes from the top level.
            let found = locate::locate(text, &p.path).or_else(|| {
                let rest = p.path.strip_prefix("groups[")?;
                locate::locate(text, &rest[rest.find("].")? + 2..])
            });
            p.line = found.map(|o| locate::line_col(text, o));
        }
    }
    ScenarioError::Invalid {
        file: label.into(),
        problems,
    }
}

/// Reads the scenario's `[world] map`, if it names one and it is not read
/// yet: a relative path is taken relative to `base` (the scenario file's
/// folder; `None`: the working folder) and replaced by the absolute path,
/// so the scenario written next to a run's outputs still finds the map.
/// A map that cannot be read is a problem at `world.map` naming the map
/// file, the place in it and the fix.
pub fn attach_map(sc: &mut Scenario, base: Option<&Path>) -> Result<(), Problem> {
    let Some(name) = &sc.world.map else {
        return Ok(());
    };
    if sc.world.loaded_map.is_some() {
        return Ok(());
    }
    let mut path = std::path::PathBuf::from(name);
    if path.is_relative()
        && let Some(b) = base
    {
        path = b.join(path);
    }
    let path = std::path::absolute(&path).unwrap_or(path);
    sc.world.map = Some(path.display().to_string());
    let map = OccupancyMap::load(&path).map_err(map_problem)?;
    sc.world.loaded_map = Some(Arc::new(map));
    Ok(())
}

/// A map that cannot be read, as a problem at `world.map`.
fn map_problem(e: MapError) -> Problem {
    Problem {
        path: "world.map".into(),
        line: None,
        message: e.to_string(),
        hint: e.hint,
    }
}

/// The scenario's map: as read by [`attach_map`], or read now.
pub(super) fn scenario_map(w: &WorldSpec) -> Option<Result<Arc<OccupancyMap>, Problem>> {
    let name = w.map.as_ref()?;
    Some(match &w.loaded_map {
        Some(m) => Ok(m.clone()),
        None => OccupancyMap::load(Path::new(name))
            .map(Arc::new)
            .map_err(map_problem),
    })
}

/// The scenario text as a TOML value whose `[[groups]]` entries hold the
/// top-level tables they inherit ([`GROUP_INHERITED`]), merged field by
/// field under their own (a group's values win).
fn inherit_group_tables(text: &str) -> Option<toml::Value> {
    let mut doc: toml::Table = toml::from_str(text).ok()?;
    let top: Vec<(String, toml::Value)> = GROUP_INHERITED
        .iter()
        .filter_map(|&k| doc.get(k).map(|v| (k.to_string(), v.clone())))
        .collect();
    if let Some(toml::Value::Array(groups)) = doc.get_mut("groups") {
        for g in groups.iter_mut() {
            let toml::Value::Table(g) = g else { continue };
            // A table the group leaves out stays out (it resolves to the
            // top level's); one it writes gets the top level's other fields.
            for (k, v) in &top {
                if let Some(own) = g.remove(k) {
                    g.insert(k.clone(), merge_under(v.clone(), own));
                }
            }
        }
    }
    Some(toml::Value::Table(doc))
}

/// `own` laid over `base`: tables merge key by key, anything else is replaced.
fn merge_under(base: toml::Value, own: toml::Value) -> toml::Value {
    match (base, own) {
        (toml::Value::Table(mut b), toml::Value::Table(o)) => {
            for (k, v) in o {
                let m = match b.remove(&k) {
                    Some(bv) => merge_under(bv, v),
                    None => v,
                };
                b.insert(k, m);
            }
            toml::Value::Table(b)
        }
        (_, o) => o,
    }
}

impl Scenario {
    /// A scenario on the ROS map `map` (a `map_server` YAML path) from
    /// `start` to `goal`, everything else defaulted: 15 agents, `mdrrf-ls`,
    /// route guidance, named after the map file. Headings that are `None`
    /// are the bearing from the start to the goal. Not yet read or
    /// checked: call [`attach_map`] and [`check`].
    pub fn on_map(
        map: &str,
        start: ([f64; 2], Option<f64>),
        goal: ([f64; 2], Option<f64>),
    ) -> Scenario {
        let stem = Path::new(map)
            .file_stem()
            .map_or("map".into(), |s| s.to_string_lossy().into_owned());
        let name: String = stem
            .chars()
            .map(|ch| {
                if ch.is_alphanumeric() || matches!(ch, '-' | '_') {
                    ch
                } else {
                    '_'
                }
            })
            .take(100)
            .collect();
        let bearing = bearing_deg(start.0, goal.0);
        let mut sc: Scenario = toml::from_str(
            "[world]\n[start]\nposition = [0.0, 0.0]\n[goal]\nposition = [0.0, 0.0]\n",
        )
        .expect("the built-in minimal scenario parses");
        sc.name = if name.is_empty() { "map".into() } else { name };
        sc.description = format!("the ROS map {map}");
        sc.world.map = Some(map.into());
        sc.start = Some(PoseSpec {
            position: start.0,
            heading_deg: start.1.unwrap_or(bearing),
        });
        sc.goal = Some(GoalSpec {
            position: goal.0,
            heading_deg: goal.1.unwrap_or(bearing),
            radius: 0.05,
        });
        sc
    }
}
