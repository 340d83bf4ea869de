//! Formations that see formations (issue 30; ALGORITHM §10): what a group
//! knows of the other groups near it ([`FormationView`], from the shared
//! world state: the other groups' agents' poses and speeds and which group
//! each belongs to, as a V2V broadcast would give), and a group-level
//! avoidance layer between formation frames ([`avoid`]):
//!
//! * **Conflict**: another travelling formation j is in conflict with i
//!   when, at i's desired velocity and j's measured one, their centres
//!   close in (d·w < 0) and pass within R = r_i + r_j + `margin` of each
//!   other within `horizon` seconds (r: the farthest agent from the
//!   centre plus the body reach).
//! * **Keep right**: a head-on conflict (headings more than 150° apart, or
//!   j standing) turns i's steering towards its own right, by
//!   `keep_right` × (1 − miss / R); both formations do it, so they always
//!   pass left side to left side and never pick the same side.
//! * **Priority** at crossings and merges: the formation nearer the
//!   crossing point of the two headings (along its own heading) goes
//!   first; within `tie` m of each other the lower group id does (a
//!   deterministic tie-break from data both see alike). The yielding one
//!   slows as the centres close, to a stop at R: its speed is capped at
//!   v_f · clamp((|d| − R) / R, 0, 1) while the conflict lasts.
//!
//! `see_formations = false` is the sensing-only mode of the paper's
//! purely local setting: the layer is off and other formations are only
//! bodies to the formation sensors. With one group, or no other formation
//! within reach, nothing changes (bit for bit).

use crate::math::{Pose, Real, Vec2, cross, perp, unit};

crate::declare_params! {
    /// The group-level avoidance layer between formations
    /// (`[method.mdrrf.meet]`; ALGORITHM §10).
    #[derive(Copy)]
    #[serde(default, deny_unknown_fields)]
    pub struct MeetParams {
        /// Whether the formation sees other formations as formations
        /// (centre, heading, velocity, extent, from the shared world
        /// state) and runs the avoidance layer; false: the sensing-only
        /// mode (other groups are bodies to the formation sensors only).
        see_formations: bool = true;
        /// Look-ahead of the conflict test.
        horizon: Real = 20.0, unit "s", gt 0, le 300;
        /// Clearance added to the sum of the two formations' extents.
        margin: Real = 0.3, unit "m", ge 0, le 5;
        /// Keep-right gain: the rightward steering added at a head-on
        /// conflict of zero miss distance, relative to the unit goal
        /// direction. 0 switches keep-right off.
        keep_right: Real = 1.0, unit "1", ge 0, le 10;
        /// Priority tie: formations whose distances to the crossing point
        /// differ by less than this are a tie, which the lower group id wins.
        tie: Real = 0.5, unit "m", ge 0, le 10;
        /// Only formations with an agent within this distance of the
        /// frame's centre are considered.
        range: Real = 6.0, unit "m", gt 0, le 100;
    }
}

/// Headings more than 150° apart meet head-on: cos 30°.
const HEAD_ON_COS: Real = 0.866_025_403_784_438_6;

/// What a formation shows the others, from its agents' poses and speeds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FormationView {
    /// Mean of the agents' positions, m.
    pub centre: Vec2,
    /// Mean of the agents' velocity vectors, m/s.
    pub velocity: Vec2,
    /// Unit heading: along the velocity when it moves (above 1 mm/s), else
    /// the mean of the agents' headings.
    pub heading: Vec2,
    /// Extent: the farthest agent from the centre plus the body reach, m.
    pub radius: Real,
    /// Whether the formation has settled on its goal.
    pub settled: bool,
}

