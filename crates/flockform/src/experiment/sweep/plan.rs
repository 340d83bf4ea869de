//! Sweep plan files: what a sweep runs, read from TOML with every problem
//! placed at its line.
//!
//! ```toml
//! scenario = "bottleneck"        # a file (relative to the plan), a built-in, or
//!                                # map = "M.yaml" with start = [x, y] and goal = [x, y]
//! methods = ["frf", "mdrrf-ls"]  # default: every method
//! seeds = [1, 2, 3, 4]           # or seeds = 4 (1..=4), or { first = 101, count = 20 }
//! params = { cup_width = 1.0 }   # fixed generator parameters
//! set = { "planner.t_h" = 2.0 }  # fixed scenario fields by dotted path
//! guidance = "route"             # fixed run options: guidance, robot, perturb,
//!                                # randomize, speeds, agents
//! [grid]                         # every combination of these
//! "param.gap_width" = [1.2, 1.5]
//! "method.mdrrf.k_c" = [0.95, 0.98]
//! guidance = ["route", "none"]
//! [zip]                          # these move together (equal lengths)
//! [[cases]]                      # hand-picked combinations
//! [report]
//! metrics = ["arrival_fraction", "time_to_goal_s"]
//! ```
//!
//! An axis is named like a fixed setting: `param.NAME` (a generator
//! parameter), one of the run options, or any other scenario field by its
//! dotted path.

use crate::methods::method_names;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};

/// The run options a plan (or an axis) can set besides scenario fields.
pub const OPTIONS: &[&str] = &[
    "scenario",
    "guidance",
    "robot",
    "perturb",
    "randomize",
    "speeds",
    "agents",
];

/// The metrics a report plots by default.
pub const DEFAULT_METRICS: &[&str] = &[
    "arrival_fraction",
    "time_to_goal_s",
    "shape_error_mean_m",
    "agent_agent_collisions",
];

/// Most runs one plan may hold.
pub const MAX_RUNS: usize = 1_000_000;

/// Where the base scene comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// A scenario file (resolved against the plan's folder) or a built-in
    /// or generator name, as written.
    Named {
        /// As written in the plan.
        written: String,
        /// What loads: a file path relative to the working folder, or the name.
        arg: String,
    },
    /// A ROS map (`map_server` YAML, resolved against the plan's folder)
    /// from `start` to `goal` ([x, y] m, optional heading in degrees).
    Map {
        /// As written in the plan.
        written: String,
        /// The YAML path relative to the working folder.
        map: String,
        /// Start position and heading.
        start: ([f64; 2], Option<f64>),
        /// Goal position and heading.
        goal: ([f64; 2], Option<f64>),
    },
    /// A ROS map with a start/goal pair drawn from each seed (`pairs`,
    /// [`crate::experiment::pairs`]).
    MapPairs {
        /// As written in the plan.
        written: String,
        /// The YAML path relative to the working folder.
        map: String,
        /// Least straight distance between a start and its goal, m.
        min_distance: f64,
    },
}

/// One setting: a name (`param.NAME`, a run option or a dotted scenario
/// field) and a value, with the plan line it was written on.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The name.
    pub name: String,
    /// The value.
    pub value: toml::Value,
    /// 1-based line in the plan.
    pub line: usize,
}

/// An axis: a name and its values, each with its line.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The name (as [`Setting::name`]).
    pub name: String,
    /// The values, each with its 1-based line.
    pub values: Vec<(toml::Value, usize)>,
}

/// A parsed plan.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPlan {
    /// The plan file's path (as given).
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// The base scene.
    pub base: Base,
    /// Methods, each once.
    pub methods: Vec<String>,
    /// Seeds, each once, in order.
    pub seeds: Vec<u64>,
    /// Fixed settings (top-level options, `params`, `set`), in file order.
    pub fixed: Vec<Setting>,
    /// Axes every combination of which runs.
    pub grid: Vec<Axis>,
    /// Axes that move together (equal lengths).
    pub zip: Vec<Axis>,
    /// Hand-picked combinations.
    pub cases: Vec<Vec<Setting>>,
    /// Metrics the report plots.
    pub metrics: Vec<String>,
    /// The `[sweep]` table of a resolved plan (`key`): what wrote it.
    pub key: Option<String>,
}

