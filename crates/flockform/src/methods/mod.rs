//! Whole-group methods behind one trait, [`GroupMethod`]: each step a
//! method looks at its agents (and the world, through its own sensors) and
//! tells each agent what to do ([`Guidance`]). The step loop never knows
//! which method runs; FRF, MDRRF (CC and LS), boids and Olfati-Saber all
//! plug in here.

pub mod boids;
pub mod drive;
pub mod frf;
pub mod mdrrf;
pub mod olfati_saber;

use crate::formation::SplineExit;
use crate::guidance::RouteGuide;
use crate::math::{Pose, Real, Vec2};
use crate::planner::{Guidance, Shaping};
use crate::robot::RobotParams;
use crate::sim::record::GroupSample;
use crate::world::World;

pub use boids::Boids;
pub use frf::Frf;
pub use mdrrf::{BoundaryMode, Mdrrf, MdrrfParams};
pub use olfati_saber::OlfatiSaber;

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
}

/// A group method: formation planning above the per-agent planner.
pub trait GroupMethod: Send + Sync {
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
    /// Whether the formation has reached its goal pose and stopped.
    fn settled(&self) -> bool;
    /// The point route guidance tracks along the route, m: the formation
    /// centre for methods with a frame, the agents' centroid otherwise.
    fn guide_point(&self, poses: &[Pose]) -> Vec2 {
        centroid(poses)
    }
    /// Copies the drawable state into `out` (for recording only).
    fn sample(&self, out: &mut GroupSample);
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
    out.boundary_kind = crate::sim::record::BoundaryKind::None;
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

/// Names of the methods this build provides.
pub const METHOD_NAMES: &[&str] = &["mdrrf-ls", "mdrrf-cc", "frf", "boids", "olfati-saber"];
