//! `flockform._native`: the Rust side of the Python package `flockform`
//! (python/flockform). Scenarios are loaded, overridden, checked and
//! planned by the library's [`Scenario::prepare`]; a [`Simulation`] is the
//! library's [`Stepper`] (observed exactly as the CLI's runs, so its
//! summary and state hash equal `summary.json`'s); runs go through the
//! library's `Runner` into a `RunFolder`; sweeps open a folder with
//! `Sweep::open` so that any Python executor can run the jobs.
//!
//! Units are SI throughout (m, s, rad, m/s, rad/s).

use flockform::experiment::sweep::{Pictures, Shard, Sweep, SweepFolder, SweepPlan, SweepRow};
use flockform::guidance::GuidanceMode;
use flockform::robot::RobotPreset;
use flockform::run::draw::DrawOptions;
use flockform::run::outputs::output_names;
use flockform::run::{Outputs, RunFolder, RunOptions, Runner, Stepper, StepperCheckpoint};
use flockform::scenario::{
    Overrides, Prepared, Scenario as CoreScenario, ScenarioError as CoreError, Source,
};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

mod env;

create_exception!(
    flockform,
    ScenarioError,
    PyValueError,
    "A scenario that cannot run: the CLI's message (file, place, hint) as str(e), every problem in e.problems (dicts: file, path, line, column, message, hint)."
);
create_exception!(
    flockform,
    RunError,
    PyException,
    "A run that failed after its scenario was accepted (an output could not be written, a folder is in use)."
);
create_exception!(
    flockform,
    SweepError,
    PyException,
    "A sweep plan that cannot run, or a sweep folder that refuses it: the CLI's message."
);

/// The Python exception for a library scenario error: its message, and
/// each problem as a dict.
fn scenario_error(e: &CoreError) -> PyErr {
    let message = e.to_string();
    Python::attach(|py| {
        let err = ScenarioError::new_err(message.clone());
        let problems = PyList::empty(py);
        let push = |file: &str,
                    path: &str,
                    line: Option<(usize, usize)>,
                    message: &str,
                    hint: &str|
         -> PyResult<()> {
            let d = PyDict::new(py);
            d.set_item("file", file)?;
            d.set_item("path", path)?;
            d.set_item("line", line.map(|l| l.0))?;
            d.set_item("column", line.map(|l| l.1))?;
            d.set_item("message", message)?;
            d.set_item("hint", hint)?;
            problems.append(d)
        };
        let filled = match e {
            CoreError::Invalid { file, problems } => problems
                .iter()
                .try_for_each(|p| push(file, &p.path, p.line, &p.message, &p.hint)),
            other => {
                let text = other.to_string();
                let (msg, hint) = match text.split_once("\n  hint: ") {
                    Some((m, h)) => (m.to_string(), h.to_string()),
                    None => (text.clone(), String::new()),
                };
                push("", "", None, &msg, &hint)
            }
        };
        let value = err.value(py);
        if filled.is_ok() {
            let _ = value.setattr("problems", problems);
        }
        let _ = value.setattr("message", message);
        err
    })
}

/// A Python value as TOML (bool, int, float, str, lists and dicts of them).
fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract::<String>()?, to_toml(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(
            items.iter().map(to_toml).collect::<PyResult<_>>()?,
        ));
    }
    Err(PyValueError::new_err(format!(
        "cannot set a scenario field to {}: use a bool, int, float, str, or a list or dict of them",
        v.repr()?
    )))
}

/// A whole number ≥ 0 for `what`, or a ValueError naming it.
fn whole(what: &str, v: i64) -> PyResult<u64> {
    u64::try_from(v)
        .map_err(|_| PyValueError::new_err(format!("{what} must be a whole number >= 0, not {v}")))
}

/// A generator parameter's value as the CLI spells it.
fn param_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    v.str()?.extract()
}

/// JSON text as Python objects (`json.loads`).
fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A scene to run: where it comes from and what to change in it. Checked
/// and planned (routes) when first needed ([`PyScenario::validate`],
/// `build`, `to_toml`), then kept until a setter changes it.
#[pyclass(module = "flockform._native", name = "Scenario")]
#[derive(Clone)]
struct PyScenario {
    source: Source,
    overrides: Overrides,
    fields: Vec<(String, toml::Value)>,
    /// Folder a relative `[world] map` is read from after a field is set.
    base: Option<PathBuf>,
    prepared: Option<Arc<Prepared>>,
}

