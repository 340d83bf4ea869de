//! The learning environments' native side (`flockform.env`): thin wrappers
//! of the library's [`flockform::learn`] types that move NumPy arrays in
//! and out and release the GIL while stepping.

use super::{PyScenario, RunError, json_to_py, scenario_error, whole};
use flockform::learn::{
    AgentEnv, EnvOptions, FORMATION_OBS, FormationEnv, RewardWeights, VecEnv, command_limits,
};
use flockform::sim::Simulation;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Mutex;

/// Reward weights from a dict of the [`RewardWeights`] names (missing
/// names keep their defaults; an unknown name is an error naming it).
fn weights(d: Option<&Bound<'_, PyDict>>) -> PyResult<RewardWeights> {
    let mut w = RewardWeights::default();
    let Some(d) = d else { return Ok(w) };
    for (k, v) in d.iter() {
        let name: String = k.extract()?;
        let x: f64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!("rewards[{name:?}] must be a number, not {}", v))
        })?;
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "rewards[{name:?}] must be finite, not {x}"
            )));
        }
        let slot = match name.as_str() {
            "progress" => &mut w.progress,
            "arrival" => &mut w.arrival,
            "collision" => &mut w.collision,
            "wall" => &mut w.wall,
            "formation" => &mut w.formation,
            "time" => &mut w.time,
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown reward term {other:?}: the terms are progress, arrival, collision, wall, formation, time"
                )));
            }
        };
        *slot = x;
    }
    Ok(w)
}

/// The options of an env from the constructor's arguments.
fn options(
    neighbours: i64,
    neighbour_radius: f64,
    rewards: Option<&Bound<'_, PyDict>>,
    experts: Vec<String>,
    measure: bool,
    solid_walls: bool,
    park_with_method: bool,
) -> PyResult<EnvOptions> {
    let k = whole("neighbours", neighbours)? as usize;
    if k > 32 {
        return Err(PyValueError::new_err(format!(
            "neighbours must be 0–32, not {k}"
        )));
    }
    if !(neighbour_radius.is_finite() && neighbour_radius > 0.0) {
        return Err(PyValueError::new_err(format!(
            "neighbour_radius must be a positive number of metres, not {neighbour_radius}"
        )));
    }
    for m in &experts {
        if flockform::methods::method(m).is_none() {
            return Err(PyValueError::new_err(format!(
                "unknown expert method {m:?}: use one of {}",
                flockform::methods::method_names().join(", ")
            )));
        }
    }
    Ok(EnvOptions {
        neighbours: k,
        neighbour_radius,
        rewards: weights(rewards)?,
        experts,
        measure,
        solid_walls,
        park_with_method,
    })
}

fn limits_array<'py>(py: Python<'py>, sim: &Simulation) -> Bound<'py, PyAny> {
    let l = command_limits(sim);
    let flat: Vec<f64> = l.iter().flat_map(|&(v, w)| [v, w]).collect();
    Array2::from_shape_vec((l.len(), 2), flat)
        .expect("n × 2")
        .into_pyarray(py)
        .into_any()
}

fn commands_array<'py>(py: Python<'py>, c: &[flockform::planner::Command]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = c.iter().flat_map(|c| [c.v, c.omega]).collect();
    Array2::from_shape_vec((c.len(), 2), flat)
        .expect("n × 2")
        .into_pyarray(py)
        .into_any()
}

fn picture<'py>(py: Python<'py>, sim: &Simulation, width: i64) -> PyResult<Bound<'py, PyAny>> {
    if !(64..=4096).contains(&width) {
        return Err(PyValueError::new_err(format!(
            "render width must be 64–4096 px, not {width}"
        )));
    }
    let (w, h, rgb) = flockform::learn::picture(sim, width as u32);
    Ok(Array3::from_shape_vec((h as usize, w as usize, 3), rgb)
        .expect("h × w × 3")
        .into_pyarray(py)
        .into_any())
}

