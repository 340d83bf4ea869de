//! Hand-made cases with known answers.

use super::*;
use crate::math::v2;

const CFG: OrcaConfig = OrcaConfig {
    time_horizon: 2.0,
    time_horizon_obst: 1.0,
    max_speed: 0.1,
    dt: 0.05,
};

fn agent(p: Vec2, v: Vec2) -> AgentState {
    AgentState { p, v, r: 0.05 }
}

fn line(point: Vec2, direction: Vec2) -> OrcaLine {
    OrcaLine {
        point,
        direction: direction.normalize(),
    }
}

/// Moves every agent with ORCA for `steps` steps (holonomic, as RVO2) and
/// returns the smallest centre distance of each pair seen.
fn run(agents: &mut [AgentState], goals: &[Vec2], obs: &Obstacles, steps: usize) -> Real {
    let mut s = OrcaScratch::default();
    let mut closest = Real::INFINITY;
    for _ in 0..steps {
        let snap = agents.to_vec();
        let mut next = Vec::new();
        for (i, a) in snap.iter().enumerate() {
            let to = goals[i] - a.p;
            let pref = if to.length() > CFG.max_speed {
                to.normalize() * CFG.max_speed
            } else {
                to
            };
            obs.near(
                a.p,
                CFG.time_horizon_obst * CFG.max_speed + a.r,
                &mut s.obstacles,
            );
            let others: Vec<AgentState> = snap
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, o)| *o)
                .collect();
            next.push(new_velocity(a, pref, obs, others, &CFG, &mut s));
        }
        for (a, v) in agents.iter_mut().zip(next) {
            a.v = v;
            a.p += v * CFG.dt;
        }
        for i in 0..agents.len() {
            for j in i + 1..agents.len() {
                closest = closest.min((agents[i].p - agents[j].p).length());
            }
        }
    }
    closest
}

#[test]
fn an_agent_alone_takes_its_preferred_velocity() {
    let me = agent(Vec2::ZERO, Vec2::ZERO);
    let mut s = OrcaScratch::default();
    let obs = Obstacles::default();
    let v = new_velocity(&me, v2(0.03, -0.04), &obs, [], &CFG, &mut s);
    assert_eq!(v, v2(0.03, -0.04));
    // Too fast: the same direction at the maximum speed.
    let v = new_velocity(&me, v2(0.3, 0.4), &obs, [], &CFG, &mut s);
    assert!((v - v2(0.06, 0.08)).length() < 1e-15, "{v}");
    // A neighbour far out of the way changes nothing.
    let far = agent(v2(0.0, 5.0), Vec2::ZERO);
    let v = new_velocity(&me, v2(0.1, 0.0), &obs, [far], &CFG, &mut s);
    assert_eq!(v, v2(0.1, 0.0));
}

#[test]
fn head_on_agents_swerve_symmetrically_and_never_touch() {
    // Two agents 0.4 m apart closing at 0.2 m/s (contact in 1.5 s, within
    // the 2 s horizon), slightly off the line so the side is decided.
    let a = agent(v2(-0.2, 0.001), v2(0.1, 0.0));
    let b = agent(v2(0.2, -0.001), v2(-0.1, 0.0));
    let mut s = OrcaScratch::default();
    let obs = Obstacles::default();
    let va = new_velocity(&a, v2(0.1, 0.0), &obs, [b], &CFG, &mut s);
    let vb = new_velocity(&b, v2(-0.1, 0.0), &obs, [a], &CFG, &mut s);
    // Point symmetry of the set-up: vb = −va.
    assert!((va + vb).length() < 1e-12, "{va} {vb}");
    // Each swerves to its own side (a up, b down), and the pair's relative
    // velocity leaves the velocity obstacle.
    assert!(va.y > 0.0 && vb.y < 0.0, "{va} {vb}");
    let line = agent_line(&a, &b, &CFG);
    assert!(!line.violated_by(va));
    // Run to the end: the discs never overlap, both reach the goals.
    let mut ag = [a, b];
    let goals = [v2(0.5, 0.0), v2(-0.5, 0.0)];
    let closest = run(&mut ag, &goals, &obs, 400);
    assert!(closest >= 0.1 - 1e-9, "closest {closest}");
    assert!((ag[0].p - goals[0]).length() < 1e-6);
    assert!((ag[1].p - goals[1]).length() < 1e-6);
}

