//! Whole-group methods behind one trait, [`GroupMethod`]: each step a
//! method looks at its agents (and the world, through its own sensors) and
//! tells each agent what to do ([`Guidance`]). The step loop never knows
//! which method runs; FRF, MDRRF (CC and LS), boids, Olfati-Saber and
//! ORCA all plug in here. Most methods guide the shared agent planner;
//! agent-level methods (ORCA) also choose each agent's command themselves
//! in phase one ([`GroupMethod::command`]), from the whole snapshot.

pub mod boids;
pub mod drive;
pub mod frf;
pub mod mdrrf;
pub mod meeting;
pub mod olfati_saber;
pub mod orca;
mod sample;

use boids::BoidsParams;
use drive::DriveParams;
use olfati_saber::OlfatiSaberParams;

use crate::formation::SplineExit;
use crate::guidance::RouteGuide;
use crate::math::{Pose, Real, Vec2};
use crate::planner::{Command, Guidance, Shaping};
use crate::robot::RobotParams;
use crate::spatial::{AgentIndex, Bodies};
use crate::world::World;

pub use boids::Boids;
pub use frf::Frf;
pub use mdrrf::{BoundaryMode, Mdrrf, MdrrfParams};
pub use meeting::FormationView;
pub use olfati_saber::OlfatiSaber;
pub use orca::{Orca, OrcaParams};
pub use sample::{BoundaryKind, GroupSample};

/// What a method sees each step: a read-only snapshot.
pub struct GroupContext<'a> {
    /// The static world.
    pub world: &'a World,
    /// Time at the start of this step, s.
    pub t: Real,
    /// Step length, s.
    pub dt: Real,
    /// Poses of this group's agents (in the group's agent order).
    pub poses: &'a [Pose],
    /// Forward speeds of this group's agents, m/s.
    pub speeds: &'a [Real],
    /// Robot parameters.
    pub robot: &'a RobotParams,
    /// With route guidance: the look-ahead point the group heads for
    /// instead of its goal (ALGORITHM §7b), m. `None`: the paper's mode.
    pub aim: Option<Vec2>,
    /// With route guidance: the group's route, for methods that steer each
    /// agent along it ([`RouteGuide::aim_for`]).
    pub guide: Option<&'a RouteGuide>,
    /// The step's agent index over every agent of every group (built from
    /// this step's poses; ids are global, see `first`). Methods that need
    /// their agents' neighbours query it instead of building their own.
    pub index: &'a AgentIndex,
    /// Global id of this group's first agent: local agent `i` is global
    /// id `first + i` in `index`.
    pub first: usize,
    /// Whether per-agent work may run in parallel
    /// ([`for_each_agent`](crate::spatial::for_each_agent));
    /// results are bit-identical either way.
    pub parallel: bool,
    /// The other groups' robots, for a method's own sensors (MDRRF's
    /// formation sensors see them as bodies); `None` when the world holds
    /// this group only.
    pub others: Option<OtherRobots<'a>>,
    /// Key of this step's counter-based noise for the group's own sensors
    /// (the noise seed, the step, the group's first agent id): a method
    /// draws its sensors' noise from [`crate::rng::gaussian_at`] and
    /// [`crate::rng::unit_at`] under it, so noise is the same at any
    /// thread count. Unused when the robot has no range noise.
    pub noise_key: [u64; 3],
}

/// Every robot in the world, as a group's own sensors see them: bodies,
/// found through the step's agent index, this group's own robots left out.
#[derive(Clone)]
pub struct OtherRobots<'a> {
    /// Every agent's pose, by id.
    pub poses: &'a [Pose],
    /// The step's agent index (built from `poses`).
    pub index: &'a AgentIndex,
    /// Every agent's body.
    pub bodies: Bodies<'a>,
    /// This group's agent ids (not sensed).
    pub own: std::ops::Range<usize>,
    /// Every group's [`FormationView`] this step, by group id (from the
    /// shared world state: its agents' poses and speeds).
    pub formations: &'a [FormationView],
}

