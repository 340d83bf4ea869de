//! Measures of what formations are for, computed from agent poses and the
//! group's nominal pattern only (so they are fair to any method): shape
//! error after a best rigid fit, radius of gyration, fragmentation under a
//! communication radius; and motion quality: stopped agent-steps,
//! accelerations, path length against the route. Each costs O(N) per
//! observation. Formulas, windows and defaults in `docs/METRICS.md`.

use crate::math::{Aabb, Pose, QuantileSketch, Real, Vec2, cross};
use crate::spatial::AgentIndex;

/// Shape error: the RMS distance of the agents `actual` from the nominal
/// pattern `nominal` (same order, same length) after the best rigid fit of
/// the pattern onto them (rotation and translation, no scale; 2-D Kabsch):
/// with q_i, p_i the points about their centroids, the best rotation is
/// θ* = atan2(Σ q_i × p_i, Σ q_i · p_i), and the error is
/// √((1/N) Σ ‖R(θ*) q_i − p_i‖²), m. `None` for no agents or different
/// lengths.
pub fn shape_error(nominal: &[Vec2], actual: &[Vec2]) -> Option<Real> {
    let n = nominal.len();
    if n == 0 || actual.len() != n {
        return None;
    }
    let cq = nominal.iter().copied().sum::<Vec2>() / n as Real;
    let cp = actual.iter().copied().sum::<Vec2>() / n as Real;
    let (mut sd, mut sc) = (0.0, 0.0);
    for (q, p) in nominal.iter().zip(actual) {
        let (q, p) = (*q - cq, *p - cp);
        sd += q.dot(p);
        sc += cross(q, p);
    }
    let (s, c) = sc.atan2(sd).sin_cos();
    let sum: Real = nominal
        .iter()
        .zip(actual)
        .map(|(q, p)| {
            let q = *q - cq;
            let rq = Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y);
            (rq - (*p - cp)).length_squared()
        })
        .sum();
    Some((sum / n as Real).sqrt())
}

/// Radius of gyration √((1/N) Σ ‖p_i − c‖²) about the centroid c, m.
/// `None` for no points.
pub fn radius_of_gyration(points: &[Vec2]) -> Option<Real> {
    let n = points.len();
    if n == 0 {
        return None;
    }
    let c = points.iter().copied().sum::<Vec2>() / n as Real;
    let s: Real = points.iter().map(|p| (*p - c).length_squared()).sum();
    Some((s / n as Real).sqrt())
}

/// Connected components of the graph joining agents whose centres are at
/// most `radius` (m) apart: union–find over the pairs an [`AgentIndex`]
/// offers (each agent looks at the cells its square of half-side `radius`
/// meets), so it costs O(N) for bounded density, not O(N²). In a run the
/// index is the step's shared one ([`Components::count_in`]); standalone,
/// an index of its own with cells of side `radius` ([`Components::count`]).
#[derive(Clone, Debug)]
pub struct Components {
    index: AgentIndex,
    radius: Real,
    parent: Vec<u32>,
    near: Vec<u32>,
}

impl Components {
    /// A counter for communication radius `radius` (m, > 0).
    pub fn new(radius: Real) -> Self {
        Self {
            index: AgentIndex::new(radius),
            radius,
            parent: Vec::new(),
            near: Vec::new(),
        }
    }

    /// Number of connected components of `poses` (0 for none), through an
    /// index of its own.
    pub fn count(&mut self, poses: &[Pose]) -> usize {
        self.index.rebuild(poses);
        union_count(
            &mut self.parent,
            &mut self.near,
            self.radius,
            poses,
            &self.index,
            0,
        )
    }

    /// Number of connected components of `poses`, a group whose first
    /// agent has global id `first` in `index` (the step's shared agent
    /// index over every group, built from the same poses): no index of
    /// its own. The count does not depend on the index or on other groups.
    pub fn count_in(&mut self, poses: &[Pose], index: &AgentIndex, first: usize) -> usize {
        union_count(
            &mut self.parent,
            &mut self.near,
            self.radius,
            poses,
            index,
            first,
        )
    }
}

