//! No allocation in the step loop: a counting global allocator
//! (`stats_alloc`, this test binary only; its one test runs alone) counts heap allocations during
//! `Simulation::step` after a warm-up, per method and workload.

use flockform::guidance::GuidanceMode;
use flockform::robot::RobotPreset;
use flockform::scenario::{self, Overrides};
use flockform::sim::Simulation;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Allocations (and reallocations) during `steps` steps of `sim` after
/// `warm` steps. With `ALLOC_DEBUG` set, prints the steps that allocated.
fn count(sim: &mut Simulation, warm: usize, steps: usize) -> u64 {
    for _ in 0..warm {
        sim.step();
    }
    let debug = std::env::var_os("ALLOC_DEBUG").is_some();
    let region = Region::new(GLOBAL);
    for k in 0..steps {
        let r = Region::new(GLOBAL);
        sim.step();
        let c = r.change();
        if debug && c.allocations + c.reallocations > 0 {
            eprintln!(
                "  step {k}: {} allocations, {} reallocations, {} bytes",
                c.allocations, c.reallocations, c.bytes_allocated
            );
        }
    }
    let c = region.change();
    (c.allocations + c.reallocations) as u64
}

fn built(scene: &str, o: Overrides) -> Simulation {
    let (sc, _) = scenario::load(scene).expect("built-in loads");
    sc.with(&o).build().expect("valid")
}

/// After a warm-up no step allocates: what remains over a window is buffer
/// growth to a new high-water mark (a scratch list meeting more
/// neighbours or obstacles than ever before: a few per hundreds of steps,
/// dying out) and, on parallel paths, rayon's own bookkeeping (its
/// work-stealing deques' epoch garbage bags, about 1.5 KB every 20–30
/// steps). The bound, fewer than one allocation per four steps in every
/// configuration, fails for anything allocated per step.
#[test]
fn steps_after_warm_up_do_not_allocate() {
    let mut report = Vec::new();
    // Every method of the registry, so a new one is covered too.
    for method in flockform::methods::METHODS.iter().map(|m| m.name) {
        for (guidance, robot) in [
            (GuidanceMode::Route, RobotPreset::Ideal),
            (GuidanceMode::None, RobotPreset::Noisy),
        ] {
            let mut sim = built(
                "tunnel",
                Overrides {
                    method: Some(method.into()),
                    guidance: Some(guidance),
                    robot: Some(robot),
                    ..Overrides::default()
                },
            );
            let n = count(&mut sim, 300, 400);
            report.push((format!("tunnel {method} {guidance:?} {robot:?}"), 400, n));
        }
        // Many agents: every parallel path (per-agent method work, phase 1,
        // contacts).
        let mut sim = built(
            "open-field",
            Overrides {
                method: Some(method.into()),
                agents: Some(200),
                ..Overrides::default()
            },
        );
        sim.set_parallel_threshold(0);
        let n = count(&mut sim, 100, 200);
        report.push((format!("open-field 200 {method} parallel"), 200, n));
    }
    // Many groups: phase 0's groups in parallel too.
    let params = [
        ("formations".to_string(), "8".to_string()),
        ("per_formation".to_string(), "25".to_string()),
    ];
    let mut swarm = scenario::generate("swarm", &params, 1)
        .expect("swarm generates")
        .build()
        .expect("valid");
    swarm.set_parallel_threshold(0);
    let n = count(&mut swarm, 50, 200);
    report.push(("swarm 8 x 25 parallel".into(), 200, n));
    for (what, steps, n) in &report {
        eprintln!("{n:>5} allocations in {steps} steps: {what}");
    }
    for (what, steps, n) in &report {
        assert!(
            n * 4 < *steps as u64,
            "{what}: {n} allocations in {steps} steps"
        );
    }
}
