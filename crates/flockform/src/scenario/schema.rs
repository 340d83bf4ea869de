//! The scenario file schema (TOML). Every field has a default documented
//! here; unknown fields are rejected. Units: metres, seconds, degrees for
//! angles written by people (converted to radians when built).

use crate::guidance::GuidanceParams;
use crate::methods::MdrrfParams;
use crate::methods::boids::BoidsParams;
use crate::methods::drive::DriveParams;
use crate::methods::olfati_saber::OlfatiSaberParams;
use crate::planner::PlannerParams;
use crate::robot::RobotParams;
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in output folders). Default "scenario".
    #[serde(default = "default_name")]
    pub name: String,
    /// Free text shown by `flockform scenarios`.
    #[serde(default)]
    pub description: String,
    /// Seed of the run's randomness (start jitter, random scenario content). Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Step length Δt, s. Default 0.05; range (0, 1].
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Time limit, s. Default 600; range (0, 10⁶].
    #[serde(default = "default_time_limit")]
    pub time_limit: f64,
    /// Number of agents. Default 15; range 1–100000.
    #[serde(default = "default_agents")]
    pub agents: usize,
    /// Scene perturbation, m: every obstacle vertex (polygon and wall
    /// points, circle and rectangle centres) is displaced uniformly in a
    /// disc of this radius, drawn from `seed` (identical points move
    /// together, so walls that share a corner stay joined). Default 0 (none,
    /// not written); range [0, 0.5].
    #[serde(default, skip_serializing_if = "is_zero")]
    pub perturb: f64,
    /// The static world.
    pub world: WorldSpec,
    /// Formation start pose.
    pub start: PoseSpec,
    /// Goal pose and goal circles.
    pub goal: GoalSpec,
    /// Nominal formation shape.
    #[serde(default)]
    pub formation: FormationSpec,
    /// Start jitter.
    #[serde(default)]
    pub jitter: JitterSpec,
    /// Robot parameters.
    #[serde(default)]
    pub robot: RobotParams,
    /// Agent planner gains.
    #[serde(default)]
    pub planner: PlannerParams,
    /// Group method and its parameters.
    #[serde(default)]
    pub method: MethodSpec,
    /// Route guidance (`[guidance]`; beyond the paper, ALGORITHM §7b):
    /// `mode = "route"` (default) or `"none"` (the paper's goal bearing).
    #[serde(default)]
    pub guidance: GuidanceParams,
}

fn default_name() -> String {
    "scenario".into()
}
fn default_seed() -> u64 {
    1
}
fn default_dt() -> f64 {
    0.05
}
fn default_time_limit() -> f64 {
    600.0
}
fn default_agents() -> usize {
    15
}
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The world: a rectangular boundary and obstacles inside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Lower-left corner of the boundary [x, y], m; coordinates within ±1e5 m.
    pub min: [f64; 2],
    /// Upper-right corner of the boundary [x, y], m; above and right of `min`, within ±1e5 m.
    pub max: [f64; 2],
    /// Obstacles (`[[world.obstacles]]` tables).
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

/// One obstacle; `kind` selects the shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    0.05
}

/// A pose written by people.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position [x, y], m; inside the world (required).
    pub position: [f64; 2],
    /// Heading, degrees counter-clockwise from +x. Default 0; range [−360, 360].
    #[serde(default)]
    pub heading_deg: f64,
}

/// The goal: a pose for the formation and one circle per agent laid out as
/// the nominal reference layout at that pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// Goal position of the formation centre [x, y], m; inside the world (required).
    pub position: [f64; 2],
    /// Goal heading, degrees. Default 0; range [−360, 360].
    #[serde(default)]
    pub heading_deg: f64,
    /// Radius of each agent's goal circle, m. Default 0.05; range (0, 10].
    #[serde(default = "default_goal_radius")]
    pub radius: f64,
}

fn default_goal_radius() -> f64 {
    0.05
}

/// Nominal formation zone: an ellipse with semi-axes `a_f` (along the
/// heading) and `b_f`, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationSpec {
    /// Semi-axis along the heading, m. Default 1.10 (paper); range (0, 100].
    pub a_f: f64,
    /// Semi-axis across the heading, m. Default 1.00 (paper); range (0, 100].
    pub b_f: f64,
}

impl Default for FormationSpec {
    fn default() -> Self {
        Self {
            a_f: 1.10,
            b_f: 1.00,
        }
    }
}

/// Start jitter around each agent's reference point (ALGORITHM §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JitterSpec {
    /// Radius of the uniform position disc, m. Default 0.05; range [0, 1].
    pub position: f64,
    /// Heading jitter ±, degrees. Default 10; range [0, 180].
    pub heading_deg: f64,
}

impl Default for JitterSpec {
    fn default() -> Self {
        Self {
            position: 0.05,
            heading_deg: 10.0,
        }
    }
}

/// The group method and its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodSpec {
    /// Method name: one of [`crate::methods::METHOD_NAMES`]. Default "mdrrf-ls".
    #[serde(default = "default_method")]
    pub name: String,
    /// Formation speed v_f, m/s. Default per method: 0.11 for `mdrrf-ls`,
    /// 0.07 for `mdrrf-cc` and `frf` (the paper's values).
    #[serde(default)]
    pub formation_speed: Option<f64>,
    /// Agent reference speed v_a, m/s (a little above v_f). Default per
    /// method: 0.117 for `mdrrf-ls`, 0.075 for `mdrrf-cc` and `frf`.
    #[serde(default)]
    pub agent_speed: Option<f64>,
    /// The formation's own motion near the goal and its turn limits.
    #[serde(default)]
    pub drive: DriveParams,
    /// MDRRF constants (used by `mdrrf-cc` and `mdrrf-ls`).
    #[serde(default)]
    pub mdrrf: MdrrfParams,
    /// Reynolds boids parameters (`[method.boids]`; used when `name = "boids"`).
    #[serde(default)]
    pub boids: BoidsParams,
    /// Olfati-Saber parameters (`[method.olfati_saber]`; used when `name = "olfati-saber"`).
    #[serde(default)]
    pub olfati_saber: OlfatiSaberParams,
}

fn default_method() -> String {
    "mdrrf-ls".into()
}

impl Default for MethodSpec {
    fn default() -> Self {
        Self {
            name: default_method(),
            formation_speed: None,
            agent_speed: None,
            drive: DriveParams::default(),
            mdrrf: MdrrfParams::default(),
            boids: BoidsParams::default(),
            olfati_saber: OlfatiSaberParams::default(),
        }
    }
}

/// Default (formation, agent) speeds of a method, m/s (the paper's values).
/// Boids and Olfati-Saber have no formation of their own; they use the
/// FRF/CC speeds so that their agents are as fast as FRF's.
pub fn default_speeds(method: &str) -> (f64, f64) {
    match method {
        "mdrrf-ls" => (0.11, 0.117),
        _ => (0.07, 0.075),
    }
}