/// Union–find over the pairs of `poses` at most `radius` apart, found
/// through `index` (the group's first global id `first`).
fn union_count(
    parent: &mut Vec<u32>,
    near: &mut Vec<u32>,
    radius: Real,
    poses: &[Pose],
    index: &AgentIndex,
    first: usize,
) -> usize {
    let n = poses.len();
    parent.clear();
    parent.extend(0..n as u32);
    let mut comps = n;
    for i in 0..n {
        crate::spatial::group_neighbours(
            index,
            Aabb::around(poses[i].p, radius),
            first,
            n,
            i,
            near,
        );
        for &j in near.iter() {
            let j = j as usize;
            if j <= i || (poses[j].p - poses[i].p).length() > radius {
                continue;
            }
            let (a, b) = (find(parent, i), find(parent, j));
            if a != b {
                // Union by smaller id: the result does not depend on order.
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                parent[hi] = lo as u32;
                comps -= 1;
            }
        }
    }
    comps
}

/// Root of `i` with path halving.
fn find(parent: &mut [u32], mut i: usize) -> usize {
    while parent[i] as usize != i {
        let g = parent[parent[i] as usize];
        parent[i] = g;
        i = g as usize;
    }
    i
}

/// Running mean and maximum.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct MeanMax {
    sum: Real,
    max: Real,
    n: u64,
}

impl MeanMax {
    pub(crate) fn add(&mut self, x: Real) {
        self.max = if self.n == 0 { x } else { self.max.max(x) };
        self.sum += x;
        self.n += 1;
    }
    pub(crate) fn mean(&self) -> Option<Real> {
        (self.n > 0).then(|| self.sum / self.n as Real)
    }
    pub(crate) fn max(&self) -> Option<Real> {
        (self.n > 0).then_some(self.max)
    }
}

/// What one group's formation and motion measures gathered, per
/// observation, from its agents' poses, speeds and goals.
#[derive(Clone, Debug)]
pub(crate) struct GroupTrack {
    /// Communication radius in use, m.
    pub comm_radius: Real,
    /// Radius of gyration of the nominal pattern, m.
    pub gyration_nominal: Real,
    /// Route (or start–goal) length per agent, m.
    pub reference_length: Vec<Real>,
    components: Components,
    /// Whether the travel window has closed (every agent on its goal once).
    closed: bool,
    pub shape: MeanMax,
    pub gyration: MeanMax,
    pub comps: MeanMax,
    pub window_s: Real,
    pub split_s: Real,
    pub stopped: u64,
    pub moving_eligible: u64,
    pub accel: QuantileSketch,
    pub alpha: QuantileSketch,
    pub path: Vec<Real>,
    prev_p: Vec<Vec2>,
    prev_v: Vec<Real>,
    prev_w: Vec<Real>,
    prev_on_goal: Vec<bool>,
    prev_t: Real,
    points: Vec<Vec2>,
}

/// One group's state at one observation, as [`GroupTrack::observe`] reads it.
pub(crate) struct GroupView<'a> {
    pub t: Real,
    pub poses: &'a [Pose],
    pub speeds: &'a [Real],
    pub omegas: &'a [Real],
    pub on_goal: &'a [bool],
    pub goals: &'a [Vec2],
    pub moving_speed: Real,
    /// The step's shared agent index over every group and this group's
    /// first global id in it (`None`: the components use an index of
    /// their own).
    pub index: Option<(&'a AgentIndex, usize)>,
}