/// A problem with a plan: `PLAN:LINE: message` and a hint.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{}: {message}{}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), if hint.is_empty() { String::new() } else { format!("\n  hint: {hint}") })]
pub struct PlanError {
    /// The plan file.
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
    /// The fix.
    pub hint: String,
}

/// One cell of the sweep: a value for every axis (grid, zip and case
/// names in order).
pub type Cell = Vec<Setting>;

impl SweepPlan {
    /// Reads and checks the plan file at `path`.
    pub fn read(path: &Path) -> Result<SweepPlan, PlanError> {
        let err = |message: String, hint: &str| PlanError {
            file: path.into(),
            line: None,
            message,
            hint: hint.into(),
        };
        let text = crate::scenario::read_text(path, 4 << 20).map_err(|e| {
            err(
                format!("cannot read the plan: {e}"),
                "check the path; a plan is a TOML file (see docs/SWEEPS.md)",
            )
        })?;
        Self::parse(&text, path)
    }

    /// Parses plan `text`, labelled and resolved as the file `path`.
    pub fn parse(text: &str, path: &Path) -> Result<SweepPlan, PlanError> {
        let at = |line: Option<usize>, message: String, hint: &str| PlanError {
            file: path.into(),
            line,
            message,
            hint: hint.into(),
        };
        let doc = DeTable::parse(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            at(
                line,
                format!("not valid TOML: {}", e.message()),
                "see docs/SWEEPS.md for the plan format",
            )
        })?;
        let doc = doc.get_ref();
        let table: toml::Table =
            toml::from_str(text).map_err(|e| at(None, format!("not valid TOML: {e}"), ""))?;
        let line_at = |keys: &[&str]| key_line(text, doc, keys);
        let folder = path.parent().unwrap_or(Path::new(""));
        let mut fixed = Vec::new();
        let mut base_name = None;
        let mut map = None;
        let (mut start, mut goal) = (None, None);
        let mut pairs: Option<f64> = None;
        let mut methods = None;
        let mut seeds = None;
        let (mut grid, mut zip, mut cases) = (Vec::new(), Vec::new(), Vec::new());
        let mut metrics = None;
        let mut key = None;
        for (k, v) in &table {
            let line = line_at(&[k]);
            let here = |m: String, hint: &str| at(line, m, hint);
            match k.as_str() {
                "name" | "description" => {}
                "scenario" => {
                    let s = string(v, k).map_err(|m| here(m, ""))?;
                    base_name = Some(s);
                }
                "map" => map = Some(string(v, k).map_err(|m| here(m, ""))?),
                "start" => start = Some(pose(v).map_err(|m| here(m, "write [x, y] or [x, y, heading_deg]"))?),
                "goal" => goal = Some(pose(v).map_err(|m| here(m, "write [x, y] or [x, y, heading_deg]"))?),
                "pairs" => pairs = Some(pair_distance(v).map_err(|m| here(m, "write pairs = true (pairs at least 5 m apart) or pairs = { min_distance = 8.0 }"))?),
                "methods" => methods = Some(method_list(v).map_err(|m| here(m, &format!("use some of: {}", method_names().join(", "))))?),
                "seeds" => seeds = Some(seed_list(v).map_err(|m| here(m, "write a list [1, 2, 3], a count (4 means 1..=4) or { first = 101, count = 20 }"))?),
                "params" | "set" => {
                    let t = v.as_table().ok_or_else(|| here(format!("`{k}` must be a table of NAME = VALUE"), ""))?;
                    for (name, value) in t {
                        let line = line_at(&[k, name]).or(line).unwrap_or(0);
                        let name = if k == "params" { format!("param.{name}") } else { name.clone() };
                        fixed.push(Setting { name, value: value.clone(), line });
                    }
                }
                o if OPTIONS.contains(&o) => fixed.push(Setting { name: o.into(), value: v.clone(), line: line.unwrap_or(0) }),
                "grid" | "zip" => {
                    let t = v.as_table().ok_or_else(|| here(format!("[{k}] must be a table of NAME = [values]"), ""))?;
                    let mut axes = Vec::new();
                    for (name, values) in t {
                        let aline = line_at(&[k, name]).or(line);
                        let arr = values.as_array().filter(|a| !a.is_empty()).ok_or_else(|| at(aline, format!("[{k}] `{name}` must be a non-empty array of values"), "e.g. \"param.gap_width\" = [1.2, 1.5]"))?;
                        let vals = arr.iter().enumerate().map(|(i, x)| (x.clone(), element_line(text, doc, &[k, name], i).or(aline).unwrap_or(0))).collect();
                        axes.push(Axis { name: name.clone(), values: vals });
                    }
                    if k == "grid" { grid = axes } else { zip = axes }
                }
                "cases" => {
                    let arr = v.as_array().ok_or_else(|| here("`cases` must be an array of tables: [[cases]]".into(), ""))?;
                    for (i, c) in arr.iter().enumerate() {
                        let cline = element_line(text, doc, &["cases"], i).or(line);
                        let t = c.as_table().ok_or_else(|| at(cline, format!("cases[{i}] must be a table of NAME = VALUE"), ""))?;
                        cases.push(t.iter().map(|(name, value)| Setting { name: name.clone(), value: value.clone(), line: cline.unwrap_or(0) }).collect::<Vec<_>>());
                    }
                }
                "report" => {
                    let t = v.as_table().ok_or_else(|| here("[report] must be a table".into(), ""))?;
                    for (rk, rv) in t {
                        let rline = line_at(&["report", rk]).or(line);
                        match rk.as_str() {
                            "metrics" => metrics = Some(metric_list(rv).map_err(|m| at(rline, m, "`flockform sweep --help` lists the metrics; see docs/METRICS.md"))?),
                            other => return Err(at(rline, format!("unknown key `report.{other}`"), "[report] takes `metrics`")),
                        }
                    }
                }
                "sweep" => key = v.get("key").and_then(|k| k.as_str()).map(str::to_string),
                other => {
                    return Err(here(
                        format!("unknown key `{other}`"),
                        "a plan takes scenario (or map, start, goal), methods, seeds, params, set, guidance, robot, perturb, randomize, speeds, agents, [grid], [zip], [[cases]] and [report]",
                    ));
                }
            }
        }
        let resolve = |p: &str| -> String {
            let q = Path::new(p);
            if q.is_absolute() {
                p.to_string()
            } else {
                folder.join(q).to_string_lossy().into_owned()
            }
        };
        // A scene axis stands in for a missing base scene.
        let scene_axis = grid
            .iter()
            .chain(&zip)
            .filter(|a| a.name == "scenario")
            .map(|a| a.values[0].0.clone())
            .chain(
                cases
                    .iter()
                    .flatten()
                    .filter(|s| s.name == "scenario")
                    .map(|s| s.value.clone()),
            )
            .next();
        if base_name.is_none() && map.is_none() {
            base_name = scene_axis.and_then(|v| v.as_str().map(str::to_string));
        }
        let base = match (base_name, map) {
            (Some(_), Some(_)) => {
                return Err(at(
                    line_at(&["map"]),
                    "a plan has `scenario` or `map`, not both".into(),
                    "remove one",
                ));
            }
            (Some(s), None) => {
                let arg = resolve_in(folder, &s);
                Base::Named { written: s, arg }
            }
            (None, Some(m)) => match (start, goal) {
                (None, None) if let Some(min_distance) = pairs => Base::MapPairs {
                    map: resolve(&m),
                    written: m,
                    min_distance,
                },
                _ if pairs.is_some() => {
                    return Err(at(
                        line_at(&["pairs"]),
                        "a map plan has `pairs` or `start` and `goal`, not both".into(),
                        "remove `pairs` to run one start and goal, or `start` and `goal` to draw a pair from each seed",
                    ));
                }
                (Some(start), Some(goal)) => Base::Map {
                    map: resolve(&m),
                    written: m,
                    start,
                    goal,
                },
                _ => {
                    return Err(at(
                        line_at(&["map"]),
                        "a map plan needs `start` and `goal`, or `pairs`".into(),
                        "add start = [x, y] and goal = [x, y] (metres in the map's frame; `flockform map MAP.yaml` shows its extent and free space), or pairs = true to draw a pair from each seed",
                    ));
                }
            },
            (None, None) => {
                return Err(at(
                    None,
                    "the plan names no scene".into(),
                    "add scenario = \"NAME or FILE\", or map = \"M.yaml\" with start and goal",
                ));
            }
        };
        let methods =
            methods.unwrap_or_else(|| method_names().iter().map(|m| m.to_string()).collect());
        let seeds = seeds.ok_or_else(|| {
            at(
                None,
                "the plan has no `seeds`".into(),
                "add seeds = 4 (seeds 1 to 4), a list, or { first = 101, count = 20 }",
            )
        })?;
        let mut names: Vec<(&str, usize)> =
            fixed.iter().map(|s| (s.name.as_str(), s.line)).collect();
        for a in grid.iter().chain(&zip) {
            names.push((a.name.as_str(), a.values[0].1));
        }
        for (i, (n, l)) in names.iter().enumerate() {
            if let Some((_, first)) = names[..i].iter().find(|(m, _)| m == n) {
                return Err(at(
                    Some(*l),
                    format!("`{n}` is set twice (first on line {first})"),
                    "give each setting or axis once",
                ));
            }
        }
        if let Some(a) = zip.iter().find(|a| a.values.len() != zip[0].values.len()) {
            return Err(at(
                Some(a.values[0].1),
                format!(
                    "[zip] `{}` has {} values and `{}` has {}",
                    a.name,
                    a.values.len(),
                    zip[0].name,
                    zip[0].values.len()
                ),
                "axes that move together need equal lengths",
            ));
        }
        let plan = SweepPlan {
            path: path.into(),
            text: text.into(),
            base,
            methods,
            seeds,
            fixed,
            grid,
            zip,
            cases,
            metrics: metrics
                .unwrap_or_else(|| DEFAULT_METRICS.iter().map(|m| m.to_string()).collect()),
            key,
        };
        let runs = plan
            .cells()
            .len()
            .saturating_mul(plan.methods.len())
            .saturating_mul(plan.seeds.len());
        if runs > MAX_RUNS {
            return Err(at(
                None,
                format!("the plan holds {runs} runs, more than {MAX_RUNS}"),
                "split it into several plans",
            ));
        }
        Ok(plan)
    }

    /// A scene named in the plan: a file relative to the plan's folder when
    /// there is one (or it looks like a path), else a built-in's name.
    pub fn resolve_scene(&self, written: &str) -> String {
        resolve_in(self.path.parent().unwrap_or(Path::new("")), written)
    }

    /// Every cell, in order: cases outermost, then the grid (last axis
    /// fastest), then the zip.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells: Vec<Cell> = if self.cases.is_empty() {
            vec![Vec::new()]
        } else {
            self.cases.clone()
        };
        for axis in &self.grid {
            cells = cells
                .into_iter()
                .flat_map(|c| {
                    axis.values.iter().map(move |(v, line)| {
                        let mut c = c.clone();
                        c.push(Setting {
                            name: axis.name.clone(),
                            value: v.clone(),
                            line: *line,
                        });
                        c
                    })
                })
                .collect();
        }
        if let Some(first) = self.zip.first() {
            cells = cells
                .into_iter()
                .flat_map(|c| {
                    (0..first.values.len()).map(move |i| {
                        let mut c = c.clone();
                        for a in &self.zip {
                            let (v, line) = &a.values[i];
                            c.push(Setting {
                                name: a.name.clone(),
                                value: v.clone(),
                                line: *line,
                            });
                        }
                        c
                    })
                })
                .collect();
        }
        cells
    }

    /// The names of the axes, in cell order (case keys first, each once).
    pub fn axis_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for c in &self.cases {
            for s in c {
                if !names.contains(&s.name) {
                    names.push(s.name.clone());
                }
            }
        }
        for a in self.grid.iter().chain(&self.zip) {
            names.push(a.name.clone());
        }
        names
    }

    /// The plan with only its first `n` seeds (a smoke test).
    pub fn first_seeds(mut self, n: usize) -> SweepPlan {
        self.seeds.truncate(n.max(1));
        self
    }

    /// The plan as run, resolved: seeds listed, defaults filled in, and a
    /// `[sweep]` table with the sweep's key and version. Read back with
    /// [`SweepPlan::parse`], it gives the same runs.
    pub fn resolved_toml(&self, key: &str) -> String {
        let mut t = toml::Table::new();
        match &self.base {
            Base::Named { written, .. } => {
                t.insert("scenario".into(), written.clone().into());
            }
            Base::Map {
                written,
                start,
                goal,
                ..
            } => {
                t.insert("map".into(), written.clone().into());
                t.insert("start".into(), pose_value(start));
                t.insert("goal".into(), pose_value(goal));
            }
            Base::MapPairs {
                written,
                min_distance,
                ..
            } => {
                t.insert("map".into(), written.clone().into());
                t.insert("pairs".into(), pairs_value(*min_distance));
            }
        }
        t.insert("methods".into(), string_array(&self.methods));
        t.insert(
            "seeds".into(),
            self.seeds
                .iter()
                .map(|&s| toml::Value::Integer(s as i64))
                .collect::<Vec<_>>()
                .into(),
        );
        let mut params = toml::Table::new();
        let mut set = toml::Table::new();
        for s in &self.fixed {
            if let Some(p) = s.name.strip_prefix("param.") {
                params.insert(p.into(), s.value.clone());
            } else if OPTIONS.contains(&s.name.as_str()) {
                t.insert(s.name.clone(), s.value.clone());
            } else {
                set.insert(s.name.clone(), s.value.clone());
            }
        }
        if !params.is_empty() {
            t.insert("params".into(), params.into());
        }
        if !set.is_empty() {
            t.insert("set".into(), set.into());
        }
        let axes = |axes: &[Axis]| -> toml::Table {
            axes.iter()
                .map(|a| {
                    (
                        a.name.clone(),
                        toml::Value::Array(a.values.iter().map(|v| v.0.clone()).collect()),
                    )
                })
                .collect()
        };
        if !self.grid.is_empty() {
            t.insert("grid".into(), axes(&self.grid).into());
        }
        if !self.zip.is_empty() {
            t.insert("zip".into(), axes(&self.zip).into());
        }
        if !self.cases.is_empty() {
            let cases: Vec<toml::Value> = self
                .cases
                .iter()
                .map(|c| {
                    toml::Value::Table(
                        c.iter()
                            .map(|s| (s.name.clone(), s.value.clone()))
                            .collect(),
                    )
                })
                .collect();
            t.insert("cases".into(), cases.into());
        }
        let mut report = toml::Table::new();
        report.insert(
            "metrics".into(),
            self.metrics
                .iter()
                .map(|m| toml::Value::from(m.as_str()))
                .collect::<Vec<_>>()
                .into(),
        );
        t.insert("report".into(), report.into());
        let mut sweep = toml::Table::new();
        sweep.insert("key".into(), key.into());
        sweep.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        t.insert("sweep".into(), sweep.into());
        format!(
            "# The plan as run (resolved by flockform {}): seeds listed, defaults filled in.\n{}",
            env!("CARGO_PKG_VERSION"),
            toml::to_string(&t).unwrap_or_default()
        )
    }
}

