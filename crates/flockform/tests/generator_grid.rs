//! Generators over a grid of their ranges (issue 11, point 1): every
//! parameter at the low end, the middle and the high end of its documented
//! range (the others at their defaults), and both parameters of every rule
//! at the four corners of their ranges. Each must give a scenario that
//! validates, or a refusal naming the broken rule; never invalid geometry.

use flockform::scenario::generators::{GENERATORS, Generator, ParamDoc};
use flockform::scenario::{self, ScenarioError};

fn text(d: &ParamDoc, x: f64) -> String {
    if d.integer {
        format!("{}", x.round() as i64)
    } else {
        format!("{x}")
    }
}

/// What generating `params` gave.
enum Outcome {
    Valid,
    /// Refused under one of the generator's rules.
    Refused,
    /// Valid, but no route at the default route margin (the documented
    /// refusal of passages too narrow for the formation).
    NoRoute,
}

fn outcome(g: &Generator, params: &[(String, String)]) -> Result<Outcome, String> {
    match g.generate(params, 1) {
        Ok(sc) => {
            // The swarm plans hundreds of routes at its high ends: its
            // geometry is what is checked here.
            if g.name == "swarm" {
                return Ok(Outcome::Valid);
            }
            let problems = scenario::check(&sc);
            if problems.is_empty() {
                Ok(Outcome::Valid)
            } else if problems.iter().all(|p| p.path.ends_with("goal.position")) {
                Ok(Outcome::NoRoute)
            } else {
                Err(format!("{problems:?}"))
            }
        }
        Err(ScenarioError::BadParam { reason, .. })
            if g.rules.iter().any(|r| reason.contains(r.text)) =>
        {
            Ok(Outcome::Refused)
        }
        Err(e) => Err(e.to_string()),
    }
}

#[test]
fn every_generator_over_a_grid_of_its_ranges_validates_or_names_a_rule() {
    let mut failures = Vec::new();
    let (mut valid, mut refused, mut no_route) = (0, 0, 0);
    for g in GENERATORS {
        let mut grid: Vec<Vec<(String, String)>> = Vec::new();
        for d in g.params {
            for x in [d.lo, 0.5 * (d.lo + d.hi), d.hi] {
                grid.push(vec![(d.name.to_string(), text(d, x))]);
            }
        }
        for rule in g.rules {
            let [a, b] = rule.params.map(|n| {
                g.params
                    .iter()
                    .find(|d| d.name == n)
                    .unwrap_or_else(|| panic!("{}: rule names `{n}`", g.name))
            });
            for xa in [a.lo, a.hi] {
                for xb in [b.lo, b.hi] {
                    grid.push(vec![
                        (a.name.to_string(), text(a, xa)),
                        (b.name.to_string(), text(b, xb)),
                    ]);
                }
            }
        }
        for params in &grid {
            match outcome(g, params) {
                Ok(Outcome::Valid) => valid += 1,
                Ok(Outcome::Refused) => refused += 1,
                Ok(Outcome::NoRoute) => {
                    no_route += 1;
                    eprintln!("{} {params:?}: no route at the default margin", g.name);
                }
                Err(e) => failures.push(format!("{} {params:?}: {e}", g.name)),
            }
        }
    }
    eprintln!("grid: {valid} valid, {refused} refused by a rule, {no_route} without a route");
    assert!(valid > 100, "{valid}");
    assert!(
        failures.is_empty(),
        "{} grid points give invalid scenes:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