fn summary<'py>(py: Python<'py>, env: &AgentEnv) -> PyResult<Bound<'py, PyAny>> {
    let s = env.stepper().summary().ok_or_else(|| {
        RunError::new_err(
            "this environment was made with measure=False: it has no summary\n  hint: pass measure=True",
        )
    })?;
    let text = flockform::output::numbers::to_json_pretty(&s)
        .map_err(|e| RunError::new_err(e.to_string()))?;
    json_to_py(py, &text)
}

/// One scene whose every robot is an agent (`flockform.env.ParallelEnv`
/// and `SceneEnv` build on it).
#[pyclass(module = "flockform._native", name = "AgentEnv")]
struct PyAgentEnv {
    env: Mutex<AgentEnv>,
    names: Vec<String>,
}

impl PyAgentEnv {
    fn env(&mut self) -> &mut AgentEnv {
        self.env.get_mut().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl PyAgentEnv {
    #[new]
    #[pyo3(signature = (scenario, seed=0, randomize=false, neighbours=4, neighbour_radius=2.0, rewards=None, experts=Vec::new(), measure=false, solid_walls=true, park_with_method=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &PyScenario,
        seed: i64,
        randomize: bool,
        neighbours: i64,
        neighbour_radius: f64,
        rewards: Option<&Bound<'_, PyDict>>,
        experts: Vec<String>,
        measure: bool,
        solid_walls: bool,
        park_with_method: bool,
    ) -> PyResult<Self> {
        let opts = options(
            neighbours,
            neighbour_radius,
            rewards,
            experts,
            measure,
            solid_walls,
            park_with_method,
        )?;
        let seed = whole("seed", seed)?;
        let maker = scenario.maker(randomize);
        let env = py
            .detach(|| AgentEnv::new(maker, opts, seed))
            .map_err(|e| scenario_error(&e))?;
        let names = env
            .stepper()
            .scenario()
            .groups()
            .iter()
            .map(|g| g.name.clone())
            .collect();
        Ok(Self {
            env: Mutex::new(env),
            names,
        })
    }

    /// Starts the episode of `seed` (a new draw with randomize).
    fn reset(&mut self, py: Python<'_>, seed: i64) -> PyResult<()> {
        let seed = whole("seed", seed)?;
        let env = self.env();
        py.detach(|| env.reset(seed))
            .map_err(|e| scenario_error(&e))?;
        self.names = self
            .env()
            .stepper()
            .scenario()
            .groups()
            .iter()
            .map(|g| g.name.clone())
            .collect();
        Ok(())
    }

    /// Every agent's observation, an (agents, dim) float32 array.
    fn observe<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let env = self.env();
        let (n, d) = (env.agents(), env.layout().dim());
        let buf = py.detach(|| {
            let mut buf = vec![0f32; n * d];
            env.observe(&mut buf);
            buf
        });
        Array2::from_shape_vec((n, d), buf)
            .expect("n × d")
            .into_pyarray(py)
            .into_any()
    }