/// [`SweepPlan::resolve_scene`] for a plan in `folder`.
fn resolve_in(folder: &Path, written: &str) -> String {
    let file = if Path::new(written).is_absolute() {
        PathBuf::from(written)
    } else {
        folder.join(written)
    };
    if file.exists() || written.ends_with(".toml") || written.contains('/') {
        file.to_string_lossy().into_owned()
    } else {
        written.to_string()
    }
}

/// Strings as a TOML array.
pub fn string_array(items: &[String]) -> toml::Value {
    items
        .iter()
        .map(|m| toml::Value::from(m.as_str()))
        .collect::<Vec<_>>()
        .into()
}

fn pose_value(p: &([f64; 2], Option<f64>)) -> toml::Value {
    let mut v = vec![toml::Value::Float(p.0[0]), toml::Value::Float(p.0[1])];
    if let Some(h) = p.1 {
        v.push(toml::Value::Float(h));
    }
    v.into()
}

fn string(v: &toml::Value, k: &str) -> Result<String, String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("`{k}` must be a string"))
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .filter(|x| x.is_finite())
}

fn pose(v: &toml::Value) -> Result<([f64; 2], Option<f64>), String> {
    let nums: Option<Vec<f64>> = v
        .as_array()
        .map(|a| a.iter().map(number).collect())
        .unwrap_or(None);
    match nums.as_deref() {
        Some([x, y]) => Ok(([*x, *y], None)),
        Some([x, y, h]) => Ok(([*x, *y], Some(*h))),
        _ => Err(format!(
            "`{v}` is not [x, y] or [x, y, heading_deg] with finite numbers"
        )),
    }
}