#[test]
fn six_agents_cross_through_the_middle_without_contact() {
    // Six agents cross to the point opposite their start through the
    // middle. (A perfectly symmetric ring of 6 or 8 jams in the middle
    // here, in RVO2 too: checked with pyrvo 0.4.3 on the same numbers.)
    let starts = [
        v2(-1.0, 0.03),
        v2(1.0, -0.02),
        v2(0.05, -1.1),
        v2(-0.04, 0.9),
        v2(-0.8, -0.7),
        v2(0.75, 0.8),
    ];
    let mut ag: Vec<AgentState> = starts.iter().map(|&p| agent(p, Vec2::ZERO)).collect();
    let goals: Vec<Vec2> = starts.iter().map(|&p| -p).collect();
    let closest = run(&mut ag, &goals, &Obstacles::default(), 800);
    assert!(closest >= 0.1 - 1e-6, "closest {closest}");
    for (a, g) in ag.iter().zip(&goals) {
        assert!(
            (a.p - *g).length() < 1e-3,
            "{} from its goal",
            (a.p - *g).length()
        );
    }
}

#[test]
fn overlapping_agents_separate_within_a_step() {
    // Discs overlapping by 2 cm, standing still: each must move away at
    // least half the overlap within one step.
    let a = agent(v2(0.0, 0.0), Vec2::ZERO);
    let b = agent(v2(0.08, 0.0), Vec2::ZERO);
    let line = agent_line(&a, &b, &CFG);
    // The permitted side: moving left by at least 0.01 m in one step.
    assert!(line.violated_by(Vec2::ZERO));
    assert!(!line.violated_by(v2(-0.01 / CFG.dt - 1e-9, 0.0)));
    assert!(line.violated_by(v2(-0.01 / CFG.dt + 1e-6, 0.0)));
}

fn wall() -> Obstacles {
    // A long wall along x = 0.5 (its left face toward the agents).
    let mut o = Obstacles::default();
    o.add_polygon(&[v2(0.5, -5.0), v2(0.7, -5.0), v2(0.7, 5.0), v2(0.5, 5.0)]);
    o
}

#[test]
fn an_agent_driving_at_a_wall_stops_short_of_it() {
    let obs = wall();
    let mut me = agent(v2(0.0, 0.0), Vec2::ZERO);
    let mut s = OrcaScratch::default();
    let mut closest = Real::INFINITY;
    for _ in 0..400 {
        obs.near(me.p, 0.15, &mut s.obstacles);
        let v = new_velocity(&me, v2(0.1, 0.0), &obs, [], &CFG, &mut s);
        me.v = v;
        me.p += v * CFG.dt;
        closest = closest.min(0.5 - me.p.x);
    }
    // The disc edge never crosses the wall and ends at rest against it.
    assert!(closest >= me.r - 1e-9, "gap {closest}");
    assert!((0.5 - me.p.x - me.r).abs() < 1e-3, "rests at {}", me.p.x);
    assert!(me.v.length() < 1e-3);
}

#[test]
fn an_agent_at_an_angle_to_a_wall_slides_along_it() {
    let obs = wall();
    let mut me = agent(v2(0.3, 0.0), Vec2::ZERO);
    let mut s = OrcaScratch::default();
    let pref = v2(1.0, 1.0).normalize() * 0.1;
    for _ in 0..200 {
        obs.near(me.p, 0.15, &mut s.obstacles);
        me.v = new_velocity(&me, pref, &obs, [], &CFG, &mut s);
        me.p += me.v * CFG.dt;
        assert!(0.5 - me.p.x >= me.r - 1e-9);
    }
    // Against the wall it keeps the along-wall part of its preferred
    // velocity, v ≈ (0, 0.0707): only a creep toward the wall remains (ORCA
    // lets the gap close at gap/τ_obst).
    assert!(me.v.x >= 0.0 && me.v.x < 1e-4, "{}", me.v);
    assert!((me.v.y - pref.y).abs() < 1e-6, "{}", me.v);
}

#[test]
fn program_2_finds_the_nearest_permitted_velocity() {
    // Half-planes x ≤ 0.02 (direction +y keeps the left side, x smaller)
    // and y ≥ 0.01 (direction +x: left is y above).
    let lines = [
        line(v2(0.02, 0.0), v2(0.0, 1.0)),
        line(v2(0.0, 0.01), v2(1.0, 0.0)),
    ];
    let mut r = Vec2::ZERO;
    assert_eq!(
        linear_program2(&lines, 0.1, v2(0.05, -0.05), false, &mut r),
        2
    );
    assert!((r - v2(0.02, 0.01)).length() < 1e-15, "{r}");
    // Preferred inside: kept.
    assert_eq!(
        linear_program2(&lines, 0.1, v2(0.0, 0.05), false, &mut r),
        2
    );
    assert_eq!(r, v2(0.0, 0.05));
    // A line the speed disc cannot reach: infeasible at that line.
    let far = [line(v2(0.0, 0.2), v2(1.0, 0.0))];
    assert_eq!(linear_program2(&far, 0.1, Vec2::ZERO, false, &mut r), 0);
    assert!(linear_program1(&far, 0, 0.1, Vec2::ZERO, false).is_none());
}

