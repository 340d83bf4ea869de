//! `flockform compare`: every method on every seed of one scenario, in
//! parallel, summarised per metric (mean, standard deviation, bootstrap
//! confidence interval) and compared pairwise over seeds against the first
//! method.

use crate::BadInput;
use anyhow::Context;
use flockform::experiment::journal::{Journal, JournalError};
use flockform::experiment::{self, Job, RunRecord};
use flockform::guidance::GuidanceMode;
use flockform::methods::method_names;
use flockform::render;
use flockform::scenario::{self, Overrides, ScenarioError};
use std::path::Path;

/// How each seed's scene is made.
pub struct Scenes<'a> {
    /// `--param` values (fixed under `--randomize`).
    pub params: &'a [(String, String)],
    /// Draw the generator's parameters from each seed.
    pub randomize: bool,
    /// Perturb each scene by up to this many metres.
    pub perturb: Option<f64>,
}

/// The speeds every method runs at (`--speeds`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speeds {
    /// Each method at its own speeds (the scenario's, else the method's
    /// defaults: MDRRF-LS 0.11/0.117 m/s, the others 0.07/0.075 m/s).
    PerMethod,
    /// Every method at the speed pair in force for the first method listed.
    Matched,
    /// Every method at this (v_f, v_a), m/s.
    Pair(f64, f64),
}

/// Parses `--speeds`: `method`, `matched`, or `VF,VA` in m/s.
pub fn parse_speeds(s: &str) -> Result<Speeds, String> {
    match s.trim() {
        "method" => Ok(Speeds::PerMethod),
        "matched" => Ok(Speeds::Matched),
        t => {
            let parts: Vec<&str> = t.split(',').map(str::trim).collect();
            let num = |x: &str| x.parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0);
            match parts.as_slice() {
                [a, b] => match (num(a), num(b)) {
                    (Some(vf), Some(va)) => Ok(Speeds::Pair(vf, va)),
                    _ => Err(format!(
                        "`{t}` is not two positive speeds\n  hint: write VF,VA in m/s, e.g. 0.07,0.075"
                    )),
                },
                _ => Err(format!(
                    "`{t}` is not a speed setting\n  hint: use `method` (each method's own speeds), `matched` (the first method's pair for all) or VF,VA in m/s"
                )),
            }
        }
    }
}

/// How every run is driven.
pub struct Settings {
    /// Route guidance for every run (`None`: the scenario's).
    pub guidance: Option<GuidanceMode>,
    /// Speeds of every method.
    pub speeds: Speeds,
    /// Robot preset for every run (`None`: the scenario's robots).
    pub robot: Option<flockform::robot::RobotPreset>,
}

/// A seed whose scene was refused: the parameters used and why.
struct Refused {
    seed: u64,
    params: Vec<(String, String)>,
    reason: String,
}