    /// One step with `actions` ((agents, 2) float64: v m/s, ω rad/s; None:
    /// every agent its method's command). Returns (rewards (agents,)
    /// float64, terminated (agents,) bool, truncated bool).
    #[pyo3(signature = (actions=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.env().agents();
        let acts: Option<Vec<[f64; 2]>> = match actions {
            Some(a) => {
                let a = a.as_array();
                if a.shape() != [n, 2] {
                    return Err(PyValueError::new_err(format!(
                        "actions must have shape ({n}, 2), not {:?}",
                        a.shape()
                    )));
                }
                if let Some(k) = a.iter().position(|x| !x.is_finite()) {
                    return Err(PyValueError::new_err(format!(
                        "actions[{}, {}] is {}: every command must be a finite number",
                        k / 2,
                        k % 2,
                        a.iter().nth(k).copied().unwrap_or(f64::NAN)
                    )));
                }
                Some(a.rows().into_iter().map(|r| [r[0], r[1]]).collect())
            }
            None => None,
        };
        let env = self.env();
        let out = py.detach(|| env.step(acts.as_deref()));
        (
            Array1::from(out.rewards).into_pyarray(py),
            Array1::from(out.terminated).into_pyarray(py),
            out.truncated,
        )
            .into_pyobject(py)
    }

    /// What `method` commands every agent now, (agents, 2) float64 (v, ω):
    /// the scene's own method, or one named in `experts=`.
    fn expert<'py>(&mut self, py: Python<'py>, method: &str) -> PyResult<Bound<'py, PyAny>> {
        let own = self.env().stepper().scenario().method.name.clone();
        match self.env().expert(method) {
            Some(c) => Ok(commands_array(py, c)),
            None => Err(PyValueError::new_err(format!(
                "no expert {method:?} in this environment: its method is {own:?}\n  hint: name it in experts=[...] when making the environment"
            ))),
        }
    }

    /// Each agent's command limits, (agents, 2) float64: v_max m/s (its
    /// method's agent speed) and ω_max rad/s (its robot's).
    fn limits<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        limits_array(py, self.env().stepper().sim())
    }

    /// Number of agents.
    #[getter]
    fn agents(&mut self) -> usize {
        self.env().agents()
    }
    /// Values per agent observation.
    #[getter]
    fn dim(&mut self) -> usize {
        self.env().layout().dim()
    }
    /// Range readings per observation.
    #[getter]
    fn rays(&mut self) -> usize {
        self.env().layout().rays
    }
    /// Simulated time, s.
    #[getter]
    fn t(&mut self) -> f64 {
        self.env().stepper().sim().time()
    }
    /// Steps taken this episode.
    #[getter]
    fn steps(&mut self) -> u64 {
        self.env().stepper().sim().steps()
    }
    /// Step length, s.
    #[getter]
    fn dt(&mut self) -> f64 {
        self.env().stepper().sim().dt()
    }
    /// The scene's time limit, s.
    #[getter]
    fn time_limit(&mut self) -> f64 {
        self.env().stepper().scenario().time_limit_s()
    }
    /// Whether the episode is over.
    #[getter]
    fn over(&mut self) -> bool {
        self.env().over()
    }
    /// Why the run stopped, if it did (`"settled"`, `"time-limit"`, …).
    #[getter]
    fn stop_reason(&mut self) -> Option<String> {
        self.env()
            .stepper()
            .stop_reason()
            .and_then(|r| serde_json::to_value(r).ok())
            .and_then(|v| v.as_str().map(String::from))
    }
    /// The scene's method.
    #[getter]
    fn method(&mut self) -> String {
        self.env().stepper().scenario().method.name.clone()
    }
    /// The groups' names, by group id.
    #[getter]
    fn group_names(&self) -> Vec<String> {
        self.names.clone()
    }
    /// Each agent's group id, (agents,) int64.
    fn group_of<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let g: Vec<i64> = self
            .env()
            .stepper()
            .sim()
            .group_of()
            .iter()
            .map(|&g| g as i64)
            .collect();
        g.into_pyarray(py).into_any()
    }
    /// The state hash `flockform run` prints (16 hex digits).
    #[getter]
    fn state_hash(&mut self) -> String {
        format!("{:016x}", self.env().stepper().sim().state_hash())
    }
    /// Poses and speeds now: a dict of (agents,) float64 arrays `x`, `y`
    /// (m), `theta` (rad), `v` (m/s), `omega` (rad/s) and bool `arrived`.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.env().stepper().sim();
        let d = PyDict::new(py);
        let p = sim.poses();
        d.set_item(
            "x",
            p.iter().map(|p| p.p.x).collect::<Vec<_>>().into_pyarray(py),
        )?;
        d.set_item(
            "y",
            p.iter().map(|p| p.p.y).collect::<Vec<_>>().into_pyarray(py),
        )?;
        d.set_item(
            "theta",
            p.iter()
                .map(|p| p.theta)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        d.set_item("v", sim.speeds().to_vec().into_pyarray(py))?;
        d.set_item("omega", sim.turn_rates().to_vec().into_pyarray(py))?;
        d.set_item("arrived", sim.arrived().to_vec().into_pyarray(py))?;
        Ok(d)
    }
    /// The run's summary so far (`summary.json` as a dict; measure=True).
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        summary(py, self.env())
    }
    /// The scene now as an (height, width, 3) uint8 RGB picture.
    #[pyo3(signature = (width=800))]
    fn render<'py>(&mut self, py: Python<'py>, width: i64) -> PyResult<Bound<'py, PyAny>> {
        picture(py, self.env().stepper().sim(), width)
    }
    /// The episode's scene as scenario TOML.
    fn scenario_toml(&mut self) -> String {
        self.env().stepper().scenario().to_toml()
    }
}

