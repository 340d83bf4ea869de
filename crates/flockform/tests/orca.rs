//! The `orca` method (issue 13): checked against the real RVO2 on a
//! recorded scene, and run through the built-in scenes with route guidance.

use flockform::experiment::compare;
use flockform::guidance::GuidanceMode;
use flockform::math::{Aabb, Pose, Real, Vec2, v2};
use flockform::methods::{Orca, OrcaParams};
use flockform::planner::PlannerParams;
use flockform::robot::RobotParams;
use flockform::scenario;
use flockform::sim::{Group, SimConfig, SimSetup, Simulation};
use flockform::world::{Obstacle, World};
use serde_json::Value;
use std::sync::Arc;

fn pts(v: &Value) -> Vec<Vec2> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| v2(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

/// flockform's ORCA in holonomic mode on the fixture's scene, with the
/// fixture's parameters, agents and obstacles in the same order.
fn fixture_sim(fx: &Value) -> Simulation {
    let f = |k: &str| fx[k].as_f64().unwrap();
    let starts = pts(&fx["starts"]);
    let goals = pts(&fx["goals"]);
    let obstacles: Vec<Obstacle> = fx["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| Obstacle::Polygon(pts(o)))
        .collect();
    let world = World::new(Aabb::from_corners(v2(-3.0, -3.0), v2(3.0, 3.0)), &obstacles);
    let params = OrcaParams {
        neighbor_dist: f("neighbor_dist"),
        max_neighbors: fx["max_neighbors"].as_u64().unwrap() as usize,
        time_horizon: f("time_horizon"),
        time_horizon_obst: f("time_horizon_obst"),
        radius: f("radius"),
        holonomic: true,
        approach_gain: f("approach_gain"),
        stop_radius: f("stop_radius"),
        ..OrcaParams::default()
    };
    let n = starts.len();
    let method = Orca::new(params, goals.clone(), f("goal_radius"), f("max_speed"));
    Simulation::new(SimSetup {
        world: Arc::new(world),
        cfg: SimConfig {
            dt: f("dt"),
            time_limit: 1e9,
            stall_time: 1e9,
            noise_seed: 0,
            parallel_threshold: 64,
        },
        groups: vec![Group {
            name: "orca".into(),
            method: Box::new(method),
            agents: 0..n,
            guide: None,
            robot: RobotParams::default(),
            planner: PlannerParams::default(),
            goal_radius: f("goal_radius"),
        }],
        poses: starts.iter().map(|&p| Pose::new(p, 0.0)).collect(),
        goals,
    })
}

/// RVO2 (pyrvo 0.4.3, scripts/record_rvo2.py) against flockform's ORCA on
/// 12 agents crossing a ring past a square and an L (a non-convex corner):
/// same parameters, same preferred velocities, holonomic agents.
///
/// Tolerances, and why: RVO2 computes in `float` (7 digits), flockform in
/// `f64`, so the two differ by ~1e-7 m from the first step, and the
/// difference grows wherever a constraint switches (which neighbour or
/// edge binds first) near a tie. Measured on this fixture (printed): the
/// largest position difference over all agents and frames is 55 µm, the
/// mean 3.7 µm, and every arrival time is RVO2's to the step. The test
/// holds the largest under 1 mm (a thirtieth of a robot's body reach), the
/// mean under 0.1 mm, and every arrival time within 1 % of RVO2's.
#[test]
fn holonomic_orca_reproduces_rvo2_trajectories() {
    let text = include_str!("fixtures/rvo2_crossing.json");
    let fx: Value = serde_json::from_str(text).unwrap();
    let mut sim = fixture_sim(&fx);
    let every = fx["every"].as_u64().unwrap();
    let steps = fx["steps"].as_u64().unwrap();
    let frames = fx["frames"].as_array().unwrap();
    let n = sim.poses().len();
    let goal_radius = fx["goal_radius"].as_f64().unwrap();
    let goals = pts(&fx["goals"]);
    let mut arrival: Vec<Option<Real>> = vec![None; n];
    let (mut worst, mut sum, mut count) = (0.0 as Real, 0.0, 0usize);
    let mut worst_at = (0, 0);
    for step in 0..=steps {
        if step > 0 {
            sim.step();
            for (i, a) in arrival.iter_mut().enumerate() {
                if a.is_none() && (sim.poses()[i].p - goals[i]).length() <= goal_radius {
                    *a = Some(step as Real * sim.dt());
                }
            }
        }
        if step % every == 0 {
            let fr = frames[(step / every) as usize].as_array().unwrap();
            for i in 0..n {
                let rvo = v2(fr[2 * i].as_f64().unwrap(), fr[2 * i + 1].as_f64().unwrap());
                let d = (sim.poses()[i].p - rvo).length();
                if d > worst {
                    worst = d;
                    worst_at = (step, i);
                }
                sum += d;
                count += 1;
            }
        }
    }
    let mean = sum / count as Real;
    eprintln!(
        "largest position difference {worst:.3e} m (step {}, agent {}), mean {mean:.3e} m",
        worst_at.0, worst_at.1
    );
    assert!(worst < 0.001, "largest difference {worst} m");
    assert!(mean < 1e-4, "mean difference {mean} m");
    for (i, rvo) in fx["arrival_s"].as_array().unwrap().iter().enumerate() {
        let rvo = rvo.as_f64().expect("every agent arrives in the fixture");
        let ours = arrival[i].expect("every agent arrives");
        eprintln!("agent {i}: arrives at {ours:.2} s, RVO2 {rvo:.2} s");
        assert!(
            (ours - rvo).abs() <= 0.01 * rvo,
            "agent {i}: {ours} s against RVO2's {rvo} s"
        );
    }
}

/// With route guidance, `orca` brings every agent home without a
/// collision on the tunnel and the U-gap (seeds 1–2; the 20-seed figures
/// are in docs/RESULTS.md).
#[test]
fn orca_with_a_route_arrives_without_collisions() {
    let methods = vec!["orca".to_string()];
    for name in ["tunnel", "u-gap", "corridor"] {
        let runs = compare(
            &methods,
            &[1, 2],
            |m, seed| {
                let (sc, _) = scenario::load_with(name, &[], Some(seed)).expect("built-in");
                let sc = sc.with(&scenario::Overrides {
                    method: Some(m.into()),
                    seed: Some(seed),
                    guidance: Some(GuidanceMode::Route),
                    ..Default::default()
                });
                assert!(scenario::check(&sc).is_empty(), "{name} {m}");
                sc
            },
            || {},
        )
        .expect("valid");
        for r in &runs {
            let m = &r.metrics;
            assert_eq!(m.arrived_at_end, m.agents, "{name} seed {}", r.seed);
            assert_eq!(
                (m.agent_agent_collisions, m.agent_obstacle_collisions),
                (0, 0),
                "{name} seed {}",
                r.seed
            );
        }
    }
}

/// Without a route, `orca` is trapped in the U-gap's cup as plain ORCA is
/// (0.40 of the agents arrive over 20 seeds), but its robots never drive
/// into the cup's walls:
/// seeds 3, 4, 5 and 14 did before the forward speed was capped to the
/// obstacle half-planes (an agent turning in place crept into the wall
/// along its heading), holonomic agents never did.
#[test]
fn orca_without_a_route_never_drives_into_a_wall() {
    let methods = vec!["orca".to_string()];
    let runs = compare(
        &methods,
        &[3, 4, 5, 14],
        |m, seed| {
            let (sc, _) = scenario::load_with("u-gap", &[], Some(seed)).expect("built-in");
            sc.with(&scenario::Overrides {
                method: Some(m.into()),
                seed: Some(seed),
                guidance: Some(GuidanceMode::None),
                ..Default::default()
            })
        },
        || {},
    )
    .expect("valid");
    for r in &runs {
        let m = &r.metrics;
        assert_eq!(m.agent_obstacle_collisions, 0, "seed {}", r.seed);
        assert_eq!(m.agent_agent_collisions, 0, "seed {}", r.seed);
        let clearance = m.min_clearance_m.expect("measured");
        assert!(clearance > 0.0, "seed {}: {clearance}", r.seed);
    }
}