impl GroupTrack {
    /// A track for a group whose nominal pattern is `goals` (the goal
    /// layout), with communication radius `comm_radius` (m) and per-agent
    /// reference lengths (m).
    pub fn new(goals: &[Vec2], comm_radius: Real, reference_length: Vec<Real>) -> Self {
        Self {
            comm_radius,
            gyration_nominal: radius_of_gyration(goals).unwrap_or(0.0),
            reference_length,
            components: Components::new(comm_radius),
            closed: false,
            shape: MeanMax::default(),
            gyration: MeanMax::default(),
            comps: MeanMax::default(),
            window_s: 0.0,
            split_s: 0.0,
            stopped: 0,
            moving_eligible: 0,
            accel: QuantileSketch::default(),
            alpha: QuantileSketch::default(),
            path: Vec::new(),
            prev_p: Vec::new(),
            prev_v: Vec::new(),
            prev_w: Vec::new(),
            prev_on_goal: Vec::new(),
            prev_t: 0.0,
            points: Vec::new(),
        }
    }

    /// Records one observation; `run_accel`/`run_alpha` also get every
    /// acceleration sample (the run's own quantiles).
    pub fn observe(
        &mut self,
        g: &GroupView<'_>,
        run_accel: &mut QuantileSketch,
        run_alpha: &mut QuantileSketch,
    ) {
        let n = g.poses.len();
        self.points.clear();
        self.points.extend(g.poses.iter().map(|p| p.p));
        let first = self.prev_p.len() != n;
        if !self.closed && g.on_goal.iter().all(|&a| a) && n > 0 {
            self.closed = true;
        }
        if !self.closed {
            if let Some(e) = shape_error(g.goals, &self.points) {
                self.shape.add(e);
            }
            if let Some(r) = radius_of_gyration(&self.points) {
                self.gyration.add(r);
            }
            let c = match g.index {
                Some((index, first)) => self.components.count_in(g.poses, index, first),
                None => self.components.count(g.poses),
            };
            self.comps.add(c as Real);
            if !first {
                let dt = g.t - self.prev_t;
                self.window_s += dt;
                if c > 1 {
                    self.split_s += dt;
                }
            }
        }
        if first {
            self.path = vec![0.0; n];
            self.prev_p.clone_from(&self.points);
            self.prev_v = g.speeds.to_vec();
            self.prev_w = g.omegas.to_vec();
            self.prev_on_goal = g.on_goal.to_vec();
            self.prev_t = g.t;
            return;
        }
        let dt = g.t - self.prev_t;
        for i in 0..n {
            self.path[i] += (self.points[i] - self.prev_p[i]).length();
            if !self.prev_on_goal[i] && dt > 0.0 {
                let a = (g.speeds[i] - self.prev_v[i]).abs() / dt;
                let al = (g.omegas[i] - self.prev_w[i]).abs() / dt;
                self.accel.add(a);
                self.alpha.add(al);
                run_accel.add(a);
                run_alpha.add(al);
                self.moving_eligible += 1;
                self.stopped += u64::from(g.speeds[i] <= g.moving_speed);
            }
        }
        self.prev_p.clone_from(&self.points);
        self.prev_v.copy_from_slice(g.speeds);
        self.prev_w.copy_from_slice(g.omegas);
        self.prev_on_goal.copy_from_slice(g.on_goal);
        self.prev_t = g.t;
    }

    /// Mean over agents of path length / reference length (agents with a
    /// zero reference length left out); `None` if none is defined.
    pub fn path_ratio_mean(&self) -> Option<Real> {
        let r: Vec<Real> = self
            .path
            .iter()
            .zip(&self.reference_length)
            .filter(|(_, l)| **l > 0.0)
            .map(|(p, l)| p / l)
            .collect();
        (!r.is_empty()).then(|| r.iter().sum::<Real>() / r.len() as Real)
    }
}