impl OtherRobots<'_> {
    /// Lowers each `hits[k]` (distance along unit ray `dirs[k]` from `o`,
    /// `None`: nothing within `reach[k]`, m) to the nearest body of a robot
    /// outside this group that the ray meets within its reach. `near` is
    /// scratch. Order-independent (a minimum), so deterministic.
    pub fn lower_hits(
        &self,
        o: Vec2,
        dirs: &[Vec2],
        reach: &[Real],
        hits: &mut [Option<Real>],
        near: &mut Vec<u32>,
    ) {
        let r_max = reach.iter().copied().fold(0.0, Real::max) + self.bodies.reach;
        self.index.near(crate::math::Aabb::around(o, r_max), near);
        for &j in near.iter() {
            let j = j as usize;
            if self.own.contains(&j) || (self.poses[j].p - o).length() > r_max {
                continue;
            }
            let body = self.bodies.body(j, &self.poses[j]);
            for k in 0..dirs.len() {
                let lim = hits[k].unwrap_or(reach[k]);
                if let Some(t) = crate::geometry::ray_ellipse(o, dirs[k], &body)
                    && t < lim
                {
                    hits[k] = Some(t);
                }
            }
        }
    }
}

/// What an agent-level method sees in phase one: the whole snapshot.
pub struct AgentView<'a> {
    /// The static world.
    pub world: &'a World,
    /// Step length, s.
    pub dt: Real,
    /// Every agent's pose, by id.
    pub poses: &'a [Pose],
    /// Every agent's forward speed, by id, m/s.
    pub speeds: &'a [Real],
    /// Every agent's avoidance radius, by id, m (its group method's
    /// [`GroupMethod::avoidance_radius`], or its body reach).
    pub radius: &'a [Real],
    /// The step's agent index (built from `poses`).
    pub index: &'a AgentIndex,
    /// Turn-rate limit of this agent's robot, rad/s.
    pub omega_max: Real,
}

/// Working memory of [`GroupMethod::command`], reused from agent to agent
/// and step to step (the engine keeps one per work chunk): a method keeps
/// buffers of whatever type it needs in it ([`MethodScratch::get`]), so
/// the trait names no method's own type. A clone is empty (it carries no
/// state from one agent to the next).
#[derive(Default)]
pub struct MethodScratch(Option<Box<dyn std::any::Any + Send>>);

impl MethodScratch {
    /// The buffers of type `T`: those kept from earlier calls, or
    /// `T::default()` when there are none or of another type (the only
    /// time this allocates).
    pub fn get<T: Default + Send + 'static>(&mut self) -> &mut T {
        let b = self.0.get_or_insert_with(|| Box::new(T::default()));
        if !b.is::<T>() {
            *b = Box::new(T::default());
        }
        b.downcast_mut::<T>().expect("holds a T")
    }
}

impl Clone for MethodScratch {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for MethodScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("MethodScratch")
    }
}

/// A group method: formation planning above the per-agent planner.
pub trait GroupMethod: Send + Sync + std::fmt::Debug {
    /// The method's name as scenario files and the CLI spell it.
    fn name(&self) -> &'static str;
    /// The agents' reference speed v_a, m/s.
    fn agent_speed(&self) -> Real;
    /// Plans one step: writes one [`Guidance`] per agent of the group.
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]);
    /// The boundary's influence on each agent (MDRRF), if any.
    fn shaping(&self) -> Option<&dyn Shaping> {
        None
    }
    /// Whether `p` is outside the formation boundary (`None`: no boundary).
    fn outside(&self, _p: Vec2) -> Option<bool> {
        None
    }
    /// Whether the method keeps its agents inside a formation boundary
    /// (MDRRF): then [`GroupMethod::outside`] answers `Some` for every
    /// point. Default `false`.
    fn has_boundary(&self) -> bool {
        false
    }
    /// Whether the formation has reached its goal pose and stopped.
    fn settled(&self) -> bool;
    /// Agent-level methods: the command of agent `id` (by id, one of this
    /// group's), from the whole snapshot and the agent's phase-0
    /// `guidance`; range sensing and the agent planner are then skipped
    /// for it. Called in parallel, once per agent. `None` (the default):
    /// the planner follows the guidance.
    fn command(
        &self,
        _view: &AgentView<'_>,
        _id: usize,
        _guidance: Guidance,
        _scratch: &mut MethodScratch,
    ) -> Option<Command> {
        None
    }
    /// The radius other agents' collision avoidance should keep around
    /// this group's agents, m (`None`: the body reach).
    fn avoidance_radius(&self) -> Option<Real> {
        None
    }
    /// The point route guidance tracks along the route, m: the formation
    /// centre for methods with a frame, the agents' centroid otherwise.
    fn guide_point(&self, poses: &[Pose]) -> Vec2 {
        centroid(poses)
    }
    /// Hands the formation's frame to an external pilot (`Some`) or back
    /// to the method's own steering (`None`); whether the method has a
    /// frame to pilot (MDRRF: `true`; the default: `false`, and nothing
    /// changes). See [`FramePilot`].
    fn set_pilot(&mut self, _pilot: Option<FramePilot>) -> bool {
        false
    }
    /// A pilot's limits (v_f m/s, ψ̇_max rad/s) for methods with a frame
    /// to pilot ([`GroupMethod::set_pilot`]); `None` otherwise.
    fn pilot_limits(&self) -> Option<(Real, Real)> {
        None
    }
    /// Copies the drawable state into `out` (for recording only).
    fn sample(&self, out: &mut GroupSample);
    /// A copy of the method in its current state (checkpoints,
    /// [`crate::sim::SimState`]); scratch buffers may come back empty.
    fn clone_box(&self) -> Box<dyn GroupMethod>;
    /// Current crossing offsets of the boundary's two curves at the front
    /// and rear nodes, m (`None` for methods without such a boundary; MDRRF
    /// LS mode only; `Real::INFINITY` when the curves do not cross near a
    /// node). For metrics only.
    fn crossing_offsets(&self) -> Option<(Real, Real)> {
        None
    }
    /// Classifies a boundary exit against a boundary sampled from a curve:
    /// the agent is at `p`, outside the boundary, and was at `before` one
    /// step earlier, m; `refine` fine samples per border edge (`None` for
    /// boundaries that are not sampled from a curve; MDRRF CC mode only).
    /// For metrics only, on exit events.
    fn spline_exit(&self, _p: Vec2, _before: Vec2, _refine: usize) -> Option<SplineExit> {
        None
    }
}

