//! No robot touches another or a wall: both MDRRF variants, with the
//! project's planner defaults (swept safety rule), route guidance on and
//! off, on every built-in scene and generator default, seeds 1–3 (issue 9).
//! The 20-seed and randomised-scene figures are in docs/RESULTS.md.

use flockform::experiment::compare;
use flockform::guidance::GuidanceMode;
use flockform::scenario;

#[test]
fn mdrrf_never_collides_on_the_built_in_scenes() {
    let methods: Vec<String> = ["mdrrf-ls", "mdrrf-cc"].map(String::from).to_vec();
    for guidance in [GuidanceMode::Route, GuidanceMode::None] {
        collision_free(&methods, guidance);
    }
}

fn collision_free(methods: &[String], guidance: GuidanceMode) {
    for name in [
        "tunnel",
        "u-gap",
        "corridor",
        "zigzag",
        "bottleneck",
        "forest",
    ] {
        let runs = compare(
            methods,
            &[1, 2, 3],
            |m, seed| {
                let (sc, _) = scenario::load_with(name, &[], Some(seed)).expect("built-in");
                let sc = sc.with(&scenario::Overrides {
                    method: Some(m.into()),
                    seed: Some(seed),
                    guidance: Some(guidance),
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
            assert_eq!(
                (m.agent_agent_collisions, m.agent_obstacle_collisions),
                (0, 0),
                "{name}, {} seed {}, guidance {guidance:?}",
                r.method,
                r.seed
            );
        }
    }
}
