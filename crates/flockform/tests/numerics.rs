//! Numerics (issue 11, point 5): no NaN or ∞ ever reaches a pose. The
//! degenerate cases a scenario file cannot produce (validation refuses
//! them) are made here by editing the engine's input directly: coincident
//! agents, agents touching or inside a wall (rays of length zero),
//! formations whose control nodes collapse, near-singular least-squares
//! fits, and non-finite commands.

use flockform::formation::{LsBoundary, MorphParams, morph_step, nominal_nodes, spline_points};
use flockform::formation::{SplineParams, border_distance};
use flockform::math::{Pose, Real, Vec2, v2};
use flockform::methods::METHODS;
use flockform::planner::{AgentMemory, Guidance, PlannerParams, plan};
use flockform::robot::RobotParams;
use flockform::scenario::{self, Overrides};
use flockform::sim::{SimSetup, Simulation};
use proptest::prelude::*;

fn setup(name: &str, method: &str) -> SimSetup {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let sc = sc.with(&Overrides {
        method: Some(method.to_string()),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty(), "{name} {method}");
    sc.setup().expect("route planned")
}

fn parse_setup(text: &str, method: &str) -> SimSetup {
    // Read without validation: these scenes are meant to be refused.
    let sc: scenario::Scenario = toml::from_str(text).expect("parses");
    sc.with(&Overrides {
        method: Some(method.to_string()),
        ..Overrides::default()
    })
    .setup()
    .expect("route planned (or guidance none)")
}

fn finite(p: &Pose) -> bool {
    p.p.x.is_finite() && p.p.y.is_finite() && p.theta.is_finite()
}

/// Runs `steps` steps, checking every pose, speed and turn rate after each.
fn run_finite(mut sim: Simulation, steps: usize, what: &str) -> Simulation {
    for s in 0..steps {
        sim.step();
        for (i, p) in sim.poses().iter().enumerate() {
            assert!(finite(p), "{what}: agent {i} pose {p:?} at step {s}");
            assert!(
                sim.speeds()[i].is_finite() && sim.turn_rates()[i].is_finite(),
                "{what}: agent {i} command at step {s}"
            );
        }
        if sim.stop_reason().is_some() {
            break;
        }
    }
    sim
}

fn method_names() -> Vec<&'static str> {
    METHODS.iter().map(|m| m.name).collect()
}

#[test]
fn coincident_agents_stay_finite_to_the_end_of_the_run() {
    for method in method_names() {
        // Every agent on one pose: every pairwise offset is zero. The run
        // ends (arrival, stall or time limit) with every pose finite.
        let mut s = setup("open-field", method);
        let p0 = s.poses[0];
        for p in &mut s.poses {
            *p = p0;
        }
        let sim = run_finite(Simulation::new(s), usize::MAX, method);
        let moved = sim.poses().iter().filter(|p| (p.p - p0.p).length() > 1e-3);
        let arrived = sim.arrived().iter().filter(|&&a| a).count();
        eprintln!(
            "{method}: pile: {} of 15 moved off it, {arrived} arrived, {:?} at {:.1} s",
            moved.count(),
            sim.stop_reason(),
            sim.time()
        );
        assert!(sim.stop_reason().is_some());
        // Two agents on one pose, the rest as placed: the others arrive.
        let mut s = setup("open-field", method);
        s.poses[1] = s.poses[0];
        let sim = run_finite(Simulation::new(s), usize::MAX, method);
        let others = sim.arrived()[2..].iter().filter(|&&a| a).count();
        eprintln!("{method}: pair: {others} of the other 13 arrived");
        assert!(others >= 12, "{method}: {others} of 13");
    }
}

/// A scene with a block in the middle of an open field; agents are put on
/// its edge (every ray that faces it has length zero), at its corner, and
/// inside it.
const BLOCK: &str = r#"
name = "block"
time_limit = 60.0
[world]
min = [-6.0, -6.0]
max = [6.0, 6.0]
[[world.obstacles]]
kind = "rectangle"
center = [0.0, 0.0]
size = [1.0, 1.0]
[start]
position = [-3.5, 0.0]
[goal]
position = [4.0, 0.0]
"#;

#[test]
fn agents_touching_or_inside_a_wall_stay_finite() {
    for method in method_names() {
        let mut s = parse_setup(BLOCK, method);
        s.poses[0] = Pose::new(v2(-0.5, 0.0), 0.0); // on the edge, facing in
        s.poses[1] = Pose::new(v2(-0.5, -0.5), 0.7); // on the corner
        s.poses[2] = Pose::new(v2(0.0, 0.0), 2.0); // at the block's centre
        s.poses[3] = Pose::new(v2(-0.52, 0.2), std::f64::consts::PI); // body overlapping
        let sim = run_finite(Simulation::new(s), 400, method);
        assert!(sim.counters().agent_obstacle_overlap_steps > 0, "{method}");
    }
}

/// A slot 0.2 m wide, far narrower than the fully contracted formation:
/// every formation sensor reads a wall at once and the control nodes
/// collapse onto their floor.
const SLOT: &str = r#"
name = "slot"
time_limit = 60.0
[guidance]
mode = "none"
[world]
min = [-3.0, -2.0]
max = [3.0, 2.0]
[[world.obstacles]]
kind = "rectangle"
center = [0.0, 1.05]
size = [6.0, 1.9]
[[world.obstacles]]
kind = "rectangle"
center = [0.0, -1.05]
size = [6.0, 1.9]
[start]
position = [-2.0, 0.0]
[goal]
position = [2.5, 0.0]
"#;