fn method_list(v: &toml::Value) -> Result<Vec<String>, String> {
    let a = v
        .as_array()
        .ok_or("`methods` must be an array of method names")?;
    let mut out: Vec<String> = Vec::new();
    for m in a {
        let m = m
            .as_str()
            .ok_or("`methods` must be an array of method names")?;
        if crate::methods::method(m).is_none() {
            return Err(format!("unknown method `{m}`"));
        }
        if out.iter().any(|x| x == m) {
            return Err(format!("`methods` names `{m}` twice"));
        }
        out.push(m.to_string());
    }
    if out.is_empty() {
        return Err("`methods` is empty".into());
    }
    Ok(out)
}

fn seed_list(v: &toml::Value) -> Result<Vec<u64>, String> {
    let max = super::super::MAX_SEEDS;
    let whole = |x: &toml::Value| x.as_integer().filter(|&i| i >= 0).map(|i| i as u64);
    let seeds: Vec<u64> = match v {
        toml::Value::Integer(_) => {
            let n = whole(v)
                .filter(|&n| (1..=max).contains(&n))
                .ok_or(format!("seeds = {v}: give 1 to {max} seeds"))?;
            (1..=n).collect()
        }
        toml::Value::Array(a) => a
            .iter()
            .map(|x| whole(x).ok_or(format!("seed `{x}` is not a whole number ≥ 0")))
            .collect::<Result<_, _>>()?,
        toml::Value::Table(t) => {
            if let Some(k) = t.keys().find(|k| *k != "first" && *k != "count") {
                return Err(format!("unknown key `seeds.{k}`"));
            }
            let first = t
                .get("first")
                .map_or(Some(1), whole)
                .ok_or("seeds.first must be a whole number ≥ 0")?;
            let count = t
                .get("count")
                .and_then(whole)
                .filter(|&n| (1..=max).contains(&n))
                .ok_or(format!("seeds.count must be 1 to {max}"))?;
            let last = first
                .checked_add(count - 1)
                .ok_or("seeds.first + seeds.count passes the largest seed")?;
            (first..=last).collect()
        }
        _ => return Err(format!("seeds = {v} is not a list, a count or a table")),
    };
    if seeds.is_empty() || seeds.len() as u64 > max {
        return Err(format!("give 1 to {max} seeds"));
    }
    for (i, s) in seeds.iter().enumerate() {
        if seeds[..i].contains(s) {
            return Err(format!("seed {s} is listed twice"));
        }
    }
    Ok(seeds)
}