impl PyScenario {
    fn new(source: Source, seed: Option<i64>, base: Option<PathBuf>) -> PyResult<Self> {
        Ok(PyScenario {
            source,
            overrides: Overrides {
                seed: seed.map(|s| whole("seed", s)).transpose()?,
                ..Overrides::default()
            },
            fields: Vec::new(),
            base,
            prepared: None,
        })
    }

    /// The scene loaded, overridden, with its fields set, checked and
    /// planned (once).
    fn prepared(&mut self) -> PyResult<Arc<Prepared>> {
        if let Some(p) = &self.prepared {
            return Ok(p.clone());
        }
        let p = CoreScenario::prepare_with_fields(
            &self.source,
            &self.overrides,
            &self.fields,
            self.base.as_deref(),
        )
        .map_err(|e| scenario_error(&e))?;
        let p = Arc::new(p);
        self.prepared = Some(p.clone());
        Ok(p)
    }

    fn changed(&mut self) {
        self.prepared = None;
    }

    /// What makes this scene for a learning environment's episodes.
    fn maker(&self, randomize: bool) -> flockform::learn::SceneMaker {
        flockform::learn::SceneMaker {
            source: self.source.clone(),
            overrides: self.overrides.clone(),
            fields: self.fields.clone(),
            base: self.base.clone(),
            randomize,
        }
    }
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario or generator by name (`flockform scenarios`
    /// lists them), with generator parameters `params` (NAME → value; the
    /// CLI's `--param`), the seed (default 1) and a perturbation of its
    /// walls, m (0–0.5).
    #[staticmethod]
    #[pyo3(signature = (name, params=None, seed=None, perturb=None))]
    fn builtin(
        name: &str,
        params: Option<&Bound<'_, PyDict>>,
        seed: Option<i64>,
        perturb: Option<f64>,
    ) -> PyResult<Self> {
        if flockform::scenario::builtin(name).is_none()
            && flockform::scenario::generators::generator(name).is_none()
        {
            return Err(scenario_error(&CoreError::UnknownBuiltin {
                name: name.into(),
                available: flockform::scenario::catalog()
                    .iter()
                    .map(|b| b.name.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            }));
        }
        let mut list = Vec::new();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                list.push((k.extract::<String>()?, param_text(&v)?));
            }
        }
        let source = Source::Named {
            arg: name.into(),
            params: list,
            perturb,
        };
        Self::new(source, seed, None)
    }

    /// A scenario TOML file (relative `[world] map` paths are read from its
    /// folder).
    #[staticmethod]
    #[pyo3(signature = (path, seed=None))]
    fn from_file(path: PathBuf, seed: Option<i64>) -> PyResult<Self> {
        if !path.is_file() {
            let kind = if path.is_dir() {
                std::io::ErrorKind::IsADirectory
            } else {
                std::io::ErrorKind::NotFound
            };
            return Err(scenario_error(&CoreError::Io {
                path: path.clone(),
                source: std::io::Error::from(kind),
            }));
        }
        let base = path.parent().map(Path::to_path_buf);
        let source = Source::Named {
            arg: path.to_string_lossy().into_owned(),
            params: Vec::new(),
            perturb: None,
        };
        Self::new(source, seed, base)
    }

    /// Scenario TOML text, named `label` in messages; a relative
    /// `[world] map` is read from `base` (default: the working folder).
    #[staticmethod]
    #[pyo3(signature = (text, label="<string>".to_string(), base=None, seed=None))]
    fn from_toml(
        text: String,
        label: String,
        base: Option<PathBuf>,
        seed: Option<i64>,
    ) -> PyResult<Self> {
        let source = Source::Text {
            text,
            label,
            base: base.clone(),
        };
        Self::new(source, seed, base)
    }

    /// A ROS map (`map_server` YAML) with the formation's start and goal
    /// (x, y) in metres in the map's frame; headings in degrees (default:
    /// the bearing from start to goal).
    #[staticmethod]
    #[pyo3(signature = (map, start, goal, start_heading=None, goal_heading=None, seed=None))]
    fn from_map(
        map: String,
        start: (f64, f64),
        goal: (f64, f64),
        start_heading: Option<f64>,
        goal_heading: Option<f64>,
        seed: Option<i64>,
    ) -> PyResult<Self> {
        let source = Source::Map {
            map,
            start: ([start.0, start.1], start_heading),
            goal: ([goal.0, goal.1], goal_heading),
        };
        Self::new(source, seed, None)
    }

