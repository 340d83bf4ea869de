//! Whole-simulation tests through the library API.

use flockform::scenario::{self, Overrides};
use flockform::sim::Simulation;

fn built(name: &str, o: Overrides) -> Simulation {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let sc = sc.with(&o);
    assert!(scenario::validate(&sc).is_empty());
    sc.build().expect("valid")
}

/// Golden test: the bits of every pose after 400 steps of the default
/// scenario, per method. A change here means results are no longer
/// reproducible across versions; update a constant only with a CHANGELOG
/// entry saying why.
#[test]
fn golden_pose_hash_after_400_steps() {
    for (method, golden) in GOLDEN {
        let mut sim = built(
            "open-field",
            Overrides {
                method: Some(method.to_string()),
                ..Overrides::default()
            },
        );
        for _ in 0..400 {
            sim.step();
        }
        assert_eq!(format!("{:016x}", sim.state_hash()), *golden, "{method}");
    }
}
const GOLDEN: &[(&str, &str)] = &[
    ("frf", "9ca79f09b92f3905"),
    ("mdrrf-ls", "3cb324fa27545574"),
    ("mdrrf-cc", "f61d84a189451789"),
];

#[test]
fn serial_and_parallel_steps_are_bit_identical() {
    for agents in [15, 120] {
        let o = || Overrides {
            agents: Some(agents),
            ..Overrides::default()
        };
        let mut serial = built("open-field", o());
        serial.set_parallel_threshold(usize::MAX);
        let mut parallel = built("open-field", o());
        parallel.set_parallel_threshold(0);
        for step in 0..300 {
            serial.step();
            parallel.step();
            assert_eq!(
                serial.state_hash(),
                parallel.state_hash(),
                "{agents} agents, step {step}"
            );
        }
    }
}

#[test]
fn seeds_change_the_start_but_not_the_layout_count() {
    let a = built(
        "open-field",
        Overrides {
            seed: Some(1),
            ..Overrides::default()
        },
    );
    let b = built(
        "open-field",
        Overrides {
            seed: Some(2),
            ..Overrides::default()
        },
    );
    assert_eq!(a.poses().len(), b.poses().len());
    assert_ne!(a.state_hash(), b.state_hash());
    let a2 = built(
        "open-field",
        Overrides {
            seed: Some(1),
            ..Overrides::default()
        },
    );
    assert_eq!(a.state_hash(), a2.state_hash());
    // Jitter stays within the 5 cm disc around the same reference layout.
    for (p, q) in a.poses().iter().zip(b.poses()) {
        assert!((p.p - q.p).length() <= 0.1 + 1e-12);
    }
}

/// In the 1.2 m corridor FRF may lose agents (the paper's point), but no
/// robot ever overlaps a wall.
#[test]
fn frf_in_corridor_never_touches_a_wall() {
    for seed in 1..=3 {
        let o = Overrides {
            seed: Some(seed),
            method: Some("frf".into()),
            ..Overrides::default()
        };
        let mut sim = built("corridor", o);
        assert_eq!(sim.groups()[0].method.name(), "frf");
        sim.run(|_| {});
        let c = sim.counters();
        assert_eq!(c.agent_obstacle_overlap_steps, 0, "seed {seed}: {c:?}");
        assert_eq!(c.agent_obstacle_collisions, 0, "seed {seed}");
        let arrived = sim.arrived().iter().filter(|&&a| a).count();
        assert!(arrived >= 10, "seed {seed}: only {arrived} arrived");
    }
}

#[test]
fn any_group_size_reaches_the_goal_in_the_open() {
    for agents in [1, 2, 5, 40] {
        let mut sim = built(
            "open-field",
            Overrides {
                agents: Some(agents),
                ..Overrides::default()
            },
        );
        sim.run(|_| {});
        let arrived = sim.arrived().iter().filter(|&&a| a).count();
        // Small groups all arrive. At 40 the swept safety rule leaves one
        // agent stalled 0.11 m short of its goal behind a parked neighbour
        // (README, Group size): the bar is the issue-8 one, N − 1 of N.
        let need = if agents >= 40 { agents - 1 } else { agents };
        assert!(arrived >= need, "{agents} agents: {arrived} arrived");
        assert_eq!(sim.counters().agent_obstacle_collisions, 0);
        assert_eq!(sim.counters().agent_agent_collisions, 0);
    }
}