/// Runs the comparison and writes its files into `out`.
pub fn compare(
    arg: &str,
    scenes: &Scenes,
    methods: &[String],
    seeds: u64,
    first_seed: u64,
    settings: &Settings,
    out: &Path,
) -> anyhow::Result<()> {
    let params = scenes.params;
    let guidance = settings.guidance;
    let bad = |m: String| anyhow::Error::new(BadInput(m));
    if methods.is_empty() {
        return Err(bad(format!(
            "--methods is empty\n  hint: use some of: {}",
            method_names().join(",")
        )));
    }
    for m in methods {
        if flockform::methods::method(m).is_none() {
            return Err(bad(format!(
                "unknown method `{m}` in --methods\n  hint: use some of: {}",
                method_names().join(",")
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
    if seeds == 0 || seeds > MAX_SEEDS {
        return Err(bad(format!(
            "--seeds {seeds} is out of range\n  hint: give 1 to {MAX_SEEDS} seeds (split larger sweeps over several --first-seed)"
        )));
    }
    let all_seeds: Vec<u64> = (0..seeds).map(|k| first_seed.wrapping_add(k)).collect();
    let generator = scenario::generators::generator(arg).filter(|_| !Path::new(arg).exists());
    if scenes.randomize && generator.is_none() {
        return Err(bad(format!(
            "--randomize draws a generator's parameters, and `{arg}` is not a generator\n  hint: use one of: {}; to vary a scenario file, use --perturb",
            scenario::generators::GENERATORS
                .iter()
                .map(|g| g.name)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    if let Some(s) = scenes.perturb
        && !(s.is_finite() && (0.0..=scenario::MAX_PERTURB).contains(&s))
    {
        return Err(bad(format!(
            "--perturb {s} is out of range\n  hint: valid range is [0, {}] m",
            scenario::MAX_PERTURB
        )));
    }
    if let Some(g) = generator {
        // The parameters given are checked alone, so a typo is bad input
        // rather than a refused draw.
        g.check_params(params).map_err(|e| bad(e.to_string()))?;
    }
    let perturbing = scenes.perturb.is_some_and(|s| s > 0.0);
    // Draws that fail are recorded, not fatal, when scenes vary by seed.
    let tolerant = scenes.randomize || perturbing;
    // Build and validate every scenario up front so bad input fails before
    // any run. A generator redraws its random content from each seed, the
    // same for every method.
    let mut bases = Vec::with_capacity(all_seeds.len());
    let mut seed_list = Vec::with_capacity(all_seeds.len());
    let mut used_params: Vec<Vec<(String, String)>> = Vec::new();
    let mut refused: Vec<Refused> = Vec::new();
    let checking = crate::output::Progress::new(all_seeds.len() as u64, "scenes checked");
    for &seed in &all_seeds {
        checking.inc();
        let drawn = match generator {
            Some(g) if scenes.randomize => g.random_params_fixing(seed, params),
            _ => params.to_vec(),
        };
        // The parameters the scene is made with (widths moved when perturbing).
        let used = match (generator, scenes.perturb) {
            (Some(g), Some(s)) if s > 0.0 => g.perturbed_params(&drawn, s, seed),
            _ => drawn.clone(),
        };
        let built = scenario::load_perturbed(arg, &drawn, Some(seed), scenes.perturb).and_then(
            |(sc, label)| {
                let sc = sc.with(&Overrides {
                    seed: Some(seed),
                    guidance,
                    robot: settings.robot,
                    ..Overrides::default()
                });
                let speeds = pair_of(settings.speeds, &sc, &methods[0]);
                for m in methods {
                    let s = sc.clone().with(&Overrides {
                        method: Some(m.clone()),
                        seed: Some(seed),
                        speeds,
                        ..Overrides::default()
                    });
                    let problems = scenario::check(&s);
                    if !problems.is_empty() {
                        return Err(ScenarioError::Invalid {
                            file: format!("{label} (method {m}, seed {seed})"),
                            problems,
                        });
                    }
                }
                Ok(sc.perturbed())
            },
        );
        match built {
            Ok(sc) => {
                bases.push(sc);
                seed_list.push(seed);
                used_params.push(used);
            }
            Err(e) if tolerant => refused.push(Refused {
                seed,
                params: used,
                reason: e.to_string(),
            }),
            Err(e) => return Err(bad(e.to_string())),
        }
    }
    checking.finish();
    if bases.is_empty() {
        return Err(bad(format!(
            "every one of the {} scenes was refused; the first: {}\n  hint: see `flockform scenarios` for the ranges and rules",
            all_seeds.len(),
            refused.first().map_or("", |r| r.reason.as_str())
        )));
    }
    let base = bases[0].clone();
    let speeds = pair_of(settings.speeds, &base, &methods[0]);
    let make = |job: &Job| {
        let k = seed_list.iter().position(|&s| s == job.seed).unwrap_or(0);
        bases[k].clone().with(&Overrides {
            method: Some(job.method.clone()),
            seed: Some(job.seed),
            guidance,
            speeds,
            ..Overrides::default()
        })
    };
    crate::output::create_out_dir(out)?;
    // The journal keeps each finished run; a comparison started again with
    // the same arguments runs only what it lacks.
    let key = comparison_key(&bases, methods, &seed_list, speeds, guidance);
    let journal_path = out.join(JOURNAL);
    let (journal, kept) = Journal::open(&journal_path, &key).map_err(|e| match e {
        JournalError::Io { .. } => anyhow::Error::new(e),
        other => bad(format!(
            "{other}\n  hint: give another --out, or delete {} to start this comparison over",
            journal_path.display()
        )),
    })?;
    // table.md, written last, marks a finished comparison.
    remove_if_present(&out.join("table.md"))?;
    let jobs = experiment::jobs(methods, &seed_list);
    let mut have: std::collections::HashMap<Job, RunRecord> = kept
        .into_iter()
        .map(|r| {
            let job = Job {
                method: r.method.clone(),
                seed: r.seed,
            };
            (job, r)
        })
        .collect();
    let todo: Vec<Job> = jobs
        .iter()
        .filter(|j| !have.contains_key(*j))
        .cloned()
        .collect();
    if todo.len() < jobs.len() {
        eprintln!(
            "resuming: {} of {} runs already done (kept in {})",
            jobs.len() - todo.len(),
            jobs.len(),
            journal_path.display()
        );
    }
    let stop = crate::interrupt_flag();
    let bar = crate::output::Progress::new(todo.len() as u64, "runs");
    let append_err: std::sync::Mutex<Option<JournalError>> = std::sync::Mutex::new(None);
    let clock = std::time::Instant::now();
    let fresh = experiment::run_jobs(&todo, make, stop, |_, r| {
        if let Err(e) = journal.append(r) {
            *append_err.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        bar.inc();
    })
    .map_err(|e| bad(e.to_string()));
    bar.finish();
    let fresh = fresh?;
    let wall = clock.elapsed().as_secs_f64();
    if let Some(e) = append_err.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(anyhow::Error::new(e));
    }
    let finished = fresh.iter().flatten().count();
    for (job, r) in todo.iter().zip(fresh) {
        if let Some(r) = r {
            have.insert(job.clone(), r);
        }
    }
    if have.len() < jobs.len() {
        return Err(anyhow::Error::new(crate::Interrupted(format!(
            "interrupted: {} of {} runs done ({finished} in this session), kept in {}\n  hint: run the same command again to resume",
            have.len(),
            jobs.len(),
            journal_path.display()
        ))));
    }
    let runs: Vec<RunRecord> = jobs.iter().filter_map(|j| have.remove(j)).collect();
    let table = experiment::aggregate(methods, &runs);
    let paired = experiment::paired(methods, &runs);

    let mut scenes_note = String::new();
    if scenes.randomize {
        scenes_note.push_str(&format!(
            "Scenes: every {} parameter drawn uniformly within its range from each seed (--randomize{}). ",
            base.name,
            if params.is_empty() {
                String::new()
            } else {
                format!(
                    "; fixed: {}",
                    params
                        .iter()
                        .map(|(k, v)| format!("{k}={v}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                )
            }
        ));
    }
    if let Some((vf, va)) = speeds {
        scenes_note.push_str(&format!(
            "Speeds: every method at v_f = {vf} m/s, v_a = {va} m/s (--speeds). "
        ));
    }
    if perturbing {
        scenes_note.push_str(&format!(
            "Scenes perturbed by up to {} m from each seed (--perturb). ",
            scenes.perturb.unwrap_or(0.0)
        ));
    }
    if tolerant {
        scenes_note.push_str(&format!(
            "{} of {} draws refused{}.\n\n",
            refused.len(),
            all_seeds.len(),
            if refused.is_empty() {
                ""
            } else {
                " (runs.csv lists them with the reason); the table is over the others"
            }
        ));
    }
    if !scenes_note.is_empty() && !scenes_note.ends_with('\n') {
        scenes_note.push_str("\n\n");
    }
    let mut md = format!(
        "{} — {} seeds ({}–{}), {} runs in {:.1} s\n\n{scenes_note}{}",
        base.name,
        seeds,
        all_seeds[0],
        all_seeds[all_seeds.len() - 1],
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
    if tolerant {
        let names: Vec<String> = generator.map_or_else(Vec::new, |g| {
            g.params.iter().map(|d| d.name.to_string()).collect()
        });
        let params_of = |seed: u64| {
            let k = seed_list.iter().position(|&s| s == seed).unwrap_or(0);
            used_params[k].clone()
        };
        write(
            &out.join("runs.json"),
            &serde_json::to_string_pretty(&runs_json(&runs, &refused, params_of)?)?,
        )?;
        write(
            &out.join("runs.csv"),
            &runs_csv_scenes(&runs, &refused, &names, params_of)?,
        )?;
    } else {
        write(
            &out.join("runs.json"),
            &serde_json::to_string_pretty(&runs)?,
        )?;
        write(&out.join("runs.csv"), &runs_csv(&runs)?)?;
    }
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

/// The speed pair every method runs at, if one is imposed: `Matched` takes
/// the pair in force for `first` on `sc` (the scenario's, else its defaults).
fn pair_of(speeds: Speeds, sc: &scenario::Scenario, first: &str) -> Option<(f64, f64)> {
    match speeds {
        Speeds::PerMethod => None,
        Speeds::Pair(vf, va) => Some((vf, va)),
        Speeds::Matched => Some(scenario::speeds(&sc.clone().with(&Overrides {
            method: Some(first.into()),
            ..Overrides::default()
        }))),
    }
}

/// One row per run: method, seed, hash, then every numeric metric.
fn runs_csv(runs: &[RunRecord]) -> anyhow::Result<String> {
    let mut keys: Vec<String> = Vec::new();
    let mut rows = Vec::new();
    for r in runs {
        let v = serde_json::to_value(&r.metrics)?;
        let mut obj = v.as_object().cloned().unwrap_or_default();
        // Per-group figures as columns `g<i>.<key>`.
        if let Some(serde_json::Value::Array(groups)) = obj.remove("groups") {
            for (i, g) in groups.iter().enumerate() {
                for (k, x) in g.as_object().into_iter().flatten() {
                    obj.insert(format!("g{i}.{k}"), x.clone());
                }
            }
        }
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

/// The value of `name` in (NAME, VALUE) pairs (the last wins).
fn value_of<'a>(params: &'a [(String, String)], name: &str) -> &'a str {
    params
        .iter()
        .rev()
        .find(|(k, _)| k.trim().replace('-', "_") == name)
        .map_or("", |(_, v)| v.as_str())
}

/// Runs and refused draws as JSON: each run with `status = "ok"` and the
/// parameters of its scene, each refused draw with its reason.
fn runs_json<P: Fn(u64) -> Vec<(String, String)>>(
    runs: &[RunRecord],
    refused: &[Refused],
    params_of: P,
) -> anyhow::Result<serde_json::Value> {
    let obj = |params: &[(String, String)]| {
        serde_json::Value::Object(
            params
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
                .collect(),
        )
    };
    let mut v = Vec::new();
    for r in runs {
        let mut j = serde_json::to_value(r)?;
        j["status"] = "ok".into();
        j["params"] = obj(&params_of(r.seed));
        v.push(j);
    }
    for r in refused {
        v.push(serde_json::json!({
            "seed": r.seed,
            "status": "refused",
            "reason": r.reason,
            "params": obj(&r.params),
        }));
    }
    Ok(serde_json::Value::Array(v))
}

/// [`runs_csv`] with a `status` column, one `param.NAME` column per
/// generator parameter and a `reason` column; refused draws are rows with
/// status `refused`, no method and no metrics.
fn runs_csv_scenes<P: Fn(u64) -> Vec<(String, String)>>(
    runs: &[RunRecord],
    refused: &[Refused],
    names: &[String],
    params_of: P,
) -> anyhow::Result<String> {
    let plain = runs_csv(runs)?;
    let mut lines = plain.lines();
    let header = lines.next().unwrap_or_default();
    let metric_keys: Vec<&str> = header.split(',').skip(3).collect();
    let param_cols: String = names.iter().map(|n| format!(",param.{n}")).collect();
    let mut s = format!(
        "method,seed,status,state_hash{param_cols},{},reason\n",
        metric_keys.join(",")
    );
    for (r, line) in runs.iter().zip(lines) {
        let rest = line.splitn(4, ',').nth(3).unwrap_or_default();
        let p = params_of(r.seed);
        let vals: String = names
            .iter()
            .map(|n| format!(",{}", value_of(&p, n)))
            .collect();
        s.push_str(&format!(
            "{},{},ok,{}{vals},{rest},\n",
            r.method, r.seed, r.state_hash
        ));
    }
    let empty = ",".repeat(metric_keys.len());
    for r in refused {
        let vals: String = names
            .iter()
            .map(|n| format!(",{}", value_of(&r.params, n)))
            .collect();
        let reason = r.reason.replace('"', "'").replace('\n', " | ");
        s.push_str(&format!(",{},refused,{vals}{empty},\"{reason}\"\n", r.seed));
    }
    Ok(s)
}

/// Writes a file whole or not at all: into `NAME.tmp`, then renamed.
fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

fn remove_if_present(path: &Path) -> anyhow::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(anyhow::Error::new(e).context(format!("removing {}", path.display())))
        }
        _ => Ok(()),
    }
}

/// Most seeds one `compare` runs.
pub const MAX_SEEDS: u64 = 10_000;

/// The journal's file name in the comparison's folder.
pub const JOURNAL: &str = "journal.jsonl";

/// A hash of everything a comparison's runs depend on: the program's
/// version, each seed's scene (as TOML), the methods, seeds, speeds and
/// guidance. A journal with another key is another comparison's.
fn comparison_key(
    bases: &[scenario::Scenario],
    methods: &[String],
    seeds: &[u64],
    speeds: Option<(f64, f64)>,
    guidance: Option<GuidanceMode>,
) -> String {
    let mut h = flockform::math::Fnv1a::default();
    h.write(env!("CARGO_PKG_VERSION").as_bytes());
    for b in bases {
        h.write(b.to_toml().as_bytes());
    }
    for m in methods {
        h.write(m.as_bytes());
        h.write(b"\0");
    }
    for s in seeds {
        h.write(&s.to_le_bytes());
    }
    h.write(format!("{speeds:?}/{guidance:?}").as_bytes());
    format!("{:016x}", h.0)
}
