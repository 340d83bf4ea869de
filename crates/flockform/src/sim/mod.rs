//! The step loop (two-phase, as in RVO2): every agent senses and plans from
//! a frozen snapshot, then all commands are committed at once. Results do
//! not depend on agent order or on the thread count: phase one writes only
//! the agent's own slots, phase two runs in id order.
//!
//! The world is shared and immutable; each group (formation) owns a
//! [`GroupMethod`] and a contiguous range of agent ids. Per-agent state is
//! kept in flat arrays, and scratch memory is reused across steps.

pub mod record;
mod sense;

use crate::geometry::ellipses_overlap;
use crate::guidance::{RouteGuide, RouteSample, RouteStats};
use crate::math::{Aabb, Fnv1a, Pose, QuantileSketch, Real, Vec2};
use crate::methods::{
    AgentView, FormationView, FramePilot, GroupContext, GroupMethod, OtherRobots,
};
use crate::planner::{AgentMemory, Command, Guidance, PlannerParams, Rays, plan_rays};
use crate::rng::{gaussian_at, unit_at};
use crate::robot::{RayFan, RobotParams, integrate};
use crate::world::World;
use record::{AgentSample, Frame, GroupSample, Recording};
use serde::Serialize;
use std::ops::Range;
use std::sync::Arc;

use crate::spatial::for_each_agent;
pub use crate::spatial::{AgentIndex, Bodies};
pub use sense::{SenseScratch, inverse_rotation, sense_agent};

/// Key offset of the actuation-noise draws (range noise uses the seed as is).
const ACTUATION_STREAM: u64 = 0xAC7_0A7E_u64 << 32;
/// Seed offset of the formation sensors' range noise (a stream apart from
/// the agents' rays, keyed by group instead of agent).
const FORMATION_SENSOR_STREAM: u64 = 0xF0A3_5E75_u64 << 24;

/// Applies `robot`'s range noise to one agent's readings: each ray's solid
/// distance (walls and robots) through [`RobotParams::noisy_range`], keyed
/// by (seed, step, agent, ray); the reading with the virtual boundary stays
/// the boundary's where that was nearer (the boundary is computed from the
/// formation, not sensed).
fn add_range_noise(
    robot: &RobotParams,
    fan: &RayFan,
    key: (u64, u64, u64),
    dist: &mut [Real],
    solid: &mut [Real],
) {
    let (seed, step, agent) = key;
    for (k, (d, so)) in dist.iter_mut().zip(solid.iter_mut()).enumerate() {
        let reach = fan.reach[k];
        if *so >= reach {
            continue;
        }
        let key = [seed, step, agent, k as u64];
        let n = gaussian_at(&key);
        let u = unit_at(&[seed, step, agent, k as u64, 2]);
        let noisy = robot.noisy_range(*so, reach, n, u);
        *d = if *d < *so { d.min(noisy) } else { noisy };
        *so = noisy;
    }
}

/// Fixed settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Step length Δt, s. Default 0.05.
    pub dt: Real,
    /// Time limit, s.
    pub time_limit: Real,
    /// The run ends as [`StopReason::Trapped`] when no agent off its goal
    /// has come [`PROGRESS_STEP`] nearer its goal for this long, s.
    /// Default 600 (longer than the built-ins' time limits).
    pub stall_time: Real,
    /// Agents at or above this count plan in parallel (rayon); results are
    /// bit-identical either way. Default 64.
    pub parallel_threshold: usize,
    /// Seed of the robots' range and actuation noise (the scenario's seed;
    /// unused when no group's robot is noisy). Default 0.
    pub noise_seed: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.05,
            time_limit: 600.0,
            stall_time: 600.0,
            parallel_threshold: 64,
            noise_seed: 0,
        }
    }
}

/// One group of agents and the method that leads it.
#[derive(Debug)]
pub struct Group {
    /// The group's name (a scenario's `[[groups]] name`, or its default
    /// `g0`, `g1`, …; empty when unnamed), recorded for the pictures.
    pub name: String,
    /// The method.
    pub method: Box<dyn GroupMethod>,
    /// Agent ids of the group (contiguous).
    pub agents: Range<usize>,
    /// Route guidance for the group (`None`: the paper's goal-bearing mode).
    pub guide: Option<RouteGuide>,
    /// The group's robots (kinematics, body, sensing).
    pub robot: RobotParams,
    /// The group's agent planner gains.
    pub planner: PlannerParams,
    /// Radius of each of the group's goal circles, m.
    pub goal_radius: Real,
}

impl Clone for Group {
    fn clone(&self) -> Self {
        Self {
            name: self.name.clone(),
            method: self.method.clone_box(),
            agents: self.agents.clone(),
            guide: self.guide.clone(),
            robot: self.robot.clone(),
            planner: self.planner.clone(),
            goal_radius: self.goal_radius,
        }
    }
}

impl Group {
    /// Whether two groups are in the same state (see [`SimState`]'s
    /// equality): parameters, route progress and method state.
    pub fn same_state(&self, o: &Group) -> bool {
        self.agents == o.agents
            && self.robot == o.robot
            && self.planner == o.planner
            && self.goal_radius.to_bits() == o.goal_radius.to_bits()
            && match (&self.guide, &o.guide) {
                (None, None) => true,
                (Some(a), Some(b)) => a.same_state(b),
                _ => false,
            }
            && self.method.name() == o.method.name()
            && format!("{:?}", self.method) == format!("{:?}", o.method)
    }
}

/// Something that happened during a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Event {
    /// Two agents' bodies began to overlap.
    AgentAgentOverlap { t: Real, a: usize, b: usize },
    /// An agent's body began to overlap an obstacle (or left the world).
    AgentObstacleOverlap { t: Real, agent: usize },
    /// An agent entered its goal circle for the first time.
    Arrived { t: Real, agent: usize },
}

