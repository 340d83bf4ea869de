//! The scenario file schema (TOML). Every field has a default documented
//! here; unknown fields are rejected. Units: metres, seconds, degrees for
//! angles written by people (converted to radians when built).

use crate::guidance::GuidanceParams;
use crate::planner::PlannerParams;
use crate::robot::RobotParams;
use crate::world::map::{OccupancyMap, UnknownCells};
use serde::{Deserialize, Serialize};

pub use crate::methods::{MethodSpec, default_speeds};
pub use crate::params::Params;
use std::sync::Arc;

crate::declare_params! {
    /// A whole scenario file.
    #[serde(deny_unknown_fields)]
    pub struct Scenario {
        /// Short name (used in output folders; 1–100 letters, digits, spaces,
        /// `-`, `_` or `.`, not starting with `.`). Default "scenario".
        [serde(default = "default_name")]
        name: String = "scenario".into();
        /// Free text shown by `flockform scenarios`.
        [serde(default)]
        description: String = String::new();
        /// Seed of the run's randomness (start jitter, random scenario
        /// content). Default 1; any whole number 0 or more.
        [serde(default = "default_seed")]
        seed: u64 = 1;
        /// Step length Δt.
        [serde(default = "default_dt")]
        dt: f64 = 0.05, unit "s", gt 0, le 1;
        /// Time limit. Unset, it follows the scene: each group's route
        /// length L (the straight way through its waypoints without a
        /// route) over its formation speed v_f, T = max(600 s, 2.5·L/v_f
        /// + 2·(a_f + b_f)/v_a + 60 s) rounded up to 10 s, the largest over
        /// the groups (ALGORITHM §7c); a run writes the value it used into
        /// its scenario.toml.
        [serde(default, skip_serializing_if = "Option::is_none")]
        time_limit: Option<f64> = None => "derived from the route (ALGORITHM §7c)",
            unit "s", gt 0, le 1e6;
        /// Stall time: the run ends with `stop_reason` "trapped" when no
        /// agent off its goal has come 1 cm nearer it for this long (a run that
        /// can make no progress ends, whatever its time limit).
        [serde(default = "default_stall_time")]
        stall_time: f64 = 600.0, unit "s", ge 1, le 1e6;
        /// Number of agents (of the one group, or the default of every
        /// `[[groups]]` entry; also at most 100000 in all groups together).
        [serde(default = "default_agents")]
        agents: usize = 15, unit "count", ge 1, le 100000;
        /// Scene perturbation: every obstacle vertex (polygon and wall
        /// points, circle and rectangle centres) is displaced uniformly in a
        /// disc of this radius, drawn from `seed` (identical points move
        /// together, so walls that share a corner stay joined). 0: none (not
        /// written).
        [serde(default, skip_serializing_if = "is_zero")]
        perturb: f64 = 0.0, unit "m", ge 0, le 0.5;
        /// The static world (required).
        world: WorldSpec;
        /// Formation start pose (required without `[[groups]]`; with them each
        /// group has its own and this must be absent).
        [serde(default, skip_serializing_if = "Option::is_none")]
        start: Option<PoseSpec> = None;
        /// Goal pose and goal circles (required without `[[groups]]`, like `start`).
        [serde(default, skip_serializing_if = "Option::is_none")]
        goal: Option<GoalSpec> = None;
        /// Nominal formation shape (default size: the agent-density rule, README "Group size").
        [serde(default)]
        formation: FormationSpec = FormationSpec::default();
        /// Start jitter.
        [serde(default)]
        jitter: JitterSpec = JitterSpec::default();
        /// Robot parameters.
        [serde(default)]
        robot: RobotParams = RobotParams::default();
        /// Agent planner gains.
        [serde(default)]
        planner: PlannerParams = PlannerParams::default();
        /// Group method and its parameters.
        [serde(default)]
        method: MethodSpec = MethodSpec::default();
        /// Route guidance (`[guidance]`; beyond the paper, ALGORITHM §7b):
        /// `mode = "route"` (default) or `"none"` (the paper's goal bearing).
        [serde(default)]
        guidance: GuidanceParams = GuidanceParams::default();
        /// Several formations in one world (`[[groups]]`, at most
        /// 10,000, `MAX_GROUPS`). Absent: the top-level `agents`, `start`, `goal`,
        /// … describe the one group. Present: each entry is a group with its
        /// own `start` and `goal`; its `agents`, `formation`, `jitter`,
        /// `robot`, `planner`, `method` and `guidance` default to the top-level
        /// ones, field by field.
        [serde(default, skip_serializing_if = "Vec::is_empty")]
        groups: Vec<GroupSpec> = Vec::new();
    }
}