impl FormationView {
    /// The view of agents `poses` with forward speeds `speeds`.
    pub fn of(poses: &[Pose], speeds: &[Real], body_reach: Real, settled: bool) -> Self {
        let n = poses.len().max(1) as Real;
        let centre = poses.iter().map(|p| p.p).sum::<Vec2>() / n;
        let velocity = poses
            .iter()
            .zip(speeds)
            .map(|(p, v)| unit(p.theta) * *v)
            .sum::<Vec2>()
            / n;
        let mean_heading = poses.iter().map(|p| unit(p.theta)).sum::<Vec2>();
        let heading = if velocity.length() > 1e-3 {
            velocity.normalize()
        } else {
            mean_heading.try_normalize().unwrap_or(Vec2::X)
        };
        let radius = poses
            .iter()
            .map(|p| (p.p - centre).length())
            .fold(0.0, Real::max)
            + body_reach;
        Self {
            centre,
            velocity,
            heading,
            radius,
            settled,
        }
    }
}

/// What the layer asks of the frame's steering this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Avoidance {
    /// Added to the steering vector (whose goal part is a unit vector).
    pub steer: Vec2,
    /// Cap on the frame's speed, a fraction of v_f (1: none).
    pub speed_cap: Real,
}

/// The layer for formation `own` (group id `own_id`, its view `views[own_id]`)
/// with unit goal direction `desired` at speed `v_f`, against the other
/// formations `others` (group ids, each once, in any order; their views in
/// `views`). `None` when no other formation is in conflict.
pub fn avoid(
    own_id: usize,
    desired: Vec2,
    v_f: Real,
    views: &[FormationView],
    others: &[u32],
    p: &MeetParams,
) -> Option<Avoidance> {
    let me = *views.get(own_id)?;
    let mut out: Option<Avoidance> = None;
    for &j in others {
        let j = j as usize;
        let Some(&o) = views.get(j) else { continue };
        if j == own_id || o.settled {
            continue;
        }
        let d = o.centre - me.centre;
        let r = me.radius + o.radius + p.margin;
        let w = o.velocity - desired * v_f;
        let closing = d.dot(w);
        if closing >= 0.0 {
            continue;
        }
        let t = (-closing / w.length_squared().max(1e-12)).min(p.horizon);
        let miss = (d + w * t).length();
        if miss >= r {
            continue;
        }
        let a = out.get_or_insert(Avoidance {
            steer: Vec2::ZERO,
            speed_cap: 1.0,
        });
        let standing = o.velocity.length() < 0.2 * v_f;
        if standing || o.heading.dot(me.heading) < -HEAD_ON_COS {
            // Head-on (or past a standing one): keep to the right.
            a.steer -= perp(desired) * (p.keep_right * (1.0 - miss / r));
            continue;
        }
        let (first, to_go) = priority(own_id, &me, j, &o, p.tie);
        if !first {
            // Yield: stop r short of the crossing point (following: r
            // behind the other's centre).
            let f = ((to_go.unwrap_or(d.length()) - r) / r).clamp(0.0, 1.0);
            a.speed_cap = a.speed_cap.min(f);
        }
    }
    out
}