/// Running counts the summary reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    /// Onsets of agent–agent overlap (a contact lasting many steps counts once).
    pub agent_agent_collisions: u64,
    /// Onsets of agent–obstacle overlap.
    pub agent_obstacle_collisions: u64,
    /// Agent-steps spent overlapping another agent.
    pub agent_agent_overlap_steps: u64,
    /// Agent-steps spent overlapping an obstacle.
    pub agent_obstacle_overlap_steps: u64,
    /// Agent-steps outside the formation boundary (methods with a boundary).
    pub agent_steps_outside_boundary: u64,
    /// Most agents outside the boundary at once.
    pub max_outside_at_once: u64,
}

/// Everything a simulation starts from.
pub struct SimSetup {
    /// The static world, shared.
    pub world: Arc<World>,
    /// Step length, time limit, parallelism.
    pub cfg: SimConfig,
    /// Groups and the agent ids each leads.
    pub groups: Vec<Group>,
    /// Start pose of every agent, by id.
    pub poses: Vec<Pose>,
    /// Goal point of every agent, by id, m.
    pub goals: Vec<Vec2>,
}

/// Everything a run's future depends on, apart from the fixed setup
/// (world, configuration, goals) and the scratch buffers the step rebuilds
/// (agent index, ray buffers, phase outputs): each group (its method's
/// state and route guidance), every agent's pose, speeds and planner
/// memory, arrival and contact bookkeeping, time, step count (which also
/// keys the robots' counter-based noise), events and counters. Cloned out
/// by [`Simulation::checkpoint`] and put back by [`Simulation::restore`];
/// a restored simulation continues bit for bit as the original would have
/// (the pattern of rapier's `PhysicsPipeline`: state apart from the
/// pipeline's scratch).
///
/// Two states compare equal when every agent array, counter and event is
/// equal bit for bit and every group's parameters, route progress and
/// method state are equal (a method compares by its `Debug` text, which
/// writes every float exactly; scratch buffers are excluded, see
/// [`Scratch`](crate::spatial::Scratch)).
#[derive(Clone, Debug)]
pub struct SimState {
    /// The groups: method state, route guidance and parameters.
    pub groups: Vec<Group>,
    /// Pose of every agent, by id.
    pub poses: Vec<Pose>,
    /// Forward speed of every agent, m/s.
    pub speed: Vec<Real>,
    /// Turn rate of every agent, rad/s.
    pub omega: Vec<Real>,
    /// The agent planner's memory of every agent.
    pub memory: Vec<AgentMemory>,
    /// Whether each agent is on its goal circle now.
    pub arrived: Vec<bool>,
    /// Whether each agent has ever been on its goal circle.
    pub ever_arrived: Vec<bool>,
    /// Per agent, the nearest it has come to its goal, m (progress, for
    /// [`StopReason::Trapped`]).
    pub best_goal_distance: Vec<Real>,
    /// When an agent last made progress, s.
    pub last_progress_t: Real,
    /// Whether each agent's body overlapped an obstacle after the last step.
    pub in_obstacle: Vec<bool>,
    /// Whether each agent was outside its formation boundary after the last step.
    pub outside: Vec<bool>,
    /// Agent pairs (lower id first, ascending) whose bodies overlapped
    /// after the last step.
    pub touching: Vec<(u32, u32)>,
    /// Simulated time, s.
    pub t: Real,
    /// Steps taken.
    pub step: u64,
    /// Events so far, in time order.
    pub events: Vec<Event>,
    /// Counters so far.
    pub counters: Counters,
    /// Time since which every agent has been on its goal circle, s.
    pub all_arrived_at: Option<Real>,
}

impl PartialEq for SimState {
    fn eq(&self, o: &Self) -> bool {
        let bits = |a: &[Real], b: &[Real]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        let pose_bits = |a: &[Pose], b: &[Pose]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(p, q)| {
                    p.p.x.to_bits() == q.p.x.to_bits()
                        && p.p.y.to_bits() == q.p.y.to_bits()
                        && p.theta.to_bits() == q.theta.to_bits()
                })
        };
        self.groups.len() == o.groups.len()
            && self
                .groups
                .iter()
                .zip(&o.groups)
                .all(|(a, b)| a.same_state(b))
            && pose_bits(&self.poses, &o.poses)
            && bits(&self.speed, &o.speed)
            && bits(&self.omega, &o.omega)
            && self.memory == o.memory
            && self.arrived == o.arrived
            && self.ever_arrived == o.ever_arrived
            && bits(&self.best_goal_distance, &o.best_goal_distance)
            && self.last_progress_t.to_bits() == o.last_progress_t.to_bits()
            && self.in_obstacle == o.in_obstacle
            && self.outside == o.outside
            && self.touching == o.touching
            && self.t.to_bits() == o.t.to_bits()
            && self.step == o.step
            && self.events == o.events
            && self.counters == o.counters
            && self.all_arrived_at.map(Real::to_bits) == o.all_arrived_at.map(Real::to_bits)
    }
}

/// Why [`Simulation::restore`] refused a state: it is not a state of this
/// simulation's scenario (other agent count or group layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RestoreError(pub String);

impl std::fmt::Display for RestoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot restore this state: {}", self.0)
    }
}
impl std::error::Error for RestoreError {}