/// Most groups a scenario may hold.
pub const MAX_GROUPS: usize = 10_000;

crate::declare_params! {
    /// One formation of a multi-group scenario (`[[groups]]`). Tables it does
    /// not write come from the scenario's top level; tables it writes override
    /// the top level's field by field (when read from a file).
    #[serde(deny_unknown_fields)]
    pub struct GroupSpec {
        /// Label in outputs (1–40 letters, digits, `-`, `_`). Default `g0`, `g1`, … by position.
        [serde(default, skip_serializing_if = "String::is_empty")]
        name: String = String::new();
        /// Number of agents.
        [serde(default, skip_serializing_if = "Option::is_none")]
        agents: Option<usize> = None => "the top-level `agents`", unit "count", ge 1, le 100000;
        /// The group's start pose (required).
        start: PoseSpec;
        /// The group's goal (required).
        goal: GoalSpec;
        /// Nominal formation shape. Default: the top-level `[formation]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        formation: Option<FormationSpec> = None;
        /// Start jitter. Default: the top-level `[jitter]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        jitter: Option<JitterSpec> = None;
        /// Robot parameters. Default: the top-level `[robot]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        robot: Option<RobotParams> = None;
        /// Planner gains. Default: the top-level `[planner]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        planner: Option<PlannerParams> = None;
        /// Method. Default: the top-level `[method]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        method: Option<MethodSpec> = None;
        /// Route guidance. Default: the top-level `[guidance]`.
        [serde(default, skip_serializing_if = "Option::is_none")]
        guidance: Option<GuidanceParams> = None;
    }
}

/// The tables of a [`GroupSpec`] that default to the top level's.
pub const GROUP_INHERITED: &[&str] = &[
    "agents",
    "formation",
    "jitter",
    "robot",
    "planner",
    "method",
    "guidance",
];

/// A group with every default applied: what validation and
/// [`Scenario::build`] work from.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedGroup {
    /// Label (`g0`, `g1`, … unless named).
    pub name: String,
    /// Index of the group in the scenario.
    pub index: usize,
    /// Number of agents.
    pub agents: usize,
    /// Start pose.
    pub start: PoseSpec,
    /// Goal.
    pub goal: GoalSpec,
    /// Formation shape as written (sizes resolved by [`Self::size`]).
    pub formation: FormationSpec,
    /// Start jitter.
    pub jitter: JitterSpec,
    /// Robot parameters.
    pub robot: RobotParams,
    /// Planner gains.
    pub planner: PlannerParams,
    /// Method.
    pub method: MethodSpec,
    /// Route guidance.
    pub guidance: GuidanceParams,
    /// Prefix of this group's fields in problem paths (`""` for a
    /// single-group scenario, `groups[3].` otherwise).
    pub path: String,
}

impl ResolvedGroup {
    /// Nominal semi-axes (a_f, b_f), m: as written, or the density rule.
    pub fn size(&self) -> (f64, f64) {
        self.formation.size(self.agents)
    }

    /// The group's guide path, waypoints [x, y] (m) in order: its
    /// `[guidance] waypoints`, or — when that is not set — the deprecated
    /// `method.mdrrf.waypoints` (validation refuses both set). What the
    /// route search, the route check and the MDRRF methods read.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        if self.guidance.waypoints.is_empty() {
            &self.method.mdrrf.waypoints
        } else {
            &self.guidance.waypoints
        }
    }

    /// The key the group's waypoints are read from
    /// ([`ResolvedGroup::waypoints`]): `guidance.waypoints` or the
    /// deprecated `method.mdrrf.waypoints`.
    pub fn waypoints_key(&self) -> &'static str {
        if self.guidance.waypoints.is_empty() && !self.method.mdrrf.waypoints.is_empty() {
            "method.mdrrf.waypoints"
        } else {
            "guidance.waypoints"
        }
    }
}

