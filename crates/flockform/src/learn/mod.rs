//! Learning environments over flockform's worlds (docs/LEARNING.md): the
//! engine behind the Python package's `flockform.env` (PettingZoo's
//! Parallel API, Gymnasium, a vectorised env).
//!
//! - [`SceneMaker`] makes the scene of each episode from a source and a
//!   seed (a generator's parameters drawn from the seed with `randomize`).
//! - [`AgentEnv`] is one scene whose every robot is an agent: it builds
//!   each agent's observation ([`ObsLayout`]), applies external (v, ω)
//!   commands through [`Stepper::step_with`], and scores each step with
//!   the documented reward terms ([`RewardWeights`]). The scene's own
//!   method still decides every step, so its commands are the expert's
//!   ([`AgentEnv::expert`]); other methods run as shadows that receive the
//!   same commands and so see the same states.
//! - [`FormationEnv`] hands one MDRRF formation's frame to a policy
//!   ([`FramePilot`]); the agents inside run their planners.
//! - [`VecEnv`] steps copies of an [`AgentEnv`] in parallel, with
//!   Gymnasium's next-step autoreset.
//!
//! Everything is deterministic: the same source, seed and actions give the
//! same bits at any thread count.

use crate::math::{Aabb, Pose, Real, Vec2};
use crate::methods::{FramePilot, GroupSample};
use crate::planner::{Command, Guidance};
use crate::rng::hash_key;
use crate::run::Stepper;
use crate::scenario::{Overrides, Prepared, Scenario, ScenarioError, Source, generators};
use crate::sim::{Simulation, StopReason};
use rayon::prelude::*;
use std::path::PathBuf;

/// Makes an episode's scene from its seed: a [`Source`] with
/// [`Overrides`] (the seed replaced by the episode's) and dotted fields
/// set after them; with `randomize`, a generator's free parameters are
/// drawn from the seed (as `compare --randomize` draws them).
#[derive(Clone, Debug)]
pub struct SceneMaker {
    /// Where the scene comes from.
    pub source: Source,
    /// What to change in it (its `seed` is replaced by each episode's).
    pub overrides: Overrides,
    /// Dotted fields set after the overrides ([`Scenario::set_fields`]).
    pub fields: Vec<(String, toml::Value)>,
    /// Folder a relative `[world] map` of a set field is read from.
    pub base: Option<PathBuf>,
    /// Draw a generator's free parameters from each episode's seed.
    pub randomize: bool,
}

impl SceneMaker {
    /// The scene of the episode with this seed, checked and planned. With
    /// `randomize`, a draw the checks refuse (a generator's parameters can
    /// combine into a scene that cannot run, e.g. a self-crossing wall) is
    /// replaced by the next of up to [`DRAW_ATTEMPTS`] draws keyed by
    /// (seed, attempt), so a seed always gives the same scene; the
    /// episode's seed (noise, placement) stays `seed`.
    pub fn make(&self, seed: u64) -> Result<Prepared, ScenarioError> {
        let overrides = Overrides {
            seed: Some(seed),
            ..self.overrides.clone()
        };
        let prepare = |source: &Source| {
            Scenario::prepare_with_fields(source, &overrides, &self.fields, self.base.as_deref())
        };
        match &self.source {
            Source::Named {
                arg,
                params,
                perturb,
            } if self.randomize => {
                let g = generators::generator(arg).ok_or_else(|| ScenarioError::Overrides {
                    label: arg.clone(),
                    message: format!(
                        "randomize draws a generator's parameters, and `{arg}` is not a generator\n  hint: use one of the generators `flockform scenarios` lists, or randomize=False"
                    ),
                })?;
                let mut first = None;
                for attempt in 0..DRAW_ATTEMPTS {
                    let key = if attempt == 0 {
                        seed
                    } else {
                        hash_key(&[seed, attempt])
                    };
                    let source = Source::Named {
                        arg: arg.clone(),
                        params: g.random_params_fixing(key, params),
                        perturb: *perturb,
                    };
                    match prepare(&source) {
                        Ok(p) => return Ok(p),
                        Err(e) => {
                            first.get_or_insert(e);
                        }
                    }
                }
                Err(first.expect("at least one attempt"))
            }
            s => prepare(s),
        }
    }
}

/// Draws a randomised episode tries before giving up ([`SceneMaker::make`]).
pub const DRAW_ATTEMPTS: u64 = 16;

