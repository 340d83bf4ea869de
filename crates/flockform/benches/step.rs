//! Criterion benchmarks of the hot paths: one simulation step per method on
//! the default tunnel, a step with many agents, the world's ray casts and
//! the LS boundary fit. Run with `cargo bench -p flockform`; compare ratios
//! measured in one run (these machines are noisy).
//!
//! History (2-core dev machine, one run each, 2026-12-13):
//! - tunnel, 15 agents, one step: mdrrf-ls ≈ 0.30 ms, frf ≈ 0.22 ms
//!   (`flockform bench tunnel`: 0.315 ms/step serial, 0.178 ms on 2 threads).

use criterion::{Criterion, criterion_group, criterion_main};
use flockform::formation::{LsBoundary, nominal_nodes};
use flockform::math::{unit, v2};
use flockform::scenario::{self, Overrides};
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
    let mut sim = sc.build();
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
    c.bench_function("formation/ls_fit+classify", |b| {
        b.iter(|| {
            let ls = LsBoundary::fit(black_box(&nodes), 0.01);
            black_box(ls.classify(v2(0.3, 0.2)))
        })
    });
}

criterion_group!(benches, step, geometry);
criterion_main!(benches);