fn default_name() -> String {
    Scenario::default().name
}
fn default_seed() -> u64 {
    Scenario::default().seed
}
fn default_dt() -> f64 {
    Scenario::default().dt
}
fn default_stall_time() -> f64 {
    Scenario::default().stall_time
}
fn default_agents() -> usize {
    Scenario::default().agents
}
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The world: a rectangular boundary and obstacles inside it, or a ROS
/// occupancy-grid map (its extent the boundary, its blocked cells
/// obstacles) with any extra obstacles on top. Its fields are declared
/// for `flockform params` in [`WorldFields`] (a test keeps the two equal).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Lower-left corner of the boundary [x, y], m; coordinates within ±1e5 m.
    /// Required without `map`; with one, absent (the map's extent is the boundary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 2]>,
    /// Upper-right corner of the boundary [x, y], m; above and right of
    /// `min`, within ±1e5 m. Required without `map`, absent with one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 2]>,
    /// A ROS `map_server` YAML file (with the PGM or PNG image it names),
    /// relative to the scenario file (README "Your own maps"). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// What the map's unknown cells are: `"occupied"` (default) or `"free"`.
    #[serde(default, skip_serializing_if = "is_default_unknown")]
    pub unknown: UnknownCells,
    /// Obstacles (`[[world.obstacles]]` tables), on top of the map's cells.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// The map as read (not part of the file): set when the scenario is
    /// loaded ([`crate::scenario::attach_map`]), shared by its copies.
    #[serde(skip)]
    pub loaded_map: Option<Arc<OccupancyMap>>,
}

fn is_default_unknown(u: &UnknownCells) -> bool {
    *u == UnknownCells::default()
}

impl WorldSpec {
    /// A rectangular world from `min` to `max` (m) with `obstacles`, no map.
    pub fn rect(min: [f64; 2], max: [f64; 2], obstacles: Vec<ObstacleSpec>) -> Self {
        Self {
            min: Some(min),
            max: Some(max),
            map: None,
            unknown: UnknownCells::default(),
            obstacles,
            loaded_map: None,
        }
    }
}

/// One obstacle; `kind` selects the shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// Solid polygon: `points = [[x, y], …]` (≥ 3, non-zero area).
    Polygon { points: Vec<[f64; 2]> },
    /// Wall along a polyline (≥ 2 points) with `thickness` m (> 0; default 0.05).
    Wall {
        points: Vec<[f64; 2]>,
        #[serde(default = "default_thickness")]
        thickness: f64,
    },
    /// Solid disc: `center = [x, y]`, `radius` m (> 0).
    Circle { center: [f64; 2], radius: f64 },
    /// Solid rectangle: `center = [x, y]`, `size = [w, h]` m (> 0), `angle_deg` (default 0).
    Rectangle {
        center: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        angle_deg: f64,
    },
}

fn default_thickness() -> f64 {
    ObstacleFields::default().thickness
}

crate::declare_params! {
    /// The fields of `[world]` ([`WorldSpec`]), declared for `flockform
    /// params` and docs/PARAMETERS.md. (Not read from files: the file's
    /// `[world]` is a [`WorldSpec`].) The corners' range is
    /// [`crate::math::MAX_COORD`], which the validator checks.
    #[serde(deny_unknown_fields, default)]
    pub struct WorldFields {
        /// Lower-left corner of the boundary [x, y]. Required without
        /// `map`; with one, absent (the map's extent is the boundary).
        min: Option<[f64; 2]> = None => "none (required without `map`)",
            unit "m", ge -1e5, le 1e5;
        /// Upper-right corner of the boundary [x, y], above and right of
        /// `min`. Required without `map`, absent with one.
        max: Option<[f64; 2]> = None => "none (required without `map`)",
            unit "m", ge -1e5, le 1e5;
        /// A ROS `map_server` YAML file (with the PGM or PNG image it
        /// names), relative to the scenario file (README "Your own maps").
        /// Its extent is the boundary, its occupied cells obstacles; at
        /// most 25,000,000 cells.
        map: Option<String> = None;
        /// What the map's unknown cells are: `"occupied"` (a robot never
        /// enters what was never seen) or `"free"`. Only with `map`.
        unknown: UnknownCells = UnknownCells::Occupied;
        /// Obstacles (`[[world.obstacles]]` tables, their fields below),
        /// on top of the map's cells; at most 100,000, with at most
        /// 1,000,000 polygon and wall points in all.
        obstacles: Vec<ObstacleSpec> = Vec::new();
    }
}