/// Weights of the per-agent reward terms, each per step (docs/LEARNING.md).
/// The reward of agent i after a step is
/// `progress·(φ_before − φ_after) + arrival·[i arrived this step]
///  − collision·[i touches another robot] − wall·[i overlaps an obstacle]
///  − formation·|p_i − r_i| − time`,
/// with φ the agent's distance to go along its group's route (to its goal
/// without a route), m, and r_i its MDRRF (or FRF) reference point now
/// (the term is 0 for methods without reference points). An agent that has
/// arrived is done: it gets no reward after its arrival step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardWeights {
    /// Per metre of progress along the route (default 1).
    pub progress: Real,
    /// Once, on arrival (default 10).
    pub arrival: Real,
    /// Per step in contact with another robot (default 1).
    pub collision: Real,
    /// Per step overlapping a wall or obstacle (default 1).
    pub wall: Real,
    /// Per metre from the agent's reference point, per step (default 0).
    pub formation: Real,
    /// Per step until arrival (default 0).
    pub time: Real,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            progress: 1.0,
            arrival: 10.0,
            collision: 1.0,
            wall: 1.0,
            formation: 0.0,
            time: 0.0,
        }
    }
}

/// Options of an [`AgentEnv`].
#[derive(Clone, Debug, PartialEq)]
pub struct EnvOptions {
    /// Nearest robots in each observation (default 4; 0–32).
    pub neighbours: usize,
    /// Radius within which neighbours are seen, m (default 2; > 0).
    pub neighbour_radius: Real,
    /// Reward weights.
    pub rewards: RewardWeights,
    /// Methods whose commands [`AgentEnv::expert`] can give besides the
    /// scene's own (each runs as a shadow simulation; e.g. `orca`, `frf`).
    pub experts: Vec<String>,
    /// Measure the run as `flockform run` does (a summary at the end, for
    /// evaluation); `false` costs only the simulation's own step.
    pub measure: bool,
    /// Solid walls (default `true`): a robot commanded into an obstacle or
    /// out of the world stops where it was ([`Simulation::set_blocking`]),
    /// so a policy cannot cut through walls; `false`: as `flockform run`,
    /// where the overlap is only counted. The methods' own runs never
    /// meet a wall on the built-in scenes, so expert replays are the same
    /// either way.
    pub solid_walls: bool,
    /// What an agent does once it is done (arrived): `false` (the default)
    /// stops it where it arrived (v = ω = 0), so it stays home whatever
    /// commanded it there; `true` hands it back to the scene's method,
    /// which parks it in its goal layout as in the method's own runs (an
    /// expert replay is then `flockform run` bit for bit; a robot brought
    /// home early by another controller may be pulled back toward the
    /// formation).
    pub park_with_method: bool,
}

impl Default for EnvOptions {
    fn default() -> Self {
        Self {
            neighbours: 4,
            neighbour_radius: 2.0,
            rewards: RewardWeights::default(),
            experts: Vec::new(),
            measure: false,
            solid_walls: true,
            park_with_method: false,
        }
    }
}

/// Where each part of an agent's observation sits (all in the agent's body
/// frame: x forward, y left).
///
/// `[0, rays)`: range readings over each ray's reach (0–1; 1 past a
/// robot's own ray count); `rays..+2`: the vector to the route's
/// look-ahead point (its goal without a route, or near the end), m;
/// `+2..+4`: own speed over v_max and turn rate over ω_max; `+4..+8`: the
/// vector to the robot's reference point (m) and the point's velocity
/// (m/s) as its method places it for the coming step (MDRRF, FRF; a
/// method that guides by a desired velocity instead — boids,
/// Olfati-Saber, ORCA — gives 0, 0 and that velocity); then per neighbour (nearest first,
/// within the radius) 5 values: relative position (m), relative velocity
/// (m/s) and 1 (0 for the padding entries, which are all 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObsLayout {
    /// Range readings per agent (the most of any group's robot).
    pub rays: usize,
    /// Neighbours per agent.
    pub neighbours: usize,
}

impl ObsLayout {
    /// Values per neighbour.
    pub const PER_NEIGHBOUR: usize = 5;
    /// Values per agent.
    pub fn dim(&self) -> usize {
        self.rays + 8 + Self::PER_NEIGHBOUR * self.neighbours
    }
}