    /// The method of every group (`mdrrf-ls`, `mdrrf-cc`, `frf`, `boids`,
    /// `olfati-saber`, `orca`); `None`: the scenario's own.
    #[getter]
    fn get_method(&mut self) -> PyResult<String> {
        Ok(self.prepared()?.scenario.method_label())
    }
    #[setter]
    fn set_method(&mut self, method: Option<String>) {
        self.overrides.method = method;
        self.changed();
    }

    /// The seed (noise, generators' draws).
    #[getter]
    fn get_seed(&mut self) -> PyResult<u64> {
        Ok(self.prepared()?.scenario.seed)
    }
    #[setter]
    fn set_seed(&mut self, seed: Option<i64>) -> PyResult<()> {
        self.overrides.seed = seed.map(|s| whole("seed", s)).transpose()?;
        self.changed();
        Ok(())
    }

    /// The number of agents of every group; the getter gives the total.
    #[getter]
    fn get_agents(&mut self) -> PyResult<usize> {
        Ok(self.prepared()?.scenario.total_agents())
    }
    #[setter]
    fn set_agents(&mut self, agents: Option<i64>) -> PyResult<()> {
        self.overrides.agents = agents
            .map(|a| whole("agents", a).map(|a| a as usize))
            .transpose()?;
        self.changed();
        Ok(())
    }

    /// Route guidance: `"route"` (A* over the map, the CLI's default for
    /// files without `[guidance]`) or `"none"` (the paper's goal bearing).
    #[setter]
    fn set_guidance(&mut self, mode: Option<&str>) -> PyResult<()> {
        self.overrides.guidance = match mode {
            None => None,
            Some("route") => Some(GuidanceMode::Route),
            Some("none") => Some(GuidanceMode::None),
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "`{other}` is not a guidance mode: use \"route\" or \"none\""
                )));
            }
        };
        self.changed();
        Ok(())
    }

    /// Robot preset for every group: `"ideal"`, `"wheeled"` or `"noisy"`.
    #[setter]
    fn set_robot(&mut self, preset: Option<&str>) -> PyResult<()> {
        self.overrides.robot = match preset {
            None => None,
            Some(name) => Some(RobotPreset::named(name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "`{name}` is not a robot preset: use \"ideal\", \"wheeled\" or \"noisy\""
                ))
            })?),
        };
        self.changed();
        Ok(())
    }

    /// Perturbation of the walls, m (0–0.5): a generator's widths and
    /// walls move, a file's obstacles move.
    #[setter]
    fn set_perturb(&mut self, perturb: Option<f64>) {
        match &mut self.source {
            Source::Named { perturb: p, .. } => *p = perturb,
            _ => {
                self.fields.retain(|(k, _)| k != "perturb");
                if let Some(v) = perturb {
                    self.fields.push(("perturb".into(), toml::Value::Float(v)));
                }
            }
        }
        self.changed();
    }

    /// Sets any scenario field by its dotted path (`planner.t_h`,
    /// `world.obstacles[2].radius`, `groups[1].agents`; `flockform
    /// params` lists them), after the overrides. Checked when the scene is
    /// next prepared. Returns the scenario, so calls chain.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        path: String,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let v = to_toml(value)?;
        slf.fields.push((path, v));
        slf.changed();
        Ok(slf)
    }

    /// The scene as a scenario file (what a run writes to scenario.toml).
    #[allow(clippy::wrong_self_convention)] // Python's name; it prepares (caches) the scene
    fn to_toml(&mut self) -> PyResult<String> {
        Ok(self.prepared()?.scenario.to_toml())
    }

    /// Checks the scene (every problem at once, with its place) and plans
    /// its routes; raises `ScenarioError`. Returns the warnings (deprecated
    /// keys), each `FILE:LINE: MESSAGE`.
    fn validate(&mut self) -> PyResult<Vec<String>> {
        let p = self.prepared()?;
        Ok(p.warnings.iter().map(|w| w.to_string()).collect())
    }

    /// The source's name in messages (a path, `builtin:NAME`, `--map M`).
    #[getter]
    fn label(&mut self) -> PyResult<String> {
        Ok(self.prepared()?.label.clone())
    }

    /// The scene's name.
    #[getter]
    fn name(&mut self) -> PyResult<String> {
        Ok(self.prepared()?.scenario.name.clone())
    }

    /// Step length Δt, s.
    #[getter]
    fn dt(&mut self) -> PyResult<f64> {
        Ok(self.prepared()?.scenario.dt)
    }

    /// Time limit, s.
    #[getter]
    fn time_limit(&mut self) -> PyResult<f64> {
        Ok(self.prepared()?.scenario.time_limit_s())
    }

    /// A copy to change independently.
    fn copy(&self) -> Self {
        self.clone()
    }

    /// The ready-to-run simulation (its world and routes from the check).
    /// `serial`: step the agents on one thread whatever their number
    /// (results are bit-identical either way). `measure`: measure every
    /// state for `summary()` (the default); `False` steps at the bare
    /// cost of `flockform bench`, without a summary.
    #[pyo3(signature = (serial=false, measure=true))]
    fn build(&mut self, serial: bool, measure: bool) -> PyResult<PySimulation> {
        let p = self.prepared()?;
        PySimulation::from_prepared(&p, self.base.clone(), serial, measure)
    }

    fn __repr__(&mut self) -> String {
        match self.prepared() {
            Ok(p) => format!(
                "Scenario({}: {}, {} agents, {}, seed {})",
                p.label,
                p.scenario.name,
                p.scenario.total_agents(),
                p.scenario.method_label(),
                p.scenario.seed
            ),
            Err(_) => "Scenario(<invalid>)".into(),
        }
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    /// Pickled as the scene's TOML (a worker process rebuilds the same
    /// scene).
    fn __reduce__<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let text = self.to_toml()?;
        let label = self.label()?;
        let f = py
            .import("flockform._native")?
            .getattr("Scenario")?
            .getattr("from_toml")?;
        let base = self.base.clone();
        (f, (text, label, base)).into_pyobject(py)
    }
}

