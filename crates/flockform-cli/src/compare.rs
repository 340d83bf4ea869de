//! `flockform compare`: every method on every seed of one scenario, in
//! parallel, summarised per metric (mean, standard deviation, bootstrap
//! confidence interval) and compared pairwise over seeds against the first
//! method.

use crate::BadInput;
use anyhow::Context;
use flockform::experiment::{self, RunRecord};
use flockform::guidance::GuidanceMode;
use flockform::methods::METHOD_NAMES;
use flockform::render;
use flockform::scenario::{self, Overrides, ScenarioError};
use std::path::Path;

/// Runs the comparison and writes its files into `out`.
pub fn compare(
    arg: &str,
    params: &[(String, String)],
    methods: &[String],
    seeds: u64,
    first_seed: u64,
    guidance: Option<GuidanceMode>,
    out: &Path,
) -> anyhow::Result<()> {
    let bad = |m: String| anyhow::Error::new(BadInput(m));
    if methods.is_empty() {
        return Err(bad(format!(
            "--methods is empty\n  hint: use some of: {}",
            METHOD_NAMES.join(",")
        )));
    }
    for m in methods {
        if !METHOD_NAMES.contains(&m.as_str()) {
            return Err(bad(format!(
                "unknown method `{m}` in --methods\n  hint: use some of: {}",
                METHOD_NAMES.join(",")
            )));
        }
    }
    if let Some(d) = methods
        .iter()
        .enumerate()
        .find_map(|(i, m)| methods[..i].contains(m).then_some(m))
    {
        return Err(bad(format!(
            "--methods names `{d}` twice\n  hint: list each method once"
        )));
    }
    if seeds == 0 || seeds > 100_000 {
        return Err(bad("--seeds must be between 1 and 100000".into()));
    }
    let seed_list: Vec<u64> = (0..seeds).map(|k| first_seed.wrapping_add(k)).collect();
    // Build and validate every scenario up front so bad input fails before
    // any run. A generator redraws its random content from each seed, the
    // same for every method.
    let mut bases = Vec::with_capacity(seed_list.len());
    for &seed in &seed_list {
        let (sc, label) =
            scenario::load_with(arg, params, Some(seed)).map_err(|e| bad(e.to_string()))?;
        for m in methods {
            let s = sc.clone().with(&Overrides {
                method: Some(m.clone()),
                seed: Some(seed),
                agents: None,
                guidance,
            });
            let problems = scenario::check(&s);
            if !problems.is_empty() {
                let e = ScenarioError::Invalid {
                    file: format!("{label} (method {m}, seed {seed})"),
                    problems,
                };
                return Err(bad(e.to_string()));
            }
        }
        bases.push(sc);
    }
    let base = bases[0].clone();
    let make = |method: &str, seed: u64| {
        let k = seed_list.iter().position(|&s| s == seed).unwrap_or(0);
        bases[k].clone().with(&Overrides {
            method: Some(method.into()),
            seed: Some(seed),
            agents: None,
            guidance,
        })
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let total = (methods.len() * seed_list.len()) as u64;
    let bar = crate::output::progress(total, "runs");
    let clock = std::time::Instant::now();
    let runs = experiment::compare(methods, &seed_list, make, || bar.inc(1));
    bar.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();
    let table = experiment::aggregate(methods, &runs);
    let paired = experiment::paired(methods, &runs);

    let mut md = format!(
        "{} — {} seeds ({}–{}), {} runs in {:.1} s\n\n{}",
        base.name,
        seeds,
        seed_list[0],
        seed_list[seed_list.len() - 1],
        runs.len(),
        wall,
        table.to_markdown()
    );
    md.push_str("\nCells: mean [95 % bootstrap CI of the mean] (runs where defined).\n");
    if methods.len() > 1 {
        md.push_str(&format!(
            "\nPaired over seeds against {} (difference = method − {0}; two-sided p):\n\n{}",
            methods[0],
            experiment::paired_markdown(&paired)
        ));
    }
    write(&out.join("table.md"), &md)?;
    write(&out.join("summary.csv"), &table.to_csv())?;
    write(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&table)?,
    )?;
    write(
        &out.join("runs.json"),
        &serde_json::to_string_pretty(&runs)?,
    )?;
    write(&out.join("runs.csv"), &runs_csv(&runs)?)?;
    write(&out.join("paired.csv"), &experiment::paired_csv(&paired))?;
    write(
        &out.join("paired.json"),
        &serde_json::to_string_pretty(&paired)?,
    )?;
    for (key, label, stats) in &table.rows {
        if stats.iter().all(|s| s.n == 0) {
            continue;
        }
        let values: Vec<f64> = stats.iter().map(|s| s.mean.unwrap_or(0.0)).collect();
        let errors: Vec<f64> = stats.iter().map(|s| s.std.unwrap_or(0.0)).collect();
        let chart = render::bar_chart(
            &format!("{label} — {}", base.name),
            methods,
            &values,
            Some(&errors),
        );
        render::save_svg(&chart, &out.join(format!("bar_{key}.svg")))?;
        render::save_png(&chart, &out.join(format!("bar_{key}.png")))?;
    }
    say!("{md}");
    say!(
        "wrote {} (table.md, summary.csv/json, runs.csv/json, paired.csv/json, bar_*.svg/png)",
        out.display()
    );
    Ok(())
}

/// One row per run: method, seed, hash, then every numeric metric.
fn runs_csv(runs: &[RunRecord]) -> anyhow::Result<String> {
    let mut keys: Vec<String> = Vec::new();
    let mut rows = Vec::new();
    for r in runs {
        let v = serde_json::to_value(&r.metrics)?;
        let obj = v.as_object().cloned().unwrap_or_default();
        if keys.is_empty() {
            keys = obj.keys().cloned().collect();
        }
        rows.push((r, obj));
    }
    let mut s = format!("method,seed,state_hash,{}\n", keys.join(","));
    for (r, obj) in rows {
        s.push_str(&format!("{},{},{}", r.method, r.seed, r.state_hash));
        for k in &keys {
            let cell = match obj.get(k) {
                Some(serde_json::Value::Null) | None => String::new(),
                Some(v) if v.is_number() || v.is_boolean() => v.to_string(),
                Some(v) => format!("\"{}\"", v.to_string().replace('"', "'")),
            };
            s.push(',');
            s.push_str(&cell);
        }
        s.push('\n');
    }
    Ok(s)
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