/// The default communication radius of a group with nominal pattern
/// `goals`: `factor` × the largest nearest-neighbour distance in the
/// pattern (so every agent of the nominal pattern has a neighbour within
/// radius / factor), m; 0 for fewer than two agents.
pub fn default_comm_radius(goals: &[Vec2], factor: Real) -> Real {
    if goals.len() < 2 {
        return 0.0;
    }
    let poses: Vec<Pose> = goals.iter().map(|&p| Pose::new(p, 0.0)).collect();
    let mut nn = Vec::new();
    super::Neighbours::new(0.25).distances(&poses, &mut nn);
    factor * nn.iter().copied().fold(0.0, Real::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rotate, v2};

    fn ring(n: usize, r: Real) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let a = crate::math::TAU * k as Real / n as Real;
                v2(r * a.cos(), r * a.sin())
            })
            .collect()
    }

    fn poses(ps: &[Vec2]) -> Vec<Pose> {
        ps.iter().map(|&p| Pose::new(p, 0.0)).collect()
    }

    #[test]
    fn a_rigidly_moved_pattern_has_no_shape_error() {
        let q: Vec<Vec2> = [v2(0.0, 0.0), v2(1.0, 0.2), v2(0.3, -0.7), v2(-0.5, 0.4)].into();
        for angle in [0.0, 0.7, -2.5, 3.1] {
            let p: Vec<Vec2> = q
                .iter()
                .map(|&x| rotate(x, angle) + v2(5.0, -3.0))
                .collect();
            let e = shape_error(&q, &p).unwrap();
            assert!(e < 1e-12, "{angle}: {e}");
        }
        // A mirror image is not a rigid motion: its error is not zero.
        let m: Vec<Vec2> = q.iter().map(|x| v2(x.x, -x.y)).collect();
        assert!(shape_error(&q, &m).unwrap() > 0.1);
        assert_eq!(shape_error(&q, &q[..2]), None);
        assert_eq!(shape_error(&[], &[]), None);
    }

    #[test]
    fn one_agent_displaced_radially_gives_the_known_error() {
        // A regular N-gon with vertex 0 moved out by d: by symmetry the best
        // rotation is 0 and the fit only shifts by d/N, so the error is
        // √(((N−1)(d/N)² + (d − d/N)²)/N) = d·√(N−1)/N.
        for (n, d) in [(6usize, 0.3), (15, 0.1), (40, 1.0)] {
            let q = ring(n, 1.0);
            let mut p = q.clone();
            p[0] += v2(d, 0.0);
            let e = shape_error(&q, &p).unwrap();
            let want = d * ((n - 1) as Real).sqrt() / n as Real;
            assert!((e - want).abs() < 1e-12, "{n}: {e} vs {want}");
            // Never more than the unfitted RMS d/√N.
            assert!(e <= d / (n as Real).sqrt());
        }
    }

    #[test]
    fn radius_of_gyration_of_known_sets() {
        assert!((radius_of_gyration(&ring(12, 0.8)).unwrap() - 0.8).abs() < 1e-12);
        // Two points 2 m apart: each 1 m from the centroid.
        let two = [v2(3.0, 1.0), v2(5.0, 1.0)];
        assert!((radius_of_gyration(&two).unwrap() - 1.0).abs() < 1e-15);
        // A square of side 2: √2 from the centre.
        let sq = [v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 2.0), v2(0.0, 2.0)];
        assert!((radius_of_gyration(&sq).unwrap() - 2.0f64.sqrt()).abs() < 1e-15);
        assert_eq!(radius_of_gyration(&[]), None);
    }

    #[test]
    fn components_split_and_join_at_the_radius() {
        let mut c = Components::new(0.5);
        // Two clusters of 5 on rings of radius 0.3, 10 m apart: 2.
        let mut pts = ring(5, 0.3);
        pts.extend(ring(5, 0.3).iter().map(|&p| p + v2(10.0, 0.0)));
        assert_eq!(c.count(&poses(&pts)), 2);
        // A chain 0.49 m apart is one component; 0.51 m apart, N.
        let chain = |s: Real| poses(&(0..20).map(|k| v2(s * k as Real, 0.0)).collect::<Vec<_>>());
        assert_eq!(c.count(&chain(0.49)), 1);
        assert_eq!(c.count(&chain(0.51)), 20);
        assert_eq!(c.count(&[]), 0);
        // Same answer as brute force on a random scatter.
        let mut rng = crate::rng::Rng::new(3);
        let pts: Vec<Vec2> = (0..300)
            .map(|_| v2(rng.range(0.0, 12.0), rng.range(0.0, 12.0)))
            .collect();
        let mut parent: Vec<usize> = (0..pts.len()).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                i = p[i];
            }
            i
        }
        for i in 0..pts.len() {
            for j in 0..i {
                if (pts[i] - pts[j]).length() <= 0.5 {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        let brute = (0..pts.len()).filter(|&i| parent[i] == i).count();
        assert_eq!(c.count(&poses(&pts)), brute);
        // Through a shared index over this group and two others (one on
        // top of it, one far away), with a different cell size: the same.
        let mut all = poses(&pts);
        let before: Vec<Pose> = (0..50)
            .map(|_| Pose::new(v2(rng.range(0.0, 12.0), rng.range(0.0, 12.0)), 0.0))
            .collect();
        let after = poses(&[v2(500.0, 0.0), v2(500.2, 0.0)]);
        all.splice(0..0, before);
        all.extend(after);
        let mut shared = AgentIndex::new(0.37);
        shared.rebuild(&all);
        assert_eq!(c.count_in(&all[50..50 + pts.len()], &shared, 50), brute);
    }

    #[test]
    fn accelerations_of_a_known_velocity_series() {
        // One agent, Δt = 0.05 s: v = 0, 0.025, 0.05, 0.05, 0 (a = 0.5, 0.5,
        // 0, 1.0 m/s²); ω = 0, 0.5, 0.5, -0.5, -0.5 (α = 10, 0, 20, 0 rad/s²).
        let goals = [v2(100.0, 0.0)];
        let mut tr = GroupTrack::new(&goals, 1.0, vec![1.0]);
        let (mut ra, mut rw) = (QuantileSketch::default(), QuantileSketch::default());
        let vs = [0.0, 0.025, 0.05, 0.05, 0.0];
        let ws = [0.0, 0.5, 0.5, -0.5, -0.5];
        let mut x = 0.0;
        for k in 0..vs.len() {
            x += vs[k] * 0.05;
            let g = GroupView {
                t: k as Real * 0.05,
                poses: &[Pose::new(v2(x, 0.0), 0.0)],
                speeds: &vs[k..=k],
                omegas: &ws[k..=k],
                on_goal: &[false],
                goals: &goals,
                moving_speed: 1e-3,
                index: None,
            };
            tr.observe(&g, &mut ra, &mut rw);
        }
        assert_eq!(tr.accel.len(), 4);
        let a_max = tr.accel.quantile(1.0).unwrap();
        assert!((a_max - 1.0).abs() < 1e-9, "{a_max}");
        let a_med = tr.accel.quantile(0.5).unwrap();
        assert!((a_med - 0.5).abs() < 1e-9, "{a_med}");
        assert!((tr.alpha.quantile(1.0).unwrap() - 20.0).abs() < 1e-9);
        assert_eq!(tr.alpha.quantile(0.5), Some(0.0));
        // The last observation has v = 0: one stopped agent-step of four.
        assert_eq!((tr.stopped, tr.moving_eligible), (1, 4));
        let path = (0.025 + 0.05 + 0.05) * 0.05;
        assert!((tr.path[0] - path).abs() < 1e-15);
        assert!((tr.path_ratio_mean().unwrap() - path).abs() < 1e-15);
    }

    #[test]
    fn the_nominal_pattern_is_one_component_at_the_default_radius() {
        let layout = crate::methods::frf::nominal_layout(15, 1.1, 1.0);
        let r = default_comm_radius(&layout, 2.0);
        assert!(r > 0.0);
        assert_eq!(Components::new(r).count(&poses(&layout)), 1);
    }
}
