//! The paper's baseline (§III, ALGORITHM §6): a fixed reference frame. The
//! reference points sit in a rigid nominal ellipse whose centre moves
//! straight to the goal at v_f, keeping its heading until it is near the
//! goal (ALGORITHM §6); no sensor network, no morphing, no boundary. With
//! route guidance it moves toward the route's look-ahead point instead and
//! turns to its direction of travel.

use super::drive::{DriveParams, step_straight};
use super::{BoundaryKind, GroupContext, GroupMethod, GroupSample};
use crate::formation::reference::{NominalEllipse, pivot_counts, reference_points};
use crate::math::{Pose, Real, Vec2, v2};
use crate::planner::Guidance;

/// Fixed-reference-frame formation.
#[derive(Clone, Debug)]
pub struct Frf {
    frame: Pose,
    goal: Pose,
    layout: Vec<Vec2>,
    a_f: Real,
    b_f: Real,
    v_f: Real,
    v_a: Real,
    rho: Real,
    drive: DriveParams,
    prev_refs: Vec<Vec2>,
    settled: bool,
    started: bool,
}

/// The nominal reference layout (§5) of `n` agents in the body frame of an
/// ellipse with semi-axes `a_f` (along the heading) and `b_f`, m.
pub fn nominal_layout(n: usize, a_f: Real, b_f: Real) -> Vec<Vec2> {
    let counts = pivot_counts(n, a_f, b_f);
    let mut out = Vec::with_capacity(n);
    let e = NominalEllipse { a_f, b_f };
    reference_points(
        v2(a_f, 0.0),
        Vec2::ZERO,
        v2(-a_f, 0.0),
        &counts,
        &e,
        &mut out,
    );
    out
}

impl Frf {
    /// A frame of `n` agents starting at `start` and heading for `goal`, with
    /// formation speed `v_f` and agent speed `v_a` (m/s).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        a_f: Real,
        b_f: Real,
        start: Pose,
        goal: Pose,
        v_f: Real,
        v_a: Real,
        drive: DriveParams,
    ) -> Self {
        let layout = nominal_layout(n, a_f, b_f);
        let rho = layout.iter().map(|q| q.length()).fold(0.0, Real::max);
        Self {
            frame: start,
            goal,
            prev_refs: layout.iter().map(|&q| start.to_world(q)).collect(),
            layout,
            a_f,
            b_f,
            v_f,
            v_a,
            rho,
            drive,
            settled: false,
            started: false,
        }
    }
    /// The frame's current pose.
    pub fn frame(&self) -> Pose {
        self.frame
    }
}

impl GroupMethod for Frf {
    fn clone_box(&self) -> Box<dyn GroupMethod> {
        Box::new(self.clone())
    }
    fn name(&self) -> &'static str {
        "frf"
    }
    fn agent_speed(&self) -> Real {
        self.v_a
    }
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        let before = self.frame;
        if !self.settled {
            let s = step_straight(
                &mut self.frame,
                &self.goal,
                ctx.aim.unwrap_or(self.goal.p),
                ctx.aim.is_some(),
                self.v_f,
                0.95 * self.v_a,
                self.rho,
                &self.drive,
                ctx.dt,
            );
            self.settled = s.settled;
        }
        let moved = self.frame != before || !self.started;
        self.started = true;
        for (i, g) in guidance.iter_mut().enumerate() {
            let r = self.frame.to_world(self.layout[i]);
            let v = if moved {
                (r - self.prev_refs[i]) / ctx.dt
            } else {
                Vec2::ZERO
            };
            self.prev_refs[i] = r;
            *g = Guidance::Reference { p: r, v };
        }
    }
    fn settled(&self) -> bool {
        self.settled
    }
    fn guide_point(&self, _poses: &[Pose]) -> Vec2 {
        self.frame.p
    }
    fn sample(&self, out: &mut GroupSample) {
        out.center = self.frame.p;
        out.heading = self.frame.theta;
        out.nodes.clear();
        out.sensor_ends.clear();
        out.sensor_blocked.clear();
        out.boundary_kind = BoundaryKind::Ellipse;
        out.boundary.clear();
        for k in 0..48 {
            let t = crate::math::TAU * k as Real / 48.0;
            out.boundary.push(
                self.frame
                    .to_world(v2(self.a_f * t.cos(), self.b_f * t.sin())),
            );
        }
        out.refs.clear();
        out.refs.extend_from_slice(&self.prev_refs);
        out.area_ratio = 1.0;
    }
}