/// What a step gave every agent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// Reward of each agent, by id.
    pub rewards: Vec<Real>,
    /// Whether each agent is done by arrival (stays `true`).
    pub terminated: Vec<bool>,
    /// Whether the episode was cut (time limit, or no progress for the
    /// scene's stall time) with agents still out.
    pub truncated: bool,
}

/// One scene whose robots are agents, stepped with external commands.
pub struct AgentEnv {
    maker: SceneMaker,
    opts: EnvOptions,
    stepper: Stepper,
    shadows: Vec<(String, Simulation)>,
    layout: ObsLayout,
    phi: Vec<Real>,
    /// Each agent's aim point and distance to go now (see `aim`).
    aims: Vec<(Vec2, Real)>,
    /// Each agent's [`command_limits`] (fixed for an episode).
    limits: Vec<(Real, Real)>,
    done: Vec<bool>,
    readings: Vec<Real>,
    near: Vec<u32>,
    cand: Vec<(Real, u32)>,
    seed: u64,
    /// Decide the next step right after each step (`true`: expert actions
    /// are ready; `false`: a formation pilot set before the step counts).
    eager: bool,
}

/// Each agent's command limits, by id: (v_max, ω_max), m/s and rad/s —
/// its method's agent speed v_a (no planner commands more; a unicycle
/// does not reverse, so v ≥ 0) and its robot's turn-rate limit.
pub fn command_limits(sim: &Simulation) -> Vec<(Real, Real)> {
    (0..sim.poses().len())
        .map(|i| {
            let g = sim.group_of()[i] as usize;
            let v = sim.groups()[g].method.agent_speed();
            (v, sim.group_robot(g).omega_max)
        })
        .collect()
}

impl AgentEnv {
    /// An environment over `maker`'s scenes, reset to the episode of `seed`.
    pub fn new(maker: SceneMaker, opts: EnvOptions, seed: u64) -> Result<Self, ScenarioError> {
        let (stepper, shadows) = Self::episode(&maker, &opts, seed)?;
        let layout = ObsLayout {
            rays: stepper.sim().max_rays(),
            neighbours: opts.neighbours,
        };
        let mut env = Self {
            maker,
            opts,
            stepper,
            shadows,
            layout,
            phi: Vec::new(),
            aims: Vec::new(),
            limits: Vec::new(),
            done: Vec::new(),
            readings: Vec::new(),
            near: Vec::new(),
            cand: Vec::new(),
            seed,
            eager: true,
        };
        env.start();
        Ok(env)
    }

    #[allow(clippy::type_complexity)]
    fn episode(
        maker: &SceneMaker,
        opts: &EnvOptions,
        seed: u64,
    ) -> Result<(Stepper, Vec<(String, Simulation)>), ScenarioError> {
        let p = maker.make(seed)?;
        let mut stepper = Stepper::new(&p.scenario, Some(&p.plan))?;
        if !opts.measure {
            stepper = stepper.unmeasured();
        }
        stepper.set_blocking(opts.solid_walls);
        stepper.set_capture(true);
        let own = p.scenario.method.name.clone();
        let mut shadows = Vec::new();
        for m in &opts.experts {
            if *m == own || shadows.iter().any(|(n, _)| n == m) {
                continue;
            }
            let ov = Overrides {
                method: Some(m.clone()),
                ..Overrides::default()
            };
            let src = Source::Scenario {
                scenario: Box::new(p.scenario.clone()),
                label: format!("{} (expert {m})", p.label),
            };
            let mut shadow = Scenario::prepare(&src, &ov)?.build()?;
            shadow.set_blocking(opts.solid_walls);
            shadows.push((m.clone(), shadow));
        }
        Ok((stepper, shadows))
    }

    fn start(&mut self) {
        let n = self.stepper.sim().poses().len();
        self.done = self.stepper.sim().arrived().to_vec();
        self.limits = command_limits(self.stepper.sim());
        self.aims = (0..n).map(|i| self.aim(i)).collect();
        self.phi = self.aims.iter().map(|a| a.1).collect();
        if self.eager {
            self.decide();
        }
    }

    /// Runs phases 0–1 for the current state in the scene and its shadows.
    fn decide(&mut self) {
        self.stepper.decide_now();
        for (_, s) in &mut self.shadows {
            s.decide_now();
        }
    }

