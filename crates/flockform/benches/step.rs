//! Criterion benchmarks of the hot paths: one simulation step per method on
//! the default tunnel, a step with many agents, and the kernels
//! (docs/PERFORMANCE.md): ray casts against the world, the agent index's
//! build and query, the LS fit and classification, the reference frame.
//! Run with `cargo bench -p flockform`; compare ratios measured in one run
//! (these machines are noisy).
//!
//! History (2-core dev machine, one run each, 2026-12-13):
//! - tunnel, 15 agents, one step: mdrrf-ls ≈ 0.30 ms, frf ≈ 0.22 ms
//!   (`flockform bench tunnel`: 0.315 ms/step serial, 0.178 ms on 2 threads).

use criterion::{Criterion, criterion_group, criterion_main};
use flockform::formation::{LsBoundary, nominal_nodes, pivot_counts, reference_points};
use flockform::math::{Aabb, Pose, unit, v2};
use flockform::scenario::{self, Overrides};
use flockform::sim::AgentIndex;
use flockform::world::Candidates;
use std::hint::black_box;

fn sim_for(name: &str, method: &str, agents: Option<usize>) -> flockform::sim::Simulation {
    let (sc, _) = scenario::load(name).expect("built-in");
    let sc = sc.with(&Overrides {
        method: Some(method.into()),
        seed: Some(1),
        agents,
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    let mut sim = sc.build().expect("valid");
    // Warm up into the interesting part of the run (the taper).
    for _ in 0..400 {
        sim.step();
    }
    sim
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for method in ["mdrrf-ls", "mdrrf-cc", "frf", "boids", "olfati-saber"] {
        let mut sim = sim_for("tunnel", method, None);
        g.bench_function(format!("tunnel/{method}/15"), |b| b.iter(|| sim.step()));
    }
    let mut big = sim_for("open-field", "frf", Some(200));
    big.set_parallel_threshold(usize::MAX);
    g.bench_function("open-field/frf/200/serial", |b| b.iter(|| big.step()));
    let mut big = sim_for("open-field", "frf", Some(200));
    big.set_parallel_threshold(0);
    g.bench_function("open-field/frf/200/parallel", |b| b.iter(|| big.step()));
    g.finish();
}

fn geometry(c: &mut Criterion) {
    let (sc, _) = scenario::load("tunnel").unwrap();
    let world = scenario::build_world(&sc);
    c.bench_function("world/ray_cast/32 rays", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for k in 0..32 {
                s += world
                    .ray_cast(v2(2.0, 0.3), unit(k as f64 * 0.196), 0.11)
                    .unwrap_or(0.11);
            }
            black_box(s)
        })
    });
    let mut nodes = nominal_nodes(1.1, 1.0);
    nodes[2] *= 0.6;
    nodes[6] *= 0.7;
    c.bench_function("world/query+32 rays", |b| {
        let mut cand = Candidates::default();
        let o = v2(2.0, 0.3);
        b.iter(|| {
            world.query(&Aabb::around(o, 0.11), &mut cand);
            let mut s = 0.0;
            for k in 0..32 {
                s += world
                    .ray_cast_in(&cand, o, unit(k as f64 * 0.196), 0.11)
                    .unwrap_or(0.11);
            }
            black_box(s)
        })
    });
    let ls = LsBoundary::fit(&nodes, 0.01);
    c.bench_function("formation/ls_fit", |b| {
        b.iter(|| black_box(LsBoundary::fit(black_box(&nodes), 0.01)))
    });
    c.bench_function("formation/ls_classify", |b| {
        b.iter(|| black_box(ls.classify(black_box(v2(0.3, 0.2)))))
    });
    c.bench_function("formation/ls_disc_inside", |b| {
        b.iter(|| black_box(ls.disc_inside(black_box(v2(0.3, 0.2)), 0.11)))
    });
    let counts = pivot_counts(50, 2.0, 1.8);
    let mut refs = Vec::new();
    c.bench_function("formation/reference_points/50", |b| {
        b.iter(|| {
            reference_points(nodes[0], v2(0.0, 0.0), nodes[4], &counts, &ls, &mut refs);
            black_box(refs.len())
        })
    });
}

fn agent_index(c: &mut Criterion) {
    let sc = scenario::generate(
        "swarm",
        &[
            ("formations".into(), "200".into()),
            ("per_formation".into(), "50".into()),
        ],
        1,
    )
    .unwrap();
    let sim = sc.build().expect("valid");
    let poses: Vec<Pose> = sim.poses().to_vec();
    let mut index = AgentIndex::new(0.275);
    c.bench_function("agent_index/rebuild/10000", |b| {
        b.iter(|| index.rebuild(black_box(&poses)))
    });
    index.rebuild(&poses);
    let mut out = Vec::new();
    c.bench_function("agent_index/query x1000", |b| {
        b.iter(|| {
            let mut n = 0;
            for p in poses.iter().step_by(10) {
                index.near(Aabb::around(p.p, 0.1375), &mut out);
                n += out.len();
            }
            black_box(n)
        })
    });
}

criterion_group!(benches, step, geometry, agent_index);
criterion_main!(benches);