#[test]
fn a_wall_ahead_is_never_crossed() {
    // A wall straight across the path: agents must stop at it, not pass.
    let text = scenario::builtin("open-field").unwrap().source.replace(
        "[start]",
        "[[world.obstacles]]\nkind = \"wall\"\npoints = [[4.0, -10.0], [4.0, 10.0]]\nthickness = 0.02\n\n[start]",
    );
    let sc = scenario::parse(&text, "wall-ahead").expect("valid");
    let mut sc = flockform::scenario::Scenario {
        time_limit: Some(200.0),
        ..sc
    };
    // The wall closes the field: no route, so the paper's reactive mode
    // (what an unguided build used to fall back to).
    sc.guidance.mode = flockform::guidance::GuidanceMode::None;
    let mut sim = sc.build().expect("valid");
    sim.run(|s| {
        assert!(
            s.poses().iter().all(|p| p.p.x < 4.0),
            "an agent crossed the wall at t = {}",
            s.time()
        )
    });
    assert_eq!(sim.counters().agent_obstacle_overlap_steps, 0);
    // The goal circles lie beyond the wall: nobody arrives.
    assert!(sim.arrived().iter().all(|&a| !a));
}

#[test]
fn many_groups_serial_and_parallel_are_bit_identical() {
    // Phase 0 (groups in parallel), phase 1 and the contact pass in
    // parallel against everything in order.
    let params = [
        ("formations".to_string(), "6".to_string()),
        ("per_formation".to_string(), "15".to_string()),
        ("spacing".to_string(), "0.3".to_string()),
    ];
    let sc = scenario::generate("swarm", &params, 3).expect("swarm generates");
    let mut serial = sc.build().expect("valid");
    serial.set_parallel_threshold(usize::MAX);
    let mut parallel = sc.build().expect("valid");
    parallel.set_parallel_threshold(0);
    for step in 0..200 {
        serial.step();
        parallel.step();
        assert_eq!(serial.state_hash(), parallel.state_hash(), "step {step}");
    }
    assert_eq!(serial.events(), parallel.events());
    assert_eq!(serial.counters(), parallel.counters());
    assert_eq!(serial.arrived(), parallel.arrived());
}

/// Boids and Olfati-Saber run their per-agent pass in parallel chunks over
/// the step's shared agent index: one thread in order and four threads in
/// parallel give the same bits at every step (open field and the corridor,
/// whose walls give Olfati-Saber β-agents; 120 agents: two chunks).
#[test]
fn boids_and_olfati_saber_are_bit_identical_at_1_and_4_threads() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("thread pool")
    };
    let (one, four) = (pool(1), pool(4));
    for method in ["boids", "olfati-saber"] {
        for scene in ["open-field", "corridor"] {
            let o = || Overrides {
                agents: Some(120),
                method: Some(method.to_string()),
                ..Overrides::default()
            };
            let mut serial = built(scene, o());
            serial.set_parallel_threshold(usize::MAX);
            let mut parallel = built(scene, o());
            parallel.set_parallel_threshold(0);
            let mut moved = false;
            let start = serial.state_hash();
            for step in 0..200 {
                one.install(|| serial.step());
                four.install(|| parallel.step());
                assert_eq!(
                    serial.state_hash(),
                    parallel.state_hash(),
                    "{method} in {scene}, step {step}"
                );
                moved |= serial.state_hash() != start;
            }
            assert!(moved, "{method} in {scene}: nobody moved");
            assert_eq!(serial.counters(), parallel.counters());
        }
    }
}
