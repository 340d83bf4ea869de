//! Synthetic worlds and recordings for render tests, examples and benches
//! (no planner involved: a formation is swept along a tunnel by formula).

use crate::geometry::{Polygon, point_in_polygon};
use crate::math::{Aabb, PI, Real, Vec2, rotate, v2};
use crate::sim::record::{AgentSample, BoundaryKind, Frame, GroupSample, Recording};
use crate::world::{Obstacle, World};

/// A 24 m × 6 m tunnel with a few blocks and a disc.
pub fn tunnel_world() -> World {
    let bounds = Aabb::from_corners(v2(0.0, 0.0), v2(24.0, 6.0));
    let obstacles = vec![
        Obstacle::Rectangle {
            center: v2(6.0, 0.9),
            size: v2(2.0, 1.8),
            angle: 0.0,
        },
        Obstacle::Rectangle {
            center: v2(11.0, 5.0),
            size: v2(2.5, 2.0),
            angle: 0.3,
        },
        Obstacle::Polygon(vec![v2(15.0, 0.0), v2(17.5, 0.0), v2(16.5, 2.0)]),
        Obstacle::Circle {
            center: v2(20.0, 4.6),
            radius: 0.6,
        },
        Obstacle::Wall {
            points: vec![v2(2.0, 5.6), v2(4.0, 5.2), v2(6.0, 5.6)],
            thickness: 0.2,
        },
    ];
    World::new(bounds, &obstacles)
}

/// A 15-agent (3 × 5 grid) formation swept along [`tunnel_world`] for
/// `steps` steps of `dt`, sampled every `every` steps, with an `kind`
/// boundary that squeezes near obstacles.
pub fn tunnel_run(
    world: &World,
    n_agents: usize,
    steps: u64,
    every: u64,
    kind: BoundaryKind,
) -> Recording {
    let dt = 0.05;
    let body = (0.09, 0.06);
    let dur = steps as Real * dt;
    let path = |t: Real| {
        let s = t / dur;
        v2(2.0 + 19.0 * s, 3.0 + 0.9 * (s * 2.0 * PI * 1.5).sin())
    };
    let cols = 5usize;
    let rows = n_agents.div_ceil(cols).max(1);
    let goal = v2(22.5, 3.0);
    let goals = vec![(goal, 0.9); n_agents];
    let mut frames = Vec::new();
    let mut step = 0;
    let sample = |step: u64, frames: &mut Vec<Frame>| {
        let t = step as Real * dt;
        let c = path(t);
        let ahead = path(t + 0.2) - c;
        let psi = ahead.y.atan2(ahead.x);
        let v = ahead.length() / 0.2;
        let squeeze = |dir: Vec2| -> Real {
            let mut r: Real = 1.0;
            for k in 1..=6 {
                if world.inside_obstacle(c + dir * (0.3 * k as Real)) {
                    r = r.min(0.3 * k as Real / 1.8);
                    break;
                }
            }
            r.max(0.45)
        };
        let (a, b) = (1.5, 1.0);
        let mut nodes = Vec::new();
        let mut ends = Vec::new();
        let mut blocked = Vec::new();
        for i in 0..8 {
            let beta = i as Real * PI / 4.0;
            let local = v2(a * beta.cos(), b * beta.sin());
            let dir = rotate(local, psi).normalize();
            let reach = local.length() * 1.25;
            let hit = world.ray_cast(c, dir, reach);
            blocked.push(hit.is_some());
            ends.push(c + dir * hit.unwrap_or(reach));
            nodes.push(c + rotate(local, psi) * squeeze(dir));
        }
        let boundary: Vec<Vec2> = (0..48)
            .map(|k| {
                let beta = k as Real * 2.0 * PI / 48.0;
                let local = v2(a * beta.cos(), b * beta.sin());
                let dir = rotate(local, psi).normalize();
                c + rotate(local, psi) * squeeze(dir)
            })
            .collect();
        let poly = Polygon {
            pts: boundary.clone(),
        };
        let mut refs = Vec::new();
        let mut agents = Vec::new();
        for id in 0..n_agents {
            let (col, row) = ((id % cols) as Real, (id / cols) as Real);
            let local = v2(
                (col - (cols as Real - 1.0) / 2.0) * 0.45,
                (row - (rows as Real - 1.0) / 2.0) * 0.5,
            );
            let r = c + rotate(local, psi);
            refs.push(r);
            let wob = v2(
                (t * 1.3 + id as Real).sin(),
                (t * 0.9 + 2.0 * id as Real).cos(),
            ) * 0.08;
            let p = r + wob;
            let theta = psi + 0.25 * (t * 1.1 + id as Real).sin();
            let outside = !point_in_polygon(p, &poly);
            let arrived = (p - goal).length() < 0.9;
            agents.push(AgentSample {
                x: p.x,
                y: p.y,
                theta,
                v,
                omega: 0.1 * (t + id as Real).cos(),
                arrived,
                outside,
            });
        }
        let area_ratio = (boundary.iter().map(|&p| (p - c).length()).sum::<Real>()
            / boundary.len() as Real)
            / 1.25;
        let group = GroupSample {
            center: c,
            heading: psi,
            nodes,
            sensor_ends: ends,
            sensor_blocked: blocked,
            boundary_kind: kind,
            boundary,
            refs,
            area_ratio,
        };
        frames.push(Frame {
            t,
            step,
            agents,
            groups: vec![group],
        });
    };
    while step <= steps {
        sample(step, &mut frames);
        step += every.max(1);
    }
    if frames.last().is_some_and(|f| f.step != steps) {
        sample(steps, &mut frames);
    }
    Recording {
        dt,
        every,
        body,
        sensing: (0.3, 0.2),
        groups: vec![crate::sim::record::GroupInfo {
            name: String::new(),
            agents: 0..n_agents,
            body,
            sensing: (0.3, 0.2),
        }],
        goals,
        frames,
        routes: Vec::new(),
        map: None,
    }
}