/// A running simulation, stepped from Python.
#[pyclass(module = "flockform._native", name = "Simulation")]
struct PySimulation {
    /// The stepper (in a mutex: the simulation's scratch is `Send`, not
    /// `Sync`; Python holds the GIL or one call at a time anyway).
    st: Mutex<Stepper>,
    /// The scene as TOML, its label and base folder (checkpoints replay
    /// from it when unpickled).
    toml: String,
    label: String,
    base: Option<PathBuf>,
    names: Vec<String>,
}

impl PySimulation {
    fn from_prepared(
        p: &Prepared,
        base: Option<PathBuf>,
        serial: bool,
        measure: bool,
    ) -> PyResult<Self> {
        let mut st = Stepper::new(&p.scenario, Some(&p.plan)).map_err(|e| scenario_error(&e))?;
        if !measure {
            st = st.unmeasured();
        }
        if serial {
            st.set_parallel_threshold(usize::MAX);
        }
        let names = p.scenario.groups().iter().map(|g| g.name.clone()).collect();
        Ok(PySimulation {
            st: Mutex::new(st),
            toml: p.scenario.to_toml(),
            label: p.label.clone(),
            base,
            names,
        })
    }

    /// The stepper, for a call that reads it.
    fn st(&self) -> std::sync::MutexGuard<'_, Stepper> {
        self.st.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The stepper, for a call that steps or restores it.
    fn st_mut(&mut self) -> &mut Stepper {
        self.st.get_mut().unwrap_or_else(|p| p.into_inner())
    }

    fn summary_json(&self) -> PyResult<String> {
        let summary = self.st().summary().ok_or_else(|| {
            RunError::new_err(
                "this simulation was built with measure=False: it has no summary\n  hint: build it with measure=True (the default)",
            )
        })?;
        flockform::output::numbers::to_json_pretty(&summary)
            .map_err(|e| RunError::new_err(e.to_string()))
    }
}

/// Points as an (n, 2) float64 array.
fn points<'py>(py: Python<'py>, p: &[flockform::math::Vec2]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = p.iter().flat_map(|v| [v.x, v.y]).collect();
    Array2::from_shape_vec((p.len(), 2), flat)
        .expect("n × 2 values")
        .into_pyarray(py)
        .into_any()
}

