//! Scenario files: schema, loading with full validation, built-in
//! scenarios, and building a [`Simulation`] from a scenario.
//!
//! Loading never panics: syntax and schema errors (unknown field, wrong
//! type) come from the TOML parser with their place; semantic checks
//! (ranges, NaN, geometry, impossible starts) run in one pass and report
//! every problem at once, each with line, column and a hint.

mod error;
pub mod generators;
mod locate;
mod schema;

pub use error::{Problem, ScenarioError};
pub use schema::*;

use crate::geometry::polygon_area;
use crate::guidance::{ClearanceGrid, GuidanceMode, NoRoute, RouteGuide, SearchSpec};
use crate::math::{Aabb, Pose, Real, Vec2, rotate, v2};
use crate::methods::drive::DriveParams;
use crate::methods::{GroupMethod, MethodArgs, frf::nominal_layout, method_names};
use crate::params::{ParamInfo, param};
use crate::rng::Rng;
use crate::sim::{Group, SimConfig, SimSetup, Simulation};
use crate::world::map::{Cell, MapError, OccupancyMap};
use crate::world::{Obstacle, World};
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
fn builtin_names() -> String {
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

fn no_params(scenario: &str, name: &str) -> ScenarioError {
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

/// [`load`] with generator parameters and a seed: a generator draws its
/// random content from `seed` (default 1). Files take no parameters; their
/// seed is left to [`Scenario::with`].
pub fn load_with(
    arg: &str,
    params: &[(String, String)],
    seed: Option<u64>,
) -> Result<(Scenario, String), ScenarioError> {
    let path = Path::new(arg);
    // `symlink_metadata` so a dangling link or a link loop is reported as
    // what it is rather than as a missing file.
    if path.symlink_metadata().is_ok() {
        let label = path.display().to_string();
        if let Some((k, _)) = params.first() {
            return Err(no_params(&label, k));
        }
        let text = read_text(path, MAX_SCENARIO_BYTES).map_err(|e| ScenarioError::Io {
            path: path.into(),
            source: e,
        })?;
        return Ok((parse_at(&text, &label, path.parent())?, label));
    }
    if generators::generator(arg).is_some() || builtin(arg).is_some() {
        return Ok((generate_opt(arg, params, seed)?, format!("builtin:{arg}")));
    }
    if arg.ends_with(".toml") || arg.contains('/') {
        Err(ScenarioError::Io {
            path: path.into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        })
    } else {
        Err(ScenarioError::UnknownBuiltin {
            name: arg.into(),
            available: builtin_names(),
        })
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
    let sc: Scenario = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| locate::line_col(text, s.start));
        let at = e.span().and_then(|s| text.get(s)).unwrap_or("");
        let msg = plain_message(e.message().trim(), at);
        let hint = if msg.contains("unknown field") {
            "remove the field or fix its spelling; `flockform scenarios show open-field` prints every field".into()
        } else if msg.contains("missing field") {
            "add the field; `flockform scenarios show open-field` shows a complete file".into()
        } else if msg.contains("invalid length") {
            "points and sizes take exactly two numbers, [x, y]; the place shown is the start of the table holding the value".into()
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
    if problems.is_empty() {
        problems = validate(&sc);
    }
    if !problems.is_empty() {
        for p in &mut problems {
            // A group's field it did not write comes from the top level.
            let found = locate::locate(text, &p.path).or_else(|| {
                let rest = p.path.strip_prefix("groups[")?;
                locate::locate(text, &rest[rest.find("].")? + 2..])
            });
            p.line = found.map(|o| locate::line_col(text, o));
        }
        return Err(ScenarioError::Invalid {
            file: label.into(),
            problems,
        });
    }
    Ok(sc)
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
fn scenario_map(w: &WorldSpec) -> Option<Result<Arc<OccupancyMap>, Problem>> {
    let name = w.map.as_ref()?;
    Some(match &w.loaded_map {
        Some(m) => Ok(m.clone()),
        None => OccupancyMap::load(Path::new(name))
            .map(Arc::new)
            .map_err(map_problem),
    })
}

/// Most agents a scenario may hold, all groups together.
pub const MAX_AGENTS: usize = 100_000;

/// Most obstacles a scenario's world may hold.
pub const MAX_OBSTACLES: usize = 100_000;

/// Most points one polygon or wall may have.
pub const MAX_OBSTACLE_POINTS: usize = 20_000;

/// Most polygon and wall points in the whole world.
pub const MAX_WORLD_POINTS: usize = 1_000_000;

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

pub use crate::math::MAX_COORD;

/// Collects problems (without places; [`parse`] adds those). Paths get
/// `prefix` in front (a group's `groups[i].`).
struct Checker(Vec<Problem>, String);

impl Checker {
    fn new() -> Self {
        Self(Vec::new(), String::new())
    }
    fn push(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) {
        self.0.push(Problem {
            path: format!("{}{}", self.1, path.into()),
            line: None,
            message: message.into(),
            hint: hint.into(),
        });
    }
    /// Checks obstacle field `name` of the obstacle at `base` against its
    /// declared range ([`ObstacleFields`]).
    fn declared<T: crate::params::Numbers>(&mut self, base: &str, name: &str, v: &T) {
        if let Some(r) = &param(ObstacleFields::PARAMS, name).range {
            crate::params::check_field(&format!("{}{base}.", self.1), name, v, r, &mut self.0);
        }
    }
    /// Checks every declared range of `t` (paths `prefix` + field).
    fn params<T: Params>(&mut self, prefix: &str, t: &T) {
        t.check(&format!("{}{prefix}", self.1), &mut self.0);
    }
    /// Whether no problem has been found at `path` (under the group's prefix).
    fn ok(&self, path: &str) -> bool {
        let full = format!("{}{path}", self.1);
        !self.0.iter().any(|p| p.path == full)
    }
    fn point(&mut self, path: &str, p: [f64; 2]) -> bool {
        if !p.iter().all(|c| c.is_finite()) {
            self.push(
                path,
                format!("point [{}, {}] is not finite", p[0], p[1]),
                "write both coordinates as plain numbers",
            );
            false
        } else if p.iter().any(|c| c.abs() > MAX_COORD) {
            self.push(
                path,
                format!("point [{:e}, {:e}] is too far out", p[0], p[1]),
                format!("coordinates are metres and must lie within ±{MAX_COORD:e} m"),
            );
            false
        } else {
            true
        }
    }
}

fn vec(p: [f64; 2]) -> Vec2 {
    v2(p[0], p[1])
}

/// Largest scene perturbation, m.
pub const MAX_PERTURB: f64 = 0.5;

/// RNG stream of the scene perturbation (the start jitter uses 1, the
/// forest 7, parameter randomisation 11).
pub const PERTURB_STREAM: u64 = 13;

/// `p` displaced uniformly in a disc of radius `s`, from `seed` and the
/// point itself: the same point always moves the same way, so corners
/// shared by two obstacles stay shared. Rounded to 0.1 mm.
pub fn displace(p: [f64; 2], s: f64, seed: u64) -> [f64; 2] {
    let mut h = crate::math::Fnv1a::default();
    h.write_real(p[0]);
    h.write_real(p[1]);
    let mut rng = Rng::stream(seed ^ h.0, PERTURB_STREAM);
    let r = s * rng.unit().sqrt();
    let a = rng.range(0.0, crate::math::TAU);
    let q = |x: f64| (x * 1e4).round() / 1e4 + 0.0;
    [q(p[0] + r * a.cos()), q(p[1] + r * a.sin())]
}

/// Every obstacle vertex of `obstacles` displaced by [`displace`].
pub fn displace_obstacles(obstacles: &mut [ObstacleSpec], s: f64, seed: u64) {
    for o in obstacles {
        match o {
            ObstacleSpec::Polygon { points } | ObstacleSpec::Wall { points, .. } => {
                for p in points {
                    *p = displace(*p, s, seed);
                }
            }
            ObstacleSpec::Circle { center, .. } | ObstacleSpec::Rectangle { center, .. } => {
                *center = displace(*center, s, seed)
            }
        }
    }
}

/// Semantic validation: every problem at once. A scenario with `perturb`
/// is checked as written and, when that is sound, as perturbed
/// ([`Scenario::perturbed`]); problems of the perturbed scene say so.
pub fn validate(sc: &Scenario) -> Vec<Problem> {
    // An invalid perturbation is reported with the other top-level numbers.
    let perturb_ok = param(Scenario::PARAMS, "perturb")
        .range
        .is_some_and(|r| r.contains(sc.perturb));
    if !perturb_ok || sc.perturb == 0.0 {
        return validate_geometry(sc);
    }
    let base = validate_geometry(&Scenario {
        perturb: 0.0,
        ..sc.clone()
    });
    if !base.is_empty() {
        return base;
    }
    let mut problems = validate_geometry(&sc.perturbed());
    for p in &mut problems {
        p.message = format!(
            "after perturbing the obstacles by up to {} m (seed {}): {}",
            sc.perturb, sc.seed, p.message
        );
        p.hint = format!("{}; or lower `perturb` or use another seed", p.hint);
    }
    problems
}

fn validate_geometry(sc: &Scenario) -> Vec<Problem> {
    let mut c = Checker::new();
    // The name becomes part of the output folder (`out/NAME-METHOD-seedS`),
    // so it may not leave `out/` or hide in it.
    let name_ok = !sc.name.is_empty()
        && sc.name.len() <= 100
        && !sc.name.starts_with('.')
        && sc
            .name
            .chars()
            .all(|ch| ch.is_alphanumeric() || matches!(ch, '-' | '_' | '.' | ' '));
    if !name_ok {
        c.push(
            "name",
            format!("`{}` cannot name an output folder", sc.name.escape_debug()),
            "use 1–100 letters, digits, spaces, `-`, `_` or `.`, not starting with `.` (no `/`, `\\` or `..`)",
        );
    }
    // The top-level numbers (dt, time_limit, stall_time, agents, perturb)
    // and each group's own `agents`, against their declared ranges.
    c.params("", sc);
    for (i, g) in sc.groups.iter().enumerate() {
        c.params(&format!("groups[{i}]."), g);
    }
    let groups = sc.groups();
    if sc.groups.is_empty() {
        if sc.start.is_none() {
            c.push("start", "the scenario has no start", "add a [start] table with position = [x, y] (or [[groups]], each with its own start and goal)");
        }
        if sc.goal.is_none() {
            c.push("goal", "the scenario has no goal", "add a [goal] table with position = [x, y] (or [[groups]], each with its own start and goal)");
        }
    } else {
        if sc.start.is_some() || sc.goal.is_some() {
            let which = if sc.start.is_some() { "start" } else { "goal" };
            c.push(
                which,
                format!("a top-level `{which}` next to [[groups]]: each group has its own"),
                "move the start and goal into the [[groups]] entries, or remove [[groups]]",
            );
        }
        if sc.groups.len() > MAX_GROUPS {
            c.push(
                "groups",
                format!("{} groups is too many", sc.groups.len()),
                format!("use at most {MAX_GROUPS} groups"),
            );
        }
        let total: usize = groups.iter().map(|g| g.agents).sum();
        if total > MAX_AGENTS {
            c.push(
                "groups",
                format!("{total} agents in all groups together"),
                format!("use at most {MAX_AGENTS} agents in all"),
            );
        }
        for g in &groups {
            let raw = &sc.groups[g.index].name;
            let ok = raw.is_empty()
                || (raw.len() <= 40
                    && raw
                        .chars()
                        .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_')));
            if !ok {
                c.push(
                    format!("groups[{}].name", g.index),
                    format!("`{}` is not a usable group name", raw.escape_debug()),
                    "use 1–40 ASCII letters, digits, `-` or `_`",
                );
            }
            if groups[..g.index].iter().any(|h| h.name == g.name) {
                c.push(
                    format!("groups[{}].name", g.index),
                    format!("two groups are called `{}`", g.name),
                    "give every group its own name",
                );
            }
        }
    }
    if sc.dt.is_finite()
        && sc.time_limit.is_finite()
        && sc.dt > 0.0
        && sc.time_limit / sc.dt > 5.0e7
    {
        c.push(
            "time_limit",
            "more than 5·10⁷ steps",
            "raise dt or lower time_limit",
        );
    }
    // World.
    let w = &sc.world;
    let mut world_ok = true;
    let mut bounds = Aabb::from_corners(Vec2::ZERO, Vec2::ZERO);
    match scenario_map(w) {
        Some(map) => {
            for (k, v) in [("world.min", w.min), ("world.max", w.max)] {
                if v.is_some() {
                    c.push(
                        k,
                        "a world with a `map` takes its extent from the map",
                        "remove `min` and `max` (the map's cells outside the region you want can be covered with obstacles)",
                    );
                }
            }
            match map {
                Ok(m) => bounds = m.extent(),
                Err(p) => {
                    world_ok = false;
                    c.0.push(p);
                }
            }
        }
        None => match (w.min, w.max) {
            (Some(min), Some(max)) => {
                world_ok = c.point("world.min", min) & c.point("world.max", max);
                if world_ok && (min[0] >= max[0] || min[1] >= max[1]) {
                    world_ok = false;
                    c.push(
                        "world.max",
                        "the world's max corner is not above and right of its min corner",
                        "make max[0] > min[0] and max[1] > min[1]",
                    );
                }
                bounds = Aabb::from_corners(vec(min), vec(max));
            }
            _ => {
                world_ok = false;
                let which = if w.min.is_none() { "min" } else { "max" };
                c.push(
                    "world",
                    format!("the world has no `{which}`"),
                    "give the boundary as min = [x, y] and max = [x, y], or a ROS map as map = \"MAP.yaml\"",
                );
            }
        },
    }
    let points_of = |o: &ObstacleSpec| match o {
        ObstacleSpec::Polygon { points } | ObstacleSpec::Wall { points, .. } => points.len(),
        _ => 0,
    };
    let world_points: usize = w.obstacles.iter().map(points_of).sum();
    if w.obstacles.len() > MAX_OBSTACLES || world_points > MAX_WORLD_POINTS {
        // Checking each of them would take long and say little more.
        c.push(
            "world.obstacles",
            format!(
                "{} obstacles with {world_points} polygon and wall points in all",
                w.obstacles.len()
            ),
            format!(
                "use at most {MAX_OBSTACLES} obstacles and {MAX_WORLD_POINTS} points \
                 (merge small obstacles, or simplify outlines)"
            ),
        );
        return c.0;
    }
    for (i, o) in w.obstacles.iter().enumerate() {
        let base = format!("world.obstacles[{i}]");
        if points_of(o) > MAX_OBSTACLE_POINTS {
            c.push(
                format!("{base}.points"),
                format!("{} points in one obstacle", points_of(o)),
                format!("use at most {MAX_OBSTACLE_POINTS} (simplify the outline, or split it)"),
            );
            continue;
        }
        match o {
            ObstacleSpec::Polygon { points } => {
                if points.len() < 3 {
                    c.push(
                        format!("{base}.points"),
                        format!("a polygon needs at least 3 points, got {}", points.len()),
                        "add points or use kind = \"wall\"",
                    );
                } else if points
                    .iter()
                    .enumerate()
                    .all(|(k, p)| c.point(&format!("{base}.points[{k}]"), *p))
                {
                    let pts: Vec<Vec2> = points.iter().map(|&p| vec(p)).collect();
                    if let Some((a, b)) = self_crossing(&pts) {
                        c.push(
                            format!("{base}.points"),
                            format!("the polygon crosses itself (edges {a} and {b})"),
                            "list the points in order around the outline, without a figure-eight",
                        );
                    } else if polygon_area(&pts).abs() < 1e-9 {
                        c.push(
                            format!("{base}.points"),
                            "the polygon has zero area",
                            "its points must not all lie on one line",
                        );
                    }
                }
            }
            ObstacleSpec::Wall { points, thickness } => {
                if points.len() < 2 {
                    c.push(
                        format!("{base}.points"),
                        format!("a wall needs at least 2 points, got {}", points.len()),
                        "give the wall's polyline as [[x0, y0], [x1, y1], …]",
                    );
                } else if points.windows(2).all(|w| w[0] == w[1]) {
                    c.push(
                        format!("{base}.points"),
                        "every point of the wall is the same: it has no length",
                        "give at least two different points (for a post, use kind = \"circle\")",
                    );
                }
                for (k, p) in points.iter().enumerate() {
                    c.point(&format!("{base}.points[{k}]"), *p);
                }
                c.declared(&base, "thickness", thickness);
            }
            ObstacleSpec::Circle { center, radius } => {
                c.point(&format!("{base}.center"), *center);
                c.declared(&base, "radius", radius);
            }
            ObstacleSpec::Rectangle {
                center,
                size,
                angle_deg,
            } => {
                c.point(&format!("{base}.center"), *center);
                c.declared(&base, "size", size);
                c.declared(&base, "angle_deg", angle_deg);
            }
        }
    }
    if c.0.len() > 50 {
        return c.0;
    }
    // Each group, with its fields' paths under `groups[i].` when there are several.
    let world = (c.0.is_empty()).then(|| build_world(sc));
    for g in &groups {
        c.1 = g.path.clone();
        // On a map, a start or goal in a blocked cell is named by its cell
        // (and the layout checks that follow are skipped).
        if world_ok && let Some(Ok(map)) = scenario_map(&sc.world) {
            on_free_cells(&mut c, sc, g, &map);
        }
        validate_group(&mut c, sc, g, world_ok, bounds, world.as_ref());
        if c.0.len() > 50 {
            break;
        }
    }
    c.1.clear();
    if c.0.is_empty() && groups.len() > 1 {
        starts_apart(&mut c, &groups);
    }
    c.0
}

/// Checks one group's fields, poses and starting room.
fn validate_group(
    c: &mut Checker,
    sc: &Scenario,
    g: &ResolvedGroup,
    world_ok: bool,
    bounds: Aabb,
    world: Option<&World>,
) {
    let w = &sc.world;
    // Poses.
    c.params("start.", &g.start);
    c.params("goal.", &g.goal);
    let start_ok = c.point("start.position", g.start.position) & c.ok("start.heading_deg");
    let goal_ok = c.point("goal.position", g.goal.position) & c.ok("goal.heading_deg");
    let inside = format!(
        "put it inside [{:.3}, {:.3}] – [{:.3}, {:.3}]",
        bounds.min.x, bounds.min.y, bounds.max.x, bounds.max.y
    );
    let what = if w.map.is_some() { "map" } else { "world" };
    if world_ok && start_ok && !bounds.contains(vec(g.start.position)) {
        c.push(
            "start.position",
            format!("the start lies outside the {what}"),
            inside.clone(),
        );
    }
    if world_ok && goal_ok && !bounds.contains(vec(g.goal.position)) {
        c.push(
            "goal.position",
            format!("the goal lies outside the {what}"),
            inside,
        );
    }
    // Every declared range of the group's tables (crate::params).
    let (a_f, b_f) = g.size();
    c.params("formation.", &g.formation);
    // The density rule's sizes (an axis not written) are checked too.
    let size_range = param(FormationSpec::PARAMS, "a_f").range;
    let f_ok = size_range.is_some_and(|r| r.contains(a_f) && r.contains(b_f))
        && c.ok("formation.a_f")
        && c.ok("formation.b_f");
    c.params("jitter.", &g.jitter);
    let r = &g.robot;
    c.params("robot.", r);
    let body_ok = c.ok("robot.body_a") & c.ok("robot.body_b");
    if r.sense_a <= r.body_a || r.sense_b <= r.body_b {
        c.push(
            "robot.sense_a",
            "the sensing zone must be larger than the body on both axes",
            "make sense_a > body_a and sense_b > body_b",
        );
    }
    c.params("planner.", &g.planner);
    let m = &g.method;
    // The method table and every method's own table under it.
    c.params("method.", m);
    let o = &m.olfati_saber;
    c.params("guidance.", &g.guidance);
    // Rules between fields.
    if crate::methods::method(&m.name).is_none() {
        c.push(
            "method.name",
            format!("unknown method `{}`", m.name),
            format!("use one of: {}", method_names().join(", ")),
        );
    }
    let (vf, va) = g.speeds();
    let sp_ok = c.ok("method.formation_speed") & c.ok("method.agent_speed");
    if sp_ok && va < vf {
        c.push("method.agent_speed", format!("agent speed {va} is below the formation speed {vf}"), "agents must be a little faster than the formation to catch up (paper: 0.075 vs 0.07 m/s)");
    }
    // One step may not carry a robot past what its sensing zone sees
    // beyond its body (it would meet walls and robots unseen).
    let seen = r.sense_a.min(r.sense_b) - r.body_reach();
    if sp_ok && sc.dt.is_finite() && sc.dt > 0.0 && seen > 0.0 && va * sc.dt > seen {
        c.push(
            "dt",
            format!(
                "one step at the agent speed {va} m/s moves {:.4} m, farther than the sensing zone reaches beyond the body ({seen:.4} m): walls and robots would be met unseen",
                va * sc.dt
            ),
            format!(
                "lower dt to at most {:.3} s, or the agent speed (method.agent_speed), or enlarge robot.sense_a and robot.sense_b",
                seen / va
            ),
        );
    }
    for (k, w) in m.mdrrf.waypoints.iter().enumerate() {
        let path = format!("method.mdrrf.waypoints[{k}]");
        if c.point(&path, *w) && world_ok && !bounds.contains(vec(*w)) {
            c.push(
                path,
                "the waypoint lies outside the world",
                "put every waypoint inside the world",
            );
        } else if world.is_some_and(|wd| wd.inside_obstacle(vec(*w))) {
            c.push(
                path,
                "the waypoint lies inside an obstacle: the formation would never reach it",
                "move the waypoint into free space",
            );
        }
    }
    let psi_max = g.drive().psi_rate_max;
    let rho = a_f.max(b_f);
    if psi_max.is_finite() && va.is_finite() && psi_max * rho >= 0.95 * va {
        // Blame what the file set: the turn rate if it wrote one, else the
        // formation's size.
        let own_rate = psi_max != crate::methods::drive::DriveParams::default().psi_rate_max;
        c.push(
            if own_rate {
                "method.drive.psi_rate_max"
            } else {
                "formation.a_f"
            },
            format!(
                "a {a_f} × {b_f} m formation turning at ψ̇_max = {psi_max} rad/s moves its rim at ψ̇_max·ρ = {:.3} m/s, at least 0.95 × the agent speed {va} m/s: it would freeze whenever it turns",
                psi_max * rho
            ),
            "shrink the formation (formation.a_f, formation.b_f), lower method.drive.psi_rate_max (default 0.05 rad/s) or raise method.agent_speed",
        );
    }
    if c.ok("method.olfati_saber.r") && c.ok("method.olfati_saber.d") && o.r <= o.d {
        c.push(
            "method.olfati_saber.r",
            format!("interaction range r = {} is not above d = {}", o.r, o.d),
            "make r > d (the paper uses r = 1.2 d)",
        );
    }
    if c.ok("method.olfati_saber.r_beta")
        && c.ok("method.olfati_saber.d_beta")
        && o.r_beta <= o.d_beta
    {
        c.push(
            "method.olfati_saber.r_beta",
            format!(
                "obstacle range r' = {} is not above d' = {}",
                o.r_beta, o.d_beta
            ),
            "make r_beta > d_beta (the paper uses r' = 1.2 d')",
        );
    }
    if c.ok("method.olfati_saber.a") && c.ok("method.olfati_saber.b") && o.a > o.b {
        c.push(
            "method.olfati_saber.b",
            format!("b = {} is below a = {}", o.b, o.a),
            "the action function needs 0 < a <= b (the paper uses a = b = 5)",
        );
    }
    // Impossible starts and goals: only when the geometry itself is sound.
    if c.0.is_empty()
        && f_ok
        && body_ok
        && let Some(world) = world
    {
        let layout = nominal_layout(g.agents.min(MAX_AGENTS), a_f, b_f);
        let start = pose_of(&g.start.position, g.start.heading_deg);
        let goal = pose_of(&g.goal.position, g.goal.heading_deg);
        // The nominal layout must leave room for the bodies: N agents in an
        // a_f × b_f ellipse cannot start closer than two body lengths apart.
        let closest = closest_pair(&layout);
        let need = 2.0 * g.robot.body_reach() + 0.005;
        if closest < need {
            c.push(
                "agents",
                format!(
                    "{} agents do not fit in the formation (semi-axes a_f × b_f = {} × {} m): reference points {:.3} m apart, bodies need {:.3} m",
                    g.agents, a_f, b_f, closest, need
                ),
                "use fewer agents, or enlarge formation.a_f and formation.b_f (spacing grows with their square root)",
            );
            return;
        }
        let mut bad_start = Vec::new();
        let mut bad_goal = Vec::new();
        for (i, &q) in layout.iter().enumerate() {
            let s = Pose::new(start.to_world(q), start.theta);
            if world.ellipse_overlaps(&g.robot.body(&s)) {
                bad_start.push(i);
            }
            if world.inside_obstacle(goal.to_world(q)) {
                bad_goal.push(i);
            }
        }
        if !bad_start.is_empty() {
            let p = start.to_world(layout[bad_start[0]]);
            c.push("start.position", format!("{} of {} agents would start inside an obstacle or outside the world (agent {} at [{:.3}, {:.3}])", bad_start.len(), layout.len(), bad_start[0], p.x, p.y), "move the start into free space at least a_f × b_f large, or shrink the formation");
        }
        if !bad_goal.is_empty() {
            let p = goal.to_world(layout[bad_goal[0]]);
            c.push("goal.position", format!("{} goal circles lie inside an obstacle or outside the world (agent {} at [{:.3}, {:.3}])", bad_goal.len(), bad_goal[0], p.x, p.y), "move the goal into free space");
        }
    }
}

/// On a map, the group's start and goal centres must lie on the map and
/// in free cells: one problem each, naming the cell, its image pixel and
/// its class.
fn on_free_cells(c: &mut Checker, sc: &Scenario, g: &ResolvedGroup, map: &OccupancyMap) {
    for (key, p) in [
        ("start.position", g.start.position),
        ("goal.position", g.goal.position),
    ] {
        let what = &key[..key.find('.').unwrap_or(0)];
        let Some((x, y)) = map.cell_of(vec(p)) else {
            if vec(p).is_finite() && map.extent().contains(vec(p)) {
                c.push(
                    key,
                    format!(
                        "the {what} [{}, {}] lies outside the (rotated) map",
                        p[0], p[1]
                    ),
                    "put it on the map's image",
                );
            }
            continue;
        };
        if map.blocked(x, y, sc.world.unknown) {
            let class = match map.cell(x, y) {
                Cell::Occupied => "an occupied",
                _ => "an unknown",
            };
            c.push(
                key,
                format!(
                    "the {what} [{}, {}] lies in {class} cell of the map (cell {x}, {y} from the lower left; image pixel column {x}, row {} from the top)",
                    p[0],
                    p[1],
                    map.height - 1 - y
                ),
                "move it to a free (white) cell; `[world] unknown = \"free\"` treats unknown cells as free",
            );
        }
    }
}

/// Groups whose nominal start layouts overlap: one problem per pair found
/// (agents of different groups may not start on each other).
fn starts_apart(c: &mut Checker, groups: &[ResolvedGroup]) {
    let mut pts: Vec<(Vec2, usize, Real)> = Vec::new();
    for g in groups {
        let (a_f, b_f) = g.size();
        let start = pose_of(&g.start.position, g.start.heading_deg);
        let r = g.robot.body_reach() + g.jitter.position;
        pts.extend(
            nominal_layout(g.agents, a_f, b_f)
                .into_iter()
                .map(|q| (start.to_world(q), g.index, r)),
        );
    }
    // Points of earlier groups within r_a + r_b of each point, in order.
    let reach = pts.iter().map(|p| p.2).fold(0.0, Real::max) * 2.0;
    let mut bins: PointBins<(usize, Real)> = PointBins::new(reach);
    let mut clash: Vec<(usize, usize)> = Vec::new();
    for &(p, g, r) in &pts {
        bins.any_near(p, |q, &(h, rh)| {
            if h != g && (q - p).length() < r + rh {
                let pair = (h.min(g), h.max(g));
                if !clash.contains(&pair) && clash.len() < 10 {
                    clash.push(pair);
                }
            }
            false
        });
        bins.insert(p, (g, r));
    }
    for (a, b) in clash {
        c.push(
            format!("groups[{b}].start.position"),
            format!("groups {a} and {b} would start on each other's agents"),
            "move the starts apart by at least the formations' sizes (a_f, b_f) plus the start jitter",
        );
    }
}

/// Smallest distance between two of `pts`, m (infinite for fewer than two).
fn closest_pair(pts: &[Vec2]) -> Real {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&i, &j| pts[i].x.total_cmp(&pts[j].x).then(i.cmp(&j)));
    let mut best = Real::INFINITY;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if pts[j].x - pts[i].x >= best {
                break;
            }
            best = best.min((pts[j] - pts[i]).length());
        }
    }
    best
}

/// [`validate`], then — when that finds nothing and the scenario's
/// guidance plans routes — whether a route exists at the formation's
/// smallest admissible width ([`route_problems`]). What `run`, `validate`
/// and `compare` check after command-line overrides.
pub fn check(sc: &Scenario) -> Vec<Problem> {
    match check_plan(sc) {
        Ok(_) => Vec::new(),
        Err(problems) => problems,
    }
}

/// What [`check_plan`] built for a scenario that passed: its world and
/// every group's route (`None` without route guidance), which
/// [`Scenario::build_planned`] reuses instead of building the world and
/// planning the routes again.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scene that runs ([`Scenario::perturbed`] of the one checked).
    scenario: Scenario,
    world: Arc<World>,
    guides: Vec<Option<RouteGuide>>,
}

impl Plan {
    /// The world the check built.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }
    /// Group `g`'s route as planned by the check (`None` without route
    /// guidance).
    pub fn guide(&self, g: usize) -> Option<&RouteGuide> {
        self.guides.get(g).and_then(Option::as_ref)
    }
}

/// [`check`], keeping what it built: `Ok` with the world and the routes
/// when there is no problem, else every problem (the same verdicts and
/// messages as [`check`], which calls this).
pub fn check_plan(sc: &Scenario) -> Result<Plan, Vec<Problem>> {
    let problems = validate(sc);
    if !problems.is_empty() {
        return Err(problems);
    }
    let (world, guides, problems) = plan_routes(sc);
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(Plan {
        scenario: sc.perturbed(),
        world,
        guides,
    })
}

/// Whether a valid scenario's formation has a route from its start to its
/// goal (empty when it has, or when guidance is off): a problem naming
/// where the way is blocked and how wide the narrowest gap is.
pub fn route_problems(sc: &Scenario) -> Vec<Problem> {
    plan_routes(sc).2
}

/// The world of a valid scenario, each group's route (`Some` for the
/// route-guided groups whose route was planned) and the problems of
/// [`route_problems`].
fn plan_routes(sc: &Scenario) -> (Arc<World>, Vec<Option<RouteGuide>>, Vec<Problem>) {
    let groups = sc.groups();
    let world = Arc::new(build_world(sc));
    let mut guides: Vec<Option<RouteGuide>> = Vec::with_capacity(groups.len());
    let mut grids: Vec<((u64, u64), Arc<ClearanceGrid>)> = Vec::new();
    // Components of each clearance raster, computed once it is needed.
    let mut labels: Vec<(Arc<ClearanceGrid>, Vec<u32>)> = Vec::new();
    let mut out = Vec::new();
    for g in &groups {
        guides.push(None);
        let grid = g.clearance_grid(&world, &mut grids);
        let start = vec(g.start.position);
        let goal = vec(g.goal.position);
        if g.guidance.mode != GuidanceMode::Route {
            // Every leg (start, waypoints, goal) connected at a width above
            // zero: widest() would find a bottleneck, so no problem, without
            // planning a route per group (a 100,000-agent swarm has 2,000).
            let k = match labels.iter().position(|(gr, _)| Arc::ptr_eq(gr, &grid)) {
                Some(k) => k,
                None => {
                    labels.push((grid.clone(), crate::guidance::search::components(&grid)));
                    labels.len() - 1
                }
            };
            let stops: Vec<Vec2> = std::iter::once(start)
                .chain(g.method.mdrrf.waypoints.iter().map(|&w| vec(w)))
                .chain(std::iter::once(goal))
                .collect();
            let lab = &labels[k].1;
            if stops
                .windows(2)
                .all(|w| crate::guidance::search::same_component(&grid, lab, w[0], w[1]))
            {
                continue;
            }
        }
        let found = g.route_guide(grid, start, goal);
        // Without route guidance a narrow way is the reactive method's to
        // find (or not), but a start or goal walled in is never reachable.
        if g.guidance.mode != GuidanceMode::Route {
            if let Err(e) = found
                && e.bottleneck.is_none()
            {
                out.push(Problem {
                    path: format!("{}goal.position", g.path),
                    line: None,
                    message: format!(
                        "the start [{:.2}, {:.2}] and the goal [{:.2}, {:.2}] are not connected at all: one of them is walled in",
                        start.x, start.y, goal.x, goal.y
                    ),
                    hint: "open a way between them, or move the start or the goal".into(),
                });
            }
            continue;
        }
        match found {
            Ok(guide) => *guides.last_mut().expect("pushed above") = Some(guide),
            Err(e) => out.push(route_problem(g, &e)),
        }
    }
    (world, guides, out)
}

/// A group's route that cannot be planned, as a problem at its goal.
fn route_problem(g: &ResolvedGroup, e: &NoRoute) -> Problem {
    Problem {
        path: format!("{}goal.position", g.path),
        line: None,
        message: e.to_string(),
        hint: "widen the passage, move the start or goal, or shrink the formation (formation.b_f, method.mdrrf.morph.floor_frac, guidance.margin); `--guidance none` (or [guidance] mode = \"none\") runs the paper's reactive mode without a route".into(),
    }
}

/// The first pair (lowest `a`, then `b`) of non-adjacent polygon edges
/// that cross, if any. Edges are binned into a uniform grid of about one
/// cell per edge and only edges sharing a cell are tested: near-linear for
/// outlines whose edges are of similar length (a 100,000-point circle takes
/// milliseconds), quadratic only when many long edges crowd one cell, which
/// [`MAX_OBSTACLE_POINTS`] bounds.
fn self_crossing(pts: &[Vec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    let seg = |i: usize| (pts[i], pts[(i + 1) % n]);
    let orient = |a: Vec2, b: Vec2, c: Vec2| crate::math::cross(b - a, c - a);
    let crosses = |i: usize, j: usize| {
        let (i, j) = (i.min(j), i.max(j));
        if j < i + 2 || (i == 0 && j == n - 1) {
            return false; // the same edge, or neighbours
        }
        let ((a, b), (c, d)) = (seg(i), seg(j));
        let (d1, d2) = (orient(c, d, a), orient(c, d, b));
        let (d3, d4) = (orient(a, b, c), orient(a, b, d));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    };
    let mut area = Aabb::around(pts[0], 0.0);
    for &p in pts {
        area = area.union(Aabb::around(p, 0.0));
    }
    let size = area.max - area.min;
    let perimeter: Real = (0..n).map(|i| (seg(i).1 - seg(i).0).length()).sum();
    // About one cell per edge, and at most 4n cells over the box.
    let cell = (perimeter / n as Real)
        .max((size.x * size.y / (4.0 * n as Real)).sqrt())
        .max(1e-9);
    let grid = crate::world::Grid::new(area.inflate(cell), cell);
    let mut binned: Vec<(usize, u32)> = Vec::with_capacity(2 * n);
    for i in 0..n {
        let (a, b) = seg(i);
        grid.for_segment_cells(a, b, 1e-9 * cell, |c| binned.push((c, i as u32)));
    }
    binned.sort_unstable();
    binned.dedup();
    let mut best: Option<(usize, usize)> = None;
    for run in binned.chunk_by(|x, y| x.0 == y.0) {
        for (k, &(_, i)) in run.iter().enumerate() {
            for &(_, j) in &run[k + 1..] {
                let pair = (i.min(j) as usize, i.max(j) as usize);
                if best.is_none_or(|b| pair < b) && crosses(pair.0, pair.1) {
                    best = Some(pair);
                }
            }
        }
    }
    best
}

/// The (formation, agent) speeds in force in the first group, m/s
/// (every group's: [`ResolvedGroup::speeds`]).
pub fn speeds(sc: &Scenario) -> (f64, f64) {
    sc.groups()[0].speeds()
}

fn pose_of(p: &[f64; 2], heading_deg: f64) -> Pose {
    Pose::new(vec(*p), heading_deg.to_radians())
}

/// Builds the static world of a (validated) scenario, perturbed when it
/// says so.
pub fn build_world(sc: &Scenario) -> World {
    if sc.perturb > 0.0 {
        return build_world(&sc.perturbed());
    }
    let obstacles: Vec<Obstacle> = sc
        .world
        .obstacles
        .iter()
        .map(|o| match o {
            ObstacleSpec::Polygon { points } => {
                Obstacle::Polygon(points.iter().map(|&p| vec(p)).collect())
            }
            ObstacleSpec::Wall { points, thickness } => Obstacle::Wall {
                points: points.iter().map(|&p| vec(p)).collect(),
                thickness: *thickness,
            },
            ObstacleSpec::Circle { center, radius } => Obstacle::Circle {
                center: vec(*center),
                radius: *radius,
            },
            ObstacleSpec::Rectangle {
                center,
                size,
                angle_deg,
            } => Obstacle::Rectangle {
                center: vec(*center),
                size: vec(*size),
                angle: angle_deg.to_radians(),
            },
        })
        .collect();
    match scenario_map(&sc.world) {
        Some(Ok(map)) => {
            let mut all = map.obstacles(sc.world.unknown);
            let n = all.len();
            all.extend(obstacles);
            World::new(map.extent(), &all).with_grid_polygons(n)
        }
        // Validation refuses a map that cannot be read; built anyway, the
        // world is the extra obstacles alone in an empty box.
        Some(Err(_)) => World::new(Aabb::from_corners(Vec2::ZERO, Vec2::ONE), &obstacles),
        None => World::new(
            Aabb::from_corners(
                vec(sc.world.min.unwrap_or_default()),
                vec(sc.world.max.unwrap_or([1.0, 1.0])),
            ),
            &obstacles,
        ),
    }
}

/// A description with the perturbation that made the scene.
pub(crate) fn perturbed_description(d: &str, s: f64, seed: u64) -> String {
    let sep = if d.is_empty() { "" } else { "; " };
    format!("{d}{sep}perturbed by up to {s} m (seed {seed})")
}

/// Command-line style overrides of a scenario.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Method name.
    pub method: Option<String>,
    /// Seed.
    pub seed: Option<u64>,
    /// Number of agents.
    pub agents: Option<usize>,
    /// Route guidance mode.
    pub guidance: Option<GuidanceMode>,
    /// Formation and agent speeds (v_f, v_a), m/s, replacing the method's
    /// (e.g. `compare --speeds matched`). Applied after `method`.
    pub speeds: Option<(f64, f64)>,
    /// The formation's start: position [x, y] (m) and heading (degrees;
    /// `None`: the bearing from the start to the goal). Single-group
    /// scenarios only ([`Overrides::check`]).
    pub start: Option<([f64; 2], Option<f64>)>,
    /// The formation's goal: position (m) and heading (degrees; `None`:
    /// the bearing from the start to the goal). Single-group scenarios only.
    pub goal: Option<([f64; 2], Option<f64>)>,
    /// Robot acceleration limits and noise for every group
    /// ([`RobotPreset::apply`](crate::robot::RobotPreset::apply)).
    pub robot: Option<crate::robot::RobotPreset>,
}

impl Overrides {
    /// Whether these overrides can apply to `sc`: a start or goal only to
    /// a scenario without `[[groups]]` (each group has its own).
    pub fn check(&self, sc: &Scenario) -> Result<(), String> {
        if (self.start.is_some() || self.goal.is_some()) && !sc.groups.is_empty() {
            return Err(format!(
                "--start and --goal set the one formation's start and goal, but this scenario has {} [[groups]], each with its own\n  hint: edit the groups' start and goal in the file, or use a scenario without [[groups]]",
                sc.groups.len()
            ));
        }
        Ok(())
    }
}

/// The heading from `a` to `b`, degrees (0 when they coincide).
fn bearing_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = vec(b) - vec(a);
    if d.length() > 0.0 {
        d.y.atan2(d.x).to_degrees()
    } else {
        0.0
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

impl Scenario {
    /// Applies overrides; the result must be validated again ([`validate`]).
    /// Overrides of the method, agents, guidance and speeds apply to every
    /// group.
    pub fn with(mut self, o: &Overrides) -> Self {
        let method = |m: &mut MethodSpec| {
            if let Some(name) = &o.method {
                if *name != m.name {
                    // Speeds written for one method are not meant for another.
                    m.formation_speed = None;
                    m.agent_speed = None;
                }
                m.name = name.clone();
            }
            if let Some((vf, va)) = o.speeds {
                m.formation_speed = Some(vf);
                m.agent_speed = Some(va);
            }
        };
        method(&mut self.method);
        if self.groups.is_empty() && (o.start.is_some() || o.goal.is_some()) {
            let start = self.start.clone().unwrap_or(PoseSpec {
                position: [0.0, 0.0],
                heading_deg: 0.0,
            });
            let mut goal = self.goal.clone().unwrap_or(GoalSpec {
                position: [0.0, 0.0],
                heading_deg: 0.0,
                radius: 0.05,
            });
            let from = o.start.map_or(start.position, |s| s.0);
            let to = o.goal.map_or(goal.position, |g| g.0);
            let bearing = bearing_deg(from, to);
            let start_heading = match o.start {
                Some((_, h)) => h.unwrap_or(bearing),
                None => start.heading_deg,
            };
            if let Some((p, h)) = o.goal {
                goal.position = p;
                goal.heading_deg = h.unwrap_or(bearing);
            }
            self.start = Some(PoseSpec {
                position: from,
                heading_deg: start_heading,
            });
            self.goal = Some(goal);
        }
        if let Some(s) = o.seed {
            self.seed = s;
        }
        if let Some(n) = o.agents {
            self.agents = n;
        }
        if let Some(g) = o.guidance {
            self.guidance.mode = g;
        }
        if let Some(r) = o.robot {
            self.robot = r.apply(&self.robot);
        }
        for g in &mut self.groups {
            if let (Some(r), Some(gr)) = (o.robot, &mut g.robot) {
                *gr = r.apply(gr);
            }
            if let Some(m) = &mut g.method {
                method(m);
            }
            if o.agents.is_some() {
                g.agents = o.agents;
            }
            if let (Some(mode), Some(gp)) = (o.guidance, &mut g.guidance) {
                gp.mode = mode;
            }
        }
        self
    }

    /// Every group with its defaults applied: the one group of a
    /// single-group scenario, or each `[[groups]]` entry in order.
    pub fn groups(&self) -> Vec<ResolvedGroup> {
        let nowhere = || PoseSpec {
            position: [0.0, 0.0],
            heading_deg: 0.0,
        };
        if self.groups.is_empty() {
            return vec![ResolvedGroup {
                name: "g0".into(),
                index: 0,
                agents: self.agents,
                start: self.start.clone().unwrap_or_else(nowhere),
                goal: self.goal.clone().unwrap_or(GoalSpec {
                    position: [0.0, 0.0],
                    heading_deg: 0.0,
                    radius: 0.05,
                }),
                formation: self.formation.clone(),
                jitter: self.jitter.clone(),
                robot: self.robot.clone(),
                planner: self.planner.clone(),
                method: self.method.clone(),
                guidance: self.guidance.clone(),
                path: String::new(),
            }];
        }
        self.groups
            .iter()
            .enumerate()
            .map(|(i, g)| ResolvedGroup {
                name: if g.name.is_empty() {
                    format!("g{i}")
                } else {
                    g.name.clone()
                },
                index: i,
                agents: g.agents.unwrap_or(self.agents),
                start: g.start.clone(),
                goal: g.goal.clone(),
                formation: g
                    .formation
                    .clone()
                    .unwrap_or_else(|| self.formation.clone()),
                jitter: g.jitter.clone().unwrap_or_else(|| self.jitter.clone()),
                robot: g.robot.clone().unwrap_or_else(|| self.robot.clone()),
                planner: g.planner.clone().unwrap_or_else(|| self.planner.clone()),
                method: g.method.clone().unwrap_or_else(|| self.method.clone()),
                guidance: g.guidance.clone().unwrap_or_else(|| self.guidance.clone()),
                path: format!("groups[{i}]."),
            })
            .collect()
    }

    /// The method's name, or the groups' distinct method names joined by
    /// `+` in group order (for folder names and titles).
    pub fn method_label(&self) -> String {
        let mut names: Vec<String> = Vec::new();
        for g in self.groups() {
            if !names.contains(&g.method.name) {
                names.push(g.method.name);
            }
        }
        names.join("+")
    }

    /// Total number of agents over all groups.
    pub fn total_agents(&self) -> usize {
        self.groups().iter().map(|g| g.agents).sum()
    }

    /// The scene with its perturbation applied: every obstacle vertex
    /// displaced by up to `perturb` m from `seed` ([`displace`]), `perturb`
    /// reset to 0 and the description saying so. Without a perturbation, a
    /// copy. Deterministic: the same seed gives the same scene bit for bit.
    pub fn perturbed(&self) -> Scenario {
        let mut sc = self.clone();
        if self.perturb > 0.0 {
            displace_obstacles(&mut sc.world.obstacles, self.perturb, self.seed);
            sc.perturb = 0.0;
            sc.description = perturbed_description(&self.description, self.perturb, self.seed);
        }
        sc
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Validates the scenario ([`validate`]) and builds a ready-to-run
    /// simulation: groups get consecutive agent ids in their order. An
    /// invalid scenario cannot run: its problems come back as
    /// [`ScenarioError::Invalid`] (labelled by the scenario's name, with
    /// paths but no lines; [`parse`] adds lines for file text), as does a
    /// route-guided group whose route cannot be planned.
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        let problems = validate(self);
        if !problems.is_empty() {
            return Err(ScenarioError::Invalid {
                file: self.name.clone(),
                problems,
            });
        }
        Ok(Simulation::new(self.setup()?))
    }

    /// [`Scenario::build`] reusing what [`check_plan`] built for this
    /// scenario (or the one it is [`Scenario::perturbed`] from): the world
    /// and the routes, not built or planned again, and no second
    /// validation (the check did it). The same simulation as
    /// [`Scenario::build`], bit for bit; a plan made for another scenario
    /// is ignored (then this is [`Scenario::build`]).
    pub fn build_planned(&self, plan: &Plan) -> Result<Simulation, ScenarioError> {
        let same = if self.perturb > 0.0 {
            self.perturbed() == plan.scenario
        } else {
            *self == plan.scenario
        };
        if !same {
            return self.build();
        }
        Ok(Simulation::new(self.setup_from(Some(plan))?))
    }

    /// The engine's input for this scenario: world, groups with their
    /// methods and routes, start poses and goal points. *Not validated*
    /// ([`Scenario::build`] validates first, then calls this): tests of the
    /// engine edit it (e.g. start poses no scenario file could give) before
    /// [`Simulation::new`]. Fails only when a route-guided group's route
    /// cannot be planned.
    pub fn setup(&self) -> Result<SimSetup, ScenarioError> {
        self.setup_from(None)
    }

    /// [`Scenario::setup`], with the world and routes taken from `plan`
    /// (made for this scenario) when there is one.
    fn setup_from(&self, plan: Option<&Plan>) -> Result<SimSetup, ScenarioError> {
        let world = match plan {
            Some(p) => p.world.clone(),
            None => Arc::new(build_world(self)),
        };
        let specs = self.groups();
        let mut poses: Vec<Pose> = Vec::new();
        let mut goals: Vec<Vec2> = Vec::new();
        let mut groups = Vec::with_capacity(specs.len());
        let mut placed = Placed::new(
            specs
                .iter()
                .map(|g| g.robot.body_reach())
                .fold(0.0, Real::max),
        );
        let mut grids: Vec<((u64, u64), Arc<ClearanceGrid>)> = Vec::new();
        for g in &specs {
            let n = g.agents;
            let (a_f, b_f) = g.size();
            let start = pose_of(&g.start.position, g.start.heading_deg);
            let goal = pose_of(&g.goal.position, g.goal.heading_deg);
            let layout = nominal_layout(n, a_f, b_f);
            let first = poses.len();
            // Each group draws its jitter from its own stream (group 0's is
            // the single-group scenario's), so adding a group leaves the
            // others' starts alone.
            let seed = if g.index == 0 {
                self.seed
            } else {
                self.seed ^ (g.index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            };
            jittered_starts(
                &world,
                &g.robot,
                &layout,
                start,
                &g.jitter,
                seed,
                &mut placed,
                &mut poses,
            );
            let group_goals: Vec<Vec2> = layout.iter().map(|&q| goal.to_world(q)).collect();
            let method = g.make_method(start, goal, &group_goals);
            goals.extend_from_slice(&group_goals);
            let planned = plan.and_then(|p| p.guides.get(groups.len()).cloned().flatten());
            let guide = if let Some(r) = planned {
                Some(r)
            } else if g.guidance.mode == GuidanceMode::Route {
                let grid = g.clearance_grid(&world, &mut grids);
                match g.route_guide(grid, start.p, goal.p) {
                    Ok(r) => Some(r),
                    Err(e) => {
                        return Err(ScenarioError::Invalid {
                            file: self.name.clone(),
                            problems: vec![route_problem(g, &e)],
                        });
                    }
                }
            } else {
                None
            };
            groups.push(Group {
                method,
                agents: first..first + n,
                guide,
                robot: g.robot.clone(),
                planner: g.planner.clone(),
                goal_radius: g.goal.radius,
            });
        }
        let cfg = SimConfig {
            dt: self.dt,
            time_limit: self.time_limit,
            stall_time: self.stall_time,
            noise_seed: self.seed,
            ..SimConfig::default()
        };
        Ok(SimSetup {
            world,
            cfg,
            groups,
            poses,
            goals,
        })
    }
}

impl ResolvedGroup {
    /// The (formation, agent) speeds in force, m/s.
    pub fn speeds(&self) -> (f64, f64) {
        let (vf, va) = default_speeds(&self.method.name);
        (
            self.method.formation_speed.unwrap_or(vf),
            self.method.agent_speed.unwrap_or(va),
        )
    }

    /// The formation's drive parameters in force: as written, except that
    /// a formation sized by the density rule (neither `a_f` nor `b_f`
    /// written) larger than the paper's turns at most
    /// `psi_rate_max · 1.10 / a_f`, so that its rim moves no faster
    /// than the paper's formation's rim (ALGORITHM §5's turn limit).
    pub fn drive(&self) -> DriveParams {
        let mut d = self.method.drive.clone();
        if self.formation.a_f.is_none() && self.formation.b_f.is_none() {
            let (a_f, _) = self.size();
            d.psi_rate_max *= (PAPER_FORMATION.1 / a_f).min(1.0);
        }
        d
    }

    /// The clearance grid this group's route search needs, shared with
    /// groups that need the same one (`cache`).
    fn clearance_grid(
        &self,
        world: &World,
        cache: &mut Vec<((u64, u64), Arc<ClearanceGrid>)>,
    ) -> Arc<ClearanceGrid> {
        let need = self.route_search().need;
        let key = (self.guidance.resolution.to_bits(), need.to_bits());
        if let Some((_, g)) = cache.iter().find(|(k, _)| *k == key) {
            return g.clone();
        }
        let g = Arc::new(ClearanceGrid::build(world, self.guidance.resolution, need));
        cache.push((key, g.clone()));
        g
    }

    /// The route search this group's formation needs: clearance at least
    /// its smallest admissible half-width (the side nodes' floor plus the
    /// morphing margin m_c) plus `guidance.margin`, preferring the nominal
    /// half-width b_f. One rule for every method, so all follow the same
    /// route.
    pub fn route_search(&self) -> SearchSpec {
        let (a_f, b_f) = self.size();
        let morph = &self.method.mdrrf.morph;
        SearchSpec {
            need: morph.floor_frac * a_f.min(b_f) + morph.m_c + self.guidance.margin,
            prefer: b_f,
            weight: self.guidance.clearance_weight,
            relax_radius: a_f.max(b_f),
            near_need: self.robot.body_reach(),
            slack: 0.5 * self.guidance.resolution,
        }
    }

    /// Plans this group's route from `start` to `goal` (m) on `grid`,
    /// through the optional waypoints (`method.mdrrf.waypoints`).
    pub fn route_guide(
        &self,
        grid: Arc<ClearanceGrid>,
        start: Vec2,
        goal: Vec2,
    ) -> Result<RouteGuide, NoRoute> {
        let (a_f, b_f) = self.size();
        let gp = &self.guidance;
        let lookahead = if gp.lookahead > 0.0 {
            gp.lookahead
        } else {
            a_f
        };
        let corridor = if gp.corridor > 0.0 {
            gp.corridor
        } else {
            a_f.max(b_f)
        };
        let via = self
            .method
            .mdrrf
            .waypoints
            .iter()
            .map(|&w| vec(w))
            .collect();
        RouteGuide::new(
            grid,
            self.route_search(),
            gp.clone(),
            lookahead,
            corridor,
            start,
            via,
            goal,
        )
    }

    /// The group method of a (validated) group; `goals` are the agents'
    /// goal points (boids and Olfati-Saber steer each agent to its own).
    fn make_method(&self, start: Pose, goal: Pose, goals: &[Vec2]) -> Box<dyn GroupMethod> {
        let m = &self.method;
        let drive = self.drive();
        let args = MethodArgs {
            agents: self.agents,
            size: self.size(),
            start,
            goal,
            speeds: self.speeds(),
            drive: &drive,
            goals,
            goal_radius: self.goal.radius,
            spec: m,
        };
        // Validation admits only registered names; FRF stands in otherwise.
        let info = crate::methods::method(&m.name).unwrap_or(&crate::methods::METHODS[2]);
        (info.build)(&args)
    }
}

/// Points binned in square cells of `cell` m, for questions about what lies
/// within `cell` of a point (the 3 × 3 cells around it). Deterministic (a
/// `BTreeMap`); items come back in cell, then insertion, order.
pub(crate) struct PointBins<T> {
    cell: Real,
    bins: std::collections::BTreeMap<(i64, i64), Vec<(Vec2, T)>>,
}

impl<T> PointBins<T> {
    /// Empty bins of `cell` m (at least 1 mm).
    pub(crate) fn new(cell: Real) -> Self {
        Self {
            cell: cell.max(1e-3),
            bins: Default::default(),
        }
    }
    fn key(&self, p: Vec2) -> (i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }
    /// Adds `item` at `p`.
    pub(crate) fn insert(&mut self, p: Vec2, item: T) {
        let k = self.key(p);
        self.bins.entry(k).or_default().push((p, item));
    }
    /// Whether `f` holds for some item in the cells around `p` (every item
    /// within `cell` of `p` is among them).
    pub(crate) fn any_near(&self, p: Vec2, mut f: impl FnMut(Vec2, &T) -> bool) -> bool {
        let (kx, ky) = self.key(p);
        (kx - 1..=kx + 1).any(|x| {
            (ky - 1..=ky + 1).any(|y| {
                self.bins
                    .get(&(x, y))
                    .is_some_and(|v| v.iter().any(|(q, t)| f(*q, t)))
            })
        })
    }
}

/// Agents placed so far (all groups), binned by position for the
/// start-clash test: (pose, index of its robot in `robots`).
struct Placed {
    bins: PointBins<(Pose, usize)>,
    reach: Real,
    robots: Vec<crate::robot::RobotParams>,
}

impl Placed {
    fn new(reach: Real) -> Self {
        let bins = PointBins::new(2.0 * reach);
        Self {
            reach: bins.cell,
            bins,
            robots: Vec::new(),
        }
    }
    fn clashes(&self, body: &crate::geometry::Ellipse, p: Vec2) -> bool {
        self.bins.any_near(p, |q, (o, r)| {
            (q - p).length() < self.reach
                && crate::geometry::ellipses_overlap(body, &self.robots[*r].body(o))
        })
    }
    fn add(&mut self, pose: Pose, robot: usize) {
        self.bins.insert(pose.p, (pose, robot));
    }
}

/// Start poses: each agent's reference point jittered uniformly in a disc,
/// heading ± the heading jitter, resampled (up to 50 times) when the body
/// would overlap an obstacle or an already placed agent.
#[allow(clippy::too_many_arguments)]
fn jittered_starts(
    world: &World,
    robot: &crate::robot::RobotParams,
    layout: &[Vec2],
    start: Pose,
    j: &JitterSpec,
    seed: u64,
    placed: &mut Placed,
    out: &mut Vec<Pose>,
) {
    let mut rng = Rng::stream(seed, 1);
    placed.robots.push(robot.clone());
    let r = placed.robots.len() - 1;
    for &q in layout {
        let base = start.to_world(q);
        let mut chosen = Pose::new(base, start.theta);
        for _ in 0..50 {
            let r = j.position * rng.unit().sqrt();
            let a = rng.range(0.0, crate::math::TAU);
            let h = rng.range(-1.0, 1.0) * j.heading_deg.to_radians();
            let cand = Pose::new(base + rotate(v2(r, 0.0), a), start.theta + h);
            let body = robot.body(&cand);
            let clash = world.ellipse_overlaps(&body) || placed.clashes(&body, cand.p);
            if !clash {
                chosen = cand;
                break;
            }
        }
        placed.add(chosen, r);
        out.push(chosen);
    }
}

/// Every table of scenario parameters with the path prefix of its fields
/// (`[]` for entries of a list), in the order of a scenario file. The
/// declarations ([`crate::declare_params!`]) are the one source of the
/// checks, `flockform params`, docs/PARAMETERS.md and the JSON Schema.
pub fn param_tables() -> Vec<(String, &'static [ParamInfo])> {
    let mut out: Vec<(String, &'static [ParamInfo])> = [
        ("", Scenario::PARAMS),
        ("world.obstacles[].", ObstacleFields::PARAMS),
        ("start.", PoseSpec::PARAMS),
        ("goal.", GoalSpec::PARAMS),
        ("formation.", FormationSpec::PARAMS),
        ("jitter.", JitterSpec::PARAMS),
        ("robot.", crate::robot::RobotParams::PARAMS),
        ("planner.", crate::planner::PlannerParams::PARAMS),
    ]
    .into_iter()
    .map(|(p, t)| (p.to_string(), t))
    .collect();
    // `[method]` and, from their declarations, every method's tables.
    MethodSpec::tables("method.", &mut out);
    out.push(("guidance.".into(), crate::guidance::GuidanceParams::PARAMS));
    out.push(("groups[].".into(), GroupSpec::PARAMS));
    out
}

/// The TOML table a prefix names (`method.mdrrf.` → `[method.mdrrf]`,
/// `` → the top level).
fn table_title(prefix: &str) -> String {
    let t = prefix.trim_end_matches('.');
    if t.is_empty() {
        "top level".into()
    } else if let Some(list) = t.strip_suffix("[]") {
        format!("[[{list}]]")
    } else {
        format!("[{t}]")
    }
}

/// Every scenario parameter as plain text (`flockform params`): per
/// table, each field with its kind, unit, default, valid range and doc.
pub fn parameters_text() -> String {
    let mut out = String::new();
    for (prefix, table) in param_tables() {
        out.push_str(&format!("{}\n", table_title(&prefix)));
        for p in table {
            let mut line = format!("  {:<22} {}", p.name, p.kind());
            if let Some(r) = &p.range {
                line.push_str(&format!(", {}, range {}", p.unit, r.text()));
            }
            line.push_str(&format!(", default {}", p.default_shown()));
            out.push_str(&line);
            out.push('\n');
            out.push_str(&format!("      {}\n", p.doc_text()));
        }
        out.push('\n');
    }
    out
}

/// docs/PARAMETERS.md: every scenario parameter and the measures'
/// settings ([`crate::metrics::MetricsParams`]) in Markdown tables, from
/// the declarations.
pub fn parameters_markdown() -> String {
    fn cell(s: &str) -> String {
        s.replace('|', "\\|")
    }
    fn section(out: &mut String, title: &str, table: &[ParamInfo]) {
        out.push_str(&format!("## {title}\n\n"));
        out.push_str("| key | kind | unit | default | valid range | meaning |\n");
        out.push_str("|---|---|---|---|---|---|\n");
        for p in table {
            let range = p.range.map_or("—".to_string(), |r| r.text());
            let unit = if p.unit.is_empty() { "—" } else { p.unit };
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                p.name,
                p.kind(),
                cell(unit),
                cell(&p.default_shown()),
                cell(&range),
                cell(&p.doc_text())
            ));
        }
        out.push('\n');
    }
    let mut out = String::from(
        "# Scenario parameters\n\n\
         Generated from the parameter declarations (`crate::params`): the same \
         declarations give the validator's range checks, `flockform params` and the \
         JSON Schema (docs/scenario.schema.json). Do not edit by hand: run \
         `cargo run --release -- params --markdown > docs/PARAMETERS.md` \
         (a test checks that this file is current).\n\n\
         Ranges: `[a, b]` includes both ends, `(a, b]` excludes a, `[a, b)` excludes b; \
         `4–1024` is a range of whole numbers; `0 or [0.5, 10]` admits 0 besides the range. \
         Unit `1` is dimensionless. Rules between fields (sensing zone larger than \
         the body, agent speed at least the formation speed, one step within the \
         sensing reach, the formation fitting its start, start and goal connected) \
         are checked too; `flockform validate` reports them.\n\n",
    );
    for (prefix, table) in param_tables() {
        section(&mut out, &table_title(&prefix), table);
    }
    section(
        &mut out,
        "Measures (library setting `metrics::MetricsParams`; not in scenario files)",
        crate::metrics::MetricsParams::PARAMS,
    );
    out
}

/// The JSON Schema (draft 2020-12) of scenario files, generated from the
/// scenario types: every field with its doc comment (unit, default and
/// valid range) as its description. Editors use it for completion and to
/// check a file as it is typed; `flockform validate` remains the full check
/// (cross-field rules, geometry, routes). Printed by `flockform schema`
/// and kept in `docs/scenario.schema.json`.
pub fn json_schema_text() -> String {
    let schema = schemars::schema_for!(Scenario);
    let mut text = serde_json::to_string_pretty(&schema).unwrap_or_default();
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;
    use proptest::prelude::*;

    /// Every pair, the definition.
    fn brute_self_crossing(pts: &[Vec2]) -> Option<(usize, usize)> {
        let n = pts.len();
        let seg = |i: usize| (pts[i], pts[(i + 1) % n]);
        let orient = |a: Vec2, b: Vec2, c: Vec2| crate::math::cross(b - a, c - a);
        for i in 0..n {
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let ((a, b), (c, d)) = (seg(i), seg(j));
                if orient(c, d, a) * orient(c, d, b) < 0.0
                    && orient(a, b, c) * orient(a, b, d) < 0.0
                {
                    return Some((i, j));
                }
            }
        }
        None
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The binned test finds the same first crossing as the pairwise
        /// definition, on random (mostly self-crossing) outlines.
        #[test]
        fn prop_binned_self_crossing_matches_every_pair(
            pts in proptest::collection::vec((-5.0..5.0f64, -5.0..5.0f64), 3..40),
        ) {
            let pts: Vec<Vec2> = pts.into_iter().map(|(x, y)| v2(x, y)).collect();
            prop_assert_eq!(self_crossing(&pts), brute_self_crossing(&pts));
        }
    }

    #[test]
    fn a_large_outline_is_checked_without_the_quadratic_search() {
        // 100,000 points on a circle: simple; then one point pulled across.
        let n = 100_000;
        let mut pts: Vec<Vec2> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                v2(10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        assert_eq!(self_crossing(&pts), None);
        pts[50_000] = v2(20.0, 0.0); // across the circle: its edges cross many
        let got = self_crossing(&pts).expect("crossing");
        assert!(got.0 < 50_000 && got.1 >= 49_999, "{got:?}");
    }
}