/// A running simulation: the fixed setup, the [`SimState`], and scratch
/// rebuilt every step.
pub struct Simulation {
    world: Arc<World>,
    /// Each group's robot parameters, by group (copied out of `groups` so
    /// that sensing can read other agents' bodies while methods are borrowed).
    robots: Vec<RobotParams>,
    /// Each group's ray table, by group.
    fans: Vec<RayFan>,
    /// Largest body reach of any group's robot, m.
    body_reach: Real,
    cfg: SimConfig,
    group_of: Vec<u32>,
    /// Avoidance radius of each agent for agent-level methods (ORCA), m.
    avoid_radius: Vec<Real>,
    goal: Vec<Vec2>,
    goal_radius: Vec<Real>,
    /// What the run's future depends on.
    state: SimState,
    // Scratch, rebuilt from the state every step.
    /// (cos, sin) of minus each heading, for body ray tests.
    rot: Vec<Vec2>,
    /// Obstacle overlap now (scratch of the contact pass).
    hit_now: Vec<bool>,
    /// Every group's view of this step (phase 0 scratch; several groups only).
    views: Vec<FormationView>,
    // Phase-one outputs and scratch.
    guidance: Vec<Guidance>,
    commands: Vec<Command>,
    index: AgentIndex,
    /// Phase-one and contact scratch, one per chunk of agents (reused every step).
    sense: Vec<SenseScratch>,
    touching_next: Vec<(u32, u32)>,
    /// Whether phases 0 and 1 have run for the current state
    /// ([`decide_now`](Simulation::decide_now)): the coming step commits
    /// `commands` without deciding again.
    decided: bool,
    /// Stop robots at walls ([`set_blocking`](Simulation::set_blocking)).
    blocking: bool,
    /// Poses before the last commit (blocking only).
    before: Vec<Pose>,
    /// Copy each agent's range readings in phase 1
    /// ([`set_capture`](Simulation::set_capture)).
    capture: bool,
    /// Each agent's readings of the last phase 1, by id (empty when not
    /// capturing).
    readings: Vec<Vec<Real>>,
    /// Instrumentation (not state).
    step_times: StepTimes,
}

/// Wall-clock times of the steps taken (instrumentation; never feeds back
/// into the simulation), kept as running aggregates in constant memory
/// whatever the run length: count, sum and maximum (exact) and a
/// [`QuantileSketch`] for the 95th percentile (nearest rank, at or above
/// the exact one and less than 0.5 % above it).
#[derive(Clone, Debug)]
pub struct StepTimes {
    n: u64,
    sum: f64,
    max: f64,
    sketch: QuantileSketch,
}

impl Default for StepTimes {
    fn default() -> Self {
        let mut sketch = QuantileSketch::default();
        // Room for steps up to 1 s up front (44 KB): adding a time then
        // never allocates inside the step loop.
        sketch.reserve_up_to(1.0);
        Self {
            n: 0,
            sum: 0.0,
            max: 0.0,
            sketch,
        }
    }
}

impl StepTimes {
    /// Adds one step's wall-clock time, s.
    pub fn add(&mut self, seconds: f64) {
        self.n += 1;
        self.sum += seconds;
        self.max = self.max.max(seconds);
        self.sketch.add(seconds);
    }
    /// Steps timed.
    pub fn count(&self) -> u64 {
        self.n
    }
    /// Total wall-clock time of the steps, s.
    pub fn total_s(&self) -> f64 {
        self.sum
    }
    /// Mean step time, ms (`None` before the first step).
    pub fn mean_ms(&self) -> Option<Real> {
        (self.n > 0).then(|| 1e3 * self.sum / self.n as f64)
    }
    /// 95th-percentile step time (nearest rank, within 0.5 %), ms.
    pub fn p95_ms(&self) -> Option<Real> {
        self.sketch.quantile(0.95).map(|s| 1e3 * s)
    }
    /// Longest step, ms.
    pub fn max_ms(&self) -> Option<Real> {
        (self.n > 0).then_some(1e3 * self.max)
    }
}

/// What every group method reads in phase 0.
struct Phase0<'a> {
    world: &'a World,
    t: Real,
    dt: Real,
    poses: &'a [Pose],
    speeds: &'a [Real],
    index: &'a AgentIndex,
    /// Whether methods may run their per-agent work in parallel.
    parallel: bool,
    /// The agent index over `poses` and every body, when there are
    /// several groups (for the methods' own sensors), and every group's
    /// view.
    others: Option<(&'a AgentIndex, Bodies<'a>, &'a [FormationView])>,
    /// The noise seed (of the formation-sensor stream) and the step number.
    noise: (u64, u64),
}