#[pymethods]
impl PySimulation {
    /// Takes up to `n` steps (n ≥ 0; the GIL released meanwhile), fewer
    /// when the run ends; returns the steps taken. Ctrl-C (any pending
    /// signal) is seen within about 0.1 s and raises KeyboardInterrupt
    /// after a whole step: the simulation stays valid.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        let n = u64::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("step(n): n must be >= 0, not {n}")))?;
        let st = self.st_mut();
        let mut taken = 0;
        while taken < n {
            let (now, over) = py.detach(|| {
                let clock = std::time::Instant::now();
                let mut now = 0;
                while taken + now < n && clock.elapsed().as_secs_f64() < 0.1 {
                    let k = st.step(1);
                    if k == 0 {
                        return (now, true);
                    }
                    now += k;
                }
                (now, false)
            });
            taken += now;
            if over {
                break;
            }
            py.check_signals()?;
        }
        Ok(taken)
    }

    /// Simulated time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.st().sim().time()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.st().sim().steps()
    }

    /// Step length Δt, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.st().sim().dt()
    }

    /// Number of agents.
    #[getter]
    fn agents(&self) -> usize {
        self.st().sim().poses().len()
    }

    /// Whether the run is over (every agent home and settled, trapped, or
    /// the time limit): `step` takes no further step.
    #[getter]
    fn done(&self) -> bool {
        self.st().done()
    }

    /// Why the run is over (`"settled"`, `"time-limit"`, `"trapped"`), or
    /// `None` while it goes on.
    #[getter]
    fn stop_reason(&self) -> Option<String> {
        self.st().stop_reason().and_then(|r| {
            serde_json::to_value(r)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
        })
    }

    /// The names of the groups, by group id.
    #[getter]
    fn group_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Hash of every agent's pose bits (16 hex digits): `summary.json`'s
    /// `state_hash` for the same state.
    #[getter]
    fn state_hash(&self) -> String {
        format!("{:016x}", self.st().sim().state_hash())
    }

    /// Every agent's state now, by id, as NumPy arrays (each made once):
    /// `x`, `y` position (m, float64), `theta` heading (rad, float64),
    /// `v` forward speed (m/s, float64), `omega` turn rate (rad/s,
    /// float64), `group` group id (int64), `arrived` on its goal circle
    /// now (bool), `outside` outside its formation's boundary after the
    /// last step (bool; false for methods without one).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let guard = self.st();
        let sim = guard.sim();
        let poses = sim.poses();
        let n = poses.len();
        let (mut x, mut y, mut th) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for p in poses {
            x.push(p.p.x);
            y.push(p.p.y);
            th.push(p.theta);
        }
        let d = PyDict::new(py);
        d.set_item("x", x.into_pyarray(py))?;
        d.set_item("y", y.into_pyarray(py))?;
        d.set_item("theta", th.into_pyarray(py))?;
        d.set_item("v", sim.speeds().to_vec().into_pyarray(py))?;
        d.set_item("omega", sim.turn_rates().to_vec().into_pyarray(py))?;
        let group: Vec<i64> = sim.group_of().iter().map(|&g| g as i64).collect();
        d.set_item("group", group.into_pyarray(py))?;
        d.set_item("arrived", sim.arrived().to_vec().into_pyarray(py))?;
        d.set_item("outside", sim.state().outside.clone().into_pyarray(py))?;
        Ok(d)
    }

    /// Each group's formation now, by group id: a dict with `name`,
    /// `method`, `agents` (first, end) ids, `center` (2,) m, `heading`
    /// rad, `nodes` the control nodes (k, 2) m (k = 8 for MDRRF, 0 for
    /// methods without nodes), `sensor_ends` (k, 2) m and `sensor_blocked`
    /// (k,) bool of the formation sensors, `boundary_kind` (`"none"`,
    /// `"ls"`, `"cc"`, …), `boundary` the closed outline (m, 2) m (first
    /// point not repeated), `refs` each agent's reference point (n, 2) m,
    /// `area_ratio` control-polygon area over nominal.
    fn formations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let frame = self.st().sim().frame();
        let out = PyList::empty(py);
        for (i, (g, s)) in self
            .st()
            .sim()
            .groups()
            .iter()
            .zip(&frame.groups)
            .enumerate()
        {
            let d = PyDict::new(py);
            d.set_item("name", self.names.get(i).cloned().unwrap_or_default())?;
            d.set_item("method", g.method.name())?;
            d.set_item("agents", (g.agents.start, g.agents.end))?;
            d.set_item("center", vec![s.center.x, s.center.y].into_pyarray(py))?;
            d.set_item("heading", s.heading)?;
            d.set_item("nodes", points(py, &s.nodes))?;
            d.set_item("sensor_ends", points(py, &s.sensor_ends))?;
            d.set_item("sensor_blocked", s.sensor_blocked.clone().into_pyarray(py))?;
            let kind = serde_json::to_value(s.boundary_kind)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default();
            d.set_item("boundary_kind", kind)?;
            d.set_item("boundary", points(py, &s.boundary))?;
            d.set_item("refs", points(py, &s.refs))?;
            d.set_item("area_ratio", s.area_ratio)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Every agent's range readings now, m, as an (agents, rays) float64
    /// array: ray k of a robot at body-frame angle β_k, what its planner
    /// would read against the current poses (walls, other robots, the LS
    /// boundary for an agent inside it), with the robot's range noise of
    /// the coming step; a free ray reads its reach. NaN past a robot's own
    /// ray count when groups differ.
    fn rays<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let st = self.st_mut();
        let (width, n) = (st.sim().max_rays(), st.sim().poses().len());
        let buf = py.detach(move || {
            let mut buf = Vec::new();
            st.sim().range_readings(&mut buf);
            buf
        });
        Array2::from_shape_vec((n, width), buf)
            .expect("n × rays values")
            .into_pyarray(py)
            .into_any()
    }

    /// The run's summary so far (the CLI's `summary.json` as a dict, at the
    /// same precision; `stop_reason` is `"step-budget"` while the run goes
    /// on).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary_json()?)
    }

    /// A copy of the state and measurements now ([`restore`] puts it back;
    /// it pickles: unpickled, it rebuilds the scene and replays to its
    /// step, checked against the state hash).
    fn checkpoint(&self) -> PyCheckpoint {
        // One lock: the state and its hash of the same instant.
        let (cp, hash) = {
            let st = self.st();
            (st.checkpoint(), format!("{:016x}", st.sim().state_hash()))
        };
        PyCheckpoint {
            cp: Arc::new(cp),
            toml: self.toml.clone(),
            label: self.label.clone(),
            base: self.base.clone(),
            hash,
        }
    }

    /// Puts a checkpoint of this simulation (or of one of the same scene)
    /// back: the run continues bit for bit from it.
    fn restore(&mut self, cp: &PyCheckpoint) -> PyResult<()> {
        if cp.toml != self.toml {
            return Err(PyValueError::new_err(
                "this checkpoint is of another scene: restore it into a simulation built from the same scenario",
            ));
        }
        self.st_mut()
            .restore(&cp.cp)
            .map_err(|e| PyValueError::new_err(format!("cannot restore: {e}")))
    }

    /// The scene that runs, as a scenario file.
    fn scenario_toml(&self) -> String {
        self.toml.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({}: {} agents, t = {:.3} s, {} steps{})",
            self.label,
            self.agents(),
            self.t(),
            self.steps(),
            if self.done() { ", done" } else { "" }
        )
    }
}