crate::declare_params! {
    /// The fields of the obstacle kinds ([`ObstacleSpec`]), declared once:
    /// the validator checks each obstacle's numbers against these ranges
    /// (points and centres against [`crate::math::MAX_COORD`], the same
    /// range). (Not a table of its own in scenario files.)
    #[serde(deny_unknown_fields, default)]
    pub struct ObstacleFields {
        /// The shape: `"polygon"` (solid, `points`), `"wall"` (a polyline
        /// `points` of `thickness`), `"circle"` (`center`, `radius`) or
        /// `"rectangle"` (`center`, `size`, `angle_deg`).
        kind: String = String::new() => "required";
        /// Vertices [[x, y], …], m, each coordinate within ±1e5 m
        /// (`kind = "polygon"`: at least 3 and a non-zero area; `"wall"`:
        /// the polyline, at least 2); at most 20,000 per obstacle.
        points: Vec<[f64; 2]> = Vec::new() => "required";
        /// Centre [x, y] (`kind = "circle"` and `"rectangle"`).
        center: [f64; 2] = [0.0, 0.0] => "required", unit "m", ge -1e5, le 1e5;
        /// Wall thickness (`kind = "wall"`).
        thickness: f64 = 0.05, unit "m", gt 0, le 100;
        /// Disc radius (`kind = "circle"`).
        radius: f64, unit "m", gt 0, le 1e4;
        /// Rectangle size [w, h] (`kind = "rectangle"`); the range holds for each.
        size: [f64; 2], unit "m", gt 0, le 1e4;
        /// Rectangle rotation (`kind = "rectangle"`).
        angle_deg: f64 = 0.0, unit "deg", ge -360, le 360;
    }
}

crate::declare_params! {
    /// A pose written by people.
    #[serde(deny_unknown_fields)]
    pub struct PoseSpec {
        /// Position [x, y], m; inside the world (required).
        position: [f64; 2];
        /// Heading, degrees counter-clockwise from +x.
        [serde(default)]
        heading_deg: f64 = 0.0, unit "deg", ge -360, le 360;
    }
}

crate::declare_params! {
    /// The goal: a pose for the formation and one circle per agent laid out as
    /// the nominal reference layout at that pose.
    #[serde(deny_unknown_fields)]
    pub struct GoalSpec {
        /// Goal position of the formation centre [x, y], m; inside the world (required).
        position: [f64; 2];
        /// Goal heading, degrees counter-clockwise from +x.
        [serde(default)]
        heading_deg: f64 = 0.0, unit "deg", ge -360, le 360;
        /// Radius of each agent's goal circle.
        [serde(default = "default_goal_radius")]
        radius: f64 = 0.05, unit "m", gt 0, le 10;
    }
}

fn default_goal_radius() -> f64 {
    GoalSpec::default().radius
}

crate::declare_params! {
    /// Nominal formation zone: an ellipse with semi-axes `a_f` (along the
    /// heading) and `b_f`, m.
    #[serde(deny_unknown_fields, default)]
    pub struct FormationSpec {
        /// Semi-axis along the heading.
        [serde(skip_serializing_if = "Option::is_none")]
        a_f: Option<f64> = None => "the density rule (FormationSpec::size; 1.10 m, the paper's, up to 15 agents)",
            unit "m", gt 0, le 100;
        /// Semi-axis across the heading.
        [serde(skip_serializing_if = "Option::is_none")]
        b_f: Option<f64> = None => "the density rule (1.00 m, the paper's, up to 15 agents)",
            unit "m", gt 0, le 100;
    }
}

/// The paper's formation: 15 agents in a 1.10 × 1.00 m ellipse.
pub const PAPER_FORMATION: (usize, f64, f64) = (15, 1.10, 1.00);

impl FormationSpec {
    /// A formation of explicit semi-axes, m.
    pub fn sized(a_f: f64, b_f: f64) -> Self {
        Self {
            a_f: Some(a_f),
            b_f: Some(b_f),
        }
    }
    /// Semi-axes (a_f, b_f) for `agents` agents, m. An axis written in the
    /// file wins; an axis left out follows the agent-density rule: the
    /// paper's 1.10 × 1.00 m up to its 15 agents, beyond that both axes
    /// scaled by √(N/15), so the nominal ellipse keeps the paper's density
    /// of 15 / (π · 1.10 · 1.00) ≈ 4.3 agents per m² (ALGORITHM §5's
    /// layout spacing, ≈ 0.43 m between reference points, stays the same).
    pub fn size(&self, agents: usize) -> (f64, f64) {
        let (n0, a0, b0) = PAPER_FORMATION;
        let k = (agents.max(n0) as f64 / n0 as f64).sqrt();
        (self.a_f.unwrap_or(a0 * k), self.b_f.unwrap_or(b0 * k))
    }
}

crate::declare_params! {
    /// Start jitter around each agent's reference point (ALGORITHM §7).
    #[serde(deny_unknown_fields, default)]
    pub struct JitterSpec {
        /// Radius of the uniform position disc.
        position: f64 = 0.05, unit "m", ge 0, le 1;
        /// Heading jitter ±.
        heading_deg: f64 = 10.0, unit "deg", ge 0, le 180;
    }
}