/// An external command for a formation's frame (a learned formation-level
/// policy): the frame moves at `v` along its heading and turns at `omega`,
/// within the method's limits — 0 ≤ v ≤ v_f, |ω| ≤ ψ̇_max, and the cap
/// that keeps the outer reference points slower than 0.95·v_a while
/// turning (ALGORITHM §3) — and its nominal size is `scale` × the
/// scenario's (a_f, b_f), clamped to [0.5, 1.5]. The node morphing, the
/// boundary, the reference points and the agents' planners run as usual;
/// within `align_radius` of the goal the method's own final approach
/// takes over so the formation can settle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FramePilot {
    /// Commanded forward speed of the frame, m/s.
    pub v: Real,
    /// Commanded turn rate of the frame, rad/s.
    pub omega: Real,
    /// Nominal size over the scenario's, 1 (default 1; range [0.5, 1.5]).
    pub scale: Real,
}

/// Centroid of the agents' positions, m (the origin for none).
pub fn centroid(poses: &[Pose]) -> Vec2 {
    if poses.is_empty() {
        return Vec2::ZERO;
    }
    poses.iter().map(|q| q.p).sum::<Vec2>() / poses.len() as Real
}

/// Records a flock without a frame or boundary (boids, Olfati-Saber): its
/// centroid and mean heading, with the goal points as the drawn references.
pub(crate) fn sample_free_flock(
    out: &mut GroupSample,
    center: Vec2,
    heading: Real,
    goals: &[Vec2],
) {
    out.center = center;
    out.heading = heading;
    out.nodes.clear();
    out.sensor_ends.clear();
    out.sensor_blocked.clear();
    out.boundary_kind = BoundaryKind::None;
    out.boundary.clear();
    out.refs.clear();
    out.refs.extend_from_slice(goals);
    out.area_ratio = 1.0;
}

/// Parking with hysteresis for methods that steer each agent to its own
/// goal (boids, Olfati-Saber): an agent parks within `stop_radius` m of its
/// goal and only unparks once it is pushed beyond the larger of the goal
/// radius and `stop_radius`, so it does not chatter at the edge.
pub(crate) fn update_parked(parked: &mut bool, dist: Real, goal_radius: Real, stop_radius: Real) {
    if dist <= stop_radius {
        *parked = true;
    } else if dist > goal_radius.max(stop_radius) {
        *parked = false;
    }
}

/// The bookkeeping of a flock whose agents each steer to their own goal
/// point (boids, Olfati-Saber, ORCA): parking, whether all are on their
/// goal circles, and the centroid and mean heading drawn for the group.
#[derive(Clone, Debug)]
pub(crate) struct OwnGoals {
    /// Each agent's goal point, m.
    pub goals: Vec<Vec2>,
    /// Goal circle radius, m.
    pub goal_radius: Real,
    /// Park within this distance of the goal point, m.
    pub stop_radius: Real,
    /// Whether each agent is parked.
    pub parked: Vec<bool>,
    settled: bool,
    center: Vec2,
    heading: Real,
}