/// A simulation's state and measurements at one step.
#[pyclass(module = "flockform._native", name = "Checkpoint", frozen)]
struct PyCheckpoint {
    cp: Arc<StepperCheckpoint>,
    toml: String,
    label: String,
    base: Option<PathBuf>,
    hash: String,
}

#[pymethods]
impl PyCheckpoint {
    /// Steps taken at the checkpoint.
    #[getter]
    fn steps(&self) -> u64 {
        self.cp.steps()
    }

    /// The state hash at the checkpoint.
    #[getter]
    fn state_hash(&self) -> String {
        self.hash.clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py
            .import("flockform._native")?
            .getattr("_replay_checkpoint")?;
        (
            f,
            (
                self.toml.clone(),
                self.label.clone(),
                self.base.clone(),
                self.cp.steps(),
                self.hash.clone(),
            ),
        )
            .into_pyobject(py)
    }
}

/// Rebuilds a pickled checkpoint: the scene from its TOML, stepped to
/// `steps`, its state hash checked.
#[pyfunction]
fn _replay_checkpoint(
    py: Python<'_>,
    toml: String,
    label: String,
    base: Option<PathBuf>,
    steps: u64,
    hash: String,
) -> PyResult<PyCheckpoint> {
    let source = Source::Text {
        text: toml,
        label,
        base: base.clone(),
    };
    let p =
        CoreScenario::prepare(&source, &Overrides::default()).map_err(|e| scenario_error(&e))?;
    let mut sim = PySimulation::from_prepared(&p, base, false, true)?;
    let st = sim.st_mut();
    let taken = py.detach(move || st.step(steps));
    if taken != steps || sim.state_hash() != hash {
        return Err(PyValueError::new_err(format!(
            "the checkpoint does not replay: after {taken} of {steps} steps the state hash is {}, the checkpoint's {hash} (another flockform version?)",
            sim.state_hash()
        )));
    }
    Ok(sim.checkpoint())
}