#[test]
fn collapsed_control_nodes_stay_finite() {
    for method in ["mdrrf-ls", "mdrrf-cc", "frf"] {
        let mut s = parse_setup(SLOT, method);
        // Stack the agents along the slot's centre line, 5 cm apart.
        for (i, p) in s.poses.iter_mut().enumerate() {
            *p = Pose::new(v2(-2.5 + 0.05 * i as Real, 0.0), 0.0);
        }
        run_finite(Simulation::new(s), 400, method);
    }
}

#[test]
fn morph_with_every_sensor_at_zero_range_keeps_nodes_finite() {
    let nominal = nominal_nodes(1.0, 0.7);
    let mut nodes = nominal;
    let p = MorphParams::default();
    for readings in [
        [Some(0.0); 8],
        [Some(Real::NAN); 8],
        [Some(Real::INFINITY); 8],
    ] {
        for _ in 0..2000 {
            morph_step(&mut nodes, &nominal, &readings, &p, 0.05);
        }
        assert!(
            nodes.iter().all(|q| q.x.is_finite() && q.y.is_finite()),
            "{readings:?}: {nodes:?}"
        );
        // Both boundaries through the collapsed nodes are finite.
        let b = LsBoundary::fit(&nodes, 1e-3);
        assert!(b.classify(v2(0.01, 0.0)).is_finite());
        let mut out = Vec::new();
        spline_points(&nodes, &SplineParams::default(), &mut out);
        assert!(out.iter().all(|q| q.x.is_finite() && q.y.is_finite()));
        assert!(border_distance(Vec2::ZERO, &out).is_finite());
    }
}

#[test]
fn planner_with_zero_length_rays_and_degenerate_guidance_is_finite() {
    let robot = RobotParams::default();
    let pp = PlannerParams::default();
    let n = robot.rays;
    let pose = Pose::new(v2(1.0, 2.0), 0.3);
    let cases: Vec<(Vec<Real>, Guidance)> = vec![
        (
            vec![0.0; n],
            Guidance::Reference {
                p: v2(3.0, 2.0),
                v: Vec2::ZERO,
            },
        ),
        (
            vec![0.0; n],
            Guidance::Reference {
                p: pose.p,
                v: Vec2::ZERO,
            },
        ),
        (
            vec![0.0; n],
            Guidance::Reference {
                p: pose.p,
                v: v2(0.1, 0.0),
            },
        ),
        (vec![0.0; n], Guidance::Velocity(Vec2::ZERO)),
        (vec![1e-300; n], Guidance::Velocity(v2(1e-300, 0.0))),
        (
            (0..n).map(|k| if k % 2 == 0 { 0.0 } else { 1.0 }).collect(),
            Guidance::Velocity(v2(0.1, 0.0)),
        ),
    ];
    for (dist, g) in cases {
        let mut mem = AgentMemory::default();
        for _ in 0..50 {
            let c = plan(
                &pose, g, &dist, None, &robot, &pp, 0.117, None, &mut mem, 0.05,
            );
            assert!(
                c.v.is_finite() && c.omega.is_finite() && c.intrusion.is_finite(),
                "{g:?} {c:?}"
            );
            assert!(c.v >= 0.0);
        }
    }
}

#[test]
fn non_finite_commands_never_reach_the_robot() {
    let r = RobotParams::default();
    for cmd in [
        (Real::NAN, 0.1),
        (0.1, Real::NAN),
        (Real::INFINITY, Real::NEG_INFINITY),
    ] {
        for robot in [r.clone(), r.limited()] {
            let (v, w) = robot.actuate((0.05, 0.0), cmd, (0.0, 0.0), 0.05);
            assert!(v.is_finite() && w.is_finite(), "{cmd:?} -> {v} {w}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Near-singular least-squares fits: the eight nodes drawn as a cluster
    /// (scales from 1e-12 to 1e3 m), some on a line, some repeated: the
    /// fitted coefficients, the classification and the outline stay finite.
    #[test]
    fn near_singular_ls_fits_stay_finite(
        scale_exp in -12i32..3,
        raw in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 8),
        on_line in any::<bool>(),
        repeat in 0usize..8,
        eps_exp in -9i32..0,
    ) {
        let s = 10f64.powi(scale_exp);
        let mut nodes = [Vec2::ZERO; 8];
        for (k, (x, y)) in raw.iter().enumerate() {
            nodes[k] = v2(x * s, if on_line { 0.0 } else { y * s });
        }
        for k in 0..repeat {
            nodes[k] = nodes[0];
        }
        let b = LsBoundary::fit(&nodes, 10f64.powi(eps_exp));
        prop_assert!(b.upper.iter().chain(&b.lower).all(|x| x.is_finite()));
        for p in [Vec2::ZERO, v2(s, 0.0), v2(0.0, -s), v2(1.0, 1.0)] {
            prop_assert!(b.classify(p).is_finite());
        }
        let mut out = Vec::new();
        b.outline(64, &mut out);
        prop_assert!(out.iter().all(|q| q.x.is_finite() && q.y.is_finite()));
    }
}