fn metric_list(v: &toml::Value) -> Result<Vec<String>, String> {
    let a = v
        .as_array()
        .filter(|a| !a.is_empty())
        .ok_or("`metrics` must be a non-empty array of metric keys")?;
    let known = super::super::metric_keys();
    a.iter()
        .map(|m| {
            let m = m
                .as_str()
                .ok_or("`metrics` must be an array of metric keys")?;
            if known.contains(&m) || m.starts_with('g') && m.contains('.') {
                Ok(m.to_string())
            } else {
                Err(format!(
                    "unknown metric `{m}` (known: {})",
                    known.join(", ")
                ))
            }
        })
        .collect()
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The value at `keys` in `doc`.
fn value_at<'a>(
    doc: &'a DeTable<'a>,
    keys: &[&str],
) -> Option<(
    &'a toml::Spanned<std::borrow::Cow<'a, str>>,
    &'a toml::Spanned<DeValue<'a>>,
)> {
    let (first, rest) = keys.split_first()?;
    let (k, v) = doc.get_key_value(*first)?;
    if rest.is_empty() {
        return Some((k, v));
    }
    match v.get_ref() {
        DeValue::Table(t) => value_at(t, rest),
        _ => None,
    }
}

/// Line of the key at `keys` (tables nested by name).
fn key_line(text: &str, doc: &DeTable, keys: &[&str]) -> Option<usize> {
    value_at(doc, keys).map(|(k, _)| line_of(text, k.span().start))
}