#[test]
fn program_3_balances_contradicting_half_planes() {
    // x ≥ 0.03 and x ≤ −0.03 cannot both hold: the least worst velocity
    // violates each by 0.03, at x = 0.
    let lines = [
        line(v2(0.03, 0.0), v2(0.0, -1.0)),
        line(v2(-0.03, 0.0), v2(0.0, 1.0)),
    ];
    let mut r = Vec2::ZERO;
    let fail = linear_program2(&lines, 0.1, v2(0.05, 0.0), false, &mut r);
    assert_eq!(fail, 1);
    let mut scratch = Vec::new();
    linear_program3(&lines, 0, fail, 0.1, &mut r, &mut scratch);
    assert!(r.x.abs() < 1e-12, "{r}");
    // An obstacle half-plane stays hard: x ≥ 0.03 kept exactly.
    let mut r = Vec2::ZERO;
    let fail = linear_program2(&lines, 0.1, v2(0.05, 0.0), false, &mut r);
    linear_program3(&lines, 1, fail, 0.1, &mut r, &mut scratch);
    assert!((r.x - 0.03).abs() < 1e-12, "{r}");
}

#[test]
fn polygons_are_made_counter_clockwise_with_convexity_flags() {
    let mut o = Obstacles::default();
    // An L shape given clockwise; its one reflex corner is (1, 1).
    let cw = [
        v2(0.0, 0.0),
        v2(0.0, 2.0),
        v2(1.0, 2.0),
        v2(1.0, 1.0),
        v2(2.0, 1.0),
        v2(2.0, 0.0),
    ];
    o.add_polygon(&cw);
    assert_eq!(o.len(), 6);
    let area: Real = (0..6)
        .map(|i| cross(o.point[i], o.point[o.next[i] as usize]))
        .sum();
    assert!(area > 0.0, "counter-clockwise");
    for i in 0..6 {
        assert_eq!(
            o.convex[i],
            o.point[i] != v2(1.0, 1.0),
            "vertex {}",
            o.point[i]
        );
        assert_eq!(o.prev[o.next[i] as usize] as usize, i);
    }
    // Only edges facing the point are listed, nearest first: the right
    // side (1 m) and the inner side of the notch (2.06 m), not the bottom
    // and top edges the point sees edge-on from inside their lines.
    let mut near = Vec::new();
    o.near(v2(3.0, 0.5), 2.5, &mut near);
    let firsts: Vec<Vec2> = near.iter().map(|&(_, i)| o.point[i as usize]).collect();
    assert_eq!(firsts, vec![v2(2.0, 0.0), v2(1.0, 1.0)], "{near:?}");
    // A disc's polygon covers the disc: every edge at least r from the centre.
    let mut d = Obstacles::default();
    d.add_disc(v2(1.0, 1.0), 0.2, 12);
    for i in 0..12 {
        let e = dist_sq_point_segment(d.point[i], d.point[d.next[i] as usize], v2(1.0, 1.0));
        assert!(e.sqrt() >= 0.2 - 1e-12);
        assert!(d.convex[i]);
    }
    // Degenerate input adds nothing.
    let mut e = Obstacles::default();
    e.add_polygon(&[v2(0.0, 0.0), v2(0.0, 0.0)]);
    assert!(e.is_empty());
}

#[test]
fn speed_along_a_heading_respects_the_half_planes() {
    // A wall's half-plane: x ≤ 0.02 (direction +y, permitted side left).
    let wall = [line(v2(0.02, 0.0), v2(0.0, 1.0))];
    // Heading straight at it: at most 0.02 m/s.
    assert!((speed_along(&wall, v2(1.0, 0.0), 0.1) - 0.02).abs() < 1e-15);
    // At 60° to the wall normal: the along-normal part is limited.
    let h = v2(0.5, 3.0_f64.sqrt() / 2.0);
    assert!((speed_along(&wall, h, 0.1) - 0.04).abs() < 1e-12);
    // Along the wall or away from it: no limit.
    assert_eq!(speed_along(&wall, v2(0.0, 1.0), 0.1), 0.1);
    assert_eq!(speed_along(&wall, v2(-1.0, 0.0), 0.1), 0.1);
    // Already beyond what the wall permits at rest: stand still.
    let tight = [line(v2(-0.01, 0.0), v2(0.0, 1.0))];
    assert_eq!(speed_along(&tight, v2(1.0, 0.0), 0.1), 0.0);
}