/// Whether formation `i` goes before `j` at the crossing of their
/// headings — the one nearer the crossing point along its own heading (for
/// headings within about 6° of parallel, the one ahead along their mean),
/// the lower id within `tie` m — and `i`'s distance to the crossing point
/// along its heading (`None` when parallel). Either side gets the same
/// answer from the same two views.
pub fn priority(
    i: usize,
    a: &FormationView,
    j: usize,
    b: &FormationView,
    tie: Real,
) -> (bool, Option<Real>) {
    let den = cross(a.heading, b.heading);
    let (si, sj, to_go) = if den.abs() < 0.1 {
        let h = (a.heading + b.heading).try_normalize().unwrap_or(a.heading);
        let ahead = (a.centre - b.centre).dot(h);
        (-ahead, ahead, None)
    } else {
        // a.centre + s_i a.heading = b.centre + s_j b.heading.
        let d = b.centre - a.centre;
        let si = cross(d, b.heading) / den;
        (si, cross(d, a.heading) / den, Some(si))
    };
    let first = if (si - sj).abs() < tie {
        i < j
    } else {
        si < sj
    };
    (first, to_go)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;

    fn view(c: Vec2, heading: Vec2, speed: Real) -> FormationView {
        FormationView {
            centre: c,
            velocity: heading * speed,
            heading,
            radius: 1.2,
            settled: false,
        }
    }

    /// Head-on, both formations steer to their own right — opposite ways
    /// in the world, so they never pick the same side — and neither slows.
    #[test]
    fn head_on_formations_both_keep_right() {
        let p = MeetParams::default();
        let views = [
            view(v2(-3.0, 0.0), Vec2::X, 0.11),
            view(v2(3.0, 0.05), -Vec2::X, 0.11),
        ];
        let a = avoid(0, Vec2::X, 0.11, &views, &[1], &p).expect("a conflict");
        let b = avoid(1, -Vec2::X, 0.11, &views, &[0], &p).expect("a conflict");
        assert!(a.steer.y < 0.0, "west turns right (−y): {:?}", a.steer);
        assert!(b.steer.y > 0.0, "east turns right (+y): {:?}", b.steer);
        assert_eq!((a.speed_cap, b.speed_cap), (1.0, 1.0));
        // Apart sideways by more than both extents: no conflict.
        let apart = [views[0], view(v2(3.0, 3.0), -Vec2::X, 0.11)];
        assert_eq!(avoid(0, Vec2::X, 0.11, &apart, &[1], &p), None);
        // A settled formation is left to the sensors.
        let mut settled = views;
        settled[1].settled = true;
        assert_eq!(avoid(0, Vec2::X, 0.11, &settled, &[1], &p), None);
    }

    /// At a crossing the formation nearer the crossing point goes first
    /// and the other slows; either side computes the same order; a tie
    /// goes to the lower group id.
    #[test]
    fn crossing_priority_is_shared_and_ties_go_to_the_lower_id() {
        let p = MeetParams::default();
        let near = view(v2(-2.0, 0.0), Vec2::X, 0.11);
        let far = view(v2(0.0, -3.0), Vec2::Y, 0.11);
        assert!(priority(0, &near, 1, &far, p.tie).0);
        assert!(!priority(1, &far, 0, &near, p.tie).0);
        let (_, to_go) = priority(1, &far, 0, &near, p.tie);
        assert!((to_go.unwrap() - 3.0).abs() < 1e-12);
        let views = [near, far];
        let yield_ = avoid(1, Vec2::Y, 0.11, &views, &[0], &p).expect("a conflict");
        assert!(yield_.speed_cap < 1.0 && yield_.steer == Vec2::ZERO);
        if let Some(first) = avoid(0, Vec2::X, 0.11, &views, &[1], &p) {
            assert_eq!(first.speed_cap, 1.0, "the first one does not slow");
        }
        // Equal distances: the lower id goes first, from both sides.
        let a = view(v2(-2.5, 0.0), Vec2::X, 0.11);
        let b = view(v2(0.0, -2.5), Vec2::Y, 0.11);
        assert!(priority(3, &a, 5, &b, p.tie).0);
        assert!(!priority(5, &b, 3, &a, p.tie).0);
        assert!(priority(3, &b, 5, &a, p.tie).0);
    }

    /// A formation's view: centre, mean velocity, heading and extent.
    #[test]
    fn view_of_agents() {
        let poses = [Pose::new(v2(0.0, 0.0), 0.0), Pose::new(v2(2.0, 0.0), 0.0)];
        let v = FormationView::of(&poses, &[0.1, 0.3], 0.03, false);
        assert_eq!(v.centre, v2(1.0, 0.0));
        assert!((v.velocity - v2(0.2, 0.0)).length() < 1e-12);
        assert_eq!(v.heading, Vec2::X);
        assert!((v.radius - 1.03).abs() < 1e-12);
        let still = FormationView::of(&poses, &[0.0, 0.0], 0.03, true);
        assert_eq!(still.heading, Vec2::X);
        assert!(still.settled);
    }
}