/// Copies of a scene stepped together in one call (`flockform.env.VectorEnv`).
#[pyclass(module = "flockform._native", name = "VecEnv")]
struct PyVecEnv {
    env: Mutex<VecEnv>,
    pool: Option<rayon::ThreadPool>,
}

impl PyVecEnv {
    fn env(&mut self) -> &mut VecEnv {
        self.env.get_mut().unwrap_or_else(|p| p.into_inner())
    }
    fn shape(&mut self) -> (usize, usize, usize) {
        let v = self.env();
        let e = &v.envs()[0];
        (v.envs().len(), e.agents(), e.layout().dim())
    }
    fn observe_all<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let (b, n, d) = self.shape();
        let mut buf = vec![0f32; b * n * d];
        let env = self.env.get_mut().unwrap_or_else(|p| p.into_inner());
        py.detach(|| {
            for (e, o) in env.envs_mut().iter_mut().zip(buf.chunks_mut(n * d)) {
                e.observe(o);
            }
        });
        Array3::from_shape_vec((b, n, d), buf)
            .expect("b × n × d")
            .into_pyarray(py)
            .into_any()
    }
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (scenario, copies, seed=0, randomize=false, neighbours=4, neighbour_radius=2.0, rewards=None, threads=None, solid_walls=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &PyScenario,
        copies: i64,
        seed: i64,
        randomize: bool,
        neighbours: i64,
        neighbour_radius: f64,
        rewards: Option<&Bound<'_, PyDict>>,
        threads: Option<i64>,
        solid_walls: bool,
    ) -> PyResult<Self> {
        let b = whole("copies", copies)? as usize;
        if b == 0 {
            return Err(PyValueError::new_err("copies must be at least 1"));
        }
        let opts = options(
            neighbours,
            neighbour_radius,
            rewards,
            Vec::new(),
            false,
            solid_walls,
            false,
        )?;
        let seed = whole("seed", seed)?;
        let pool = match threads {
            None => None,
            Some(t) => {
                let t = whole("threads", t)? as usize;
                Some(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(t.max(1))
                        .build()
                        .map_err(|e| RunError::new_err(e.to_string()))?,
                )
            }
        };
        let maker = scenario.maker(randomize);
        let make = || VecEnv::new(maker, opts, b, seed);
        let env = py
            .detach(|| match &pool {
                Some(p) => p.install(make),
                None => make(),
            })
            .map_err(|e| scenario_error(&e))?;
        Ok(Self {
            env: Mutex::new(env),
            pool,
        })
    }

    /// Resets copy b to seed `seed + b`; returns the observations
    /// (copies, agents, dim) float32.
    fn reset<'py>(&mut self, py: Python<'py>, seed: i64) -> PyResult<Bound<'py, PyAny>> {
        let seed = whole("seed", seed)?;
        let (env, pool) = (
            self.env.get_mut().unwrap_or_else(|p| p.into_inner()),
            &self.pool,
        );
        py.detach(|| match pool {
            Some(p) => p.install(|| env.reset(seed)),
            None => env.reset(seed),
        })
        .map_err(|e| scenario_error(&e))?;
        Ok(self.observe_all(py))
    }

    /// One step of every copy with `actions` (copies, agents, 2) float64.
    /// Returns (obs (copies, agents, dim) float32, rewards (copies, agents)
    /// float64, terminated (copies, agents) bool, truncated (copies,) bool,
    /// reset (copies,) bool: the copies this call reset instead of
    /// stepping, Gymnasium's next-step autoreset).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray3<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (b, n, d) = self.shape();
        let a = actions.as_array();
        if a.shape() != [b, n, 2] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({b}, {n}, 2), not {:?}",
                a.shape()
            )));
        }
        if let Some(k) = a.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "actions[{}, {}, {}] is not a finite number: every command must be",
                k / (2 * n),
                (k / 2) % n,
                k % 2
            )));
        }
        let acts: Vec<[f64; 2]> = match a.as_slice() {
            Some(s) => s.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            None => a
                .rows()
                .into_iter()
                .map(|r| [r[0], r[1]])
                .collect::<Vec<_>>(),
        };
        let mut obs = vec![0f32; b * n * d];
        let mut rew = vec![0f64; b * n];
        let mut term = vec![false; b * n];
        let mut trunc = vec![false; b];
        let (env, pool) = (
            self.env.get_mut().unwrap_or_else(|p| p.into_inner()),
            &self.pool,
        );
        let reset = py
            .detach(|| {
                let mut go = || env.step(&acts, &mut obs, &mut rew, &mut term, &mut trunc);
                match pool {
                    Some(p) => p.install(go),
                    None => go(),
                }
            })
            .map_err(|e| scenario_error(&e))?;
        (
            Array3::from_shape_vec((b, n, d), obs)
                .expect("b × n × d")
                .into_pyarray(py),
            Array2::from_shape_vec((b, n), rew)
                .expect("b × n")
                .into_pyarray(py),
            Array2::from_shape_vec((b, n), term)
                .expect("b × n")
                .into_pyarray(py),
            Array1::from(trunc).into_pyarray(py),
            Array1::from(reset).into_pyarray(py),
        )
            .into_pyobject(py)
    }

    /// What each copy's own method commands every agent now, (copies,
    /// agents, 2) float64.
    fn expert<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let (b, n, _) = self.shape();
        let mut flat = Vec::with_capacity(b * n * 2);
        for e in self.env().envs_mut() {
            let m = e.stepper().scenario().method.name.clone();
            let c = e.expert(&m).expect("the scene's own method");
            flat.extend(c.iter().flat_map(|c| [c.v, c.omega]));
        }
        Array3::from_shape_vec((b, n, 2), flat)
            .expect("b × n × 2")
            .into_pyarray(py)
            .into_any()
    }

    /// Each agent's command limits (agents, 2): v_max m/s and ω_max rad/s.
    fn limits<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        limits_array(py, self.env().envs()[0].stepper().sim())
    }
    /// Number of copies.
    #[getter]
    fn copies(&mut self) -> usize {
        self.shape().0
    }
    /// Agents per copy.
    #[getter]
    fn agents(&mut self) -> usize {
        self.shape().1
    }
    /// Values per agent observation.
    #[getter]
    fn dim(&mut self) -> usize {
        self.shape().2
    }
    /// Range readings per observation.
    #[getter]
    fn rays(&mut self) -> usize {
        self.env().envs()[0].layout().rays
    }
    /// Each copy's current episode seed.
    #[getter]
    fn seeds(&mut self) -> Vec<u64> {
        self.env().envs().iter().map(AgentEnv::seed).collect()
    }
    /// Each copy's state hash now (16 hex digits).
    fn state_hashes(&mut self) -> Vec<String> {
        self.env()
            .envs()
            .iter()
            .map(|e| format!("{:016x}", e.stepper().sim().state_hash()))
            .collect()
    }
    /// Copy `b`'s scene now as an (height, width, 3) uint8 RGB picture.
    #[pyo3(signature = (b=0, width=800))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        b: usize,
        width: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env();
        let e = env.envs().get(b).ok_or_else(|| {
            PyValueError::new_err(format!(
                "copy {b} does not exist: there are {}",
                env.envs().len()
            ))
        })?;
        picture(py, e.stepper().sim(), width)
    }
}