/// Line of element `i` of the array at `keys`.
fn element_line(text: &str, doc: &DeTable, keys: &[&str], i: usize) -> Option<usize> {
    match value_at(doc, keys)?.1.get_ref() {
        DeValue::Array(a) => a.get(i).map(|v| line_of(text, v.span().start)),
        _ => None,
    }
}

/// A plan's `pairs`: `true` (the default distance) or `{ min_distance = D }`
/// with D in (0, 10⁴] m.
fn pair_distance(v: &toml::Value) -> Result<f64, String> {
    use crate::experiment::pairs::DEFAULT_PAIR_DISTANCE;
    match v {
        toml::Value::Boolean(true) => Ok(DEFAULT_PAIR_DISTANCE),
        toml::Value::Table(t) => {
            if let Some(k) = t.keys().find(|k| *k != "min_distance") {
                return Err(format!("unknown key `pairs.{k}`"));
            }
            match t.get("min_distance") {
                None => Ok(DEFAULT_PAIR_DISTANCE),
                Some(d) => d
                    .as_float()
                    .or_else(|| d.as_integer().map(|i| i as f64))
                    .filter(|d| d.is_finite() && *d > 0.0 && *d <= 1e4)
                    .ok_or_else(|| {
                        format!("`pairs.min_distance` must be a distance in (0, 10000] m, not {d}")
                    }),
            }
        }
        other => Err(format!("`pairs` takes true or a table, not {other}")),
    }
}

/// `pairs` as a plan writes it.
pub fn pairs_value(min_distance: f64) -> toml::Value {
    let mut t = toml::Table::new();
    t.insert("min_distance".into(), min_distance.into());
    t.into()
}