/// Runs a scenario to its end into the folder `out`, writing `outputs`
/// (names as the CLI's `--outputs`: trajectory, timeseries, events,
/// recording, mcap, sheet, snapshot, gif, replay, plots, summary, all)
/// with frames every `record_every` steps (default: 1 s of simulated
/// time). Returns the summary as `summary.json` text. An earlier run in
/// `out` is kept until this one succeeds.
#[pyfunction]
#[pyo3(signature = (scenario, out, outputs=None, record_every=None))]
fn _run(
    py: Python<'_>,
    scenario: &mut PyScenario,
    out: PathBuf,
    outputs: Option<Vec<String>>,
    record_every: Option<u64>,
) -> PyResult<String> {
    let p = scenario.prepared()?;
    let names = outputs.unwrap_or_else(|| vec!["all".into()]);
    let outputs =
        Outputs::parse(&names, &output_names(), "outputs").map_err(PyValueError::new_err)?;
    let every = RunOptions {
        record_every,
        ..RunOptions::default()
    }
    .record_every_for(&p.scenario);
    let inputs: Vec<PathBuf> = match &scenario.source {
        Source::Named { arg, .. } if Path::new(arg).is_file() => vec![PathBuf::from(arg)],
        _ => Vec::new(),
    };
    py.detach(move || {
        let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        let folder = RunFolder::begin_guarded(&out, &input_refs)
            .map_err(|e| RunError::new_err(e.to_string()))?;
        let made = (|| -> Result<_, String> {
            folder
                .write("scenario.toml", &p.scenario.to_toml())
                .map_err(|e| e.to_string())?;
            let mut sinks = outputs.sinks(folder.stage(), every, &DrawOptions::default());
            Runner::new(&p.scenario)
                .plan(&p.plan)
                .options(RunOptions {
                    record_every: Some(every),
                    ..RunOptions::default()
                })
                .run(&mut sinks)
                .map_err(|e| e.to_string())
        })();
        let outcome = match made {
            Ok(o) => o,
            Err(e) => {
                folder.abandon();
                return Err(RunError::new_err(e));
            }
        };
        folder
            .commit(&outcome.summary)
            .map_err(|e| RunError::new_err(e.to_string()))?;
        let text = std::fs::read_to_string(out.join("summary.json")).map_err(|e| {
            RunError::new_err(format!("{}: {e}", out.join("summary.json").display()))
        })?;
        Ok(text)
    })
}

/// Checks a recording (`recording.jsonl`) whole, raising `ValueError` with
/// the file, line and fix for the first thing wrong.
#[pyfunction]
fn _check_recording(py: Python<'_>, path: PathBuf) -> PyResult<()> {
    py.detach(|| {
        flockform::output::recording::RecordingFile::open(&path)
            .map(|_| ())
            .map_err(|e| PyValueError::new_err(e.to_string()))
    })
}

/// A prepared sweep, cached per process by plan path and text, so a
/// worker running many jobs of one plan expands it once.
fn sweep_for(plan: &Path) -> PyResult<Arc<Sweep>> {
    type Cache = HashMap<(PathBuf, String), Arc<Sweep>>;
    static CACHE: Mutex<Option<Cache>> = Mutex::new(None);
    let text = flockform::scenario::read_text(plan, 4 << 20).map_err(|e| {
        SweepError::new_err(format!("{}: cannot read the plan: {e}", plan.display()))
    })?;
    let key = (plan.to_path_buf(), text.clone());
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(s) = cache.get_or_insert_with(HashMap::new).get(&key) {
        return Ok(s.clone());
    }
    let parsed = SweepPlan::parse(&text, plan).map_err(|e| SweepError::new_err(e.to_string()))?;
    let sweep =
        Arc::new(Sweep::prepare(parsed, &()).map_err(|e| SweepError::new_err(e.to_string()))?);
    let map = cache.get_or_insert_with(HashMap::new);
    if map.len() > 16 {
        map.clear();
    }
    map.insert(key, sweep.clone());
    Ok(sweep)
}

/// Runs one job of the sweep plan at `plan` (by its run id) and returns
/// its row as JSON text: what a worker process does.
#[pyfunction]
fn _sweep_job(py: Python<'_>, plan: PathBuf, run_id: String) -> PyResult<String> {
    py.detach(|| {
        let sweep = sweep_for(&plan)?;
        let job = sweep
            .jobs()
            .iter()
            .find(|j| j.run_id == run_id)
            .ok_or_else(|| {
                SweepError::new_err(format!("{}: no run {run_id} in this plan", plan.display()))
            })?;
        let row = sweep.run_job(job);
        serde_json::to_string(&row).map_err(|e| SweepError::new_err(e.to_string()))
    })
}