    /// Starts the episode of `seed` (a new scene when the source draws it
    /// from the seed).
    pub fn reset(&mut self, seed: u64) -> Result<(), ScenarioError> {
        let (stepper, shadows) = Self::episode(&self.maker, &self.opts, seed)?;
        self.stepper = stepper;
        self.shadows = shadows;
        self.layout.rays = self.stepper.sim().max_rays();
        self.seed = seed;
        self.start();
        Ok(())
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// The stepper (state, summary).
    pub fn stepper(&self) -> &Stepper {
        &self.stepper
    }
    /// The observation layout.
    pub fn layout(&self) -> ObsLayout {
        self.layout
    }
    /// Number of agents.
    pub fn agents(&self) -> usize {
        self.done.len()
    }
    /// Whether each agent is done by arrival.
    pub fn done(&self) -> &[bool] {
        &self.done
    }
    /// Whether the episode is over (every agent done, or cut).
    pub fn over(&self) -> bool {
        self.stepper.done() || self.done.iter().all(|&d| d)
    }

    /// Agent `i`'s distance to go along its group's route (to its goal
    /// without a route), m, and the point it aims for.
    fn aim(&self, i: usize) -> (Vec2, Real) {
        let sim = self.stepper.sim();
        let p = sim.poses()[i].p;
        let goal = sim.goals().0[i];
        let g = sim.group_of()[i] as usize;
        match &sim.groups()[g].guide {
            Some(guide) => {
                let (aim, rest) = guide.aim_and_remaining(p, goal);
                (aim, (aim - p).length() + rest)
            }
            None => (goal, (goal - p).length()),
        }
    }

    /// The commands the method `method` decides for every agent now, by id
    /// (the scene's own method or one of [`EnvOptions::experts`]); `None`
    /// for a method not tracked.
    pub fn expert(&mut self, method: &str) -> Option<&[Command]> {
        if self.stepper.scenario().method.name == method {
            return Some(self.stepper.decide_now());
        }
        let s = self.shadows.iter_mut().find(|(n, _)| n == method)?;
        Some(s.1.decide_now())
    }

    /// Writes every agent's observation (`agents() × layout().dim()`
    /// values, by id) into `out`.
    pub fn observe(&mut self, out: &mut [f32]) {
        let d = self.layout.dim();
        assert_eq!(out.len(), self.agents() * d, "observation buffer size");
        let mut readings = std::mem::take(&mut self.readings);
        let sim = self.stepper.sim();
        let rays = self.layout.rays;
        match sim.captured_readings() {
            // Phase 1 of the coming step has sensed this state already.
            Some(r) => {
                readings.clear();
                for x in r {
                    readings.extend_from_slice(x);
                    readings.resize(readings.len() + rays - x.len(), Real::NAN);
                }
            }
            None => sim.range_readings(&mut readings),
        }
        let (poses, speeds, omegas) = (sim.poses(), sim.speeds(), sim.turn_rates());
        let k = self.layout.neighbours;
        for (i, o) in out.chunks_exact_mut(d).enumerate() {
            let g = sim.group_of()[i] as usize;
            let fan = sim.ray_fan(g);
            let (v_max, omega_max) = (
                sim.groups()[g].method.agent_speed(),
                sim.group_robot(g).omega_max,
            );
            for r in 0..rays {
                let x = readings[i * rays + r];
                o[r] = if x.is_finite() {
                    (x / fan.reach[r]).clamp(0.0, 1.0) as f32
                } else {
                    1.0
                };
            }
            let pose = poses[i];
            let aim = self.aims[i].0;
            let a = to_body(&pose, aim - pose.p);
            o[rays] = a.x as f32;
            o[rays + 1] = a.y as f32;
            o[rays + 2] = (speeds[i] / v_max.max(1e-9)) as f32;
            o[rays + 3] = (omegas[i] / omega_max.max(1e-9)) as f32;
            let (r, rv) = match sim.guidance()[i] {
                Guidance::Reference { p, v } => (to_body(&pose, p - pose.p), to_body(&pose, v)),
                Guidance::Velocity(v) => (Vec2::ZERO, to_body(&pose, v)),
            };
            o[rays + 4..rays + 8].copy_from_slice(&[
                r.x as f32,
                r.y as f32,
                rv.x as f32,
                rv.y as f32,
            ]);
            let nb = &mut o[rays + 8..];
            nb.fill(0.0);
            if k == 0 {
                continue;
            }
            let r = self.opts.neighbour_radius;
            sim.agent_index()
                .near(Aabb::around(pose.p, r), &mut self.near);
            self.cand.clear();
            for &j in &self.near {
                let dist = (poses[j as usize].p - pose.p).length();
                if j as usize != i && dist <= r {
                    self.cand.push((dist, j));
                }
            }
            // Nearest first; ties by id (deterministic).
            self.cand
                .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let vi = pose.heading() * speeds[i];
            for (slot, &(_, j)) in nb
                .chunks_exact_mut(ObsLayout::PER_NEIGHBOUR)
                .zip(self.cand.iter().take(k))
            {
                let q = poses[j as usize];
                let rel = to_body(&pose, q.p - pose.p);
                let dv = to_body(&pose, q.heading() * speeds[j as usize] - vi);
                slot.copy_from_slice(&[rel.x as f32, rel.y as f32, dv.x as f32, dv.y as f32, 1.0]);
            }
        }
        self.readings = readings;
    }

    /// One step: agent i takes `actions[i] = (v, ω)` (m/s, rad/s; v
    /// clamped to [0, v_max] of [`command_limits`], a non-finite value
    /// taken as 0, then through its robot's limits — |ω| ≤ ω_max — and
    /// noise) unless it is done (then it stops, or
    /// follows its method with [`EnvOptions::park_with_method`]), or every
    /// agent its method's command when `actions` is `None`. Nothing happens once the scene's stop rule holds; after every
    /// agent is done (the episode is [`over`](Self::over)) the scene still
    /// steps, with zero rewards.
    pub fn step(&mut self, actions: Option<&[[Real; 2]]>) -> StepOutcome {
        let n = self.agents();
        if let Some(a) = actions {
            assert_eq!(a.len(), n, "one action per agent");
        }
        // Once every agent is done the scene still runs on (its method
        // settles the formation) until its stop rule holds.
        if self.stepper.done() {
            return StepOutcome {
                rewards: vec![0.0; n],
                terminated: self.done.clone(),
                truncated: self.stepper.stop_reason().is_some_and(cut),
            };
        }
        let done = &self.done;
        let park = self.opts.park_with_method;
        let limits = &self.limits;
        let mut applied: Vec<Command> = Vec::new();
        self.stepper.step_with(|cmds| {
            if let Some(a) = actions {
                for (i, c) in cmds.iter_mut().enumerate() {
                    let v_max = limits[i].0;
                    let finite = |x: Real| if x.is_finite() { x } else { 0.0 };
                    let (v, w) = if done[i] {
                        if park { (c.v, c.omega) } else { (0.0, 0.0) }
                    } else {
                        (finite(a[i][0]).clamp(0.0, v_max), finite(a[i][1]))
                    };
                    if !(done[i] && park) {
                        c.v = v;
                        c.omega = w;
                        c.heading = None;
                    }
                }
            }
            applied.extend_from_slice(cmds);
        });
        for (_, s) in &mut self.shadows {
            s.step_with(|cmds| cmds.copy_from_slice(&applied));
        }
        let w = self.opts.rewards;
        let sim = self.stepper.sim();
        let st = sim.state();
        let mut touching = vec![false; n];
        for &(a, b) in &st.touching {
            touching[a as usize] = true;
            touching[b as usize] = true;
        }
        let mut rewards = vec![0.0; n];
        self.aims.clear();
        for i in 0..n {
            let a = self.aim(i);
            self.aims.push(a);
        }
        for i in 0..n {
            if self.done[i] {
                continue;
            }
            let phi = self.aims[i].1;
            let mut r = w.progress * (self.phi[i] - phi) - w.time;
            self.phi[i] = phi;
            if sim.arrived()[i] {
                r += w.arrival;
                self.done[i] = true;
            }
            if touching[i] {
                r -= w.collision;
            }
            if st.in_obstacle[i] {
                r -= w.wall;
            }
            if let Guidance::Reference { p, .. } = sim.guidance()[i]
                && w.formation != 0.0
            {
                r -= w.formation * (sim.poses()[i].p - p).length();
            }
            rewards[i] = r;
        }
        let truncated =
            !self.done.iter().all(|&d| d) && self.stepper.stop_reason().is_some_and(cut);
        if self.eager {
            self.decide();
        }
        StepOutcome {
            rewards,
            terminated: self.done.clone(),
            truncated,
        }
    }
}

/// Whether a stop reason cuts an episode (rather than ending it).
fn cut(r: StopReason) -> bool {
    !matches!(r, StopReason::Settled)
}

/// `v` (world) in the body frame of `pose`.
fn to_body(pose: &Pose, v: Vec2) -> Vec2 {
    let (s, c) = pose.theta.sin_cos();
    Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// Copies of an [`AgentEnv`] stepped together, in parallel (rayon), with
/// Gymnasium's next-step autoreset: the step after a copy's episode ended
/// resets it (to the next seed of its sequence: `seed + B·episode`)
/// instead of stepping, with zero rewards and no flags.
pub struct VecEnv {
    envs: Vec<AgentEnv>,
    /// Whether each copy's last step ended its episode (it resets next).
    ended: Vec<bool>,
    /// Episodes each copy has begun (its next seed's offset).
    episodes: Vec<u64>,
    base_seed: u64,
}

impl VecEnv {
    /// `copies` environments over `maker`'s scenes, copy b at seed
    /// `seed + b`; every copy must have the same agent count and layout.
    pub fn new(
        maker: SceneMaker,
        opts: EnvOptions,
        copies: usize,
        seed: u64,
    ) -> Result<Self, ScenarioError> {
        let envs = (0..copies as u64)
            .into_par_iter()
            .map(|b| AgentEnv::new(maker.clone(), opts.clone(), seed.wrapping_add(b)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut v = Self {
            ended: vec![false; copies],
            episodes: vec![1; copies],
            envs,
            base_seed: seed,
        };
        v.check_shapes()?;
        Ok(v)
    }

    fn check_shapes(&mut self) -> Result<(), ScenarioError> {
        let first = self.envs.first().map(|e| (e.agents(), e.layout()));
        for e in &self.envs {
            if Some((e.agents(), e.layout())) != first {
                return Err(ScenarioError::Overrides {
                    label: "vector env".into(),
                    message: format!(
                        "the copies' scenes differ in shape: seed {} has {} agents and {} rays, seed {} has {:?}\n  hint: fix the agent count (agents=) or the parameters that change it, so every draw has the same agents",
                        self.base_seed,
                        first.map_or(0, |f| f.0),
                        first.map_or(0, |f| f.1.rays),
                        e.seed(),
                        (e.agents(), e.layout().rays)
                    ),
                });
            }
        }
        Ok(())
    }

    /// Resets every copy: copy b to `seed + b`.
    pub fn reset(&mut self, seed: u64) -> Result<(), ScenarioError> {
        self.base_seed = seed;
        self.envs
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(b, e)| e.reset(seed.wrapping_add(b as u64)))?;
        self.ended.fill(false);
        self.episodes.fill(1);
        self.check_shapes()
    }

    /// The copies.
    pub fn envs(&self) -> &[AgentEnv] {
        &self.envs
    }
    /// The copies, mutably.
    pub fn envs_mut(&mut self) -> &mut [AgentEnv] {
        &mut self.envs
    }

    /// One step of every copy. `actions`: `copies × agents` (v, ω) pairs;
    /// `obs`: `copies × agents × dim`; `rewards`/`terminated`: `copies ×
    /// agents`; `truncated`: per copy. A copy whose episode ended at the
    /// last step is reset instead (its outputs: the new episode's
    /// observation, zero rewards, no flags). Returns which copies reset.
    pub fn step(
        &mut self,
        actions: &[[Real; 2]],
        obs: &mut [f32],
        rewards: &mut [Real],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<Vec<bool>, ScenarioError> {
        let b = self.envs.len();
        let n = self.envs.first().map_or(0, AgentEnv::agents);
        let d = self.envs.first().map_or(0, |e| e.layout().dim());
        assert_eq!(actions.len(), b * n);
        let base = self.base_seed;
        let results: Vec<Result<bool, ScenarioError>> = self
            .envs
            .par_iter_mut()
            .zip(self.ended.par_iter_mut())
            .zip(self.episodes.par_iter_mut())
            .zip(actions.par_chunks(n.max(1)))
            .zip(obs.par_chunks_mut((n * d).max(1)))
            .zip(rewards.par_chunks_mut(n.max(1)))
            .zip(terminated.par_chunks_mut(n.max(1)))
            .zip(truncated.par_iter_mut())
            .enumerate()
            .map(|(k, (((((((env, ended), ep), act), ob), rw), te), tr))| {
                if *ended {
                    let seed = base.wrapping_add(k as u64 + b as u64 * *ep);
                    env.reset(seed)?;
                    *ep += 1;
                    *ended = false;
                    rw.fill(0.0);
                    te.fill(false);
                    *tr = false;
                    env.observe(ob);
                    return Ok(true);
                }
                let out = env.step(Some(act));
                rw.copy_from_slice(&out.rewards);
                te.copy_from_slice(&out.terminated);
                *tr = out.truncated;
                *ended = env.over();
                env.observe(ob);
                Ok(false)
            })
            .collect();
        results.into_iter().collect()
    }
}

/// One MDRRF formation flown by a policy ([`FramePilot`]): the observation
/// and reward of a formation-level step (docs/LEARNING.md).
pub struct FormationEnv {
    env: AgentEnv,
    group: usize,
    phi: Real,
    sample: GroupSample,
    /// (v_f, ψ̇_max) of the formation, m/s and rad/s.
    limits: (Real, Real),
}

/// Values in a [`FormationEnv`] observation: the look-ahead point and the
/// goal in the frame's body frame (2 + 2, m), the 8 sensors' free distance
/// from the centre (m) and blocked flags (8 + 8), the area ratio, the
/// share of agents arrived, the agents' mean distance to their reference
/// points (m) and the frame's speed over v_f.
pub const FORMATION_OBS: usize = 24;

impl FormationEnv {
    /// Group `group` of `maker`'s scenes flown by a pilot; its method must
    /// be MDRRF.
    pub fn new(
        maker: SceneMaker,
        opts: EnvOptions,
        group: usize,
        seed: u64,
    ) -> Result<Self, ScenarioError> {
        let mut env = AgentEnv::new(maker, opts, seed)?;
        // The pilot's command of a step must be in place before that
        // step's decision.
        env.eager = false;
        let mut f = Self {
            env,
            group,
            phi: 0.0,
            sample: GroupSample::default(),
            limits: (0.0, 0.0),
        };
        f.start()?;
        Ok(f)
    }

    fn start(&mut self) -> Result<(), ScenarioError> {
        let sc = self.env.stepper.scenario();
        let label = sc.name.clone();
        let groups = self.env.stepper.sim().groups().len();
        if self.group >= groups {
            return Err(ScenarioError::Overrides {
                label,
                message: format!(
                    "group {} does not exist: the scene has {groups}\n  hint: give a group index below {groups}",
                    self.group
                ),
            });
        }
        let limits = self.env.stepper.sim().groups()[self.group]
            .method
            .pilot_limits();
        let Some(limits) = limits else {
            return Err(ScenarioError::Overrides {
                label,
                message: format!(
                    "group {}'s method is `{}`, which has no frame to fly\n  hint: use mdrrf-ls or mdrrf-cc (method=)",
                    self.group,
                    self.env.stepper.sim().groups()[self.group].method.name()
                ),
            });
        };
        self.limits = limits;
        self.phi = self.distance_to_go();
        Ok(())
    }

    /// Starts the episode of `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<(), ScenarioError> {
        self.env.reset(seed)?;
        self.start()
    }

    /// (v_f, ψ̇_max): the pilot's speed and turn-rate limits, m/s, rad/s.
    pub fn limits(&self) -> (Real, Real) {
        self.limits
    }
    /// The agent environment underneath.
    pub fn agents(&self) -> &AgentEnv {
        &self.env
    }

    fn group_range(&self) -> std::ops::Range<usize> {
        self.env.stepper.sim().groups()[self.group].agents.clone()
    }

    /// The formation centre's distance to go, m.
    fn distance_to_go(&mut self) -> Real {
        let sim = self.env.stepper.sim();
        let g = &sim.groups()[self.group];
        g.method.sample(&mut self.sample);
        let c = self.sample.center;
        let goal = self.goal();
        match &g.guide {
            Some(guide) => {
                let (aim, rest) = guide.aim_and_remaining(c, goal);
                (aim - c).length() + rest
            }
            None => (goal - c).length(),
        }
    }

    /// The formation's goal centre: the mean of its agents' goal points, m.
    fn goal(&self) -> Vec2 {
        let r = self.group_range();
        let goals = &self.env.stepper.sim().goals().0[r.clone()];
        goals.iter().fold(Vec2::ZERO, |a, &g| a + g) / r.len().max(1) as Real
    }

    /// The observation now ([`FORMATION_OBS`] values).
    pub fn observe(&mut self) -> [f32; FORMATION_OBS] {
        let sim = self.env.stepper.sim();
        let g = &sim.groups()[self.group];
        g.method.sample(&mut self.sample);
        let s = &self.sample;
        let frame = Pose {
            p: s.center,
            theta: s.heading,
        };
        let goal = self.goal();
        let aim = match &g.guide {
            Some(guide) => guide.aim_and_remaining(s.center, goal).0,
            None => goal,
        };
        let mut o = [0f32; FORMATION_OBS];
        let a = to_body(&frame, aim - s.center);
        let b = to_body(&frame, goal - s.center);
        o[..4].copy_from_slice(&[a.x as f32, a.y as f32, b.x as f32, b.y as f32]);
        for k in 0..8 {
            o[4 + k] = s
                .sensor_ends
                .get(k)
                .map_or(0.0, |e| (*e - s.center).length() as f32);
            o[12 + k] = f32::from(u8::from(s.sensor_blocked.get(k).copied().unwrap_or(false)));
        }
        o[20] = s.area_ratio as f32;
        let r = self.group_range();
        let n = r.len().max(1) as Real;
        o[21] = (sim.arrived()[r.clone()].iter().filter(|&&x| x).count() as Real / n) as f32;
        let poses = &sim.poses()[r.clone()];
        let dev: Real = poses
            .iter()
            .zip(&s.refs)
            .map(|(p, q)| (p.p - *q).length())
            .sum();
        o[22] = (dev / n) as f32;
        let v: Real = sim.speeds()[r].iter().sum::<Real>() / n;
        o[23] = (v / self.limits.0.max(1e-9)) as f32;
        o
    }

    /// One formation-level step: the frame flies at (v, ω) (m/s, rad/s;
    /// `scale` its nominal size, 0.5–1.5), the agents follow their
    /// planners. Returns (reward, terminated, truncated): reward =
    /// `progress·Δφ_centre + arrival·(share of agents arriving this step)
    /// − collision·(agents in contact) − wall·(agents on walls) −
    /// formation·(mean distance to reference points, m) − time`;
    /// terminated when every agent of the formation has arrived.
    pub fn step(&mut self, v: Real, omega: Real, scale: Real) -> (Real, bool, bool) {
        let g = self.group;
        let pilot = FramePilot { v, omega, scale };
        let before: usize = self.env.done[self.group_range()]
            .iter()
            .filter(|&&d| d)
            .count();
        // Not decided yet (the env is lazy): the step decides with it.
        self.env.stepper.set_pilot(g, Some(pilot));
        let out = self.env.step(None);
        let r = self.group_range();
        let n = r.len().max(1) as Real;
        let after: usize = self.env.done[r.clone()].iter().filter(|&&d| d).count();
        let st = self.env.stepper.sim().state();
        let contacts = st
            .touching
            .iter()
            .filter(|(a, b)| r.contains(&(*a as usize)) || r.contains(&(*b as usize)))
            .count() as Real;
        let walls = st.in_obstacle[r.clone()].iter().filter(|&&x| x).count() as Real;
        let phi = self.distance_to_go();
        let w = self.env.opts.rewards;
        let s = &self.sample;
        let poses = &self.env.stepper.sim().poses()[r.clone()];
        let dev: Real = poses
            .iter()
            .zip(&s.refs)
            .map(|(p, q)| (p.p - *q).length())
            .sum::<Real>()
            / n;
        let reward = w.progress * (self.phi - phi) + w.arrival * (after - before) as Real / n
            - w.collision * contacts
            - w.wall * walls
            - w.formation * dev
            - w.time;
        self.phi = phi;
        let terminated = after == r.len();
        (reward, terminated, out.truncated && !terminated)
    }
}

/// The simulation now as an RGB picture (the renderer's snapshot, `width`
/// px wide): (width, height, `height × width × 3` bytes, row-major) — what
/// `render_mode="rgb_array"` returns.
#[cfg(feature = "render")]
pub fn picture(sim: &Simulation, width: u32) -> (u32, u32, Vec<u8>) {
    let mut rec = sim.new_recording(1);
    rec.frames.push(sim.frame());
    let opts = crate::render::snapshot::SnapshotOptions {
        width,
        ..Default::default()
    };
    let pm = crate::render::snapshot::snapshot(sim.world(), &rec, 0, &opts).to_pixmap();
    // The snapshot's background is opaque: premultiplied = straight RGB.
    let rgb = pm
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (pm.width(), pm.height(), rgb)
}