impl OwnGoals {
    pub fn new(goals: Vec<Vec2>, goal_radius: Real, stop_radius: Real) -> Self {
        Self {
            parked: vec![false; goals.len()],
            goals,
            goal_radius,
            stop_radius,
            settled: false,
            center: Vec2::ZERO,
            heading: 0.0,
        }
    }
    /// Updates parking (see [`update_parked`]), arrival, centroid and mean
    /// heading from the group's `poses`.
    pub fn update(&mut self, poses: &[Pose]) {
        let mut all_in = true;
        let (mut c, mut h) = (Vec2::ZERO, Vec2::ZERO);
        for (i, me) in poses.iter().enumerate() {
            c += me.p;
            h += me.heading();
            let dist = (self.goals[i] - me.p).length();
            all_in &= dist <= self.goal_radius;
            update_parked(
                &mut self.parked[i],
                dist,
                self.goal_radius,
                self.stop_radius,
            );
        }
        self.settled = all_in;
        if !poses.is_empty() {
            self.center = c / poses.len() as Real;
            self.heading = crate::math::angle_of(h);
        }
    }
    /// Whether every agent is on its goal circle.
    pub fn settled(&self) -> bool {
        self.settled
    }
    /// Records the flock (see [`sample_free_flock`]).
    pub fn sample(&self, out: &mut GroupSample) {
        sample_free_flock(out, self.center, self.heading, &self.goals);
    }
}

/// What every method's constructor is given: one group's agents, frame,
/// speeds and its `[method]` table (a method reads its own sub-table).
pub struct MethodArgs<'a> {
    /// Agents in the group.
    pub agents: usize,
    /// Nominal semi-axes (a_f, b_f), m.
    pub size: (Real, Real),
    /// Start pose of the formation.
    pub start: Pose,
    /// Goal pose of the formation.
    pub goal: Pose,
    /// Formation speed v_f and agent speed v_a, m/s.
    pub speeds: (Real, Real),
    /// The formation's drive (goal approach, turn limits).
    pub drive: &'a drive::DriveParams,
    /// Each agent's goal point, m (methods without a frame steer to these).
    pub goals: &'a [Vec2],
    /// Goal circle radius, m.
    pub goal_radius: Real,
    /// The group's guide path, waypoints [x, y] (m) in order (its
    /// `[guidance] waypoints`, or the deprecated `method.mdrrf.waypoints`).
    pub waypoints: &'a [[Real; 2]],
    /// The group's `[method]` table as written (speeds and drive above are
    /// the resolved ones); each method reads its own table from it
    /// (`spec.mdrrf`, `spec.orca`, …).
    pub spec: &'a MethodSpec,
}