/// Phase 0 over `groups`, whose agents start at id `base` and whose
/// guidance is `guidance`: split in halves and run in parallel (no
/// allocation), or in order.
fn update_groups(
    groups: &mut [Group],
    guidance: &mut [Guidance],
    base: usize,
    s: &Phase0<'_>,
    parallel: bool,
) {
    if parallel && groups.len() > 1 {
        let mid = groups.len() / 2;
        let (ga, gb) = groups.split_at_mut(mid);
        let split = gb[0].agents.start - base;
        let (a, b) = guidance.split_at_mut(split);
        rayon::join(
            || update_groups(ga, a, base, s, true),
            || update_groups(gb, b, base + split, s, true),
        );
        return;
    }
    for g in groups {
        let r = g.agents.clone();
        let aim = g.guide.as_mut().map(|guide| {
            let c = g.method.guide_point(&s.poses[r.clone()]);
            guide.update(c, s.t)
        });
        let ctx = GroupContext {
            world: s.world,
            t: s.t,
            dt: s.dt,
            poses: &s.poses[r.clone()],
            speeds: &s.speeds[r.clone()],
            robot: &g.robot,
            aim,
            guide: g.guide.as_ref(),
            index: s.index,
            first: r.start,
            parallel: s.parallel,
            others: s.others.map(|(index, bodies, formations)| OtherRobots {
                poses: s.poses,
                index,
                bodies,
                own: r.clone(),
                formations,
            }),
            noise_key: [s.noise.0, s.noise.1, r.start as u64],
        };
        g.method
            .update(&ctx, &mut guidance[r.start - base..r.end - base]);
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// Every formation settled and every agent is on its goal circle and still.
    Settled,
    /// The time limit was reached.
    TimeLimit,
    /// For [`SimConfig::stall_time`] no agent off its goal came nearer it:
    /// the run can make no more progress.
    Trapped,
    /// A runner's step budget (`run::RunOptions::max_steps`) was spent
    /// first; never returned by [`Simulation::stop_reason`].
    StepBudget,
}

/// Progress that counts for [`StopReason::Trapped`]: an agent's distance to
/// its goal shrinking below its best so far by this much, m.
pub const PROGRESS_STEP: Real = 0.01;

impl Simulation {
    /// A simulation from its setup, whose group ranges must cover the
    /// agents exactly once, contiguous and in id order (the scenario layer
    /// guarantees it; panics otherwise).
    pub fn new(setup: SimSetup) -> Self {
        let SimSetup {
            world,
            cfg,
            groups,
            poses,
            goals,
        } = setup;
        let n = poses.len();
        let mut group_of = vec![0u32; n];
        let mut goal_radius = vec![0.0; n];
        let mut avoid_radius = vec![0.0; n];
        let mut next = 0;
        for g in &groups {
            assert!(
                g.agents.start == next,
                "group agent ranges must be contiguous and in id order"
            );
            next = g.agents.end;
        }
        assert_eq!(next, n, "group agent ranges must cover every agent");
        for (gi, g) in groups.iter().enumerate() {
            let r = g.method.avoidance_radius().unwrap_or(g.robot.body_reach());
            for a in g.agents.clone() {
                group_of[a] = gi as u32;
                goal_radius[a] = g.goal_radius;
                avoid_radius[a] = r;
            }
        }
        let robots: Vec<RobotParams> = groups.iter().map(|g| g.robot.clone()).collect();
        let fans: Vec<RayFan> = robots.iter().map(RayFan::new).collect();
        let body_reach = robots.iter().map(|r| r.body_reach()).fold(0.0, Real::max);
        let sense_reach = robots
            .iter()
            .map(|r| r.sense_a.max(r.sense_b))
            .fold(0.0, Real::max);
        let mut sim = Self {
            // Cells of twice the sensing query's half-width: a query meets
            // at most 2 × 2 cells.
            index: AgentIndex::new(2.0 * (sense_reach + body_reach)),
            world,
            robots,
            fans,
            body_reach,
            cfg,
            group_of,
            avoid_radius,
            goal: goals,
            goal_radius,
            hit_now: vec![false; n],
            views: Vec::new(),
            guidance: vec![Guidance::default(); n],
            commands: vec![Command::default(); n],
            rot: poses.iter().map(|p| inverse_rotation(p.theta)).collect(),
            state: SimState {
                groups,
                speed: vec![0.0; n],
                omega: vec![0.0; n],
                memory: vec![AgentMemory::default(); n],
                arrived: vec![false; n],
                ever_arrived: vec![false; n],
                best_goal_distance: vec![Real::INFINITY; n],
                last_progress_t: 0.0,
                in_obstacle: vec![false; n],
                outside: vec![false; n],
                poses,
                touching: Vec::new(),
                t: 0.0,
                step: 0,
                events: Vec::new(),
                counters: Counters::default(),
                all_arrived_at: None,
            },
            sense: Vec::new(),
            touching_next: Vec::new(),
            decided: false,
            blocking: false,
            before: Vec::new(),
            capture: false,
            readings: vec![Vec::new(); n],
            step_times: StepTimes::default(),
        };
        sim.rebuild_index();
        let chunks = sim.find_contacts();
        sim.record_events(true, chunks);
        sim
    }

    /// Advances one step of Δt, in phases as RVO2's `doStep` (each below):
    /// the groups plan ([`plan_groups`](Self::plan_groups)), every agent
    /// decides its command from the same snapshot
    /// ([`decide`](Self::decide)), all commands are committed at once
    /// ([`commit`](Self::commit)), then the step's agent index is built
    /// from the committed poses ([`rebuild_index`](Self::rebuild_index))
    /// for the contact pass ([`find_contacts`](Self::find_contacts)), whose
    /// findings become counters and events in id order
    /// ([`record_events`](Self::record_events)).
    pub fn step(&mut self) {
        self.step_with(|_| ());
    }

    /// Runs phases 0 and 1 for the current state, once (later calls before
    /// the step return the same): every agent's [`Command`] as its method
    /// and planner decide it now, by id. The group methods' plans and the
    /// planners' memory advance as in [`step`](Self::step), so deciding
    /// early and then stepping gives the same bits as stepping; a learning
    /// environment reads these as the expert's actions, and
    /// [`guidance`](Self::guidance) as the references behind them.
    pub fn decide_now(&mut self) -> &[Command] {
        if !self.decided {
            self.plan_groups();
            self.decide();
            self.decided = true;
        }
        &self.commands
    }

    /// Each agent's phase-0 [`Guidance`] for the coming step, by id
    /// (MDRRF: its reference point and velocity); current once
    /// [`decide_now`](Self::decide_now) has run for this state, the last
    /// step's otherwise.
    pub fn guidance(&self) -> &[Guidance] {
        &self.guidance
    }

    /// One step whose commands `f` may change before they are committed:
    /// phases 0 and 1 run (unless [`decide_now`](Self::decide_now) already
    /// ran them), `f` gets every agent's decided command by id and may
    /// replace any (an external controller, a learned policy), then the
    /// step commits and measures as [`step`](Self::step). A replaced
    /// command goes through the robot's limits and noise like any other
    /// (ALGORITHM §2); `heading` must stay `None` for a unicycle.
    pub fn step_with(&mut self, f: impl FnOnce(&mut [Command])) {
        let clock = std::time::Instant::now();
        if !self.decided {
            self.plan_groups();
            self.decide();
        }
        self.decided = false;
        f(&mut self.commands);
        if self.blocking {
            self.before.clone_from(&self.state.poses);
        }
        self.commit();
        self.rebuild_index();
        let mut chunks = self.find_contacts();
        if self.blocking && self.block() {
            self.rebuild_index();
            chunks = self.find_contacts();
        }
        self.record_events(false, chunks);
        self.step_times.add(clock.elapsed().as_secs_f64());
    }

    /// Whether this simulation's per-agent passes run in parallel (results
    /// are bit-identical either way).
    fn parallel(&self) -> bool {
        self.state.poses.len() >= self.cfg.parallel_threshold
    }

    /// Phase 0: route guidance advances and each group method plans its
    /// frame from the snapshot, writing one [`Guidance`] per agent (groups
    /// in parallel above the threshold: each writes only its own agents'
    /// guidance).
    fn plan_groups(&mut self) {
        let parallel = self.parallel();
        // Every group's view, from this step's poses and speeds (several
        // groups only).
        self.views.clear();
        if self.state.groups.len() > 1 {
            let (poses, speeds) = (&self.state.poses, &self.state.speed);
            self.views.extend(self.state.groups.iter().map(|g| {
                let r = g.agents.clone();
                FormationView::of(
                    &poses[r.clone()],
                    &speeds[r],
                    self.body_reach,
                    g.method.settled(),
                )
            }));
        }
        let shared = Phase0 {
            world: &self.world,
            t: self.state.t,
            dt: self.cfg.dt,
            poses: &self.state.poses,
            speeds: &self.state.speed,
            index: &self.index,
            parallel,
            others: (self.state.groups.len() > 1).then_some((
                &self.index,
                Bodies {
                    robots: &self.robots,
                    group_of: &self.group_of,
                    reach: self.body_reach,
                },
                &self.views[..],
            )),
            noise: (
                self.cfg.noise_seed ^ FORMATION_SENSOR_STREAM,
                self.state.step,
            ),
        };
        let parallel_groups = parallel && self.state.groups.len() > 1;
        update_groups(
            &mut self.state.groups,
            &mut self.guidance,
            0,
            &shared,
            parallel_groups,
        );
    }

    /// Phase 1: every agent decides its [`Command`] from the same snapshot
    /// (the agent index was built from these poses after the last
    /// commit): an agent-level method (ORCA) chooses it itself; otherwise
    /// the agent senses (range noise keyed by seed, step, agent and ray)
    /// and the planner follows its guidance. Fixed chunks with reused
    /// scratch ([`for_each_agent`]), each agent writing only its own
    /// command and planner memory.
    fn decide(&mut self) {
        let parallel = self.parallel();
        let (world, dt) = (&*self.world, self.cfg.dt);
        let bodies = Bodies {
            robots: &self.robots,
            group_of: &self.group_of,
            reach: self.body_reach,
        };
        let (poses, rot, index, groups, group_of, guidance, fans) = (
            &self.state.poses,
            &self.rot,
            &self.index,
            &self.state.groups,
            &self.group_of,
            &self.guidance,
            &self.fans,
        );
        let (speeds, avoid_radius) = (&self.state.speed, &self.avoid_radius);
        let (seed, step) = (self.cfg.noise_seed, self.state.step);
        let capture = self.capture;
        let lanes = (
            &mut self.commands[..],
            (&mut self.state.memory[..], &mut self.readings[..]),
        );
        for_each_agent(
            lanes,
            &mut self.sense,
            parallel,
            |i, (cmd, (mem, read)), s| {
                let gi = group_of[i] as usize;
                let g = &groups[gi];
                // Agent-level methods (ORCA) choose the command themselves.
                let view = AgentView {
                    world,
                    dt,
                    poses,
                    speeds,
                    radius: avoid_radius,
                    index,
                    omega_max: g.robot.omega_max,
                };
                let fan = &fans[gi];
                let shaping = g.method.shaping();
                let sense = |s: &mut SenseScratch| {
                    sense_agent(world, index, poses, rot, bodies, fan, i, shaping, s);
                    if g.robot.range_noisy() && !s.all_free {
                        let key = (seed, step, i as u64);
                        add_range_noise(&g.robot, fan, key, &mut s.dist, &mut s.solid);
                    }
                };
                if let Some(c) = g.method.command(&view, i, guidance[i], &mut s.method) {
                    *cmd = c;
                    if capture {
                        sense(s);
                        read.clone_from(&s.dist);
                    }
                    return;
                }
                sense(s);
                if capture {
                    read.clone_from(&s.dist);
                }
                let rays = Rays {
                    fan,
                    dirs: &s.dirs,
                    dist: &s.dist,
                    solid: Some(&s.solid),
                    all_free: s.all_free,
                };
                *cmd = plan_rays(
                    &poses[i],
                    guidance[i],
                    &rays,
                    &g.robot,
                    &g.planner,
                    g.method.agent_speed(),
                    shaping,
                    mem,
                    dt,
                );
            },
        );
    }

    /// Phase 2: commit every command at once: the robot executes it
    /// through its acceleration limits and actuation noise (counter-based:
    /// the same draw whatever thread commits the agent), and the executed
    /// (v, ω) is integrated exactly; then time advances by Δt. Each agent
    /// writes only its own pose, rotation and speeds, in fixed chunks
    /// ([`for_each_agent`], no scratch).
    fn commit(&mut self) {
        let parallel = self.parallel();
        let dt = self.cfg.dt;
        let (commands, robots, group_of) = (&self.commands, &self.robots, &self.group_of);
        let noise_seed = self.cfg.noise_seed ^ ACTUATION_STREAM;
        let step = self.state.step;
        let st = &mut self.state;
        let lanes = (
            (&mut st.poses[..], &mut self.rot[..]),
            (&mut st.speed[..], &mut st.omega[..]),
        );
        // A `Vec` of `()` never allocates.
        let mut none: Vec<()> = Vec::new();
        for_each_agent(lanes, &mut none, parallel, |i, ((pose, rot), (v, w)), _| {
            let c = commands[i];
            if let Some(h) = c.heading
                && h.is_finite()
            {
                pose.theta = h;
            }
            let robot = &robots[group_of[i] as usize];
            let noise = if robot.actuation_noisy() {
                (
                    gaussian_at(&[noise_seed, step, i as u64, 0]),
                    gaussian_at(&[noise_seed, step, i as u64, 1]),
                )
            } else {
                (0.0, 0.0)
            };
            let (v1, w1) = robot.actuate((*v, *w), (c.v, c.omega), noise, dt);
            *pose = integrate(*pose, v1, w1, dt);
            *rot = inverse_rotation(pose.theta);
            *v = v1;
            *w = w1;
        });
        self.state.t = (self.state.step + 1) as Real * dt;
        self.state.step += 1;
    }

    /// The step's one agent index, built from the committed poses: used
    /// by the contact pass, the next step's sensing and methods, and
    /// metrics.
    fn rebuild_index(&mut self) {
        self.index.rebuild(&self.state.poses);
    }

    /// The contact pass, per agent in fixed chunks ([`for_each_agent`]):
    /// obstacle overlap (into `hit_now`), boundary exit (into the state's
    /// `outside`), and overlaps with higher-numbered agents (into the
    /// chunk's scratch `pairs`). Returns how many scratch entries (chunks)
    /// hold pairs, for [`record_events`](Self::record_events).
    fn find_contacts(&mut self) -> usize {
        let parallel = self.parallel();
        let (world, poses, index, groups, group_of) = (
            &*self.world,
            &self.state.poses,
            &self.index,
            &self.state.groups,
            &self.group_of,
        );
        let bodies = Bodies {
            robots: &self.robots,
            group_of: &self.group_of,
            reach: self.body_reach,
        };
        let reach = 2.0 * self.body_reach;
        for s in &mut self.sense {
            s.pairs.clear();
        }
        let lanes = (&mut self.hit_now[..], &mut self.state.outside[..]);
        for_each_agent(lanes, &mut self.sense, parallel, |i, (hit, outside), s| {
            let body = bodies.body(i, &poses[i]);
            // A box around the body's reach holds its bounding box (extra
            // candidates are tested exactly, so the answer is the same).
            world.query(
                &Aabb::around(body.c, body.a.max(body.b) * (1.0 + 1e-9)),
                &mut s.cand,
            );
            *hit = world.ellipse_overlaps_in(&s.cand, &body);
            *outside = groups[group_of[i] as usize]
                .method
                .outside(poses[i].p)
                .unwrap_or(false);
            index.near(Aabb::around(poses[i].p, reach), &mut s.near);
            for &j in &s.near {
                let j = j as usize;
                if j <= i || (poses[j].p - poses[i].p).length() > reach {
                    continue;
                }
                if ellipses_overlap(&body, &bodies.body(j, &poses[j])) {
                    s.pairs.push((i as u32, j as u32));
                }
            }
        })
    }

    /// The contact pass's findings (the pairs in the first `chunks`
    /// scratch entries) in id order: obstacle and agent–agent overlap
    /// onsets, arrivals, progress, boundary exits, counters and events.
    /// `initial`: the state before the first step (overlaps there are
    /// not collisions, exits not counted).
    fn record_events(&mut self, initial: bool, chunks: usize) {
        let n = self.state.poses.len();
        let t = self.state.t;
        // In id order: counters and events.
        for i in 0..n {
            let hit = self.hit_now[i];
            if hit {
                self.state.counters.agent_obstacle_overlap_steps += 1;
                if !self.state.in_obstacle[i] && !initial {
                    self.state.counters.agent_obstacle_collisions += 1;
                    self.state
                        .events
                        .push(Event::AgentObstacleOverlap { t, agent: i });
                }
            }
            self.state.in_obstacle[i] = hit;
            let to_goal = (self.state.poses[i].p - self.goal[i]).length();
            let arrived = to_goal <= self.goal_radius[i];
            if to_goal < self.state.best_goal_distance[i] - PROGRESS_STEP
                || arrived != self.state.arrived[i]
            {
                self.state.best_goal_distance[i] = self.state.best_goal_distance[i].min(to_goal);
                self.state.last_progress_t = t;
            }
            if arrived && !self.state.ever_arrived[i] {
                self.state.ever_arrived[i] = true;
                self.state.events.push(Event::Arrived { t, agent: i });
            }
            self.state.arrived[i] = arrived;
        }
        // Agent–agent overlaps (pairs in (min, max) order).
        self.touching_next.clear();
        for s in &self.sense[..chunks] {
            self.touching_next.extend_from_slice(&s.pairs);
        }
        self.touching_next.sort_unstable();
        self.state.counters.agent_agent_overlap_steps += 2 * self.touching_next.len() as u64;
        for &(a, b) in &self.touching_next {
            if !initial && self.state.touching.binary_search(&(a, b)).is_err() {
                self.state.counters.agent_agent_collisions += 1;
                self.state.events.push(Event::AgentAgentOverlap {
                    t,
                    a: a as usize,
                    b: b as usize,
                });
            }
        }
        std::mem::swap(&mut self.state.touching, &mut self.touching_next);
        // Boundary exits.
        let outside_now = self.state.outside.iter().filter(|&&o| o).count() as u64;
        if !initial {
            self.state.counters.agent_steps_outside_boundary += outside_now;
            self.state.counters.max_outside_at_once =
                self.state.counters.max_outside_at_once.max(outside_now);
        }
        if self.state.all_arrived_at.is_none() && self.state.arrived.iter().all(|&a| a) {
            self.state.all_arrived_at = Some(t);
        }
        if !self.state.arrived.iter().all(|&a| a) {
            self.state.all_arrived_at = None;
        }
    }

    /// Why the run should stop now, if it should.
    pub fn stop_reason(&self) -> Option<StopReason> {
        let settled = self.state.groups.iter().all(|g| g.method.settled())
            && self.state.arrived.iter().all(|&a| a)
            && self.state.speed.iter().all(|&v| v == 0.0)
            && self.state.omega.iter().all(|&w| w == 0.0);
        if settled {
            Some(StopReason::Settled)
        } else if self.state.t >= self.cfg.time_limit - 1e-9 {
            Some(StopReason::TimeLimit)
        } else if self.state.t - self.state.last_progress_t >= self.cfg.stall_time - 1e-9 {
            Some(StopReason::Trapped)
        } else {
            None
        }
    }

    /// Runs to the end, calling `observe` after the initial state and after
    /// every step (for recording and progress).
    pub fn run(&mut self, mut observe: impl FnMut(&Simulation)) -> StopReason {
        observe(self);
        loop {
            if let Some(r) = self.stop_reason() {
                return r;
            }
            self.step();
            observe(self);
        }
    }

    /// Sets the agent count at which phase one runs in parallel (results are
    /// bit-identical either way; tests use this to compare the two paths).
    pub fn set_parallel_threshold(&mut self, agents: usize) {
        self.cfg.parallel_threshold = agents;
    }

    /// Step length Δt, s.
    pub fn dt(&self) -> Real {
        self.cfg.dt
    }
    /// Simulated time, s.
    pub fn time(&self) -> Real {
        self.state.t
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.state.step
    }
    /// Agent poses by id.
    pub fn poses(&self) -> &[Pose] {
        &self.state.poses
    }
    /// Agent forward speeds (m/s) by id.
    pub fn speeds(&self) -> &[Real] {
        &self.state.speed
    }
    /// Agent turn rates (rad/s) by id.
    pub fn turn_rates(&self) -> &[Real] {
        &self.state.omega
    }
    /// Whether each agent is on its goal circle now.
    pub fn arrived(&self) -> &[bool] {
        &self.state.arrived
    }
    /// The groups.
    pub fn groups(&self) -> &[Group] {
        &self.state.groups
    }
    /// Every route planned so far, over all groups, by group then time.
    pub fn routes(&self) -> Vec<RouteSample> {
        let mut out = Vec::new();
        for (gi, g) in self.state.groups.iter().enumerate() {
            for (t, pts) in g.guide.iter().flat_map(|r| r.log()) {
                out.push(RouteSample {
                    t: *t,
                    group: gi,
                    points: pts.clone(),
                });
            }
        }
        out
    }
    /// What each group's route guidance did (`None` for groups without it).
    pub fn route_stats(&self) -> Vec<Option<RouteStats>> {
        self.state
            .groups
            .iter()
            .map(|g| g.guide.as_ref().map(|r| r.stats()))
            .collect()
    }
    /// The world.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }
    /// Robot parameters of the first group (every group's: [`Self::group_robot`]).
    pub fn robot(&self) -> &RobotParams {
        &self.robots[0]
    }
    /// Robot parameters of group `g`.
    pub fn group_robot(&self, g: usize) -> &RobotParams {
        &self.robots[g]
    }
    /// Group of each agent, by id.
    pub fn group_of(&self) -> &[u32] {
        &self.group_of
    }
    /// Every agent's body, from its group's robot.
    pub fn bodies(&self) -> Bodies<'_> {
        Bodies {
            robots: &self.robots,
            group_of: &self.group_of,
            reach: self.body_reach,
        }
    }
    /// Goal points by agent id (m), and each agent's goal radius (m).
    pub fn goals(&self) -> (&[Vec2], &[Real]) {
        (&self.goal, &self.goal_radius)
    }
    /// The step's agent index: every agent's current pose, by cell (built
    /// once per step after the commit; shared by sensing, methods, the
    /// contact pass and metrics).
    pub fn agent_index(&self) -> &AgentIndex {
        &self.index
    }
    /// Events so far, in time order.
    pub fn events(&self) -> &[Event] {
        &self.state.events
    }
    /// Counters so far.
    pub fn counters(&self) -> &Counters {
        &self.state.counters
    }
    /// Time at which every agent was on its goal circle (and has stayed), s.
    pub fn all_arrived_at(&self) -> Option<Real> {
        self.state.all_arrived_at
    }
    /// Wall-clock times of the steps so far, as running aggregates
    /// (instrumentation; never feeds back into the simulation).
    pub fn step_times(&self) -> &StepTimes {
        &self.step_times
    }

    /// Everything the run's future depends on (see [`SimState`]).
    pub fn state(&self) -> &SimState {
        &self.state
    }

    /// A copy of the state now, to [`restore`](Self::restore) later into
    /// this simulation or into a fresh one built from the same scenario.
    pub fn checkpoint(&self) -> SimState {
        self.state.clone()
    }

    /// Puts `state` back (a [`checkpoint`](Self::checkpoint) of this
    /// simulation or of one built from the same scenario) and rebuilds the
    /// scratch from it: the run then continues bit for bit as it did (or
    /// would have) from the checkpoint. Refused when the state's agent
    /// count or group layout differs from this simulation's; step times
    /// (instrumentation) are kept.
    pub fn restore(&mut self, state: SimState) -> Result<(), RestoreError> {
        let n = self.goal.len();
        let lens = [
            state.poses.len(),
            state.speed.len(),
            state.omega.len(),
            state.memory.len(),
            state.arrived.len(),
            state.ever_arrived.len(),
            state.best_goal_distance.len(),
            state.in_obstacle.len(),
            state.outside.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(RestoreError(format!(
                "it has per-agent arrays of {lens:?} entries, this simulation {n} agents"
            )));
        }
        let layout = |g: &[Group]| g.iter().map(|g| g.agents.clone()).collect::<Vec<_>>();
        if layout(&state.groups) != layout(&self.state.groups) {
            return Err(RestoreError(format!(
                "its groups hold agents {:?}, this simulation's {:?}",
                layout(&state.groups),
                layout(&self.state.groups)
            )));
        }
        if state
            .groups
            .iter()
            .zip(&self.robots)
            .any(|(g, r)| g.robot != *r)
        {
            return Err(RestoreError(
                "its robots differ from this simulation's".into(),
            ));
        }
        self.state = state;
        self.decided = false;
        for (r, p) in self.rot.iter_mut().zip(&self.state.poses) {
            *r = inverse_rotation(p.theta);
        }
        self.index.rebuild(&self.state.poses);
        Ok(())
    }

    /// Hands group `g`'s frame to an external pilot (`Some`: from the next
    /// decision on, the frame moves at the pilot's commanded speed and turn
    /// rate, within the method's own limits) or back to the method (`None`).
    /// A decision already made for this state ([`decide_now`](Self::decide_now))
    /// stands; the pilot flies from the next one.
    /// Whether the group's method has a frame to pilot (MDRRF); `false`
    /// for every other method and for a group that does not exist.
    pub fn set_pilot(&mut self, g: usize, pilot: Option<FramePilot>) -> bool {
        self.state
            .groups
            .get_mut(g)
            .is_some_and(|grp| grp.method.set_pilot(pilot))
    }

    /// Makes walls solid for the coming steps (`true`; a learning
    /// environment's default) or leaves them as the methods' runs have
    /// them (`false`, the default: a robot may drive into an obstacle, and
    /// the overlap is counted as a collision). Solid: a robot whose step
    /// would end overlapping an obstacle it was clear of, or outside the
    /// world's region, stays where it was, stopped (v = ω = 0); the overlap
    /// never happens, so no collision is counted. A run whose robots never
    /// meet a wall is the same either way.
    pub fn set_blocking(&mut self, on: bool) {
        self.blocking = on;
    }

    /// Puts back the robots the last commit moved into an obstacle (or out
    /// of the world); whether any was.
    fn block(&mut self) -> bool {
        let bounds = self.world.bounds();
        let mut any = false;
        for (i, &pose) in self.before.iter().enumerate() {
            let p = self.state.poses[i].p;
            let out = p.x < bounds.min.x
                || p.y < bounds.min.y
                || p.x > bounds.max.x
                || p.y > bounds.max.y;
            if (self.hit_now[i] && !self.state.in_obstacle[i]) || out {
                self.state.poses[i] = pose;
                self.rot[i] = inverse_rotation(pose.theta);
                self.state.speed[i] = 0.0;
                self.state.omega[i] = 0.0;
                any = true;
            }
        }
        any
    }

    /// Copies every agent's range readings while deciding (`true`; off by
    /// default), so that [`captured_readings`](Self::captured_readings)
    /// gives them without sensing again. The run is the same either way.
    pub fn set_capture(&mut self, on: bool) {
        self.capture = on;
    }

    /// Every agent's range readings as phase 1 took them for the coming
    /// step, by id (what [`range_readings`](Self::range_readings) gives
    /// once [`decide_now`](Self::decide_now) has run), when capturing and
    /// decided for this state; `None` otherwise.
    pub fn captured_readings(&self) -> Option<&[Vec<Real>]> {
        (self.capture && self.decided).then_some(&self.readings[..])
    }

    /// Group `g`'s ray table (ALGORITHM §2).
    pub fn ray_fan(&self, g: usize) -> &RayFan {
        &self.fans[g]
    }

    /// The most rays of any group's robot (the width of
    /// [`range_readings`](Self::range_readings)).
    pub fn max_rays(&self) -> usize {
        self.fans.iter().map(|f| f.beta.len()).max().unwrap_or(0)
    }

    /// Every agent's range readings now, m: `out` gets
    /// [`max_rays`](Self::max_rays) values per agent, by id, in the order
    /// of its robot's rays (body-frame angle β_k, ALGORITHM §2), NaN past
    /// a robot's own ray count. Each is what the agent's planner would read
    /// against the current poses: walls, other robots and (MDRRF-LS, for
    /// an agent inside it) the boundary of the group's last plan as a
    /// virtual obstacle, with the robot's range noise of the coming step;
    /// a free ray reads its reach r_E(β_k). Computed serially on request;
    /// the simulation is not changed.
    pub fn range_readings(&self, out: &mut Vec<Real>) {
        let width = self.max_rays();
        out.clear();
        out.resize(self.state.poses.len() * width, Real::NAN);
        let bodies = Bodies {
            robots: &self.robots,
            group_of: &self.group_of,
            reach: self.body_reach,
        };
        let mut s = SenseScratch::default();
        let (seed, step) = (self.cfg.noise_seed, self.state.step);
        for i in 0..self.state.poses.len() {
            let gi = self.group_of[i] as usize;
            let g = &self.state.groups[gi];
            let fan = &self.fans[gi];
            let shaping = g.method.shaping();
            let (poses, rot) = (&self.state.poses, &self.rot);
            sense_agent(
                &self.world,
                &self.index,
                poses,
                rot,
                bodies,
                fan,
                i,
                shaping,
                &mut s,
            );
            if g.robot.range_noisy() && !s.all_free {
                add_range_noise(
                    &g.robot,
                    fan,
                    (seed, step, i as u64),
                    &mut s.dist,
                    &mut s.solid,
                );
            }
            out[i * width..i * width + s.dist.len()].copy_from_slice(&s.dist);
        }
    }

    /// A stable hash of every agent's pose bits (golden tests, run ids).
    pub fn state_hash(&self) -> u64 {
        let mut h = Fnv1a::default();
        for p in &self.state.poses {
            h.write_real(p.p.x);
            h.write_real(p.p.y);
            h.write_real(p.theta);
        }
        h.0
    }

    /// Copies the current state into a recording frame.
    pub fn frame(&self) -> Frame {
        let agents = (0..self.state.poses.len())
            .map(|i| AgentSample {
                x: self.state.poses[i].p.x,
                y: self.state.poses[i].p.y,
                theta: self.state.poses[i].theta,
                v: self.state.speed[i],
                omega: self.state.omega[i],
                arrived: self.state.arrived[i],
                outside: self.state.outside[i],
            })
            .collect();
        let groups = self
            .state
            .groups
            .iter()
            .map(|g| {
                let mut s = GroupSample::default();
                g.method.sample(&mut s);
                s
            })
            .collect();
        Frame {
            t: self.state.t,
            step: self.state.step,
            agents,
            groups,
        }
    }

    /// An empty recording carrying this run's constant data.
    pub fn new_recording(&self, every: u64) -> Recording {
        Recording {
            dt: self.cfg.dt,
            every: every.max(1),
            body: (self.robots[0].body_a, self.robots[0].body_b),
            sensing: (self.robots[0].sense_a, self.robots[0].sense_b),
            goals: self
                .goal
                .iter()
                .zip(&self.goal_radius)
                .map(|(&g, &r)| (g, r))
                .collect(),
            groups: record::GroupInfo::of(&self.state.groups),
            frames: Vec::new(),
            routes: self.routes(),
            map: self.world.map_stamp().cloned(),
        }
    }
}
