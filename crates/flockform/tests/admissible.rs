//! Issue 11's property tests: random admissible scenarios (every generator,
//! its parameters drawn across their whole documented ranges, every method,
//! both guidance modes) never panic and never produce a non-finite pose or a
//! robot whose centre is inside a wall; and the scenario parser, fed mutated
//! text, answers every input with a scenario or an error, never a panic.

use flockform::methods::method_names;
use flockform::scenario::{self, Overrides, generators::GENERATORS};
use proptest::prelude::*;

/// Steps each drawn scene runs (the start of a run is where the most
/// different situations meet: starts next to walls, first contractions).
const STEPS: u64 = 120;

/// Random draws (generator, seed, method, route or not).
const DRAWS: u32 = 600;

/// Largest share of draws that may be skipped as refused (a rule between
/// generator parameters, or no route for the formation): above it the
/// property would say little about the generators' ranges.
const MAX_SKIPPED: f64 = 0.25;

#[test]
fn random_admissible_scenes_keep_every_pose_finite_and_out_of_walls() {
    use std::sync::atomic::{AtomicU32, Ordering};
    let refused = AtomicU32::new(0);
    let unchecked = AtomicU32::new(0);
    let ran = AtomicU32::new(0);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(DRAWS));
    let strategy = (
        0..GENERATORS.len(),
        0u64..1_000_000,
        0usize..16,
        any::<bool>(),
    );
    let result = runner.run(&strategy, |(g, seed, m, route)| {
        let generator = &GENERATORS[g];
        // The swarm's counts stay small (its whole range, up to 100,000
        // agents, is the scale benchmarks' business); every other parameter
        // of every generator is drawn across its range.
        let fixed: Vec<(String, String)> = if generator.name == "swarm" {
            vec![
                ("formations".into(), (1 + seed % 4).to_string()),
                ("per_formation".into(), (3 + seed % 13).to_string()),
            ]
        } else {
            Vec::new()
        };
        let params = generator.random_params_fixing(seed, &fixed);
        // A draw the generator refuses (a documented rule between
        // parameters) is not admissible: nothing to run.
        let Ok(sc) = generator.generate(&params, seed) else {
            refused.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        };
        let methods = method_names();
        let guidance = if route {
            flockform::guidance::GuidanceMode::Route
        } else {
            flockform::guidance::GuidanceMode::None
        };
        let mut sc = sc.with(&Overrides {
            method: Some(methods[m % methods.len()].to_string()),
            guidance: Some(guidance),
            ..Overrides::default()
        });
        if !scenario::check(&sc).is_empty() {
            unchecked.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        }
        ran.fetch_add(1, Ordering::Relaxed);
        sc.time_limit = Some(STEPS as f64 * sc.dt);
        let mut sim = sc.build().expect("valid");
        let world = sim.world().clone();
        for _ in 0..STEPS {
            sim.step();
            for (i, p) in sim.poses().iter().enumerate() {
                prop_assert!(
                    p.p.x.is_finite() && p.p.y.is_finite() && p.theta.is_finite(),
                    "{} {:?} agent {}: {:?}",
                    generator.name,
                    params,
                    i,
                    p
                );
                prop_assert!(
                    !world.inside_obstacle(p.p),
                    "{} {:?} {} seed {}: agent {} at {:?} is inside a wall at t = {}",
                    generator.name,
                    params,
                    sc.method.name,
                    seed,
                    i,
                    p.p,
                    sim.time()
                );
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (refused, unchecked, ran) = (
        refused.into_inner(),
        unchecked.into_inner(),
        ran.into_inner(),
    );
    let total = refused + unchecked + ran;
    let skipped = (refused + unchecked) as f64 / total as f64;
    eprintln!(
        "{total} draws: {ran} ran, {refused} refused by the generator, {unchecked} refused by the checks (mostly no route): {:.1} % skipped",
        100.0 * skipped
    );
    assert!(
        skipped < MAX_SKIPPED,
        "{:.1} % of the draws were skipped as refused",
        100.0 * skipped
    );
}

/// Mutations of a valid scenario's text: a byte replaced, a span deleted or
/// duplicated, or a token inserted.
fn mutated() -> impl Strategy<Value = String> {
    let base = scenario::generate("corridor", &[], 1).unwrap().to_toml();
    let n = base.len();
    let tokens = prop::sample::select(vec![
        "=",
        "[",
        "]",
        "[[",
        "]]",
        "\"",
        "nan",
        "inf",
        "-1",
        "1e308",
        "0",
        "{",
        "}",
        ",",
        "\n",
        "[world]",
        "kind = \"circle\"",
        "1979-05-27",
        "true",
        "'",
        "#",
        "\u{0}",
        "é",
    ]);
    (0..n, 0..n, 0usize..4, tokens, any::<u8>()).prop_map(move |(a, b, op, tok, byte)| {
        let (lo, hi) = (a.min(b), a.max(b).min(a.min(b) + 40));
        let mut s = base.clone().into_bytes();
        match op {
            0 => s[lo] = byte,
            1 => {
                s.drain(lo..hi);
            }
            2 => {
                let dup = s[lo..hi].to_vec();
                s.splice(hi..hi, dup);
            }
            _ => {
                s.splice(lo..lo, tok.bytes());
            }
        }
        String::from_utf8_lossy(&s).into_owned()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn the_parser_answers_mutated_text_without_panicking(text in mutated()) {
        // Ok or a located error; either way no panic and, for an error, a
        // message and a hint.
        if let Err(e) = scenario::parse(&text, "fuzz.toml") {
            let msg = e.to_string();
            prop_assert!(msg.contains("fuzz.toml"), "{msg}");
        }
    }
}