/// One method of this build: how scenario files and the CLI name it, its
/// default speeds, and its constructor. Adding a method is its module, one
/// entry in [`METHODS`] and, if it has constants of its own, one `@table`
/// field in [`MethodSpec`] (checks, `flockform params`,
/// docs/PARAMETERS.md and the JSON Schema follow from its declaration).
pub struct MethodInfo {
    /// Name as scenario files and the CLI spell it.
    pub name: &'static str,
    /// Default (formation, agent) speeds, m/s (the paper's values).
    pub default_speeds: (Real, Real),
    /// Builds the method for one group.
    pub build: fn(&MethodArgs<'_>) -> Box<dyn GroupMethod>,
}

fn build_mdrrf(mode: BoundaryMode, a: &MethodArgs<'_>) -> Box<dyn GroupMethod> {
    Box::new(
        Mdrrf::new(
            mode,
            a.agents,
            a.size.0,
            a.size.1,
            a.start,
            a.goal,
            a.speeds.0,
            a.speeds.1,
            a.drive.clone(),
            a.spec.mdrrf.clone(),
        )
        .with_goals(a.goals.to_vec())
        .with_waypoints(a.waypoints),
    )
}

/// Every method this build provides, in the order `compare` lists them.
/// Boids and Olfati-Saber have no formation of their own; they use the
/// FRF/CC speeds so that their agents are as fast as FRF's. ORCA runs at
/// the robots' top speed as MDRRF-LS does (its maximum speed is v_a).
pub const METHODS: &[MethodInfo] = &[
    MethodInfo {
        name: "mdrrf-ls",
        default_speeds: (0.11, 0.117),
        build: |a| build_mdrrf(BoundaryMode::LsFit, a),
    },
    MethodInfo {
        name: "mdrrf-cc",
        default_speeds: (0.07, 0.075),
        build: |a| build_mdrrf(BoundaryMode::Spline, a),
    },
    MethodInfo {
        name: "frf",
        default_speeds: (0.07, 0.075),
        build: |a| {
            Box::new(Frf::new(
                a.agents,
                a.size.0,
                a.size.1,
                a.start,
                a.goal,
                a.speeds.0,
                a.speeds.1,
                a.drive.clone(),
            ))
        },
    },
    MethodInfo {
        name: "boids",
        default_speeds: (0.07, 0.075),
        build: |a| {
            Box::new(Boids::new(
                a.spec.boids.clone(),
                a.goals.to_vec(),
                a.goal_radius,
                a.speeds.1,
            ))
        },
    },
    MethodInfo {
        name: "olfati-saber",
        default_speeds: (0.07, 0.075),
        build: |a| {
            Box::new(OlfatiSaber::new(
                a.spec.olfati_saber.clone(),
                a.goals.to_vec(),
                a.goal_radius,
                a.speeds.1,
            ))
        },
    },
    MethodInfo {
        name: "orca",
        default_speeds: (0.11, 0.117),
        build: |a| {
            Box::new(Orca::new(
                a.spec.orca.clone(),
                a.goals.to_vec(),
                a.goal_radius,
                a.speeds.1,
            ))
        },
    },
];

/// The method called `name`, if this build has it.
pub fn method(name: &str) -> Option<&'static MethodInfo> {
    METHODS.iter().find(|m| m.name == name)
}

/// Names of the methods this build provides, in [`METHODS`] order.
pub fn method_names() -> Vec<&'static str> {
    METHODS.iter().map(|m| m.name).collect()
}

crate::declare_params! {
    /// The group method and its parameters: `name` chooses the method;
    /// each method's own constants live in its table (`[method.mdrrf]`,
    /// `[method.orca]`, …), read only when that method runs.
    // A new method's table is one `@table` field here (its checks,
    // `flockform params`, docs/PARAMETERS.md and the JSON Schema follow
    // from the declaration) next to its entry in `METHODS` above.
    #[serde(deny_unknown_fields, default)]
    pub struct MethodSpec {
        /// Method name: one of the registered methods (the JSON Schema's
        /// enum and `flockform compare --help` list them; an unknown name is
        /// an error that names them). Default "mdrrf-ls".
        name: String = "mdrrf-ls".into();
        /// Formation speed v_f.
        formation_speed: Option<f64> = None => "per method: 0.11 for mdrrf-ls, 0.07 for mdrrf-cc and frf (the paper's values)",
            unit "m/s", gt 0, le 10;
        /// Agent reference speed v_a (a little above v_f).
        agent_speed: Option<f64> = None => "per method: 0.117 for mdrrf-ls, 0.075 for mdrrf-cc and frf",
            unit "m/s", gt 0, le 10;
        /// The formation's own motion near the goal and its turn limits.
        @table drive: DriveParams = DriveParams::default();
        /// MDRRF constants (used by `mdrrf-cc` and `mdrrf-ls`).
        @table mdrrf: MdrrfParams = MdrrfParams::default();
        /// Reynolds boids parameters (`[method.boids]`; used when `name = "boids"`).
        @table boids: BoidsParams = BoidsParams::default();
        /// Olfati-Saber parameters (`[method.olfati_saber]`; used when `name = "olfati-saber"`).
        @table olfati_saber: OlfatiSaberParams = OlfatiSaberParams::default();
        /// ORCA parameters (`[method.orca]`; used when `name = "orca"`).
        @table orca: OrcaParams = OrcaParams::default();
    }
}

/// Default (formation, agent) speeds of a method, m/s (the paper's values).
/// Boids and Olfati-Saber have no formation of their own; they use the
/// FRF/CC speeds so that their agents are as fast as FRF's.
/// (The values live in [`METHODS`]; an unknown name gets the FRF speeds.)
pub fn default_speeds(method: &str) -> (f64, f64) {
    self::method(method).map_or((0.07, 0.075), |m| m.default_speeds)
}