/// Runs a whole sweep plan in this process (the CLI's `flockform sweep`):
/// the shard `"K/N"` (default all) into `out`, on the library's thread
/// pool. Returns the number of rows.
#[pyfunction]
#[pyo3(signature = (plan, out, shard=None, pictures=false, command=Vec::new()))]
fn _sweep_local(
    py: Python<'_>,
    plan: PathBuf,
    out: PathBuf,
    shard: Option<String>,
    pictures: bool,
    command: Vec<String>,
) -> PyResult<usize> {
    let shard = parse_shard(shard)?;
    py.detach(|| {
        let sweep = sweep_for(&plan)?;
        let stop = std::sync::atomic::AtomicBool::new(false);
        let pictures = if pictures {
            Pictures::Failed
        } else {
            Pictures::None
        };
        sweep
            .run_in(&out, shard, pictures, &command, &stop, &())
            .map(|rows| rows.len())
            .map_err(|e| SweepError::new_err(e.to_string()))
    })
}

fn parse_shard(shard: Option<String>) -> PyResult<Shard> {
    match shard {
        None => Ok(Shard::default()),
        Some(s) => Shard::parse(&s, &|k| std::env::var(k).ok()).map_err(SweepError::new_err),
    }
}

/// A sweep folder open for a driver whose workers run the jobs
/// elsewhere: `todo()` lists the run ids to run, `record(row)` appends
/// each row as it comes back, `finish()` writes the aggregates.
#[pyclass(module = "flockform._native", name = "SweepDriver")]
struct PySweepDriver {
    /// The open folder (it holds the shared sweep); `None` once finished.
    folder: Option<SweepFolder<'static>>,
    plan: PathBuf,
}

impl PySweepDriver {
    fn folder(&self) -> PyResult<&SweepFolder<'static>> {
        self.folder
            .as_ref()
            .ok_or_else(|| SweepError::new_err("this sweep folder is finished"))
    }
}

#[pymethods]
impl PySweepDriver {
    /// Opens `out` for the shard `"K/N"` (default all) of the plan at
    /// `plan`: locked, its journal read (rows kept), `plan.toml` written.
    #[new]
    #[pyo3(signature = (plan, out, shard=None))]
    fn new(py: Python<'_>, plan: PathBuf, out: PathBuf, shard: Option<String>) -> PyResult<Self> {
        let shard = parse_shard(shard)?;
        py.detach(|| {
            let folder = sweep_for(&plan)?
                .open_shared(&out, shard)
                .map_err(|e| SweepError::new_err(e.to_string()))?;
            Ok(PySweepDriver {
                folder: Some(folder),
                plan,
            })
        })
    }

    /// The plan file's path (what workers are given).
    #[getter]
    fn plan(&self) -> PathBuf {
        self.plan.clone()
    }

    /// The run ids the folder does not hold yet, in plan order.
    fn todo(&self) -> PyResult<Vec<String>> {
        Ok(self
            .folder()?
            .todo()
            .iter()
            .map(|j| j.run_id.clone())
            .collect())
    }

    /// Runs the folder already held.
    fn kept(&self) -> PyResult<usize> {
        Ok(self.folder()?.kept())
    }

    /// Appends a row (JSON text from a worker's `_sweep_job`) to
    /// runs.jsonl and runs.csv.
    fn record(&self, py: Python<'_>, row: String) -> PyResult<()> {
        let folder = self.folder()?;
        let row: SweepRow = serde_json::from_str(&row)
            .map_err(|e| SweepError::new_err(format!("not a sweep row: {e}")))?;
        py.detach(|| folder.record(row))
            .map_err(|e| SweepError::new_err(e.to_string()))
    }

    /// Writes summary.csv, table.md, the plots and meta.json (with
    /// `command`) once every run is recorded; the number of rows.
    #[pyo3(signature = (pictures=false, command=Vec::new()))]
    fn finish(&mut self, py: Python<'_>, pictures: bool, command: Vec<String>) -> PyResult<usize> {
        let folder = self
            .folder
            .take()
            .ok_or_else(|| SweepError::new_err("this sweep folder is finished"))?;
        let pictures = if pictures {
            Pictures::Failed
        } else {
            Pictures::None
        };
        py.detach(|| folder.finish(pictures, &command))
            .map(|rows| rows.len())
            .map_err(|e| SweepError::new_err(e.to_string()))
    }
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyCheckpoint>()?;
    m.add_class::<PySweepDriver>()?;
    m.add_function(wrap_pyfunction!(_replay_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(_run, m)?)?;
    m.add_function(wrap_pyfunction!(_check_recording, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_job, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    env::register(m)?;
    Ok(())
}