/// One MDRRF formation flown by a policy (`flockform.env.FormationEnv`).
#[pyclass(module = "flockform._native", name = "FormationEnv")]
struct PyFormationEnv {
    env: Mutex<FormationEnv>,
}

impl PyFormationEnv {
    fn env(&mut self) -> &mut FormationEnv {
        self.env.get_mut().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl PyFormationEnv {
    #[new]
    #[pyo3(signature = (scenario, group=0, seed=0, randomize=false, rewards=None, measure=false, solid_walls=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &PyScenario,
        group: i64,
        seed: i64,
        randomize: bool,
        rewards: Option<&Bound<'_, PyDict>>,
        measure: bool,
        solid_walls: bool,
    ) -> PyResult<Self> {
        let opts = options(0, 2.0, rewards, Vec::new(), measure, solid_walls, false)?;
        let (group, seed) = (whole("group", group)? as usize, whole("seed", seed)?);
        let maker = scenario.maker(randomize);
        let env = py
            .detach(|| FormationEnv::new(maker, opts, group, seed))
            .map_err(|e| scenario_error(&e))?;
        Ok(Self {
            env: Mutex::new(env),
        })
    }
    /// Starts the episode of `seed`.
    fn reset(&mut self, py: Python<'_>, seed: i64) -> PyResult<()> {
        let seed = whole("seed", seed)?;
        let env = self.env();
        py.detach(|| env.reset(seed))
            .map_err(|e| scenario_error(&e))
    }
    /// The observation now, (24,) float32 (see docs/LEARNING.md).
    fn observe<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyAny> {
        let o = self.env().observe();
        debug_assert_eq!(o.len(), FORMATION_OBS);
        o.to_vec().into_pyarray(py).into_any()
    }
    /// One formation step: frame speed `v` m/s, turn rate `omega` rad/s,
    /// nominal size `scale` (0.5–1.5). Returns (reward, terminated,
    /// truncated).
    #[pyo3(signature = (v, omega, scale=1.0))]
    fn step(&mut self, py: Python<'_>, v: f64, omega: f64, scale: f64) -> (f64, bool, bool) {
        let env = self.env();
        py.detach(|| env.step(v, omega, scale))
    }
    /// (v_f m/s, ψ̇_max rad/s): the pilot's limits.
    #[getter]
    fn limits(&mut self) -> (f64, f64) {
        self.env().limits()
    }
    /// Simulated time, s.
    #[getter]
    fn t(&mut self) -> f64 {
        self.env().agents().stepper().sim().time()
    }
    /// Whether the episode is over.
    #[getter]
    fn over(&mut self) -> bool {
        self.env().agents().over()
    }
    /// The state hash now (16 hex digits).
    #[getter]
    fn state_hash(&mut self) -> String {
        format!("{:016x}", self.env().agents().stepper().sim().state_hash())
    }
    /// The run's summary so far (measure=True).
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        summary(py, self.env().agents())
    }
    /// The scene now as an (height, width, 3) uint8 RGB picture.
    #[pyo3(signature = (width=800))]
    fn render<'py>(&mut self, py: Python<'py>, width: i64) -> PyResult<Bound<'py, PyAny>> {
        picture(py, self.env().agents().stepper().sim(), width)
    }
}

/// Adds the env classes to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAgentEnv>()?;
    m.add_class::<PyVecEnv>()?;
    m.add_class::<PyFormationEnv>()?;
    Ok(())
}
